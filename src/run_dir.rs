//! Where a run's files go.

use std::path::{Path, PathBuf};

/// `out` if given, else a new folder `runs/<name>-<unix seconds>-<pid>`.
pub fn choose(out: Option<&Path>, name: &str) -> std::io::Result<PathBuf> {
    let dir = match out {
        Some(p) => p.to_path_buf(),
        None => {
            let secs = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0);
            PathBuf::from("runs").join(format!("{name}-{secs}-{}", std::process::id()))
        }
    };
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// Metadata the recorder copies into `summary.json`.
pub fn meta(plan: &railcosim_launch::LaunchPlan, transport: &str) -> serde_json::Value {
    let r = &plan.launch.run;
    serde_json::json!({
        "software": format!("railcosim {}", env!("CARGO_PKG_VERSION")),
        "launch_file": plan.file,
        "launch": plan.resolved_toml,
        "run": r.name,
        "mode": r.mode.name(),
        "dt": r.dt,
        "duration": r.duration,
        "seed": r.seed,
        "speed_kmh": r.speed_kmh,
        "transport": transport,
    })
}
