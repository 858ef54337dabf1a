//! `--in-process`: every node of a plan in this process, through the in-memory bus.

use crate::progress::Progress;
use crate::run_dir;
use anyhow::Context;
use railcosim_launch::{build_node, BuildContext, LaunchPlan};
use railcosim_msgs::MsgKind;
use railcosim_runtime::inproc::{self, InprocNode, ScheduledAdmin};
use std::path::Path;

/// Parses a `--swap K:node/what=JSON` option into a scheduled admin request.
pub fn parse_swap(plan: &LaunchPlan, text: &str) -> anyhow::Result<ScheduledAdmin> {
    let bad = |why: &str| anyhow::anyhow!("--swap {text:?}: {why} (expected K:node/what=JSON)");
    let (tick, rest) = text
        .split_once(':')
        .ok_or_else(|| bad("no ':' after the tick"))?;
    let tick: u64 = tick
        .trim()
        .parse()
        .map_err(|_| bad("the tick is not a whole number"))?;
    let (target, json) = rest
        .split_once('=')
        .ok_or_else(|| bad("no '=' before the JSON request"))?;
    let (node, what) = target
        .trim()
        .split_once('/')
        .ok_or_else(|| bad("the target is not node/what"))?;
    let index = plan
        .index_of(node)
        .ok_or_else(|| bad(&format!("there is no node '{node}' in {}", plan.file)))?;
    let request: serde_json::Value =
        serde_json::from_str(json).map_err(|e| bad(&format!("the request is not JSON: {e}")))?;
    if tick == 0 || tick > plan.clock().end_tick {
        return Err(bad(&format!(
            "tick {tick} is outside the run (1..={})",
            plan.clock().end_tick
        )));
    }
    Ok(ScheduledAdmin {
        tick,
        node: index,
        what: what.to_owned(),
        request,
    })
}

/// Each node's summary, by name.
pub type Summaries = Vec<(String, serde_json::Value)>;

/// Runs `plan` in-process, writing the run's files into `out_dir`.
pub fn run(
    plan: &LaunchPlan,
    out_dir: &Path,
    admin: &[ScheduledAdmin],
    show_progress: bool,
) -> anyhow::Result<Summaries> {
    let ctx = BuildContext {
        out_dir: out_dir.to_path_buf(),
        meta: run_dir::meta(plan, "in-process"),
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
        let model = build_node(plan, n, &ctx)?;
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
            node: model,
            sources,
        });
    }
    let clock = plan.clock();
    let bar = Progress::new("in-process", clock.end_tick, "ticks", show_progress);
    let mut progress = |k: u64| bar.set(k);
    let result = inproc::run(&mut nodes, clock, admin, &mut |_| {}, &mut progress);
    bar.finish();
    Ok(result?)
}
