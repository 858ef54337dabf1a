//! `railcosim bench`: figures measured side by side in one run on this machine.
//!
//! - ticks per second of one launch file in-process and as five processes in lockstep
//!   (median of `--runs` runs each, interleaved);
//! - the raw Zenoh round-trip rate between two client sessions through a router on
//!   loopback (what one lockstep tick costs at least);
//! - realtime at 1 kHz: deadline misses and p50/p99/max release jitter per node;
//! - model step costs: the 23-DOF plant, the four MR dampers;
//! - each node's step and flush inside one in-process run of the file ([`components`]).

mod components;

use crate::{inprocess, launcher, run_dir};
use clap::Args;
use railcosim_launch::LaunchPlan;
use railcosim_runtime::zenoh_shell::open_session;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use zenoh::Wait;

const DEFAULT_FILE: &str = include_str!("../../launch/vehicle-eq19.toml");

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Launch file to time (default: the shipped launch/vehicle-eq19.toml).
    #[arg(long)]
    pub file: Option<PathBuf>,
    /// Simulated seconds per timed run.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Timed runs per mode (median quoted).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// Round trips for the Zenoh ping-pong.
    #[arg(long, default_value_t = 20_000)]
    pub pings: usize,
    /// Realtime run length [s] (0 skips it).
    #[arg(long, default_value_t = 20.0)]
    pub realtime: f64,
    /// Folder for the runs' files (default: a temporary folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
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

fn plan(a: &BenchArgs, sets: &[String]) -> anyhow::Result<LaunchPlan> {
    Ok(match &a.file {
        Some(f) => LaunchPlan::load(f, sets)?,
        None => LaunchPlan::from_text("launch/vehicle-eq19.toml (embedded)", DEFAULT_FILE, sets)?,
    })
}

/// Zenoh ping-pong between two client sessions through an embedded router: round trips per
/// second and the median round-trip time [us].
fn zenoh_round_trip(pings: usize) -> anyhow::Result<(f64, f64)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let ep = vec![format!("tcp/127.0.0.1:{port}")];
    let _router = open_session(None, "router", &ep, &[])?;
    let a = open_session(None, "client", &[], &ep)?;
    let b = open_session(None, "client", &[], &ep)?;
    let pong = b
        .declare_publisher("railcosim/bench/pong")
        .express(true)
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let _echo = b
        .declare_subscriber("railcosim/bench/ping")
        .callback(move |s| {
            let _ = pong.put(s.payload().clone()).wait();
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let (tx, rx) = flume::unbounded::<()>();
    let _back = a
        .declare_subscriber("railcosim/bench/pong")
        .callback(move |_| {
            let _ = tx.send(());
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let ping = a
        .declare_publisher("railcosim/bench/ping")
        .express(true)
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let payload = vec![0u8; 400];
    // Warm up until the route exists.
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        ping.put(payload.clone())
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        if rx.recv_timeout(Duration::from_millis(50)).is_ok() {
            break;
        }
        anyhow::ensure!(Instant::now() < deadline, "no ping-pong route within 10 s");
    }
    while rx.try_recv().is_ok() {}
    let mut rtts = Vec::with_capacity(pings);
    let t0 = Instant::now();
    for _ in 0..pings {
        let t = Instant::now();
        ping.put(payload.clone())
            .wait()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        rx.recv_timeout(Duration::from_secs(5))
            .map_err(|_| anyhow::anyhow!("ping lost"))?;
        rtts.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let rate = pings as f64 / t0.elapsed().as_secs_f64();
    Ok((rate, median(rtts)))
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
    let p = plan(&a, &sets)?;
    let ticks = p.clock().end_tick as f64;
    let (mut inproc, mut procs) = (Vec::new(), Vec::new());
    for i in 0..a.runs.max(1) {
        eprintln!(
            "  bench: run {}/{} (in-process, then processes)",
            i + 1,
            a.runs.max(1)
        );
        let d = run_dir::choose(Some(&tmp.join(format!("inproc-{i}"))), "bench")?;
        let t = Instant::now();
        inprocess::run(&p, &d, &[], false)?;
        inproc.push(ticks / t.elapsed().as_secs_f64());
        let d = run_dir::choose(Some(&tmp.join(format!("procs-{i}"))), "bench")?;
        let o = launcher::run(&p, &d, &launcher::Transport::default(), false)?;
        let wall = o.reports.values().map(|r| r.wall_s).fold(0.0, f64::max);
        procs.push(ticks / wall);
    }
    eprintln!("  bench: zenoh ping-pong ({} round trips)", a.pings);
    let (rtt_rate, rtt_us) = zenoh_round_trip(a.pings)?;
    let mut realtime = serde_json::Value::Null;
    if a.realtime > 0.0 {
        eprintln!("  bench: realtime at 1 kHz for {} s", a.realtime);
        let rt_sets = vec![
            format!("run.duration={}", a.realtime),
            "run.mode=realtime".to_string(),
        ];
        let rp = plan(&a, &rt_sets)?;
        let d = run_dir::choose(Some(&tmp.join("realtime")), "bench")?;
        let o = launcher::run(&rp, &d, &launcher::Transport::default(), false)?;
        realtime = o
            .reports
            .iter()
            .map(|(n, r)| {
                (
                    n.clone(),
                    json!({
                        "deadline_misses": r.deadline_misses,
                        "jitter_p50_us": r.jitter_p50_us,
                        "jitter_p99_us": r.jitter_p99_us,
                        "jitter_max_us": r.jitter_max_us,
                        "stale": r.stale,
                    }),
                )
            })
            .collect::<serde_json::Map<_, _>>()
            .into();
    }
    let plant = railcosim_plant::bench_step(300.0 / 3.6, 20_000)?;
    let dampers_ns = railcosim_damper::bench_four_dampers(20_000);
    let comps = components::measure(&p, &tmp.join("components"))?;
    let doc = json!({
        "file": p.file,
        "simulated_s_per_run": a.duration,
        "runs": a.runs,
        "in_process_ticks_per_s_median": median(inproc.clone()),
        "processes_ticks_per_s_median": median(procs.clone()),
        "in_process_ticks_per_s": inproc,
        "processes_ticks_per_s": procs,
        "zenoh_round_trips_per_s": rtt_rate,
        "zenoh_rtt_median_us": rtt_us,
        "realtime_1khz": realtime,
        "plant_23dof_ns_per_tick": plant.ns_per_tick,
        "mr_dampers_x4_ns_per_tick": dampers_ns,
        "components": comps,
    });
    let _ = std::fs::remove_dir_all(&tmp);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "railcosim bench: {} ({} s simulated per run, {} runs per mode, medians)",
        doc["file"].as_str().unwrap_or(""),
        a.duration,
        a.runs
    );
    println!(
        "  in-process lockstep        {:>12.0} ticks/s  ({:.0}x real time at 1 ms)",
        median(doc_vec(&doc, "in_process_ticks_per_s")),
        median(doc_vec(&doc, "in_process_ticks_per_s")) / 1000.0
    );
    println!(
        "  five processes, lockstep   {:>12.0} ticks/s  ({:.2}x real time)",
        median(doc_vec(&doc, "processes_ticks_per_s")),
        median(doc_vec(&doc, "processes_ticks_per_s")) / 1000.0
    );
    println!("  zenoh round trips (router) {rtt_rate:>12.0} /s      (median RTT {rtt_us:.0} us)");
    println!(
        "  23-DOF plant step          {:>12.0} ns/tick",
        plant.ns_per_tick
    );
    println!("  four MR dampers step       {dampers_ns:>12.0} ns/tick");
    components::print(&comps);
    if let Some(m) = doc["realtime_1khz"].as_object() {
        println!("  realtime 1 kHz, {} s:", a.realtime);
        println!(
            "    {:<12} {:>8} {:>10} {:>10} {:>10}",
            "node", "misses", "p50 [us]", "p99 [us]", "max [us]"
        );
        for (n, r) in m {
            let u = |k: &str| r[k].as_u64().unwrap_or(0);
            println!(
                "    {:<12} {:>8} {:>10} {:>10} {:>10}",
                n,
                u("deadline_misses"),
                u("jitter_p50_us"),
                u("jitter_p99_us"),
                u("jitter_max_us")
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn doc_vec(doc: &serde_json::Value, key: &str) -> Vec<f64> {
    doc[key]
        .as_array()
        .map(|v| v.iter().filter_map(|x| x.as_f64()).collect())
        .unwrap_or_default()
}
