//! The study's cases as independent jobs, run in parallel across cores (`rayon`), and what
//! each case keeps on disk.
//!
//! Every case is its own run (its own nodes, its own folder, its own embedded router in the
//! process mode) and shares nothing with the others, so running them concurrently gives the
//! same numbers as running them one after the other; results are collected in job order,
//! so the tables are byte-identical whatever `--jobs` is.
//!
//! Outputs of a paper-study case ([`paper_recorder_sets`]): by default its `summary.json`
//! (the indices the tables come from) and the recorder's SVG plots (time histories thinned
//! to a few thousand points and the PSDs, some hundred kB), nothing per tick: the recorder
//! is told `timeseries = "off"` and `mcap = false`, so it never writes the per-tick files.
//! Only the cases drawn in Figs. 16-17 (the highest speed) keep the plots' points as CSV
//! (`plot_data`, about 2 MB a case: the figures are drawn from them); the others are told
//! `plot_data = false`, which keeps a 40-case study under 50 MB. `--keep-timeseries`
//! leaves the recorder's settings as the launch file has them (per-tick CSV and MCAP by
//! default).
//!
//! The worker threads are rayon's: `--jobs N`, else `RAYON_NUM_THREADS`, else one per core.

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

/// Per-case recorder overrides of the paper study: every recorder of `probe` writes no
/// per-tick rows (`<recorder>.timeseries="off"`) and no MCAP (`<recorder>.mcap=false`),
/// and keeps its summary and plots; the plots' points as CSV only when `drawn` (the case
/// is in Figs. 16-17), else `<recorder>.plot_data=false`. Empty when `keep_timeseries`.
pub fn paper_recorder_sets(probe: &LaunchPlan, keep_timeseries: bool, drawn: bool) -> Vec<String> {
    if keep_timeseries {
        return vec![];
    }
    let mut sets = Vec::new();
    for n in probe.nodes.iter().filter(|n| n.kind == NodeKind::Recorder) {
        sets.push(format!("{}.timeseries=\"off\"", n.name));
        sets.push(format!("{}.mcap=false", n.name));
        if !drawn {
            sets.push(format!("{}.plot_data=false", n.name));
        }
    }
    sets
}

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
    /// Cases run at once (0: one per core).
    pub jobs: usize,
}

/// The worker pool: `jobs` threads, or with 0 rayon's default (`RAYON_NUM_THREADS`, else
/// one per core).
pub fn pool(jobs: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("study-{i}"))
        .build()?)
}

/// Runs every job, `opts.jobs` at a time, and returns the results in job order.
pub fn run_all(
    jobs: Vec<Job>,
    opts: RunOptions,
    progress: &Progress,
) -> anyhow::Result<Vec<CaseResult>> {
    run_in(&pool(opts.jobs)?, jobs, opts, progress)
}

/// [`run_all`] on the threads of `pool`.
pub fn run_in(
    pool: &rayon::ThreadPool,
    jobs: Vec<Job>,
    opts: RunOptions,
    progress: &Progress,
) -> anyhow::Result<Vec<CaseResult>> {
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
