//! Running a set of (track, speed, law) cases through the study's parallel runner
//! ([`super::super::jobs`]), shared by `study controllers` and `tune`, and the damper peaks
//! each case's per-tick record gives (the recorder's summary has no damper statistics).
//!
//! A case keeps its `summary.json`; its `timeseries.csv` is read for the damper peaks after
//! the settling time and then deleted (the MCAP and SVG plots are never written).

use super::super::{jobs, one_line, slug, CaseResult, TrackBase};
use anyhow::Context;
use railcosim_launch::LaunchPlan;
use std::path::Path;

/// Label of the reference case: the launch file as shipped (passive secondary dampers).
pub const REFERENCE: &str = "PSS";

/// One law case: a label and its overrides of the track's launch file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LawCase {
    /// Label in the tables (the strategy name, or [`REFERENCE`]).
    pub label: String,
    /// `--set` overrides.
    pub sets: Vec<String>,
}

impl LawCase {
    /// The passive suspension as shipped.
    pub fn reference() -> Self {
        Self {
            label: REFERENCE.into(),
            sets: vec![],
        }
    }

    /// Strategy `name` on the MR dampers, with extra controller overrides `extra`
    /// (`controller.c_sky=...`).
    pub fn mr(label: &str, name: &str, extra: &[String]) -> Self {
        let mut sets = vec![
            "damper.model=mr".to_owned(),
            format!("controller.strategy={name}"),
        ];
        sets.extend(extra.iter().cloned());
        Self {
            label: label.to_owned(),
            sets,
        }
    }
}

/// What every case shares.
#[derive(Debug, Clone)]
pub struct Setup {
    /// Tracks.
    pub tracks: Vec<TrackBase>,
    /// Speeds [km/h].
    pub speeds: Vec<f64>,
    /// Simulated duration of a run [s].
    pub duration: f64,
    /// Settling time [s] (default: the larger of 5 s and the fade-in at the run speed).
    pub settle: Option<f64>,
    /// Seed of every random process (default: the launch file's).
    pub seed: Option<u64>,
    /// Overrides applied to every run.
    pub extra: Vec<String>,
    /// In-process (else one process per node over Zenoh).
    pub in_process: bool,
    /// Cases at once (0: one per core).
    pub jobs: usize,
    /// Draw the progress line.
    pub progress: bool,
}

/// Peaks of the damper record after settling, over the four corners.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DamperPeaks {
    /// Peak |stroke| [m].
    pub stroke_m: f64,
    /// Peak |damper force| [N].
    pub force_n: f64,
    /// Peak |command rate| |c_k - c_{k-1}| / dt [1/s].
    pub command_rate_per_s: f64,
}

/// One finished case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Outcome {
    /// The study's result (headlines per point, error).
    #[serde(flatten)]
    pub result: CaseResult,
    /// Damper peaks, when the run succeeded.
    pub damper: Option<DamperPeaks>,
}

/// Runs every (track, speed, case) with `out/<track>/<speed>kmh/<label>/` as run folders;
/// results in that order.
pub fn run(setup: &Setup, cases: &[LawCase], out: &Path) -> anyhow::Result<Vec<Outcome>> {
    let jobs = build_jobs(setup, cases, out)?;
    let progress = jobs::Progress::new(jobs.len(), setup.progress);
    let opts = jobs::RunOptions {
        in_process: setup.in_process,
        jobs: setup.jobs,
    };
    let results = jobs::run_all(jobs, opts, &progress)?;
    progress.end();
    Ok(results.into_iter().map(with_damper_peaks).collect())
}

fn build_jobs(setup: &Setup, cases: &[LawCase], out: &Path) -> anyhow::Result<Vec<jobs::Job>> {
    let mut list = Vec::new();
    for tb in &setup.tracks {
        for &v in &setup.speeds {
            let mut common = tb.sets.clone();
            common.push(format!("speed_kmh={v}"));
            common.push(format!("run.duration={}", setup.duration));
            if let Some(seed) = setup.seed {
                common.push(format!("run.seed={seed}"));
            }
            common.extend(setup.extra.iter().cloned());
            let probe = LaunchPlan::from_text(&tb.file, &tb.text, &common)
                .with_context(|| format!("track {}", tb.name))?;
            let settle = setup.settle.unwrap_or_else(|| probe.settle_s().max(5.0));
            // No MCAP, no plots, but the per-tick CSV (read for the damper peaks).
            let quiet: Vec<String> =
                jobs::quiet_recorder_sets(&tb.file, &tb.text, &common, &probe, false)
                    .into_iter()
                    .filter(|s| !s.contains(".timeseries="))
                    .collect();
            for c in cases {
                let mut sets = common.clone();
                sets.push(format!("run.settle_s={settle}"));
                sets.push(format!(
                    "run.name={}",
                    slug(&format!("{}-{v}-{}", tb.name, c.label))
                ));
                sets.extend(quiet.iter().cloned());
                sets.extend(c.sets.iter().cloned());
                let plan = LaunchPlan::from_text(&tb.file, &tb.text, &sets)
                    .map_err(|e| one_line(&e.to_string()));
                list.push(jobs::Job {
                    track: tb.name.clone(),
                    speed: v,
                    case: c.label.clone(),
                    settle,
                    dir: out
                        .join(slug(&tb.name))
                        .join(format!("{v}kmh"))
                        .join(slug(&c.label)),
                    plan,
                });
            }
        }
    }
    Ok(list)
}

fn with_damper_peaks(result: CaseResult) -> Outcome {
    let csv = Path::new(&result.dir).join("timeseries.csv");
    let damper = match &result.error {
        Some(_) => None,
        None => std::fs::read_to_string(&csv)
            .ok()
            .and_then(|t| damper_peaks(&t, result.settle_s)),
    };
    let _ = std::fs::remove_file(&csv);
    Outcome { result, damper }
}

/// Damper peaks of a recorder `timeseries.csv` from `settle_s` on; `None` when the columns
/// are missing.
pub fn damper_peaks(csv: &str, settle_s: f64) -> Option<DamperPeaks> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next()?.split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let t = col("t[s]")?;
    let four = |q: &str, u: &str| -> Option<[usize; 4]> {
        Some([
            col(&format!("{q}_0[{u}]"))?,
            col(&format!("{q}_1[{u}]"))?,
            col(&format!("{q}_2[{u}]"))?,
            col(&format!("{q}_3[{u}]"))?,
        ])
    };
    let (stroke, force, command) = (
        four("stroke", "m")?,
        four("force", "N")?,
        four("command", "-")?,
    );
    let mut peaks = DamperPeaks::default();
    let mut last: Option<(f64, [f64; 4])> = None;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| {
            f.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let time = num(t);
        if time.is_nan() || time < settle_s {
            continue;
        }
        let c = command.map(num);
        for k in 0..4 {
            peaks.stroke_m = peaks.stroke_m.max(num(stroke[k]).abs());
            peaks.force_n = peaks.force_n.max(num(force[k]).abs());
        }
        if let Some((t0, c0)) = last {
            let dt = time - t0;
            for k in 0..4 {
                let rate = ((c[k] - c0[k]) / dt).abs();
                if rate.is_finite() {
                    peaks.command_rate_per_s = peaks.command_rate_per_s.max(rate);
                }
            }
        }
        last = Some((time, c));
    }
    Some(peaks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damper_peaks_after_settling() {
        let csv = "tick,t[s],stroke_0[m],stroke_1[m],stroke_2[m],stroke_3[m],force_0[N],force_1[N],force_2[N],force_3[N],command_0[-],command_1[-],command_2[-],command_3[-]\n\
                   0,0,0.5,0,0,0,9000,0,0,0,0,0,0,0\n\
                   1,0.001,0.01,-0.02,0,0,100,-300,0,0,0,0,0,0\n\
                   2,0.002,0,0,0,0,0,0,0,0,0.5,0,0,0\n";
        let p = damper_peaks(csv, 0.001).unwrap();
        assert_eq!(p.stroke_m, 0.02);
        assert_eq!(p.force_n, 300.0);
        assert!((p.command_rate_per_s - 500.0).abs() < 1e-6);
        assert!(damper_peaks("tick,t[s]\n0,0\n", 0.0).is_none());
    }
}
