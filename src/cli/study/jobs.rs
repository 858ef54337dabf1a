//! The study's cases as independent jobs, run in parallel across cores (`rayon`), and what
//! each case keeps on disk.
//!
//! Every case is its own run (its own nodes, its own folder, its own embedded router in the
//! process mode) and shares nothing with the others, so running them concurrently gives the
//! same numbers as running them one after the other; results are collected in job order,
//! so the tables are byte-identical whatever `--jobs` is.
//!
//! Outputs: by default a case keeps its `summary.json` (the indices the tables come from)
//! and its plots with their thinned data (bounded, a few hundred kB: the study's Figs.
//! 16-17 are drawn from them), nothing per tick: the study turns the recorder's MCAP off and, as long
//! as the recorder has no switch for its per-tick CSV, deletes `timeseries.csv` once the
//! case is done. `--keep-timeseries` keeps every per-tick output of every case.

use super::{read_headlines, short_error, CaseResult};
use crate::{inprocess, launcher};
use railcosim_launch::{LaunchPlan, NodeKind};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// One case to run.
pub struct Job {
    /// Track name.
    pub track: String,
    /// Speed [km/h].
    pub speed: f64,
    /// Case label.
    pub case: String,
    /// Settling time [s].
    pub settle: f64,
    /// Run folder.
    pub dir: PathBuf,
    /// The plan, or why it cannot be built.
    pub plan: Result<LaunchPlan, String>,
}

/// Per-case recorder overrides that switch off the per-tick outputs of every recorder of
/// `probe` (`<recorder>.mcap=false` and
/// `<recorder>.timeseries=off` where the recorder knows that key). Empty when
/// `keep_timeseries`.
pub fn quiet_recorder_sets(
    file: &str,
    text: &str,
    common: &[String],
    probe: &LaunchPlan,
    keep_timeseries: bool,
) -> Vec<String> {
    if keep_timeseries {
        return vec![];
    }
    let mut sets = Vec::new();
    for n in probe.nodes.iter().filter(|n| n.kind == NodeKind::Recorder) {
        sets.push(format!("{}.mcap=false", n.name));
        let off = format!("{}.timeseries=\"off\"", n.name);
        let mut trial = common.to_vec();
        trial.push(off.clone());
        if LaunchPlan::from_text(file, text, &trial).is_ok() {
            sets.push(off);
        }
    }
    sets
}

/// Files of a finished case that only `--keep-timeseries` keeps.
const PER_TICK_FILES: [&str; 2] = ["timeseries.csv", "run.mcap"];

/// The study's progress (cases done), shared by the worker threads.
pub struct Progress {
    bar: crate::progress::Progress,
}

impl Progress {
    /// A display of `total` cases; `show = false` draws nothing.
    pub fn new(total: usize, show: bool) -> Self {
        Self {
            bar: crate::progress::Progress::new("study", total as u64, "cases", show),
        }
    }
    /// One more case done (`what`: which, and whether it failed).
    pub fn case_done(&self, what: &str) {
        self.bar.step(what);
    }
    /// Ends the display.
    pub fn end(&self) {
        self.bar.finish();
    }
}

/// How the cases are run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// In-process (else one process per node over Zenoh).
    pub in_process: bool,
    /// Keep the per-tick files of every case.
    pub keep_timeseries: bool,
    /// Cases run at once (0: one per core).
    pub jobs: usize,
}

/// Runs every job, `opts.jobs` at a time, and returns the results in job order.
pub fn run_all(
    jobs: Vec<Job>,
    opts: RunOptions,
    progress: &Progress,
) -> anyhow::Result<Vec<CaseResult>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .thread_name(|i| format!("study-{i}"))
        .build()?;
    pool.install(|| {
        jobs.into_par_iter()
            .map(|job| run_one(job, opts, progress))
            .collect()
    })
}

fn run_one(job: Job, opts: RunOptions, progress: &Progress) -> anyhow::Result<CaseResult> {
    std::fs::create_dir_all(&job.dir)?;
    let t = Instant::now();
    let outcome: Result<(), String> = match &job.plan {
        Err(e) => Err(e.clone()),
        Ok(plan) => execute(plan, &job, opts.in_process).map_err(|e| short_error(&e)),
    };
    let wall_s = t.elapsed().as_secs_f64();
    let mut res = CaseResult {
        track: job.track,
        speed_kmh: job.speed,
        case: job.case,
        dir: job.dir.display().to_string(),
        settle_s: job.settle,
        error: None,
        wall_s,
        points: vec![None; 3],
        notes: vec![],
        rejected: 0,
        stale_inputs: 0,
    };
    match outcome.and_then(|_| read_headlines(&job.dir).map_err(|e| format!("{e:#}"))) {
        Ok(n) => {
            res.points = n.points;
            res.notes = n.notes;
            res.rejected = n.rejected;
            res.stale_inputs = n.stale;
        }
        Err(e) => res.error = Some(e),
    }
    if !opts.keep_timeseries {
        for f in PER_TICK_FILES {
            let _ = std::fs::remove_file(job.dir.join(f));
        }
    }
    let failed = if res.error.is_some() { " (failed)" } else { "" };
    progress.case_done(&format!(
        "{} {} km/h {}{failed}",
        res.track, res.speed_kmh, res.case
    ));
    Ok(res)
}

fn execute(plan: &LaunchPlan, job: &Job, in_process: bool) -> anyhow::Result<()> {
    if in_process {
        inprocess::run(plan, &job.dir, &[], false).map(|_| ())
    } else {
        let o = launcher::run(plan, &job.dir, &launcher::Transport::default(), false)?;
        let reports = serde_json::to_value(&o.reports)?;
        railcosim_recorder::merge_node_reports(&job.dir, &reports)?;
        Ok(())
    }
}
