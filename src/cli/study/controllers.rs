//! `railcosim study controllers`: every control law of the controller
//! ([`railcosim_controller::STRATEGY_NAMES`], with its default gains) on the MR dampers of
//! the full vehicle against the passive suspension (PSS, the launch file as shipped), on
//! each track at each speed, at the carbody CG and above both bogies.
//!
//! The tracks are the study's (`eq19`: `launch/vehicle-eq19.toml`, `german-high`:
//! `launch/vehicle-german-high.toml`, a spectrum name or a launch file); a law case is the
//! track's file with `damper.model=mr; controller.strategy=<law>`, which is
//! `launch/vehicle-mr.toml` with that track's keys. `passive` in the law list is the MR
//! damper at 0 A, not PSS.
//!
//! Outputs in the study folder: `ranking.md` (the ranking table, then the PRI and value
//! tables per track), `controllers.csv` (long format), `controllers.json`, and one
//! `controllers-<track>.svg` per track. The ranking orders the laws by their mean PRI of
//! the rms vertical acceleration against PSS over every track, speed and point
//! (docs/controller-study.md §1).

pub mod eval;
mod tables;

use super::{track_base, StudyArgs};
use crate::run_dir;
use anyhow::{bail, Context};
use eval::{LawCase, Setup, REFERENCE};
use railcosim_controller::STRATEGY_NAMES;
use std::process::ExitCode;
use std::time::Instant;

/// The laws of `--laws` (default: every law), checked against the controller's list.
pub fn parse_laws(laws: &[String]) -> anyhow::Result<Vec<String>> {
    if laws.is_empty() {
        return Ok(STRATEGY_NAMES.iter().map(|s| (*s).to_owned()).collect());
    }
    let mut out: Vec<String> = Vec::new();
    for l in laws.iter().map(|l| l.trim()) {
        if !STRATEGY_NAMES.contains(&l) {
            bail!("unknown law {l:?} (known: {})", STRATEGY_NAMES.join(", "));
        }
        if !out.iter().any(|o| o == l) {
            out.push(l.to_owned());
        }
    }
    Ok(out)
}

/// Checks `--speeds` and `--duration`.
pub fn check_speeds_duration(speeds: &[f64], duration: f64) -> anyhow::Result<()> {
    if speeds.is_empty() {
        bail!("--speeds is empty: give at least one speed [km/h]");
    }
    if let Some(v) = speeds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        bail!("--speeds: {v} is not a positive speed [km/h]");
    }
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration must be > 0 s, got {duration}");
    }
    Ok(())
}

/// Runs the study.
pub fn run(a: StudyArgs) -> anyhow::Result<ExitCode> {
    let laws = parse_laws(&a.laws)?;
    check_speeds_duration(&a.speeds, a.duration)?;
    if !a.cases.is_empty() {
        bail!("study controllers takes --laws, not --case");
    }
    let tracks = a
        .track
        .iter()
        .map(|t| track_base(t))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let out = run_dir::choose(a.out.as_deref(), "study-controllers")
        .context("creating the study folder")?;
    if !a.in_process {
        crate::launcher::install_ctrl_c();
    }
    let mut cases = vec![LawCase::reference()];
    cases.extend(laws.iter().map(|l| LawCase::mr(l, l, &[])));
    let setup = Setup {
        tracks,
        speeds: a.speeds.clone(),
        duration: a.duration,
        settle: a.settle,
        seed: a.seed,
        extra: a.set.clone(),
        in_process: a.in_process,
        jobs: a.jobs,
        progress: !a.quiet,
    };
    let started = Instant::now();
    let outcomes = eval::run(&setup, &cases, &out)?;
    let wall = started.elapsed().as_secs_f64();

    let track_names: Vec<String> = setup.tracks.iter().map(|t| t.name.clone()).collect();
    let grid = tables::Grid {
        tracks: &track_names,
        speeds: &setup.speeds,
        laws: &laws,
        outcomes: &outcomes,
    };
    let ranking = grid.ranking();
    let mut md = format!(
        "# railcosim study controllers\n\nEvery law with its default gains on the MR dampers against {REFERENCE} \
         (the passive suspension): run duration {} s, settling {}, seed {}; PRI = (PSS - x) / PSS x 100 [%], \
         positive is better than passive.\n\n",
        a.duration,
        a.settle.map_or("the larger of 5 s and the fade-in".to_owned(), |s| format!("{s} s")),
        a.seed.map_or("as in the launch files".to_owned(), |s| s.to_string()),
    );
    md.push_str(&tables::ranking_table(&ranking));
    md.push_str(&grid.detail_tables());
    let mut files = vec![
        "ranking.md".to_owned(),
        "controllers.csv".to_owned(),
        "controllers.json".to_owned(),
    ];
    for t in &track_names {
        let svg = format!("controllers-{}.svg", super::slug(t));
        grid.figure(t).save(out.join(&svg))?;
        files.push(svg);
    }
    std::fs::write(out.join("ranking.md"), &md)?;
    std::fs::write(out.join("controllers.csv"), grid.csv())?;
    let doc = serde_json::json!({
        "study": "controllers",
        "transport": if a.in_process { "in-process" } else { "processes" },
        "out": out.display().to_string(),
        "wall_s": wall,
        "duration_s": a.duration,
        "seed": a.seed,
        "tracks": track_names,
        "speeds_kmh": setup.speeds,
        "laws": laws,
        "cases": cases,
        "ranking": ranking,
        "failed": outcomes.iter().filter(|o| o.result.error.is_some()).count(),
        "results": outcomes,
        "files": files,
    });
    std::fs::write(
        out.join("controllers.json"),
        serde_json::to_string_pretty(&doc)?,
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{md}");
        println!(
            "study controllers: {} runs in {wall:.1} s, {} failed; files in {}",
            outcomes.len(),
            doc["failed"],
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_come_from_the_controller_and_unknown_ones_are_errors() {
        assert_eq!(parse_laws(&[]).unwrap().len(), STRATEGY_NAMES.len());
        let l = parse_laws(&["sa-c".into(), "pid".into(), "sa-c".into()]).unwrap();
        assert_eq!(l, vec!["sa-c", "pid"]);
        let e = parse_laws(&["magic".into()]).unwrap_err().to_string();
        assert!(
            e.contains("unknown law \"magic\"") && e.contains("sa-c"),
            "{e}"
        );
        assert!(check_speeds_duration(&[], 1.0)
            .unwrap_err()
            .to_string()
            .contains("--speeds is empty"));
        assert!(check_speeds_duration(&[-3.0], 1.0).is_err());
        assert!(check_speeds_duration(&[60.0], 0.0).is_err());
    }
}
