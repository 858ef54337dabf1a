//! `[run] baseline = "passive"`: after the run, the baseline suspension runs in-process on
//! the same track and seed into `<out>/baseline-<name>/`, and the run's `summary.json` gets
//! the comparison (each index in both runs and its PRI, docs/ride-indices.md §4).
//!
//! Memory: the baseline is the in-process runner on the same nodes as the run, so it keeps
//! no per-tick buffer (its peak heap is the same at 200 s and 600 s simulated: the test
//! below counts it). What does grow with the run's length is bounded elsewhere: the random
//! track's grid (synthesised at start-up; the run's length lengthens it up to 8 192 m only,
//! `railcosim_track::random::LENGTH_PERIOD_MAX`, README: long runs),
//! and the run's `summary.json` this module reads and writes back (events and gaps listed
//! up to 1000, `events_dropped`, `gaps_dropped`). The 1.2 GB seen at the end of a realtime
//! hour (old binary) is not reproduced in-process; its likely cause is the old recorder's
//! unbounded events list, held as JSON in several copies by the launcher (node reports,
//! summaries, `summary.json` read back) while the baseline ran.

use crate::inprocess;
use anyhow::Context;
use railcosim_launch::{LaunchPlan, NodeKind};
use railcosim_recorder::{BaselineComparison, ComparedValue, Headline, RunSummary, POINT_NAMES};
use std::path::Path;

/// One compared index: headline key, printed label, unit, accessor.
pub type Index = (
    &'static str,
    &'static str,
    &'static str,
    fn(&Headline) -> f64,
);

/// The indices compared.
pub const INDICES: [Index; 5] = [
    ("rms_acc_vertical", "rms acc z", "m/s^2", |h| {
        h.rms_acc_vertical
    }),
    ("wz_quality_vertical", "Sperling RQ z", "-", |h| {
        h.wz_quality_vertical
    }),
    ("wz_comfort_vertical", "Sperling RC z", "-", |h| {
        h.wz_comfort_vertical
    }),
    ("a_w_vertical_wk", "ISO 2631 a_w Wk z", "m/s^2", |h| {
        h.a_w_vertical_wk
    }),
    ("n_mv", "EN 12299 N_MV", "-", |h| h.n_mv),
];

/// Runs the baseline of `plan` (if it names one) and adds the comparison to
/// `<out>/summary.json`. Returns the comparison. The baseline runs without a progress
/// display: in-process it takes a small part of the run's time.
pub fn run(plan: &LaunchPlan, out: &Path) -> anyhow::Result<Option<BaselineComparison>> {
    let Some(base_plan) = plan.baseline_plan()? else {
        return Ok(None);
    };
    let Some(which) = plan.launch.run.baseline else {
        return Ok(None);
    };
    let folder = format!("baseline-{}", which.name());
    let dir = out.join(&folder);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    inprocess::run(&base_plan, &dir, &[], false)
        .with_context(|| format!("running the {} baseline", which.name()))?;
    let mut summary = railcosim_recorder::read_summary(out)
        .with_context(|| format!("reading {}/summary.json", out.display()))?;
    let base = railcosim_recorder::read_summary(&dir)
        .with_context(|| format!("reading {}/summary.json", dir.display()))?;
    let cmp = BaselineComparison {
        baseline: which.name().into(),
        run: label(plan),
        folder,
        rows: compare(&summary, &base),
    };
    summary.baseline = Some(cmp.clone());
    railcosim_recorder::write_summary(out, &summary).context("writing summary.json")?;
    Ok(Some(cmp))
}

/// `damper model / controller strategy` of the run, e.g. `mr/sa-c`.
pub fn label(plan: &LaunchPlan) -> String {
    let doc: toml::Table = toml::from_str(&plan.resolved_toml).unwrap_or_default();
    let key = |kind: NodeKind, key: &str| {
        plan.nodes
            .iter()
            .find(|n| n.kind == kind)
            .and_then(|n| doc.get("nodes")?.get(&n.name)?.get("config")?.get(key))
            .and_then(|v| v.as_str().map(str::to_owned))
    };
    match (
        key(NodeKind::Damper, "model"),
        key(NodeKind::Controller, "strategy"),
    ) {
        (Some(d), Some(c)) => format!("{d}/{c}"),
        (Some(d), None) => d,
        (None, Some(c)) => c,
        (None, None) => plan.launch.run.name.clone(),
    }
}

/// Every index of [`INDICES`] at every point, in `run` and `base`, with its PRI.
pub fn compare(run: &RunSummary, base: &RunSummary) -> Vec<ComparedValue> {
    let headline = |s: &RunSummary, p: usize| s.ride.get(p).and_then(|r| r.headline);
    let finite = |v: f64| v.is_finite().then_some(v);
    let mut rows = Vec::new();
    for (p, point) in POINT_NAMES.iter().enumerate() {
        for (key, _, unit, get) in INDICES {
            let r = headline(run, p).map(|h| get(&h)).and_then(finite);
            let b = headline(base, p).map(|h| get(&h)).and_then(finite);
            let pri = r.zip(b).and_then(|(r, b)| railcosim_ride::pri(b, r).ok());
            rows.push(ComparedValue {
                point: (*point).into(),
                index: key.into(),
                unit: unit.into(),
                run: r,
                baseline: b,
                pri,
            });
        }
    }
    rows
}

/// The comparison table, one line per point and index.
pub fn print(c: &BaselineComparison) {
    println!(
        "  {} against the {} baseline (same track and seed; {}/):",
        c.run, c.baseline, c.folder
    );
    println!(
        "  {:<6} {:<18} {:>7} {:>11} {:>11} {:>9}",
        "point", "index", "unit", c.run, c.baseline, "PRI [%]"
    );
    let num = |v: Option<f64>, d: usize| v.map_or("n/a".into(), |v| format!("{v:.d$}"));
    for r in &c.rows {
        let label = INDICES
            .iter()
            .find(|i| i.0 == r.index)
            .map_or(r.index.as_str(), |i| i.1);
        println!(
            "  {:<6} {:<18} {:>7} {:>11} {:>11} {:>9}",
            r.point,
            label,
            r.unit,
            num(r.run, 4),
            num(r.baseline, 4),
            num(r.pri, 2)
        );
    }
}

#[cfg(test)]
mod tests {
    use crate::alloc_probe::peak_during;
    use railcosim_launch::LaunchPlan;

    /// Peak heap of the passive baseline of the shipped `vehicle-eq19.toml` run (with
    /// `run.baseline = "passive"`) for `duration` [s], plots on, no per-tick files
    /// (`recorder.timeseries="off"`, `recorder.mcap=false`) [bytes], the lower of two runs.
    ///
    /// Without per-tick files the recorder's writer thread has nothing to format, so the
    /// flushes queued for it (up to `QUEUE_DEPTH` batches of 1000 rows, a few MB) do not
    /// depend on how often a loaded machine schedules that thread; with MCAP on, a run on a
    /// machine at load 6 peaked 2.9 MB higher at 600 s than at 200 s from queued batches alone.
    fn baseline_peak(duration: f64) -> i64 {
        let text = include_str!("../launch/vehicle-eq19.toml");
        let sets = [
            format!("run.duration={duration}"),
            "run.baseline=passive".into(),
            "recorder.timeseries=\"off\"".into(),
            "recorder.mcap=false".into(),
        ];
        let plan = LaunchPlan::from_text("vehicle-eq19.toml", text, &sets).unwrap();
        let base = plan.baseline_plan().unwrap().expect("a baseline was named");
        let once = || {
            let dir = tempfile::tempdir().unwrap();
            let (r, peak) = peak_during(|| crate::inprocess::run(&base, dir.path(), &[], false));
            r.unwrap();
            peak
        };
        once().min(once())
    }

    /// The baseline keeps no per-tick buffer: 600 s against 200 s (both past the ride
    /// indices' exact-record limit of 2^17 samples, on the same periodic track) leave its
    /// peak heap within 1 MB, where one f64 per tick would add 3.2 MB.
    #[test]
    fn baseline_peak_heap_does_not_grow_with_ticks() {
        let short = baseline_peak(200.0);
        let long = baseline_peak(600.0);
        eprintln!("baseline peak heap: {short} B at 200 s, {long} B at 600 s");
        assert!(short > 1_000_000, "the probe saw the run: {short} B");
        assert!(
            long - short < 1 << 20,
            "peak heap {short} B at 200 s, {long} B at 600 s"
        );
    }
}
