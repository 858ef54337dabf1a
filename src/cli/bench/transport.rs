//! The transport's limit, measured between two OS processes on this host with exactly the
//! session configuration the node processes use (peer sessions connected to the embedded
//! router and linked directly to each other, the nodes' Zenoh runtime threads (the
//! realtime nodes' for the 1 kHz streams, the lockstep nodes' for the ping-pong), `express`
//! publishers, `Drop` in realtime and `Block` in lockstep):
//!
//! - one-way latency of a 1 kHz publication (p50, p99, p99.9, max, share later than 1 ms,
//!   lost messages), over Zenoh and, as the physical floor, over a plain Unix-domain
//!   datagram socket;
//! - the host's own floor under those and under every node's release jitter: one thread
//!   sleeping to absolute 1 ms releases as a node's tick thread does, no message at all
//!   (`timer_wakeup`): no node's release can be more punctual than this;
//! - the lockstep hop-bound rate: message hops per second of a ping-pong (two hops per
//!   round trip). With Jacobi coupling one lockstep tick needs at least one hop, so this is
//!   the ceiling of the lockstep tick rate as processes.
//!
//! One-way latency is the receiver's `CLOCK_REALTIME` minus the sender's stamp in the
//! message (same host, same clock), taken in the subscriber callback. The second process is
//! `railcosim bench-peer` (hidden), which prints `ready` once its subscriber is declared and
//! its figures as one JSON line at the end.

use crate::local_link::{self, LinkKind, LocalRouter};
use anyhow::{anyhow, bail, Context};
use clap::{Args, ValueEnum};
use railcosim_runtime::clock::{percentile, tighten_timer_slack, unix_ns};
use railcosim_runtime::schedule::ClockMode;
use railcosim_runtime::session::SessionOptions;
use railcosim_runtime::zenoh_shell::pace::{Clock as _, WallClock};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixDatagram;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Message size [bytes]: about a plant state message.
pub(super) const MSG_BYTES: usize = 308;
/// Warm-up messages before the measured ones (routes settle, caches warm).
const WARMUP: u64 = 500;
const KEY_ONE_WAY: &str = "railcosim/bench/oneway";
const KEY_PING: &str = "railcosim/bench/ping";
const KEY_PONG: &str = "railcosim/bench/pong";
const PHASE_WARMUP: u8 = 0;
const PHASE_MEASURE: u8 = 1;
pub(super) const PHASE_END: u8 = 2;

/// What a `bench-peer` process does.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Role {
    /// Subscribe to the 1 kHz stream and report its latency.
    ZenohSub,
    /// Publish the 1 kHz stream.
    ZenohPub,
    /// Echo pings (the other end of the hop-bound ping-pong).
    ZenohEcho,
    /// Ping `--count` times and report the round-trip rate.
    ZenohPing,
    /// Receive the 1 kHz stream on a Unix datagram socket at `--path`.
    UdsSub,
    /// Echo pings over the shared-memory plane in the folder `--path`.
    PlaneEcho,
    /// Ping `--count` times over the shared-memory plane in `--path`.
    PlanePing,
    /// Receive the 1 kHz stream over the shared-memory plane in `--path`.
    PlaneSub,
}

/// Arguments of the hidden `bench-peer` subcommand.
#[derive(Debug, Args)]
pub struct PeerArgs {
    /// Role of this process.
    #[arg(value_enum)]
    pub role: Role,
    /// Router endpoints (Zenoh roles).
    #[arg(long)]
    pub connect: Vec<String>,
    /// Measured messages or round trips.
    #[arg(long, default_value_t = 1000)]
    pub count: u64,
    /// Socket path (`uds-sub`).
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// Zenoh configuration file (JSON5), as `railcosim node --zenoh-config`.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Where this peer listens for the other peers (as `railcosim node --listen`; the
    /// launcher's Unix socket on a Unix link, loopback TCP otherwise).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Plane ping-pong: sleep on the doorbell at once, without yielding first (the wait
    /// before [`railcosim_runtime::plane::LOCKSTEP_SPIN`]).
    #[arg(long)]
    pub sleep_at_once: bool,
}

/// One-way latency of a 1 kHz stream.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Latency {
    /// Messages received (of those sent in the measured phase).
    pub received: u64,
    /// Measured messages sent but not received.
    pub lost: u64,
    /// Median [us].
    pub p50_us: u32,
    /// 99th percentile [us].
    pub p99_us: u32,
    /// 99.9th percentile [us].
    pub p999_us: u32,
    /// Largest [us].
    pub max_us: u32,
    /// Share of the sent messages later than 1 ms, lost ones included [%].
    pub late_1ms_pct: f64,
}

impl Latency {
    fn of(mut us: Vec<u32>, sent: u64) -> Self {
        let late = us.iter().filter(|&&u| u > 1000).count() as u64;
        let received = us.len() as u64;
        let lost = sent.saturating_sub(received);
        Self {
            received,
            lost,
            p50_us: percentile(&mut us, 50.0),
            p99_us: percentile(&mut us, 99.0),
            p999_us: percentile(&mut us, 99.9),
            max_us: us.last().copied().unwrap_or(0),
            late_1ms_pct: 100.0 * (late + lost) as f64 / sent.max(1) as f64,
        }
    }
}

/// Ping-pong between two processes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HopRate {
    /// Round trips per second.
    pub round_trips_per_s: f64,
    /// Median round trip [us].
    pub rtt_p50_us: u32,
    /// One-way hops per second (twice the round trips): the lockstep ceiling [1/s].
    pub hops_per_s: f64,
}

/// Everything the transport section reports.
#[derive(Debug, Clone, Serialize)]
pub struct TransportFigures {
    /// The router's link (`tcp` or `unix`).
    pub link: String,
    /// Zenoh one-way, two client processes through the embedded router.
    pub zenoh: Latency,
    /// Plain Unix datagram socket, two processes.
    pub unix_datagram: Latency,
    /// The shared-memory plane (a ring and a doorbell), two processes.
    pub plane: Latency,
    /// No message: one thread of this process sleeping to absolute 1 ms releases as a
    /// node's tick thread does (1 us timer slack), late by this much. The host's own floor
    /// under every node's release jitter.
    pub timer_wakeup: Latency,
    /// Lockstep hop-bound rate over Zenoh.
    pub hop: HopRate,
    /// Lockstep hop-bound rate over the shared-memory plane, waiting as lockstep nodes
    /// do (yielding, then sleeping).
    pub plane_hop: HopRate,
    /// The same ping-pong with both ends sleeping at once on their doorbells.
    pub plane_hop_sleeping: HopRate,
}

/// Measures the transport: `seconds` of the 1 kHz stream on each path, `pings` round trips.
/// `cfg` is the Zenoh config file of the router and both processes (as `launch
/// --zenoh-config`).
pub fn measure(
    link: LinkKind,
    cfg: Option<&Path>,
    seconds: f64,
    pings: u64,
) -> anyhow::Result<TransportFigures> {
    let count = (seconds * 1000.0).round().max(1.0) as u64;
    let timer_wakeup = timer_wakeup(count)?;
    let base = SessionOptions {
        config_file: cfg.map(Path::to_path_buf),
        ..Default::default()
    };
    let router = local_link::open_router(&base, link)?;
    let zenoh = zenoh_one_way(&router, cfg, count)?;
    let unix_datagram = uds_one_way(count)?;
    let hop = hop_rate(&router, cfg, pings)?;
    drop(router);
    let plane = super::plane::one_way(count)?;
    let plane_hop = super::plane::hop_rate(pings, false)?;
    let plane_hop_sleeping = super::plane::hop_rate(pings, true)?;
    Ok(TransportFigures {
        link: format!("{link:?}").to_lowercase(),
        zenoh,
        unix_datagram,
        plane,
        timer_wakeup,
        hop,
        plane_hop,
        plane_hop_sleeping,
    })
}

/// A `bench-peer` child; killed on drop if still running.
pub(super) struct Peer {
    child: Child,
    out: BufReader<ChildStdout>,
}

impl Peer {
    /// Starts role `role` with the Zenoh runtime of the nodes of `mode`.
    pub(super) fn spawn(role: &str, args: &[String], mode: ClockMode) -> anyhow::Result<Self> {
        let mut cmd = Command::new(std::env::current_exe()?);
        cmd.arg("bench-peer")
            .arg(role)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        local_link::node_env(&mut cmd, mode);
        let mut child = cmd.spawn().context("spawning bench-peer")?;
        let out = BufReader::new(child.stdout.take().context("bench-peer stdout")?);
        Ok(Self { child, out })
    }

    fn line(&mut self) -> anyhow::Result<String> {
        let mut s = String::new();
        if self.out.read_line(&mut s)? == 0 {
            bail!("bench-peer ended without an answer");
        }
        Ok(s.trim().to_owned())
    }

    pub(super) fn ready(mut self) -> anyhow::Result<Self> {
        let l = self.line()?;
        anyhow::ensure!(l == "ready", "bench-peer: expected ready, got {l:?}");
        Ok(self)
    }

    pub(super) fn result<T: for<'de> Deserialize<'de>>(mut self) -> anyhow::Result<T> {
        let l = self.line()?;
        let _ = self.child.wait();
        serde_json::from_str(&l).with_context(|| format!("bench-peer answered {l:?}"))
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The arguments of the `bench-peer` of `role`: the router, the count, the config, and the
/// peer listener the launcher would give a node of that name.
fn connect_args(r: &LocalRouter, role: &str, cfg: Option<&Path>, count: u64) -> Vec<String> {
    let mut v: Vec<String> = r
        .endpoints
        .iter()
        .flat_map(|e| ["--connect".to_owned(), e.clone()])
        .collect();
    v.extend(["--count".to_owned(), count.to_string()]);
    if let Some(c) = cfg {
        v.extend(["--zenoh-config".to_owned(), c.display().to_string()]);
    }
    if let Some(ep) = r
        .socket_dir
        .as_ref()
        .and_then(|d| d.peer_endpoint(role, None))
    {
        v.extend(["--listen".to_owned(), ep]);
    }
    v
}

fn zenoh_one_way(r: &LocalRouter, cfg: Option<&Path>, count: u64) -> anyhow::Result<Latency> {
    let stream = |role, short| zenoh_peer(role, r, short, cfg, count, ClockMode::Realtime);
    let sub = stream("zenoh-sub", "sub")?.ready()?;
    let publ = stream("zenoh-pub", "pub")?;
    let lat = sub.result::<Latency>()?;
    drop(publ);
    Ok(lat)
}

/// A Zenoh `bench-peer` in `role` (peer name `short`) for `n` messages, with the Zenoh
/// runtime of the nodes of `mode`.
fn zenoh_peer(
    role: &str,
    r: &LocalRouter,
    short: &str,
    cfg: Option<&Path>,
    n: u64,
    mode: ClockMode,
) -> anyhow::Result<Peer> {
    Peer::spawn(role, &connect_args(r, short, cfg, n), mode)
}

fn uds_one_way(count: u64) -> anyhow::Result<Latency> {
    let path = std::env::temp_dir().join(format!("rcs-uds-{}.sock", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let args = vec![
        "--count".to_owned(),
        count.to_string(),
        "--path".to_owned(),
        path.display().to_string(),
    ];
    let sub = Peer::spawn("uds-sub", &args, ClockMode::Realtime)?.ready()?;
    let sock = UnixDatagram::unbound()?;
    stream_1khz(count, |buf| {
        sock.send_to(buf, &path)?;
        Ok(())
    })?;
    let lat = sub.result();
    let _ = std::fs::remove_file(&path);
    lat
}

/// How late one thread wakes for `count` absolute 1 kHz releases (after the stream's
/// warm-up), sleeping as a node's tick thread does. A thread of its own, so the timer
/// slack it sets stays with it.
fn timer_wakeup(count: u64) -> anyhow::Result<Latency> {
    let sleeper = std::thread::spawn(move || {
        tighten_timer_slack();
        let mut us = Vec::with_capacity(count as usize);
        each_1khz_release(count, |k, release| {
            let late = Instant::now()
                .saturating_duration_since(release)
                .as_micros();
            if k >= WARMUP {
                us.push(late.min(u32::MAX as u128) as u32);
            }
        });
        Latency::of(us, count)
    });
    sleeper
        .join()
        .map_err(|_| anyhow!("the timer wake-up thread panicked"))
}

fn hop_rate(r: &LocalRouter, cfg: Option<&Path>, pings: u64) -> anyhow::Result<HopRate> {
    let ping_pong = |role, short| zenoh_peer(role, r, short, cfg, pings, ClockMode::Lockstep);
    let echo = ping_pong("zenoh-echo", "echo")?.ready()?;
    let hop = ping_pong("zenoh-ping", "ping")?.result::<HopRate>()?;
    drop(echo);
    Ok(hop)
}

/// Sleeps to each absolute 1 ms release of the warm-up and then of `count` more, as a
/// node's tick thread does, and calls `at(k, release)` on waking.
fn each_1khz_release(count: u64, mut at: impl FnMut(u64, Instant)) {
    let t0 = Instant::now();
    for k in 0..WARMUP + count {
        let release = t0 + Duration::from_millis(k);
        WallClock.sleep_until(release);
        at(k, release);
    }
}

/// Sends the warm-up, `count` measured messages at 1 kHz and the end marker.
pub(super) fn stream_1khz(
    count: u64,
    mut send: impl FnMut(&[u8]) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let mut buf = vec![0u8; MSG_BYTES];
    each_1khz_release(count, |k, _| {
        let phase = if k < WARMUP {
            PHASE_WARMUP
        } else {
            PHASE_MEASURE
        };
        stamp(&mut buf, phase, k);
        // A full receive queue is a lost message, not a failed bench.
        let _ = send(&buf);
    });
    // Several end markers (the stream may drop one); the receiver leaves at the first,
    // so a refused send after it is expected.
    for k in 0..5 {
        std::thread::sleep(Duration::from_millis(20));
        stamp(&mut buf, PHASE_END, k);
        let _ = send(&buf);
    }
    Ok(())
}

pub(super) fn stamp(buf: &mut [u8], phase: u8, seq: u64) {
    buf[0] = phase;
    buf[1..9].copy_from_slice(&seq.to_le_bytes());
    buf[9..17].copy_from_slice(&unix_ns().to_le_bytes());
}

/// `(phase, latency [us])` of a received message, if it is one of ours.
fn read_stamp(b: &[u8]) -> Option<(u8, u32)> {
    let sent = u64::from_le_bytes(b.get(9..17)?.try_into().ok()?);
    let us = unix_ns().saturating_sub(sent) / 1000;
    Some((*b.first()?, us.min(u32::MAX as u64) as u32))
}

/// Collects measured latencies from `rx` until the end marker (or a silent 5 s).
pub(super) fn collect(mut rx: impl FnMut(Duration) -> Option<Vec<u8>>, count: u64) -> Latency {
    let mut us = Vec::with_capacity(count as usize);
    while let Some(b) = rx(Duration::from_secs(5)) {
        match read_stamp(&b) {
            Some((PHASE_MEASURE, u)) => us.push(u),
            Some((PHASE_END, _)) => break,
            _ => {}
        }
    }
    Latency::of(us, count)
}

pub(super) fn say(line: &str) -> anyhow::Result<()> {
    let mut o = std::io::stdout();
    writeln!(o, "{line}")?;
    o.flush()?;
    Ok(())
}

/// The node processes' session on the embedded router's host (as `railcosim node`): a
/// Zenoh peer connected to the router and linked directly to the other peers.
fn node_session(a: &PeerArgs) -> anyhow::Result<zenoh::Session> {
    let mut o = SessionOptions {
        config_file: a.zenoh_config.clone(),
        connect: a.connect.clone(),
        ..Default::default()
    };
    crate::launcher::peer_session(&mut o, &a.listen);
    Ok(o.open()?)
}

fn zerr(e: zenoh::Error) -> anyhow::Error {
    anyhow!("zenoh: {e}")
}

/// Runs one `bench-peer` role.
pub fn peer(a: PeerArgs) -> anyhow::Result<ExitCode> {
    match a.role {
        Role::UdsSub => uds_sub(&a)?,
        Role::ZenohSub => zenoh_sub(&a)?,
        Role::ZenohPub => zenoh_pub(&a)?,
        Role::ZenohEcho => zenoh_echo(&a)?,
        Role::ZenohPing => zenoh_ping(&a)?,
        Role::PlaneEcho => super::plane::echo(&a)?,
        Role::PlanePing => super::plane::ping(&a)?,
        Role::PlaneSub => super::plane::sub(&a)?,
    }
    Ok(ExitCode::SUCCESS)
}

fn uds_sub(a: &PeerArgs) -> anyhow::Result<()> {
    let path = a.path.as_ref().context("uds-sub needs --path")?;
    let sock = UnixDatagram::bind(path)?;
    say("ready")?;
    let mut buf = vec![0u8; 2 * MSG_BYTES];
    let rx = |t: Duration| {
        sock.set_read_timeout(Some(t)).ok()?;
        let n = sock.recv(&mut buf).ok()?;
        Some(buf[..n].to_vec())
    };
    let lat = collect(rx, a.count);
    say(&serde_json::to_string(&lat)?)
}

fn zenoh_sub(a: &PeerArgs) -> anyhow::Result<()> {
    let s = node_session(a)?;
    let (tx, rx) = flume::unbounded::<Vec<u8>>();
    let _sub = s
        .declare_subscriber(KEY_ONE_WAY)
        .callback(move |m| {
            let _ = tx.send(m.payload().to_bytes().into_owned());
        })
        .wait()
        .map_err(zerr)?;
    say("ready")?;
    let lat = collect(|t| rx.recv_timeout(t).ok(), a.count);
    say(&serde_json::to_string(&lat)?)
}

fn zenoh_pub(a: &PeerArgs) -> anyhow::Result<()> {
    let s = node_session(a)?;
    let p = s
        .declare_publisher(KEY_ONE_WAY)
        .congestion_control(CongestionControl::Drop)
        .express(true)
        .wait()
        .map_err(zerr)?;
    // Until the router has the subscriber's route (the warm-up covers the rest).
    let deadline = Instant::now() + Duration::from_secs(10);
    while !p.matching_status().wait().map_err(zerr)?.matching() {
        anyhow::ensure!(Instant::now() < deadline, "no subscriber within 10 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    stream_1khz(a.count, |b| p.put(b.to_vec()).wait().map_err(zerr))
}

fn zenoh_echo(a: &PeerArgs) -> anyhow::Result<()> {
    let s = node_session(a)?;
    let pong = s
        .declare_publisher(KEY_PONG)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(zerr)?;
    let (tx, rx) = flume::bounded::<()>(1);
    let _sub = s
        .declare_subscriber(KEY_PING)
        .callback(move |m| {
            if m.payload().to_bytes().first() == Some(&PHASE_END) {
                let _ = tx.try_send(());
            } else {
                let _ = pong.put(m.payload().clone()).wait();
            }
        })
        .wait()
        .map_err(zerr)?;
    say("ready")?;
    let _ = rx.recv_timeout(Duration::from_secs(600));
    Ok(())
}

fn zenoh_ping(a: &PeerArgs) -> anyhow::Result<()> {
    let s = node_session(a)?;
    let (tx, rx) = flume::unbounded::<()>();
    let _back = s
        .declare_subscriber(KEY_PONG)
        .callback(move |_| {
            let _ = tx.send(());
        })
        .wait()
        .map_err(zerr)?;
    let ping = s
        .declare_publisher(KEY_PING)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .map_err(zerr)?;
    let mut buf = vec![0u8; MSG_BYTES];
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        ping.put(buf.clone()).wait().map_err(zerr)?;
        if rx.recv_timeout(Duration::from_millis(50)).is_ok() {
            break;
        }
        anyhow::ensure!(Instant::now() < deadline, "no ping-pong route within 10 s");
    }
    std::thread::sleep(Duration::from_millis(100));
    while rx.try_recv().is_ok() {}
    let hop = time_round_trips(a.count, &mut buf, |b, k| {
        ping.put(b.to_vec()).wait().map_err(zerr)?;
        rx.recv_timeout(Duration::from_secs(5))
            .map_err(|_| anyhow!("ping {k} lost"))?;
        Ok(())
    })?;
    stamp(&mut buf, PHASE_END, 0);
    ping.put(buf).wait().map_err(zerr)?;
    say(&serde_json::to_string(&hop)?)
}

/// Times `count` round trips, each `round_trip(buf, k)` sending `buf` stamped `k` and
/// waiting for its echo, as a [`HopRate`] (Zenoh's ping-pong and the plane's).
pub(super) fn time_round_trips(
    count: u64,
    buf: &mut [u8],
    mut round_trip: impl FnMut(&mut [u8], u64) -> anyhow::Result<()>,
) -> anyhow::Result<HopRate> {
    let mut rtt = Vec::with_capacity(count as usize);
    let t0 = Instant::now();
    for k in 0..count {
        let t = Instant::now();
        stamp(buf, PHASE_MEASURE, k);
        round_trip(buf, k)?;
        rtt.push(t.elapsed().as_micros().min(u32::MAX as u128) as u32);
    }
    let rate = count as f64 / t0.elapsed().as_secs_f64();
    Ok(HopRate {
        round_trips_per_s: rate,
        rtt_p50_us: percentile(&mut rtt, 50.0),
        hops_per_s: 2.0 * rate,
    })
}

/// Prints the transport section.
pub fn print(t: &TransportFigures) {
    println!(
        "  transport, two processes, 1 kHz one-way ({} router link):",
        t.link
    );
    println!(
        "    {:<28} {:>8} {:>8} {:>9} {:>9} {:>9} {:>6}",
        "path", "p50 [us]", "p99 [us]", "p99.9 [us]", "max [us]", "> 1 ms", "lost"
    );
    for (name, l) in [
        ("zenoh (nodes' session)", &t.zenoh),
        ("unix datagram socket", &t.unix_datagram),
        ("shared-memory plane", &t.plane),
        ("no message: timer wake-up", &t.timer_wakeup),
    ] {
        println!(
            "    {:<28} {:>8} {:>8} {:>9} {:>9} {:>8.2}% {:>6}",
            name, l.p50_us, l.p99_us, l.p999_us, l.max_us, l.late_1ms_pct, l.lost
        );
    }
    for (name, h) in [
        ("zenoh", &t.hop),
        ("shared-memory plane", &t.plane_hop),
        ("plane, sleeping at once", &t.plane_hop_sleeping),
    ] {
        println!(
            "    hop-bound rate, {name:<23} {:>9.0} hops/s  ({:.0} round trips/s, median RTT {} us)",
            h.hops_per_s, h.round_trips_per_s, h.rtt_p50_us
        );
    }
}
