//! `railcosim tune <law>`: a law's gains optimised (argmin's Nelder-Mead) for a ride
//! objective against the passive suspension, on the full vehicle with MR dampers, over a
//! speed range or per speed, under stroke, force and command-rate limits as penalties; the
//! tuned gains are then evaluated on a held-out track seed against the law's default gains.
//!
//! Every objective evaluation is one in-process run per (track, speed) through the study's
//! parallel runner; runs are deterministic, so the tuning is deterministic given the seeds.
//! The simplex starts at the law's default gains (plus one step of 0.15 of each gain's
//! search range), so the tuned gains are never worse than the defaults on the tuning seed.
//! Output: `tuned.toml` (the `[nodes.controller.config]` fragment to paste into a launch
//! file), `tune.md`, `tune.json` in the output folder (docs/controller-study.md §3).

mod gains;
mod objective;

use crate::cli::study::controllers::check_speeds_duration;
use crate::cli::study::controllers::eval::{self, LawCase, Outcome, Setup};
use crate::cli::study::track_base;
use crate::run_dir;
use anyhow::{bail, Context};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use clap::Args;
use gains::Gain;
use objective::{Limits, Objective, Score};
use railcosim_recorder::POINT_NAMES;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Arguments of `tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// The law: one of the controller's strategies (`sa-c`, `clipped-optimal` (its LQR
    /// weights), `skyhook-continuous`, ...).
    pub law: String,
    /// Objective: `rms-acc` (rms vertical acceleration), `sperling` (Wz comfort), `n-mv`
    /// (EN 12299), or `weighted` (see --weights); each relative to passive.
    #[arg(long, default_value = "rms-acc")]
    pub objective: String,
    /// Weights of `--objective weighted`: `acc=1,sperling=0.5,n-mv=1`.
    #[arg(long, value_delimiter = ',')]
    pub weights: Vec<String>,
    /// Tracks (as `study --track`): `german-high`, `eq19`, a spectrum name or a launch file.
    #[arg(
        long,
        visible_alias = "tracks",
        value_delimiter = ',',
        default_value = "german-high"
    )]
    pub track: Vec<String>,
    /// Speeds [km/h]: one set of gains for all of them (or one per speed with --per-speed).
    #[arg(long, value_delimiter = ',', default_value = "60,120,180,240,300")]
    pub speeds: Vec<f64>,
    /// Tune each speed on its own (a gain schedule) instead of one set over the range.
    #[arg(long)]
    pub per_speed: bool,
    /// Carbody points of the objective: cg, front, rear.
    #[arg(long, value_delimiter = ',', default_value = "cg,front,rear")]
    pub points: Vec<String>,
    /// Simulated duration of every run [s].
    #[arg(long, default_value_t = 20.0)]
    pub duration: f64,
    /// Settling time [s] (default: the larger of 5 s and the fade-in at the run speed).
    #[arg(long)]
    pub settle: Option<f64>,
    /// Track seed the gains are tuned on.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Held-out track seed the tuned gains are evaluated on (must differ from --seed).
    #[arg(long, default_value_t = 2)]
    pub eval_seed: u64,
    /// Nelder-Mead iterations.
    #[arg(long, default_value_t = 25)]
    pub iterations: u64,
    /// Limit on the peak |damper stroke| [m].
    #[arg(long)]
    pub max_stroke: Option<f64>,
    /// Limit on the peak |damper force| [N].
    #[arg(long)]
    pub max_force: Option<f64>,
    /// Limit on the peak |command rate| [1/s].
    #[arg(long)]
    pub max_command_rate: Option<f64>,
    /// Output folder (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs at once (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Everything one tuning needs.
struct Problem {
    law: String,
    gains: Vec<Gain>,
    fixed: gains::Fixed,
    objective: Objective,
    limits: Limits,
    points: Vec<usize>,
    setup: Setup,
    pss: Vec<Outcome>,
    dir: PathBuf,
    evals: AtomicUsize,
    history: Mutex<Vec<(Vec<f64>, Score)>>,
}

impl Problem {
    fn values(&self, u: &[f64]) -> Vec<f64> {
        self.gains.iter().zip(u).map(|(g, x)| g.value(*x)).collect()
    }

    fn case(&self, label: &str, values: &[f64]) -> LawCase {
        LawCase::mr(
            label,
            &self.law,
            &gains::sets(&self.gains, values, &self.fixed),
        )
    }

    fn score(&self, values: &[f64]) -> anyhow::Result<Score> {
        let n = self.evals.fetch_add(1, Ordering::Relaxed);
        let dir = self.dir.join(format!("eval-{n}"));
        let runs = eval::run(&self.setup, &[self.case("law", values)], &dir)?;
        let _ = std::fs::remove_dir_all(&dir);
        Ok(objective::score(
            &self.objective,
            &self.limits,
            &self.points,
            &self.pss,
            &runs,
        ))
    }
}

impl CostFunction for Problem {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let values = self.values(u);
        let s = self.score(&values)?;
        if let Ok(mut h) = self.history.lock() {
            h.push((values, s));
        }
        Ok(s.total() + objective::PENALTY * gains::outside(u))
    }
}

/// The result of one tuning (one speed group).
#[derive(Debug, serde::Serialize)]
struct Tuned {
    speeds_kmh: Vec<f64>,
    keys: Vec<&'static str>,
    default: Vec<f64>,
    tuned: Vec<f64>,
    evaluations: usize,
    tuning_seed: Score,
    tuning_seed_default: Score,
    held_out_default: Score,
    held_out_tuned: Score,
    /// 100 (1 - J) of the tuned gains against passive on the held-out seed [%].
    held_out_pri_vs_passive: f64,
    /// The same for the default gains [%].
    held_out_default_pri_vs_passive: f64,
    /// 100 (J_default - J_tuned) / J_default on the held-out seed [%].
    held_out_pri_vs_default: f64,
    /// PRI of the rms vertical acceleration against passive per track, speed and point on
    /// the held-out seed: (track, speed, point, default, tuned) [%].
    held_out_cells: Vec<(String, f64, String, f64, f64)>,
    fragment: String,
}

/// Runs `tune`.
pub fn run(a: TuneArgs) -> anyhow::Result<ExitCode> {
    let (gains, fixed) = gains::gains_of(&a.law)?;
    let objective = Objective::parse(&a.objective, &a.weights)?;
    check_speeds_duration(&a.speeds, a.duration)?;
    if a.seed == a.eval_seed {
        bail!("--eval-seed must differ from --seed (the gains are evaluated on a held-out track)");
    }
    if a.iterations == 0 {
        bail!("--iterations must be at least 1");
    }
    let points = a
        .points
        .iter()
        .map(|p| {
            POINT_NAMES
                .iter()
                .position(|n| n == p)
                .with_context(|| format!("--points: {p:?} is not cg, front or rear"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if points.is_empty() {
        bail!("--points is empty");
    }
    let tracks = a
        .track
        .iter()
        .map(|t| track_base(t))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if objective.needs_blocks() && a.duration - a.settle.unwrap_or(5.0) < 5.0 {
        bail!("--objective {}: Sperling and N_MV need at least 5 s of record after settling; raise --duration", a.objective);
    }
    let limits = Limits {
        stroke_m: a.max_stroke,
        force_n: a.max_force,
        command_rate_per_s: a.max_command_rate,
    };
    let out = run_dir::choose(a.out.as_deref(), &format!("tune-{}", a.law))
        .context("creating the tune folder")?;
    let groups: Vec<Vec<f64>> = if a.per_speed {
        a.speeds.iter().map(|v| vec![*v]).collect()
    } else {
        vec![a.speeds.clone()]
    };
    let mut results = Vec::new();
    for speeds in groups {
        let setup = Setup {
            tracks: tracks.clone(),
            speeds: speeds.clone(),
            duration: a.duration,
            settle: a.settle,
            seed: Some(a.seed),
            extra: vec![],
            in_process: true,
            jobs: a.jobs,
            progress: false,
        };
        let dir = out.join(group_name(&speeds));
        let pss = eval::run(&setup, &[LawCase::reference()], &dir.join("pss"))?;
        let problem = Problem {
            law: a.law.clone(),
            gains: gains.clone(),
            fixed: fixed.clone(),
            objective,
            limits,
            points: points.clone(),
            setup,
            pss,
            dir: dir.clone(),
            evals: AtomicUsize::new(0),
            history: Mutex::new(Vec::new()),
        };
        let t = tune_group(problem, &a, &dir)?;
        eprintln!(
            "tune {}: {} km/h: {} evaluations, held-out PRI vs passive {:.1} % (default gains {:.1} %)",
            a.law,
            group_name(&speeds),
            t.evaluations,
            t.held_out_pri_vs_passive,
            t.held_out_default_pri_vs_passive
        );
        results.push(t);
    }
    write_outputs(&a, &out, &results, &objective, &limits)?;
    Ok(ExitCode::SUCCESS)
}

fn group_name(speeds: &[f64]) -> String {
    speeds
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join("-")
}

/// The starting simplex: the defaults and one step along each gain.
fn simplex(u0: &[f64]) -> Vec<Vec<f64>> {
    let mut s = vec![u0.to_vec()];
    for i in 0..u0.len() {
        let mut v = u0.to_vec();
        v[i] += if v[i] + 0.15 <= 1.0 { 0.15 } else { -0.15 };
        s.push(v);
    }
    s
}

fn tune_group(problem: Problem, a: &TuneArgs, dir: &Path) -> anyhow::Result<Tuned> {
    let default: Vec<f64> = problem
        .gains
        .iter()
        .map(|g| gains::default_of(&a.law, g.key))
        .collect::<anyhow::Result<_>>()?;
    let u0: Vec<f64> = problem
        .gains
        .iter()
        .zip(&default)
        .map(|(g, d)| g.to_u(*d))
        .collect();
    let solver = NelderMead::new(simplex(&u0))
        .with_sd_tolerance(1e-4)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let res = Executor::new(problem, solver)
        .configure(|s| s.max_iters(a.iterations))
        .run()
        .map_err(|e| anyhow::anyhow!("tuning {}: {e:#}", a.law))?;
    let best_u = res
        .state()
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| u0.clone());
    let problem = res
        .problem
        .problem
        .context("the optimiser kept the problem")?;
    let history = problem
        .history
        .lock()
        .map(|h| h.clone())
        .unwrap_or_default();
    let mut tuned = problem.values(&best_u);
    // The best evaluated point (the simplex's best is one of them).
    let (first, best) = (
        history.first(),
        history
            .iter()
            .min_by(|x, y| x.1.total().total_cmp(&y.1.total())),
    );
    let tuning_seed_default = first.map(|h| h.1).context("no evaluation")?;
    let tuning_seed = match best {
        Some((v, s)) if s.total() <= tuning_seed_default.total() => {
            tuned = v.clone();
            *s
        }
        _ => tuning_seed_default,
    };
    held_out(
        &problem,
        a,
        dir,
        default,
        tuned,
        tuning_seed,
        tuning_seed_default,
        history.len(),
    )
}

#[allow(clippy::too_many_arguments)]
fn held_out(
    problem: &Problem,
    a: &TuneArgs,
    dir: &Path,
    default: Vec<f64>,
    tuned: Vec<f64>,
    tuning_seed: Score,
    tuning_seed_default: Score,
    evaluations: usize,
) -> anyhow::Result<Tuned> {
    let mut setup = problem.setup.clone();
    setup.seed = Some(a.eval_seed);
    let cases = [
        LawCase::reference(),
        problem.case("default", &default),
        problem.case("tuned", &tuned),
    ];
    let runs = eval::run(&setup, &cases, &dir.join("held-out"))?;
    let pick = |label: &str| -> Vec<Outcome> {
        runs.iter()
            .filter(|o| o.result.case == label)
            .cloned()
            .collect()
    };
    let (pss, d, t) = (pick(eval::REFERENCE), pick("default"), pick("tuned"));
    let sc = |x: &[Outcome]| {
        objective::score(
            &problem.objective,
            &problem.limits,
            &problem.points,
            &pss,
            x,
        )
    };
    let (held_out_default, held_out_tuned) = (sc(&d), sc(&t));
    let mut cells = Vec::new();
    for ((b, d), t) in pss.iter().zip(&d).zip(&t) {
        for &p in &problem.points {
            let acc = |o: &Outcome| {
                o.result
                    .points
                    .get(p)
                    .copied()
                    .flatten()
                    .map_or(f64::NAN, |h| h.rms_acc_vertical)
            };
            let pri = |o: &Outcome| railcosim_ride::pri(acc(b), acc(o)).unwrap_or(f64::NAN);
            cells.push((
                b.result.track.clone(),
                b.result.speed_kmh,
                POINT_NAMES[p].to_owned(),
                pri(d),
                pri(t),
            ));
        }
    }
    let fragment = fragment(problem, a, &tuned, held_out_tuned, held_out_default);
    Ok(Tuned {
        speeds_kmh: problem.setup.speeds.clone(),
        keys: problem.gains.iter().map(|g| g.key).collect(),
        default,
        tuned,
        evaluations,
        tuning_seed,
        tuning_seed_default,
        held_out_pri_vs_passive: 100.0 * (1.0 - held_out_tuned.objective),
        held_out_default_pri_vs_passive: 100.0 * (1.0 - held_out_default.objective),
        held_out_pri_vs_default: 100.0 * (held_out_default.total() - held_out_tuned.total())
            / held_out_default.total(),
        held_out_default,
        held_out_tuned,
        held_out_cells: cells,
        fragment,
    })
}

/// The launch-file fragment of the tuned gains: `strategy` first, then the fixed keys, then
/// the gains (a dotted key `lqr.q_stroke` goes into an inline `lqr = { ... }` table).
fn fragment(p: &Problem, a: &TuneArgs, tuned: &[f64], t: Score, d: Score) -> String {
    let mut body = format!("[nodes.controller.config]\nstrategy = \"{}\"\n", p.law);
    for (k, v) in &p.fixed {
        let _ = writeln!(body, "{k} = {v}");
    }
    let mut tables: Vec<(&str, Vec<String>)> = Vec::new();
    for (g, v) in p.gains.iter().zip(tuned) {
        let value = format!("{:?}", significant(*v));
        match g.key.split_once('.') {
            None => {
                let _ = writeln!(body, "{} = {value}", g.key);
            }
            Some((table, key)) => match tables.iter_mut().find(|(n, _)| *n == table) {
                Some((_, kv)) => kv.push(format!("{key} = {value}")),
                None => tables.push((table, vec![format!("{key} = {value}")])),
            },
        }
    }
    for (table, kv) in tables {
        let _ = writeln!(body, "{table} = {{ {} }}", kv.join(", "));
    }
    format!(
        "# railcosim tune {}: objective {} on {} at {} km/h ({}), tuned on seed {};\n\
         # held-out seed {}: J = {:.4} (default gains {:.4}; J = 1 is passive)\n{body}",
        p.law,
        a.objective,
        a.track.join(", "),
        group_name(&p.setup.speeds),
        a.points.join(", "),
        a.seed,
        a.eval_seed,
        t.total(),
        d.total(),
    )
}

/// `v` rounded to 5 significant digits (a gain's tuning does not resolve more), through
/// its decimal text so that the fragment prints it short.
fn significant(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.4e}").parse().unwrap_or(v)
}

fn limit(l: Option<f64>, unit: &str) -> String {
    l.map_or("none".into(), |x| format!("<= {x} {unit}"))
}

fn write_outputs(
    a: &TuneArgs,
    out: &Path,
    results: &[Tuned],
    objective: &Objective,
    limits: &Limits,
) -> anyhow::Result<()> {
    let frag: String = results.iter().map(|t| t.fragment.clone() + "\n").collect();
    std::fs::write(out.join("tuned.toml"), &frag)?;
    let mut md = format!(
        "# railcosim tune {}\n\nObjective {} (weights acc {}, Sperling {}, N_MV {}), tracks {}, points {}, {} s runs, tuned on seed {}, evaluated on held-out seed {}; limits: stroke {}, force {}, command rate {}.\n\n\
         | speeds [km/h] | gains | default | tuned | evals | J tuning seed (default -> tuned) | J held-out (default -> tuned) | held-out PRI vs passive, default -> tuned [%] | held-out PRI tuned vs default [%] |\n\
         |---|---|---|---|---:|---|---|---|---:|\n",
        a.law,
        a.objective,
        objective.acc,
        objective.sperling,
        objective.n_mv,
        a.track.join(", "),
        a.points.join(", "),
        a.duration,
        a.seed,
        a.eval_seed,
        limit(limits.stroke_m, "m"),
        limit(limits.force_n, "N"),
        limit(limits.command_rate_per_s, "1/s"),
    );
    for t in results {
        let v = |x: &[f64]| {
            x.iter()
                .map(|x| format!("{:.5e}", x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.4} -> {:.4} | {:.4} -> {:.4} | {:.1} -> {:.1} | {:.1} |",
            group_name(&t.speeds_kmh),
            t.keys.join(", "),
            v(&t.default),
            v(&t.tuned),
            t.evaluations,
            t.tuning_seed_default.total(),
            t.tuning_seed.total(),
            t.held_out_default.total(),
            t.held_out_tuned.total(),
            t.held_out_default_pri_vs_passive,
            t.held_out_pri_vs_passive,
            t.held_out_pri_vs_default
        );
    }
    md.push_str("\nHeld-out PRI of the rms vertical acceleration against passive per cell [%]:\n\n| track | speed [km/h] | point | default | tuned |\n|---|---:|---|---:|---:|\n");
    for t in results {
        for (tr, v, p, d, x) in &t.held_out_cells {
            let _ = writeln!(md, "| {tr} | {v} | {p} | {d:.1} | {x:.1} |");
        }
    }
    let _ = write!(
        md,
        "\nThe tuned gains as a launch-file fragment (`tuned.toml`):\n\n```toml\n{frag}```\n"
    );
    std::fs::write(out.join("tune.md"), &md)?;
    let doc = serde_json::json!({
        "law": a.law,
        "objective": a.objective,
        "weights": objective,
        "limits": limits,
        "tracks": a.track,
        "points": a.points,
        "duration_s": a.duration,
        "seed": a.seed,
        "eval_seed": a.eval_seed,
        "iterations": a.iterations,
        "results": results,
        "out": out.display().to_string(),
    });
    std::fs::write(out.join("tune.json"), serde_json::to_string_pretty(&doc)?)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{md}");
        println!("tune: files in {}", out.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplex_starts_at_the_defaults_inside_the_box() {
        let s = simplex(&[0.5, 0.95]);
        assert_eq!(s.len(), 3);
        assert_eq!(s[0], vec![0.5, 0.95]);
        assert_eq!(s[1], vec![0.65, 0.95]);
        // A step that would leave the box goes the other way.
        assert_eq!(s[2][0], 0.5);
        assert!((s[2][1] - 0.8).abs() < 1e-12);
        assert_eq!(significant(81234.567), 81235.0);
        assert_eq!(significant(4.0e-8), 4.0e-8);
        assert_eq!(format!("{:?}", significant(4.394_550_1)), "4.3946");
    }
}
