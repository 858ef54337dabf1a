//! The shared-memory plane's own limit (`run.data_plane = "shared-memory"`): a ping-pong
//! between two processes over two rings and their doorbells (lockstep's hop-bound rate)
//! and the one-way latency of a 1 kHz stream over one ring (realtime's), used as the nodes
//! use them (`railcosim_runtime::plane`), beside Zenoh's in `transport.rs`.

use super::transport::{
    collect, say, stamp, stream_1khz, time_round_trips, HopRate, Latency, Peer, PeerArgs,
    MSG_BYTES, PHASE_END,
};
use crate::local_link;
use anyhow::{anyhow, bail, Context};
use railcosim_msgs::MsgKind;
use railcosim_runtime::plane::{NodePlane, PlaneSpec, RingSpec, LOCKSTEP_SPIN};
use railcosim_runtime::schedule::ClockMode;
use std::path::Path;
use std::time::{Duration, Instant};

/// The two rings: `ping` writes to `echo` and back.
fn spec(dir: &Path) -> PlaneSpec {
    let ring = |source: &str, kind, reader: &str| RingSpec {
        source: source.into(),
        kind,
        readers: vec![reader.into()],
    };
    PlaneSpec {
        dir: dir.to_path_buf(),
        rings: vec![
            ring("ping", MsgKind::State, "echo"),
            ring("echo", MsgKind::Force, "ping"),
        ],
    }
}

/// A fresh plane folder with the two rings, and the arguments of a peer measuring
/// `count` messages on it.
fn fresh(count: u64) -> anyhow::Result<(local_link::PlaneDir, Vec<String>)> {
    let dir = local_link::plane_folder()?;
    spec(dir.path()).create(&["ping", "echo"])?;
    let args = vec![
        "--path".to_owned(),
        dir.path().display().to_string(),
        "--count".to_owned(),
        count.to_string(),
    ];
    Ok((dir, args))
}

/// Round trips of `pings` messages between two processes over the plane, both ends
/// waiting as lockstep nodes do, or sleeping at once if `sleep_at_once`.
pub fn hop_rate(pings: u64, sleep_at_once: bool) -> anyhow::Result<HopRate> {
    let (_dir, mut args) = fresh(pings)?;
    if sleep_at_once {
        args.push("--sleep-at-once".to_owned());
    }
    let echo = Peer::spawn("plane-echo", &args, ClockMode::Lockstep)?.ready()?;
    let hop = Peer::spawn("plane-ping", &args, ClockMode::Lockstep)?.result::<HopRate>()?;
    drop(echo);
    Ok(hop)
}

/// One-way latency of `count` messages at 1 kHz from this process to another over the
/// plane; a full ring drops the message, as a realtime node's writer does.
pub fn one_way(count: u64) -> anyhow::Result<Latency> {
    let (dir, args) = fresh(count)?;
    let sub = Peer::spawn("plane-sub", &args, ClockMode::Realtime)?.ready()?;
    let mut p = spec(dir.path()).open("ping")?;
    let out = p.outputs.first_mut().context("no output ring")?;
    stream_1khz(count, |b| {
        if out.ring.try_push(b)? {
            out.ring_bells(false);
        }
        Ok(())
    })?;
    sub.result()
}

/// The receiving end of [`one_way`]: collects the stream's latencies and prints them.
pub fn sub(a: &PeerArgs) -> anyhow::Result<()> {
    let mut p = open(a, "echo")?;
    say("ready")?;
    let mut buf = vec![0u8; MSG_BYTES];
    let rx = |t: Duration| {
        // A realtime node sleeps at once on its doorbell: so does this end.
        let n = receive(&mut p, &mut buf, Duration::ZERO, t).ok()?;
        Some(buf[..n].to_vec())
    };
    let lat = collect(rx, a.count);
    say(&serde_json::to_string(&lat)?)
}

fn open(a: &PeerArgs, name: &str) -> anyhow::Result<NodePlane> {
    let dir = a.path.as_ref().context("a plane peer needs --path")?;
    Ok(spec(dir).open(name)?)
}

/// Sends `msg` on the node's one output and rings its reader.
fn send(p: &mut NodePlane, msg: &[u8]) -> anyhow::Result<()> {
    let out = p.outputs.first_mut().context("no output ring")?;
    while !out.ring.try_push(msg)? {
        out.ring.wait_space(Duration::from_millis(50));
    }
    out.ring_bells(false);
    Ok(())
}

/// Waits for the next message on the node's one input, at most `timeout`, yielding for
/// `spin` before each sleep (as a lockstep node does: [`LOCKSTEP_SPIN`]).
fn receive(
    p: &mut NodePlane,
    buf: &mut [u8],
    spin: Duration,
    timeout: Duration,
) -> anyhow::Result<usize> {
    let until = Instant::now() + timeout;
    loop {
        let seen = p.bell.seen();
        let input = p.inputs.first_mut().context("no input ring")?;
        if let Some(n) = input.ring.pop(input.reader, buf) {
            return Ok(n);
        }
        let now = Instant::now();
        if now >= until {
            bail!("nothing on the plane within {timeout:?}");
        }
        p.bell.wait_yielding(seen, 1, spin, until - now);
    }
}

/// How long a ping-pong end yields before it sleeps: as a lockstep node, unless told
/// to sleep at once.
fn spin(a: &PeerArgs) -> Duration {
    if a.sleep_at_once {
        Duration::ZERO
    } else {
        LOCKSTEP_SPIN
    }
}

/// The echo end: sends every message back until the end marker.
pub fn echo(a: &PeerArgs) -> anyhow::Result<()> {
    let mut p = open(a, "echo")?;
    say("ready")?;
    let mut buf = vec![0u8; MSG_BYTES];
    loop {
        let n = receive(&mut p, &mut buf, spin(a), Duration::from_secs(600))?;
        if buf.first() == Some(&PHASE_END) {
            return Ok(());
        }
        send(&mut p, &buf[..n])?;
    }
}

/// The ping end: `--count` round trips, then the end marker; prints the [`HopRate`].
pub fn ping(a: &PeerArgs) -> anyhow::Result<()> {
    let mut p = open(a, "ping")?;
    let mut buf = vec![0u8; MSG_BYTES];
    let hop = time_round_trips(a.count, &mut buf, |b, k| {
        send(&mut p, b)?;
        receive(&mut p, b, spin(a), Duration::from_secs(5))
            .map_err(|e| anyhow!("ping {k}: {e}"))?;
        Ok(())
    })?;
    stamp(&mut buf, PHASE_END, 0);
    send(&mut p, &buf)?;
    say(&serde_json::to_string(&hop)?)
}
