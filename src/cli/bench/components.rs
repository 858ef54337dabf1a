//! Where a tick of the in-process pipeline goes: each node's `step` and `flush` timed
//! inside one in-process run, side by side with the same plan run untimed.
//!
//! Each node is wrapped in [`Timed`], which reads the clock around `step` and `flush` and
//! forwards everything else; the wrapper's own cost (two clock reads per call, about
//! 40 ns per node and tick) is in the timed run only, not in the untimed pipeline figure.
//! The graph is assembled as in `crate::inprocess::run` (same sources, same schedule).
//! Work a node hands to threads of its own (the recorder's file writer) is the process's
//! CPU time minus the tick thread's over the timed run, reported as "other threads" and
//! counted in the sum.

use anyhow::Context;
use railcosim_launch::{build_node, BuildContext, LaunchPlan};
use railcosim_msgs::events::Event;
use railcosim_msgs::MsgKind;
use railcosim_runtime::cpu;
use railcosim_runtime::inproc::{self, InprocNode};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use serde::Serialize;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Accumulated wall time of one node [ns].
#[derive(Debug, Default)]
struct Clocks {
    step_ns: AtomicU64,
    flush_ns: AtomicU64,
}

/// A node whose `step` and `flush` are timed.
struct Timed {
    inner: Box<dyn Node>,
    clocks: Arc<Clocks>,
}

fn elapsed_ns(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

impl Node for Timed {
    railcosim_runtime::forward_node_identity!(inner);
    fn on_event(&mut self, event: &Event) {
        self.inner.on_event(event)
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        let t = Instant::now();
        let r = self.inner.step(ctx, inbox, out);
        self.clocks
            .step_ns
            .fetch_add(elapsed_ns(t), Ordering::Relaxed);
        r
    }
    fn flush(&mut self) -> Result<(), NodeError> {
        let t = Instant::now();
        let r = self.inner.flush();
        self.clocks
            .flush_ns
            .fetch_add(elapsed_ns(t), Ordering::Relaxed);
        r
    }
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        self.inner.finish()
    }
}

/// One node's cost per tick.
#[derive(Debug, Clone, Serialize)]
pub struct NodeCost {
    /// Node name.
    pub node: String,
    /// Node kind.
    pub kind: String,
    /// `step` [ns/tick].
    pub step_ns: f64,
    /// `flush` (the recorder's file writes) spread over the ticks [ns/tick].
    pub flush_ns: f64,
}

/// The breakdown of one plan's tick.
#[derive(Debug, Clone, Serialize)]
pub struct Components {
    /// Ticks per run.
    pub ticks: u64,
    /// Per node, in plan order.
    pub nodes: Vec<NodeCost>,
    /// CPU time of the run's other threads (the recorder's file writer) [ns/tick].
    pub off_thread_ns: f64,
    /// Sum of every node's step and flush and the other threads' CPU time [ns/tick].
    pub sum_ns: f64,
    /// Untimed in-process run, everything included (bus, scheduler, finish) [ns/tick].
    pub pipeline_ns: f64,
    /// Untimed in-process rate [ticks/s].
    pub pipeline_ticks_per_s: f64,
}

fn graph(
    plan: &LaunchPlan,
    out_dir: &Path,
    wrap: &mut dyn FnMut(Box<dyn Node>) -> Box<dyn Node>,
) -> anyhow::Result<Vec<InprocNode>> {
    let ctx = BuildContext {
        out_dir: out_dir.to_path_buf(),
        meta: crate::run_dir::meta(plan, "in-process"),
    };
    let controllers: Vec<usize> = plan
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.kind.outputs().contains(&MsgKind::Command))
        .map(|(i, _)| i)
        .collect();
    let mut nodes = Vec::with_capacity(plan.nodes.len());
    for n in &plan.nodes {
        let mut sources = Vec::new();
        for (kind, src) in &n.inputs {
            let first = plan.index_of(src).context("wired source vanished")?;
            let mut list = vec![first];
            if *kind == MsgKind::Command {
                list.extend(controllers.iter().copied().filter(|&c| c != first));
            }
            sources.push((*kind, list));
        }
        nodes.push(InprocNode {
            name: n.name.clone(),
            sender: n.sender(),
            node: wrap(build_node(plan, n, &ctx)?),
            sources,
        });
    }
    Ok(nodes)
}

/// Runs `plan` in-process twice, in `dir`: untimed (the pipeline figure), then with every
/// node timed.
pub fn measure(plan: &LaunchPlan, dir: &Path) -> anyhow::Result<Components> {
    let clock = plan.clock();
    let ticks = clock.end_tick.max(1);
    let mut plain = graph(plan, &dir.join("plain"), &mut |n| n)?;
    let t = Instant::now();
    inproc::run(&mut plain, clock, &[], &mut |_| {}, &mut |_| {})?;
    let pipeline_s = t.elapsed().as_secs_f64();
    drop(plain);

    let mut clocks: Vec<Arc<Clocks>> = Vec::new();
    let mut timed = graph(plan, &dir.join("timed"), &mut |inner| {
        let c = Arc::new(Clocks::default());
        clocks.push(c.clone());
        Box::new(Timed { inner, clocks: c })
    })?;
    let (process0, thread0) = (cpu::process_cpu_ns(), cpu::thread_cpu_ns());
    inproc::run(&mut timed, clock, &[], &mut |_| {}, &mut |_| {})?;
    let off_thread =
        (cpu::process_cpu_ns() - process0).saturating_sub(cpu::thread_cpu_ns() - thread0);
    let per_tick = |ns: &AtomicU64| ns.load(Ordering::Relaxed) as f64 / ticks as f64;
    let nodes: Vec<NodeCost> = timed
        .iter()
        .zip(&clocks)
        .map(|(n, c)| NodeCost {
            node: n.name.clone(),
            kind: n.node.kind().to_owned(),
            step_ns: per_tick(&c.step_ns),
            flush_ns: per_tick(&c.flush_ns),
        })
        .collect();
    let off_thread_ns = off_thread as f64 / ticks as f64;
    let sum_ns = nodes.iter().map(|n| n.step_ns + n.flush_ns).sum::<f64>() + off_thread_ns;
    Ok(Components {
        ticks,
        nodes,
        off_thread_ns,
        sum_ns,
        pipeline_ns: pipeline_s * 1e9 / ticks as f64,
        pipeline_ticks_per_s: ticks as f64 / pipeline_s,
    })
}

/// Prints the breakdown as a table.
pub fn print(c: &Components) {
    println!("  in-process tick, per node ({} ticks):", c.ticks);
    println!(
        "    {:<12} {:<11} {:>12} {:>12}",
        "node", "kind", "step [ns]", "flush [ns]"
    );
    for n in &c.nodes {
        println!(
            "    {:<12} {:<11} {:>12.0} {:>12.0}",
            n.node, n.kind, n.step_ns, n.flush_ns
        );
    }
    println!(
        "    {:<24} {:>25.0}",
        "other threads (writer)", c.off_thread_ns
    );
    println!(
        "    sum of the nodes {:>10.0} ns/tick; whole pipeline {:.0} ns/tick ({:.0} ticks/s, {:.2}x the sum)",
        c.sum_ns,
        c.pipeline_ns,
        c.pipeline_ticks_per_s,
        c.pipeline_ns / c.sum_ns.max(1.0)
    );
}
