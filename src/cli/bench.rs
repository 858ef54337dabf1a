//! `railcosim bench`: figures measured side by side in one run on this machine.
//!
//! - ticks per second of one launch file in-process and as five processes in lockstep,
//!   over Zenoh and on the shared-memory plane (median of `--runs` runs each, interleaved),
//!   each process run also with every model frozen ([`railcosim_runtime::frozen`]): the
//!   file's own transport limit on this host;
//! - the transport's limit between two processes (`bench/transport.rs`): one-way latency
//!   of a 1 kHz stream over Zenoh with the nodes' session configuration, over a plain
//!   Unix datagram socket and over the shared-memory plane, and the lockstep hop-bound
//!   rate over Zenoh and over the plane (`bench/plane.rs`);
//! - realtime at 1 kHz, passive (`vehicle-eq19.toml`) and MR + Sa-C (`vehicle-mr.toml`):
//!   every node's stale ticks per port, deadline misses, jitter, fail-safe and gap ticks,
//!   over Zenoh and on the shared-memory plane (`bench/nodes.rs`);
//! - model step costs: the 23-DOF plant, the four MR dampers;
//! - each node's step and flush inside one in-process run of the last file (the MR vehicle
//!   by default; [`components`]).

mod components;

mod plane;
pub mod transport;

use crate::local_link::LinkKind;
use crate::{inprocess, launcher, realtime_figures, run_dir};
use anyhow::Context as _;
use clap::Args;
use railcosim_launch::LaunchPlan;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const DEFAULT_FILE: &str = include_str!("../../launch/vehicle-eq19.toml");
const MR_FILE: &str = include_str!("../../launch/vehicle-mr.toml");

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Launch file to time (default: the shipped launch/vehicle-eq19.toml, passive, and
    /// launch/vehicle-mr.toml, MR + Sa-C).
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Simulated seconds per timed run.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Timed runs per mode (median quoted).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Round trips for the Zenoh ping-pong (the hop-bound rate).
    #[arg(long, default_value_t = 20_000)]
    pub pings: u64,
    /// Length of each 1 kHz one-way latency stream [s].
    #[arg(long, default_value_t = 15.0)]
    pub stream: f64,
    /// Link of the embedded router and the peers for the whole bench: `unix` (what local
    /// runs use) or `tcp`.
    #[arg(long, default_value = "unix")]
    pub link: LinkKind,
    /// Zenoh configuration file (JSON5) for the router and every process, as `launch
    /// --zenoh-config` (to compare settings; without it, the project defaults).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Realtime run length [s] (0 skips it).
    #[arg(long, default_value_t = 20.0)]
    pub realtime: f64,
    /// Folder for the runs' files, kept (default: a temporary folder, removed at the end).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Fast mode only: the in-process rates, the model step costs and the per-node
    /// breakdown; no process runs, no transport figures, no realtime run.
    #[arg(long)]
    pub in_process_only: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Ticks of each timed run of a model's step (0.2-0.6 s of the plant's).
const STEP_TICKS: u64 = 100_000;

/// Median step costs over `runs` timed runs of [`STEP_TICKS`] ticks [ns/tick]: the 23-DOF
/// plant (300 km/h, `railcosim_plant::bench_step`) and four MR dampers. One run is too
/// short to be read alone: the host's speed swings by a third between seconds.
fn step_costs(runs: usize) -> anyhow::Result<(f64, f64)> {
    let mut plant = Vec::new();
    let mut dampers = Vec::new();
    for _ in 0..runs.max(1) {
        plant.push(railcosim_plant::bench_step(300.0 / 3.6, STEP_TICKS)?.ns_per_tick);
        dampers.push(railcosim_damper::bench_four_dampers(STEP_TICKS as usize));
    }
    Ok((median(plant), median(dampers)))
}

/// The files to time: `--file`, else the passive and the MR + Sa-C vehicle.
fn plans(a: &BenchArgs, sets: &[String]) -> anyhow::Result<Vec<LaunchPlan>> {
    Ok(match &a.file {
        Some(f) => vec![LaunchPlan::load(f, sets)?],
        None => vec![
            LaunchPlan::from_text("launch/vehicle-eq19.toml (embedded)", DEFAULT_FILE, sets)?,
            LaunchPlan::from_text("launch/vehicle-mr.toml (embedded)", MR_FILE, sets)?,
        ],
    })
}

fn transport_of(a: &BenchArgs) -> launcher::Transport {
    launcher::Transport {
        local_link: Some(a.link),
        zenoh_config: a.zenoh_config.clone(),
        ..Default::default()
    }
}

/// How a lockstep process run is timed: the models stepping, or frozen
/// ([`railcosim_runtime::frozen`]: the file's own transport limit).
#[derive(Clone, Copy)]
enum Models {
    Stepping,
    Frozen,
}

/// Lockstep ticks/s of one file, `runs` runs of each way interleaved [ticks/s].
#[derive(Default)]
struct Rates {
    in_process: Vec<f64>,
    processes: Vec<f64>,
    /// As processes on the shared-memory plane (empty when the file cannot use it).
    plane: Vec<f64>,
    /// The same two with every model frozen.
    frozen: Vec<f64>,
    plane_frozen: Vec<f64>,
}

/// Ticks/s of a process run of `p` in the folder `d`: the slowest node's tick loop (from
/// the start signal to its last tick: not its start-up, nor the recorder's summary and plots
/// after the end, which a frozen run would skip).
fn process_rate(
    a: &BenchArgs,
    p: &LaunchPlan,
    d: &std::path::Path,
    models: Models,
) -> anyhow::Result<f64> {
    let d = run_dir::choose(Some(d), "bench")?;
    let t = launcher::Transport {
        frozen_models: matches!(models, Models::Frozen),
        ..transport_of(a)
    };
    let o = launcher::run(p, &d, &t, false)?;
    let wall = o.reports.values().map(|r| r.loop_s).fold(0.0, f64::max);
    Ok(p.clock().end_tick as f64 / wall)
}

/// In-process, process and (with `plane`, the same file on the shared-memory plane)
/// plane lockstep ticks/s of `p`, `runs` runs each, interleaved.
fn lockstep(
    a: &BenchArgs,
    p: &LaunchPlan,
    plane: Option<&LaunchPlan>,
    tmp: &std::path::Path,
) -> anyhow::Result<Rates> {
    let ticks = p.clock().end_tick as f64;
    let mut r = Rates::default();
    for i in 0..a.runs.max(1) {
        eprintln!(
            "  bench: {} run {}/{} (in-process, then processes)",
            p.file,
            i + 1,
            a.runs.max(1)
        );
        let d = run_dir::choose(Some(&tmp.join(format!("inproc-{i}"))), "bench")?;
        let t = Instant::now();
        inprocess::run(p, &d, &[], false)?;
        r.in_process.push(ticks / t.elapsed().as_secs_f64());
        if a.in_process_only {
            continue;
        }
        let run = |p, name: &str, m| process_rate(a, p, &tmp.join(format!("{name}-{i}")), m);
        r.processes.push(run(p, "procs", Models::Stepping)?);
        r.frozen.push(run(p, "frozen", Models::Frozen)?);
        if let Some(pp) = plane {
            r.plane.push(run(pp, "plane", Models::Stepping)?);
            r.plane_frozen
                .push(run(pp, "plane-frozen", Models::Frozen)?);
        }
    }
    Ok(r)
}

/// The files of `plans` again on the shared-memory plane, where they can use it.
fn plane_plans(a: &BenchArgs, sets: &[String], n: usize) -> Vec<Option<LaunchPlan>> {
    let mut sets = sets.to_vec();
    sets.push("run.data_plane=shared-memory".into());
    match plans(a, &sets) {
        Ok(v) => v.into_iter().map(Some).collect(),
        Err(e) => {
            eprintln!("  bench: no shared-memory plane runs: {e}");
            vec![None; n]
        }
    }
}

/// Realtime at 1 kHz for `--realtime` seconds, each file over Zenoh (`realtime_1khz`)
/// and then on the shared-memory plane where it can use it (`plane_realtime_1khz`).
fn realtime(a: &BenchArgs, tmp: &std::path::Path, files: &mut [Value]) -> anyhow::Result<()> {
    let sets = vec![
        format!("run.duration={}", a.realtime),
        "run.mode=realtime".to_string(),
    ];
    let zenoh = [sets.clone(), vec!["run.data_plane=zenoh".to_string()]].concat();
    let on_plane = plane_plans(a, &sets, files.len());
    for (i, (rp, pp)) in plans(a, &zenoh)?.iter().zip(&on_plane).enumerate() {
        let ways = [
            ("realtime_1khz", Some(rp)),
            ("plane_realtime_1khz", pp.as_ref()),
        ];
        for (key, p) in ways {
            let Some(p) = p else { continue };
            eprintln!(
                "  bench: {} realtime at 1 kHz for {} s ({key})",
                p.file, a.realtime
            );
            let d = run_dir::choose(Some(&tmp.join(format!("{key}-{i}"))), "bench")?;
            let o = launcher::run(p, &d, &transport_of(a), false)?;
            files[i][key] = realtime_figures::figures(&o);
            files[i][format!("{key}_host_steal_ms")] = json!(o.host_steal_ms);
        }
    }
    Ok(())
}

/// Each way's lockstep rate against the same way's with the models frozen: the share of
/// the file's own transport limit that the run reaches.
fn frozen_ratios(f: &mut Value) {
    for (way, frozen, ratio) in [
        (
            "processes_ticks_per_s_median",
            "frozen_processes_ticks_per_s_median",
            "processes_over_frozen",
        ),
        (
            "plane_processes_ticks_per_s_median",
            "plane_frozen_processes_ticks_per_s_median",
            "plane_processes_over_plane_frozen",
        ),
    ] {
        if let (Some(r), Some(fr)) = (f[way].as_f64(), f[frozen].as_f64()) {
            f[ratio] = json!(r / fr);
        }
    }
}

/// Runs the benchmark and prints its figures.
pub fn run(a: BenchArgs) -> anyhow::Result<ExitCode> {
    let tmp = match &a.out {
        Some(o) => o.clone(),
        None => std::env::temp_dir().join(format!("railcosim-bench-{}", std::process::id())),
    };
    let sets = vec![
        format!("run.duration={}", a.duration),
        "run.mode=lockstep".to_string(),
    ];
    let zenoh_sets = [sets.clone(), vec!["run.data_plane=zenoh".to_string()]].concat();
    let mut files = Vec::new();
    let zenoh_plans = plans(&a, &zenoh_sets)?;
    let on_plane = plane_plans(&a, &sets, zenoh_plans.len());
    for (i, (p, pp)) in zenoh_plans.iter().zip(&on_plane).enumerate() {
        let r = lockstep(&a, p, pp.as_ref(), &tmp.join(format!("f{i}")))?;
        files.push(json!({
            "file": p.file,
            "in_process_ticks_per_s_median": median(r.in_process.clone()),
            "processes_ticks_per_s_median": median(r.processes.clone()),
            "plane_processes_ticks_per_s_median": (!r.plane.is_empty()).then(|| median(r.plane.clone())),
            "frozen_processes_ticks_per_s_median": (!r.frozen.is_empty()).then(|| median(r.frozen.clone())),
            "plane_frozen_processes_ticks_per_s_median": (!r.plane_frozen.is_empty()).then(|| median(r.plane_frozen.clone())),
            "in_process_ticks_per_s": r.in_process,
            "processes_ticks_per_s": r.processes,
            "plane_processes_ticks_per_s": r.plane,
            "frozen_processes_ticks_per_s": r.frozen,
            "plane_frozen_processes_ticks_per_s": r.plane_frozen,
        }));
        frozen_ratios(files.last_mut().context("a file was just timed")?);
    }
    let tr = if a.in_process_only {
        None
    } else {
        eprintln!(
            "  bench: transport ({} s streams at 1 kHz, {} round trips)",
            a.stream, a.pings
        );
        Some(transport::measure(
            a.link,
            a.zenoh_config.as_deref(),
            a.stream,
            a.pings,
        )?)
    };
    let hops = tr.as_ref().map_or(f64::NAN, |t| t.hop.hops_per_s);
    let plane_hops = tr.as_ref().map_or(f64::NAN, |t| t.plane_hop.hops_per_s);
    let plane_sleeping = tr
        .as_ref()
        .map_or(f64::NAN, |t| t.plane_hop_sleeping.hops_per_s);
    for f in &mut files {
        f["processes_over_hop_bound"] =
            json!(f["processes_ticks_per_s_median"].as_f64().unwrap_or(0.0) / hops);
        if let Some(pr) = f["plane_processes_ticks_per_s_median"].as_f64() {
            f["plane_processes_over_plane_hop_bound"] = json!(pr / plane_hops);
            f["plane_processes_over_sleeping_hop_bound"] = json!(pr / plane_sleeping);
        }
    }
    if a.realtime > 0.0 && !a.in_process_only {
        realtime(&a, &tmp, &mut files)?;
    }
    let (plant_ns, dampers_ns) = step_costs(a.runs)?;
    let comp_plan = plans(&a, &[format!("run.duration={}", a.duration)])?
        .pop()
        .ok_or_else(|| anyhow::anyhow!("no launch file to time"))?;
    let comps = components::measure(&comp_plan, &tmp.join("components"))?;
    let doc = json!({
        "simulated_s_per_run": a.duration,
        "runs": a.runs,
        "realtime_s": a.realtime,
        "files": files,
        "transport": tr,
        "plant_23dof_ns_per_tick": plant_ns,
        "mr_dampers_x4_ns_per_tick": dampers_ns,
        "components": comps,
    });
    if a.out.is_none() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "railcosim bench ({} s simulated per lockstep run, {} runs per mode, medians; router link {:?})",
        a.duration, a.runs, a.link
    );
    if let Some(tr) = &tr {
        transport::print(tr);
    }
    for f in &files {
        let ip = f["in_process_ticks_per_s_median"].as_f64().unwrap_or(0.0);
        let pr = f["processes_ticks_per_s_median"].as_f64().unwrap_or(0.0);
        println!("  {}", f["file"].as_str().unwrap_or(""));
        println!(
            "    in-process lockstep        {ip:>12.0} ticks/s  ({:.0}x real time at 1 ms)",
            ip / 1000.0
        );
        if !a.in_process_only {
            println!(
                "    five processes, lockstep   {pr:>12.0} ticks/s  ({:.2}x real time, {:.2} of zenoh's hop-bound rate)",
                pr / 1000.0,
                pr / hops
            );
        }
        print_frozen(
            f,
            "frozen_processes_ticks_per_s_median",
            "processes_over_frozen",
        );
        if let Some(pp) = f["plane_processes_ticks_per_s_median"].as_f64() {
            println!(
                "      on the shared-memory plane {pp:>10.0} ticks/s  ({:.2}x real time, {:.2} of the plane's hop-bound rate, {:.2} of it sleeping at once)",
                pp / 1000.0,
                pp / plane_hops,
                pp / plane_sleeping
            );
        }
        print_frozen(
            f,
            "plane_frozen_processes_ticks_per_s_median",
            "plane_processes_over_plane_frozen",
        );
        for (key, way) in [
            ("realtime_1khz", "over zenoh"),
            ("plane_realtime_1khz", "on the shared-memory plane"),
        ] {
            if !f[key].is_null() {
                let steal = realtime_figures::steal_note(&f[format!("{key}_host_steal_ms")]);
                let title = format!("realtime 1 kHz, {} s, {way}{steal}", a.realtime);
                realtime_figures::print(&title, &f[key]);
            }
        }
    }
    println!("  23-DOF plant step          {plant_ns:>12.0} ns/tick");
    println!("  four MR dampers step       {dampers_ns:>12.0} ns/tick");
    components::print(&comps);
    Ok(ExitCode::SUCCESS)
}

/// The line of a frozen run (the line above it is the same way with its models).
fn print_frozen(f: &Value, rate: &str, ratio: &str) {
    if let (Some(r), Some(x)) = (f[rate].as_f64(), f[ratio].as_f64()) {
        println!(
            "        the same, models frozen  {r:>10.0} ticks/s  (this file's own transport limit: the run above reaches {x:.2} of it)"
        );
    }
}
