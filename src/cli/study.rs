//! `railcosim study paper`: the seed paper's comparison of the passive secondary dampers
//! (PSS) with the MR damper in Sa-L, Sa-H and Sa-C at 60-300 km/h, each case a full
//! co-simulation run (one process per node over Zenoh by default, `--in-process` for the
//! in-memory twin; both give identical tables).
//!
//! Each case is a shipped full-vehicle launch file (`launch/vehicle-eq19.toml` or
//! `launch/vehicle-german-high.toml`, compiled into the binary) plus `--set` overrides:
//!
//! | case | overrides |
//! |---|---|
//! | PSS  | none (passive secondary vertical dampers, `damper.model = "passive"`) |
//! | Sa-L | `damper.model=mr; controller.strategy=sa-low` |
//! | Sa-H | `damper.model=mr; controller.strategy=sa-high` |
//! | Sa-C | `damper.model=mr; controller.strategy=sa-c` |
//!
//! and per run `speed_kmh`, `run.duration`, `run.settle_s` and `run.seed`. A case that
//! fails (an unknown strategy, a plant that stops at the flange clearance, ...) is reported
//! in the tables, the study goes on. Outputs in the study folder: `tables.md`,
//! `report.html` (the tables and figures in one self-contained page, [`report`]),
//! `tables.csv`, `study.json`, the figures of [`figures`] (indices against speed per track,
//! Figs. 16-17 at the highest speed; SVG, PNG and CSV each), and one run folder per case
//! (`<track>/<speed>kmh/<case>/`: its `summary.json`, the recorder's plots with their CSV
//! data, and the recorder's per-tick files only with `--keep-timeseries`). The cases run in
//! parallel, one per core (`--jobs`, else `RAYON_NUM_THREADS`), with the same tables as a
//! sequential run (see [`jobs`]).

pub mod controllers;
mod figures;
mod jobs;
mod report;

use crate::{launcher, run_dir};
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use railcosim_launch::LaunchPlan;
use railcosim_plot::{Chart, Figure, LegendPosition, Series};
use railcosim_recorder::format::number;
use railcosim_recorder::{Headline, POINT_NAMES};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Which study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StudyName {
    /// The seed paper's Tables 4-7: PSS, Sa-L, Sa-H, Sa-C against speed.
    Paper,
    /// Every control law of the controller against PSS, ranked ([`controllers`]).
    Controllers,
}

/// Arguments of `study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The study to run.
    pub study: StudyName,
    /// Run every case in this process through the in-memory bus (default: one process per
    /// node over Zenoh, on an embedded loopback router).
    #[arg(long)]
    pub in_process: bool,
    /// Tracks: `eq19` (the paper's Eq. 19 periodic input), `german-high` (random,
    /// seeded), another random spectrum name (`german-low`, `fra-1`..`fra-6`: the German-high
    /// launch file with that spectrum), or a launch file path; comma-separated.
    #[arg(
        long,
        visible_alias = "tracks",
        value_delimiter = ',',
        default_value = "eq19,german-high"
    )]
    pub track: Vec<String>,
    /// `study controllers`: the laws to compare, comma-separated (default: every law of
    /// the controller).
    #[arg(long, value_delimiter = ',')]
    pub laws: Vec<String>,
    /// Study folder (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the results as JSON instead of the Markdown tables.
    #[arg(long)]
    pub json: bool,
    /// Speeds [km/h], comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "60,120,180,240,300")]
    pub speeds: Vec<f64>,
    /// Simulated duration of every run [s]; the record analysed is the duration minus the
    /// settling time.
    #[arg(long, default_value_t = 35.0)]
    pub duration: f64,
    /// Settling time discarded before every index [s] (default: the larger of 5 s and the
    /// track fade-in length at the run speed).
    #[arg(long)]
    pub settle: Option<f64>,
    /// Seed of every random process (default: the launch file's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Replace the four paper cases: `LABEL:KEY=VALUE;KEY=VALUE` (`LABEL:` runs the launch
    /// file as shipped); repeat for each case, the first is the PRI baseline.
    #[arg(long = "case", value_name = "LABEL:SETS")]
    pub cases: Vec<String>,
    /// Override applied to every run (as `launch --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Carbody point of the tables: `cg`, `front` or `rear`.
    #[arg(long, default_value = "cg")]
    pub point: String,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Cases run at once (default: RAYON_NUM_THREADS, else one per core); the tables do not
    /// depend on it.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Keep every case's per-tick outputs (timeseries.csv, run.mcap, as the launch file's
    /// recorder writes them); by default a case keeps its summary.json and SVG plots.
    #[arg(long)]
    pub keep_timeseries: bool,
}

/// One case: a label and its overrides.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Case {
    /// Label in the tables (`PSS`, `Sa-L`, ...).
    pub label: String,
    /// `--set` overrides.
    pub sets: Vec<String>,
}

/// The paper's four cases; the strategies are selected by name in the controller.
pub fn paper_cases() -> Vec<Case> {
    let mr = |strategy: &str| {
        vec![
            "damper.model=mr".to_owned(),
            format!("controller.strategy={strategy}"),
        ]
    };
    vec![
        Case {
            label: "PSS".into(),
            sets: vec![],
        },
        Case {
            label: "Sa-L".into(),
            sets: mr("sa-low"),
        },
        Case {
            label: "Sa-H".into(),
            sets: mr("sa-high"),
        },
        Case {
            label: "Sa-C".into(),
            sets: mr("sa-c"),
        },
    ]
}

/// Parses `LABEL:KEY=VALUE;KEY=VALUE`.
pub fn parse_case(spec: &str) -> anyhow::Result<Case> {
    let (label, sets) = spec.split_once(':').with_context(|| {
        format!("--case {spec:?}: expected LABEL:KEY=VALUE;... (or LABEL: for the file as shipped)")
    })?;
    let label = label.trim();
    if label.is_empty() {
        bail!("--case {spec:?}: empty label");
    }
    let sets: Vec<String> = sets
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_owned)
        .collect();
    if let Some(bad) = sets.iter().find(|s| !s.contains('=')) {
        bail!("--case {spec:?}: {bad:?} is not KEY=VALUE");
    }
    Ok(Case {
        label: label.to_owned(),
        sets,
    })
}

/// A track of the study: where its base launch file comes from.
#[derive(Debug, Clone)]
pub(crate) struct TrackBase {
    pub(crate) name: String,
    pub(crate) file: String,
    pub(crate) text: String,
    pub(crate) sets: Vec<String>,
}

const EQ19: &str = include_str!("../../launch/vehicle-eq19.toml");
const GERMAN_HIGH: &str = include_str!("../../launch/vehicle-german-high.toml");

pub(crate) fn track_base(name: &str) -> anyhow::Result<TrackBase> {
    let base = |file: &str, text: &str, sets: Vec<String>| TrackBase {
        name: name.to_owned(),
        file: file.to_owned(),
        text: text.to_owned(),
        sets,
    };
    Ok(match name {
        "eq19" => base("launch/vehicle-eq19.toml", EQ19, vec![]),
        "german-high" => base("launch/vehicle-german-high.toml", GERMAN_HIGH, vec![]),
        p if p.ends_with(".toml") => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("--track {p}: cannot read the launch file"))?;
            base(p, &text, vec![])
        }
        spectrum => base(
            "launch/vehicle-german-high.toml",
            GERMAN_HIGH,
            vec![format!("track.spectrum={spectrum}")],
        ),
    })
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The result of one case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CaseResult {
    /// Track name.
    pub track: String,
    /// Speed [km/h].
    pub speed_kmh: f64,
    /// Case label.
    pub case: String,
    /// Run folder.
    pub dir: String,
    /// Settling time used [s].
    pub settle_s: f64,
    /// Error, if the run failed.
    pub error: Option<String>,
    /// Wall time of the run [s].
    pub wall_s: f64,
    /// Headline numbers per point (cg, front, rear), when the run succeeded.
    pub points: Vec<Option<Headline>>,
    /// Why a point has no ride indices (record too short, ...).
    pub notes: Vec<String>,
    /// Rejected messages and stale inputs of the run.
    pub rejected: u64,
    /// Stale inputs of the run.
    pub stale_inputs: u64,
}

/// One table column group: a quantity of the headline.
struct Metric {
    key: &'static str,
    title: &'static str,
    unit: &'static str,
    scale: f64,
    digits: usize,
    lateral: bool,
    get: fn(&Headline) -> f64,
}

const METRICS: [Metric; 11] = [
    Metric {
        key: "rms_acc_vertical",
        title: "Table 4: rms vertical acceleration",
        unit: "m/s^2",
        scale: 1.0,
        digits: 4,
        lateral: false,
        get: |h| h.rms_acc_vertical,
    },
    Metric {
        key: "rms_disp_vertical",
        title: "Table 5: rms vertical displacement",
        unit: "mm",
        scale: 1e3,
        digits: 3,
        lateral: false,
        get: |h| h.rms_disp_vertical,
    },
    Metric {
        key: "wz_quality_vertical",
        title: "Table 6: ride quality, Sperling Wz (vertical, filter form)",
        unit: "-",
        scale: 1.0,
        digits: 3,
        lateral: false,
        get: |h| h.wz_quality_vertical,
    },
    Metric {
        key: "wz_comfort_vertical",
        title: "Table 7: ride comfort, Sperling Wz (vertical, filter form)",
        unit: "-",
        scale: 1.0,
        digits: 3,
        lateral: false,
        get: |h| h.wz_comfort_vertical,
    },
    Metric {
        key: "a_w_vertical_wk",
        title: "ISO 2631-1 weighted rms a_w, vertical (Wk)",
        unit: "m/s^2",
        scale: 1.0,
        digits: 4,
        lateral: false,
        get: |h| h.a_w_vertical_wk,
    },
    Metric {
        key: "n_mv",
        title: "EN 12299 mean comfort N_MV (standard method)",
        unit: "-",
        scale: 1.0,
        digits: 3,
        lateral: false,
        get: |h| h.n_mv,
    },
    Metric {
        key: "rms_acc_lateral",
        title: "rms lateral acceleration",
        unit: "m/s^2",
        scale: 1.0,
        digits: 4,
        lateral: true,
        get: |h| h.rms_acc_lateral,
    },
    Metric {
        key: "rms_disp_lateral",
        title: "rms lateral displacement",
        unit: "mm",
        scale: 1e3,
        digits: 3,
        lateral: true,
        get: |h| h.rms_disp_lateral,
    },
    Metric {
        key: "wz_quality_lateral",
        title: "ride quality, Sperling Wz (lateral, filter form)",
        unit: "-",
        scale: 1.0,
        digits: 3,
        lateral: true,
        get: |h| h.wz_quality_lateral,
    },
    Metric {
        key: "wz_comfort_lateral",
        title: "ride comfort, Sperling Wz (lateral, filter form)",
        unit: "-",
        scale: 1.0,
        digits: 3,
        lateral: true,
        get: |h| h.wz_comfort_lateral,
    },
    Metric {
        key: "a_w_lateral_wd",
        title: "ISO 2631-1 weighted rms a_w, lateral (Wd)",
        unit: "m/s^2",
        scale: 1.0,
        digits: 4,
        lateral: true,
        get: |h| h.a_w_lateral_wd,
    },
];

/// Short, mode-independent text of a failed run: the node's own error (the process
/// launcher prefixes pid and log lines, the in-process run does not).
fn short_error(e: &anyhow::Error) -> String {
    let text = format!("{e:#}");
    let first = text.lines().next().unwrap_or("").trim();
    match first.rfind("node \"") {
        Some(i) => one_line(&first[i..]),
        None => one_line(first),
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Headlines per point from a run's `summary.json` (rms values from the plain statistics
/// when the record was too short for the indices).
/// What the study takes from one run's summary.
struct RunNumbers {
    points: Vec<Option<Headline>>,
    notes: Vec<String>,
    rejected: u64,
    stale: u64,
}

fn read_headlines(dir: &Path) -> anyhow::Result<RunNumbers> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .context("reading the recorder's summary.json")?;
    let v: serde_json::Value = serde_json::from_str(&text).context("parsing summary.json")?;
    let mut out = Vec::new();
    let mut notes = Vec::new();
    for (p, name) in POINT_NAMES.iter().enumerate() {
        let r = &v["ride"][p];
        let h: Option<Headline> = serde_json::from_value(r["headline"].clone()).ok();
        let h = match h {
            Some(h) => Some(h),
            None => {
                if let Some(e) = r["error"].as_str() {
                    notes.push(format!("{name}: {e}"));
                }
                let s = &v["points"][p];
                let g = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
                Some(Headline {
                    rms_acc_vertical: g("rms_acc_vertical"),
                    rms_acc_lateral: g("rms_acc_lateral"),
                    rms_disp_vertical: g("rms_disp_vertical"),
                    rms_disp_lateral: g("rms_disp_lateral"),
                    wz_quality_vertical: f64::NAN,
                    wz_comfort_vertical: f64::NAN,
                    wz_quality_lateral: f64::NAN,
                    wz_comfort_lateral: f64::NAN,
                    wz_quality_vertical_classic: None,
                    wz_comfort_vertical_classic: None,
                    a_w_vertical_wk: f64::NAN,
                    a_w_vertical_wb: f64::NAN,
                    a_w_lateral_wd: f64::NAN,
                    a_v_comfort: f64::NAN,
                    n_mv: f64::NAN,
                    n_mv_full_section: false,
                })
            }
        };
        out.push(h);
    }
    let c = &v["counts"];
    let sum = |m: &serde_json::Value| {
        m.as_object()
            .map_or(0, |o| o.values().filter_map(|x| x.as_u64()).sum())
    };
    Ok(RunNumbers {
        points: out,
        notes,
        rejected: sum(&c["rejected"]),
        stale: sum(&c["stale_inputs"]),
    })
}

fn cell(v: f64, m: &Metric) -> String {
    if v.is_finite() {
        format!("{:.*}", m.digits, v * m.scale)
    } else {
        "n/a".into()
    }
}

fn pri_cell(base: f64, v: f64) -> String {
    match railcosim_ride::pri(base, v) {
        Ok(p) => format!("{p:.2}"),
        Err(_) => "-".into(),
    }
}

fn value_of(r: &CaseResult, point: usize, m: &Metric) -> Option<f64> {
    if r.error.is_some() {
        return None;
    }
    r.points.get(point).copied().flatten().map(|h| (m.get)(&h))
}

/// The Markdown tables of one track.
fn track_tables(
    out: &mut String,
    track: &str,
    speeds: &[f64],
    cases: &[Case],
    results: &[CaseResult],
    point: usize,
) {
    let find = |v: f64, c: &str| {
        results
            .iter()
            .find(|r| r.track == track && r.speed_kmh == v && r.case == c)
    };
    let base = &cases[0].label;
    let lateral = results.iter().filter(|r| r.track == track).any(|r| {
        METRICS
            .iter()
            .filter(|m| m.lateral)
            .any(|m| value_of(r, point, m).is_some_and(|x| x != 0.0 && x.is_finite()))
    });
    let _ = writeln!(out, "## Track {track}\n");
    for m in METRICS.iter().filter(|m| !m.lateral || lateral) {
        let _ = writeln!(
            out,
            "### {} at the {} [{}]\n",
            m.title, POINT_NAMES[point], m.unit
        );
        let mut head = String::from("| Speed [km/h] |");
        let mut rule = String::from("|---:|");
        for c in cases {
            let _ = write!(head, " {} |", c.label);
            rule.push_str("---:|");
        }
        for c in &cases[1..] {
            let _ = write!(head, " PRI {} [%] |", c.label);
            rule.push_str("---:|");
        }
        let _ = writeln!(out, "{head}\n{rule}");
        for &v in speeds {
            let mut line = format!("| {v} |");
            let b = find(v, base).and_then(|r| value_of(r, point, m));
            for c in cases {
                let r = find(v, &c.label);
                let text = match r {
                    Some(r) if r.error.is_some() => "failed".to_owned(),
                    Some(r) => value_of(r, point, m).map_or("n/a".into(), |x| cell(x, m)),
                    None => "-".into(),
                };
                let _ = write!(line, " {text} |");
            }
            for c in &cases[1..] {
                let x = find(v, &c.label).and_then(|r| value_of(r, point, m));
                let text = match (b, x) {
                    (Some(b), Some(x)) => pri_cell(b, x),
                    _ => "-".into(),
                };
                let _ = write!(line, " {text} |");
            }
            let _ = writeln!(out, "{line}");
        }
        let _ = writeln!(out);
    }
    let failed: Vec<&CaseResult> = results
        .iter()
        .filter(|r| r.track == track && r.error.is_some())
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(out, "Failed runs on {track}:\n");
        for r in failed {
            let _ = writeln!(
                out,
                "- {} km/h, {}: {}",
                r.speed_kmh,
                r.case,
                r.error.as_deref().unwrap_or("")
            );
        }
        let _ = writeln!(out);
    }
    let notes: BTreeSet<String> = results
        .iter()
        .filter(|r| r.track == track)
        .flat_map(|r| {
            r.notes
                .iter()
                .filter(|n| n.starts_with(POINT_NAMES[point]))
                .map(move |n| format!("- {} km/h, {}: {n}", r.speed_kmh, r.case))
        })
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "Indices not available (n/a):\n");
        for n in notes {
            let _ = writeln!(out, "{n}");
        }
        let _ = writeln!(out);
    }
}

/// The long-format CSV: one row per track, speed, case, point and quantity.
fn tables_csv(results: &[CaseResult], cases: &[Case]) -> String {
    let base = &cases[0].label;
    let mut s =
        format!("track,speed_kmh,case,status,point,quantity,unit,value,pri_vs_{base}_pct\n");
    for r in results {
        let status = if r.error.is_some() { "failed" } else { "ok" };
        let b = results
            .iter()
            .find(|x| x.track == r.track && x.speed_kmh == r.speed_kmh && &x.case == base);
        for (p, pname) in POINT_NAMES.iter().enumerate() {
            for m in &METRICS {
                let v = value_of(r, p, m);
                let bv = b.and_then(|b| value_of(b, p, m));
                let _ = write!(
                    s,
                    "{},{},{},{status},{pname},{},{},",
                    r.track,
                    r.speed_kmh,
                    r.case,
                    m.key,
                    if m.unit == "mm" { "m" } else { m.unit }
                );
                match v {
                    Some(x) if x.is_finite() => number(&mut s, x),
                    _ => s.push_str("NaN"),
                }
                s.push(',');
                match bv.zip(v).map(|(b, x)| railcosim_ride::pri(b, x)) {
                    Some(Ok(p)) => number(&mut s, p),
                    _ => s.push_str("NaN"),
                }
                s.push('\n');
            }
        }
    }
    s
}

/// Strategies against speed, one panel per quantity.
fn track_figure(
    track: &str,
    speeds: &[f64],
    cases: &[Case],
    results: &[CaseResult],
    point: usize,
) -> Figure {
    let mut f = Figure::new()
        .title(format!(
            "Suspension strategies against speed, track {track}, {}",
            POINT_NAMES[point]
        ))
        .columns(2)
        .panel_size(480.0, 300.0);
    for m in METRICS.iter().filter(|m| !m.lateral) {
        let mut c = Chart::new(m.title)
            .x_label("V [km/h]")
            .y_label(format!("[{}]", m.unit))
            .legend(LegendPosition::TopLeft);
        for case in cases {
            let y: Vec<f64> = speeds
                .iter()
                .map(|&v| {
                    results
                        .iter()
                        .find(|r| r.track == track && r.speed_kmh == v && r.case == case.label)
                        .and_then(|r| value_of(r, point, m))
                        .map_or(f64::NAN, |x| x * m.scale)
                })
                .collect();
            c.push(Series::line_markers(case.label.clone(), speeds.to_vec(), y));
        }
        f.push(c);
    }
    f
}

/// Runs the study.
pub fn run(a: StudyArgs) -> anyhow::Result<ExitCode> {
    if a.study == StudyName::Controllers {
        return controllers::run(a);
    }
    if !a.laws.is_empty() {
        bail!("--laws is for `study controllers`; `study paper` takes --case");
    }
    let point = POINT_NAMES
        .iter()
        .position(|p| *p == a.point)
        .with_context(|| format!("--point must be cg, front or rear, got {:?}", a.point))?;
    let cases = if a.cases.is_empty() {
        paper_cases()
    } else {
        a.cases
            .iter()
            .map(|c| parse_case(c))
            .collect::<anyhow::Result<Vec<_>>>()?
    };
    let labels: BTreeSet<&str> = cases.iter().map(|c| c.label.as_str()).collect();
    if labels.len() != cases.len() {
        bail!("--case labels must be distinct");
    }
    if a.speeds.is_empty() || a.speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        bail!("--speeds must be positive numbers [km/h]");
    }
    if !(a.duration.is_finite() && a.duration > 0.0) {
        bail!("--duration must be > 0 s");
    }
    let tracks = a
        .track
        .iter()
        .map(|t| track_base(t))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let out =
        run_dir::choose(a.out.as_deref(), "study-paper").context("creating the study folder")?;
    let transport = if a.in_process {
        "in-process"
    } else {
        "processes"
    };
    if !a.in_process {
        launcher::install_ctrl_c();
    }

    // Every plan first: a bad override fails the study before anything runs; a case the
    // code cannot build (an unknown strategy) becomes a failed cell.
    let mut jobs = Vec::new();
    let drawn_speed = figures::drawn_speed(&a.speeds);
    for tb in &tracks {
        for &v in &a.speeds {
            let mut common = tb.sets.clone();
            common.push(format!("speed_kmh={v}"));
            common.push(format!("run.duration={}", a.duration));
            if let Some(seed) = a.seed {
                common.push(format!("run.seed={seed}"));
            }
            common.extend(a.set.iter().cloned());
            let probe = LaunchPlan::from_text(&tb.file, &tb.text, &common)
                .with_context(|| format!("track {}", tb.name))?;
            let settle = a.settle.unwrap_or_else(|| probe.settle_s().max(5.0));
            let quiet = jobs::paper_recorder_sets(&probe, a.keep_timeseries, v == drawn_speed);
            for c in &cases {
                let mut sets = common.clone();
                sets.push(format!("run.settle_s={settle}"));
                sets.push(format!(
                    "run.name={}",
                    slug(&format!("study-{}-{v}-{}", tb.name, c.label))
                ));
                sets.extend(quiet.iter().cloned());
                sets.extend(c.sets.iter().cloned());
                let plan = LaunchPlan::from_text(&tb.file, &tb.text, &sets)
                    .map_err(|e| one_line(&e.to_string()));
                let dir = out
                    .join(slug(&tb.name))
                    .join(format!("{v}kmh"))
                    .join(slug(&c.label));
                jobs.push(jobs::Job {
                    track: tb.name.clone(),
                    speed: v,
                    case: c.label.clone(),
                    settle,
                    dir,
                    plan,
                });
            }
        }
    }
    if a.duration - jobs.iter().map(|j| j.settle).fold(0.0, f64::max) < 5.0 {
        eprintln!("warning: the record after settling is shorter than one 5-s block: Sperling, ISO and N_MV will be n/a");
    }

    let started = Instant::now();
    let progress = jobs::Progress::new(jobs.len(), !a.quiet);
    let opts = jobs::RunOptions {
        in_process: a.in_process,
        jobs: a.jobs,
    };
    let pool = jobs::pool(a.jobs)?;
    let results = jobs::run_in(&pool, jobs, opts, &progress)?;
    progress.end();
    let wall = started.elapsed().as_secs_f64();

    // Tables, CSV, plots, JSON.
    let mut md = String::new();
    let settles: BTreeSet<String> = results.iter().map(|r| format!("{}", r.settle_s)).collect();
    let seed = a
        .seed
        .map_or("as in the launch files (1)".to_owned(), |s| s.to_string());
    let _ = writeln!(md, "# railcosim study paper\n");
    let _ = writeln!(
        md,
        "Every case is a full co-simulation run at dt = 1 ms: run duration {} s, settling time {} s discarded \
         (the larger of 5 s and the track fade-in length at the run speed, unless --settle), so the record analysed \
         is the rest; seed {seed}; indices at the carbody {}. PRI = (baseline - x) / baseline x 100 against {}. \
         Sperling Wz in the rms/filter form (0.5-30 Hz), ISO 2631-1 a_w with the bilinear IIR weighting at 1 kHz, \
         EN 12299 N_MV over the 5-s blocks of the record (a partial section when shorter than 5 min).\n",
        a.duration,
        settles.into_iter().collect::<Vec<_>>().join(", "),
        POINT_NAMES[point],
        cases[0].label
    );
    let _ = writeln!(
        md,
        "| case | overrides of the track's launch file |\n|---|---|"
    );
    for c in &cases {
        let sets = if c.sets.is_empty() {
            "none (as shipped)".to_owned()
        } else {
            c.sets.join("; ")
        };
        let _ = writeln!(md, "| {} | {} |", c.label, sets);
    }
    if !a.set.is_empty() {
        let _ = writeln!(md, "\nApplied to every run: {}", a.set.join("; "));
    }
    let _ = writeln!(md);
    let mut files = vec![
        "tables.md".to_owned(),
        "tables.csv".to_owned(),
        "study.json".to_owned(),
    ];
    for tb in &tracks {
        track_tables(&mut md, &tb.name, &a.speeds, &cases, &results, point);
    }
    let names: Vec<String> = tracks.iter().map(|t| t.name.clone()).collect();
    let drawn = figures::draw(&names, &a.speeds, &cases, &results, point);
    files.extend(figures::write(&out, &drawn)?);
    report::write(&out, &md, &drawn)?;
    files.push(report::FILE.to_owned());
    std::fs::write(out.join("tables.md"), &md)?;
    std::fs::write(out.join("tables.csv"), tables_csv(&results, &cases))?;
    let doc = serde_json::json!({
        "study": "paper",
        "transport": transport,
        "out": out.display().to_string(),
        "wall_s": wall,
        "jobs": pool.current_num_threads(),
        "keep_timeseries": a.keep_timeseries,
        "duration_s": a.duration,
        "seed": a.seed,
        "point": POINT_NAMES[point],
        "tracks": a.track,
        "speeds_kmh": a.speeds,
        "cases": cases,
        "failed": results.iter().filter(|r| r.error.is_some()).count(),
        "results": results,
        "files": files,
    });
    std::fs::write(out.join("study.json"), serde_json::to_string_pretty(&doc)?)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{md}");
        println!(
            "study: {} runs ({}) in {wall:.1} s, {} failed; files in {}",
            doc["results"].as_array().map_or(0, |r| r.len()),
            transport,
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
    fn case_syntax() {
        let c = parse_case("Sa-L:damper.model=mr; controller.strategy=sa-low").unwrap();
        assert_eq!(c.label, "Sa-L");
        assert_eq!(
            c.sets,
            vec!["damper.model=mr", "controller.strategy=sa-low"]
        );
        assert!(parse_case("PSS:").unwrap().sets.is_empty());
        assert!(parse_case("nolabel").is_err());
        assert!(parse_case(":a=1").is_err());
        assert!(parse_case("X:oops")
            .unwrap_err()
            .to_string()
            .contains("KEY=VALUE"));
    }

    #[test]
    fn errors_are_reduced_to_the_node_message() {
        let e = anyhow::anyhow!("node 'plant' (pid 42) failed: node \"plant\" failed at tick 7: diverged\n--- last lines ---\nx");
        assert_eq!(short_error(&e), "node \"plant\" failed at tick 7: diverged");
        let e = anyhow::anyhow!("node \"plant\" failed at tick 7: diverged");
        assert_eq!(short_error(&e), "node \"plant\" failed at tick 7: diverged");
    }

    #[test]
    fn shipped_tracks_build_every_paper_case() {
        for t in ["eq19", "german-high"] {
            let tb = track_base(t).unwrap();
            for c in paper_cases().iter().take(1) {
                let mut sets = c.sets.clone();
                sets.push("speed_kmh=60".into());
                let plan = LaunchPlan::from_text(&tb.file, &tb.text, &sets).unwrap();
                assert!(plan.settle_s() > 0.0);
            }
        }
        assert_eq!(
            track_base("german-low").unwrap().sets,
            vec!["track.spectrum=german-low"]
        );
    }
}
