//! `railcosim launch <file.toml>`.

use crate::realtime_figures::{figures, print as print_nodes, steal_note};
use crate::{inprocess, launcher, run_dir};
use anyhow::Context;
use clap::Args;
use railcosim_launch::LaunchPlan;
use railcosim_runtime::schedule::ClockMode;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `launch`.
#[derive(Debug, Args)]
pub struct LaunchArgs {
    /// Launch file (TOML).
    pub file: PathBuf,
    /// Run every node in this process through the in-memory bus (fast, no network).
    #[arg(long)]
    pub in_process: bool,
    /// Folder for the run's files (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override a launch-file value: `speed_kmh=120`, `run.duration=5`,
    /// `track.amplitude=0.005` (node.key means nodes.<node>.config.<key>).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Join an external Zenoh router (e.g. `tcp/10.0.0.1:7447`) instead of the embedded one.
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh configuration file (JSON5) for the launcher and every node.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Start only these nodes on this host (comma-separated); the others run elsewhere.
    #[arg(long, value_delimiter = ',')]
    pub only: Option<Vec<String>>,
    /// Run id shared by the launchers of a multi-host run (default: generated;
    /// `[A-Za-z0-9_.-]`).
    #[arg(long, value_parser = railcosim_msgs::keys::parse_run_id)]
    pub run_id: Option<String>,
    /// Multi-host: do not publish the start signal; the leader launcher on another host
    /// does once every node of the file, on every host, is up.
    #[arg(long)]
    pub follower: bool,
    /// `user:password` file with the Zenoh identities of this launcher (user `launcher`,
    /// or --zenoh-user) and of its nodes (user = node name), for routers that require
    /// authentication (see launch/acl/).
    #[arg(long)]
    pub credentials: Option<PathBuf>,
    /// Zenoh user of this launcher (default `launcher`).
    #[arg(long, requires = "credentials")]
    pub zenoh_user: Option<String>,
    /// Realtime only: start these controller nodes again if their process is lost; the new
    /// process joins at the current tick (the damper is in fail-safe meanwhile).
    #[arg(long, value_delimiter = ',')]
    pub respawn: Vec<String>,
    /// Link of the embedded router and the peers: `unix` (default) or `tcp` (loopback), for
    /// comparisons.
    #[arg(long, hide = true)]
    pub local_link: Option<crate::local_link::LinkKind>,
    /// Embedded router without per-run credentials and access control: any local process
    /// can join and publish (today's open behaviour; a warning says so), in a realtime run
    /// at most 4 puts per tick per session on each hot-path port. By default the
    /// embedded router admits only this run's nodes and the identities the launch file's
    /// `[access]` names (credentials in `<out>/access/`), with the graph-derived ACL.
    #[arg(long, conflicts_with = "connect")]
    pub insecure: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// In-process live swap: `K:node/what=JSON` applies admin request `what` to `node` at the
    /// boundary of tick K, e.g. `5000:damper/active-controller={"controller":"shadow"}` or
    /// `5000:controller/strategy={"strategy":"sa-c"}` (process runs: send the admin query).
    #[arg(long, value_name = "K:NODE/WHAT=JSON")]
    pub swap: Vec<String>,
}

/// Runs a launch file.
pub fn run(a: LaunchArgs) -> anyhow::Result<ExitCode> {
    let plan = LaunchPlan::load(&a.file, &a.set)?;
    let out = run_dir::choose(a.out.as_deref(), &plan.launch.run.name)
        .context("creating the run folder")?;
    let started = std::time::Instant::now();
    let swaps = a
        .swap
        .iter()
        .map(|s| inprocess::parse_swap(&plan, s))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !swaps.is_empty() && !a.in_process {
        anyhow::bail!(
            "--swap schedules admin requests of an --in-process run; in a process run send the query \
             railcosim/<run>/<node>/admin/<what> with {{..., \"at_tick\": K}} instead"
        );
    }
    let (transport, summaries, extra) = if a.in_process {
        let s = inprocess::run(&plan, &out, &swaps, !a.quiet)?;
        ("in-process", s, serde_json::Value::Null)
    } else {
        launcher::install_ctrl_c();
        let t = launcher::Transport {
            connect: a.connect.clone(),
            zenoh_config: a.zenoh_config.clone(),
            only: a.only.clone(),
            run_id: a.run_id.clone(),
            follower: a.follower,
            credentials: a.credentials.clone(),
            zenoh_user: a.zenoh_user.clone(),
            respawn: a.respawn.clone(),
            local_link: a.local_link,
            insecure: a.insecure,
            frozen_models: false,
        };
        let o = launcher::run(&plan, &out, &t, !a.quiet)?;
        let s = o
            .reports
            .iter()
            .map(|(n, r)| (n.clone(), r.summary.clone()))
            .collect();
        let nodes = serde_json::to_value(&o.reports)?;
        // Exact rejected/stale counts of every node into the recorder's summary.json.
        if out.join("summary.json").exists() {
            railcosim_recorder::merge_node_reports(&out, &nodes)
                .context("merging node reports into summary.json")?;
        }
        let respawns = serde_json::to_value(&o.respawns)?;
        let realtime = (plan.launch.run.mode == ClockMode::Realtime).then(|| figures(&o));
        (
            "processes",
            s,
            serde_json::json!({
                "run_id": o.run_id,
                "data_plane": o.data_plane,
                "nodes": nodes,
                "respawns": respawns,
                "realtime": realtime,
                "host_steal_ms": o.host_steal_ms,
            }),
        )
    };
    let wall = started.elapsed().as_secs_f64();
    let comparison = crate::baseline::run(&plan, &out)?;
    let clock = plan.clock();
    let recorder = summaries
        .iter()
        .find(|(_, v)| v.get("points").is_some())
        .map(|(_, v)| v.clone())
        .unwrap_or(serde_json::Value::Null);
    let doc = serde_json::json!({
        "ok": true,
        "file": plan.file,
        "out": out.display().to_string(),
        "transport": transport,
        "ticks": clock.end_tick,
        "wall_s": wall,
        "ticks_per_s": clock.end_tick as f64 / wall.max(1e-9),
        "recorder": recorder,
        "distributed": extra,
        "baseline": comparison,
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print_summary(&doc);
        let d = &doc["distributed"];
        if !d["realtime"].is_null() {
            let steal = steal_note(&d["host_steal_ms"]);
            let plane = d["data_plane"].as_str().unwrap_or("?");
            let title = format!("realtime, every node, on {plane}{steal}");
            print_nodes(&title, &d["realtime"]);
        }
        if let Some(c) = &comparison {
            crate::baseline::print(c);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_summary(doc: &serde_json::Value) {
    println!(
        "run ok: {} ticks in {:.2} s ({:.0} ticks/s, {}); files in {}",
        doc["ticks"],
        doc["wall_s"].as_f64().unwrap_or(0.0),
        doc["ticks_per_s"].as_f64().unwrap_or(0.0),
        doc["transport"].as_str().unwrap_or(""),
        doc["out"].as_str().unwrap_or("")
    );
    let r = &doc["recorder"];
    if let Some(points) = r["points"].as_array() {
        println!(
            "  settle {:.3} s; carbody rms after settling:",
            r["settle_s"].as_f64().unwrap_or(0.0)
        );
        println!(
            "  {:<7} {:>14} {:>14} {:>13} {:>13}",
            "point", "acc_z [m/s^2]", "acc_y [m/s^2]", "disp_z [mm]", "disp_y [mm]"
        );
        for (name, p) in ["cg", "front", "rear"].iter().zip(points) {
            println!(
                "  {:<7} {:>14.5} {:>14.5} {:>13.4} {:>13.4}",
                name,
                p["rms_acc_vertical"].as_f64().unwrap_or(f64::NAN),
                p["rms_acc_lateral"].as_f64().unwrap_or(f64::NAN),
                1e3 * p["rms_disp_vertical"].as_f64().unwrap_or(f64::NAN),
                1e3 * p["rms_disp_lateral"].as_f64().unwrap_or(f64::NAN),
            );
        }
        print_indices(r);
        let gaps: u64 = r["gaps"]
            .as_object()
            .map(|m| {
                m.values()
                    .filter_map(|v| v.as_array())
                    .map(|a| a.len() as u64)
                    .sum()
            })
            .unwrap_or(0);
        println!(
            "  gaps {gaps}, stale ticks {}, fail-safe ticks {}, events {}",
            r["stale_ticks"],
            r["failsafe_ticks"],
            r["events"].as_array().map_or(0, |e| e.len())
        );
    }
}

fn print_indices(r: &serde_json::Value) {
    let Some(ride) = r["ride"].as_array() else {
        return;
    };
    if ride.iter().all(|p| p["headline"].is_null()) {
        if let Some(e) = ride.first().and_then(|p| p["error"].as_str()) {
            println!("  ride indices: none ({e})");
        }
        return;
    }
    println!(
        "  ride indices ({:.1} s after settling): {:<6} {:>8} {:>8} {:>8} {:>8} {:>10} {:>10} {:>7}",
        r["record_s"].as_f64().unwrap_or(0.0),
        "point",
        "RQ z",
        "RC z",
        "RQ y",
        "RC y",
        "a_w Wk z",
        "a_w Wd y",
        "N_MV"
    );
    for p in ride {
        let h = &p["headline"];
        let g = |k: &str| h[k].as_f64().unwrap_or(f64::NAN);
        println!(
            "  {:>37} {:<6} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>10.4} {:>10.4} {:>7.3}",
            "",
            p["point"].as_str().unwrap_or("?"),
            g("wz_quality_vertical"),
            g("wz_comfort_vertical"),
            g("wz_quality_lateral"),
            g("wz_comfort_lateral"),
            g("a_w_vertical_wk"),
            g("a_w_lateral_wd"),
            g("n_mv")
        );
    }
}
