//! `railcosim describe`: the graph of a launch file as text.

use crate::plan::LaunchPlan;
use std::fmt::Write as _;

/// Human-readable description of the run and its wiring.
pub fn describe(plan: &LaunchPlan) -> String {
    let r = &plan.launch.run;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: run '{}', {} mode, dt = {} s, duration = {} s ({} ticks), speed = {} km/h, seed = {}, settle = {:.3} s",
        plan.file,
        r.name,
        r.mode.name(),
        r.dt,
        r.duration,
        plan.clock().end_tick,
        r.speed_kmh,
        r.seed,
        plan.settle_s()
    );
    for n in &plan.nodes {
        let outs: Vec<String> = n
            .kind
            .outputs()
            .iter()
            .map(|k| format!("{}/{}", n.name, k.port()))
            .collect();
        let _ = writeln!(
            s,
            "  {} [{}] -> {}",
            n.name,
            n.kind.name(),
            if outs.is_empty() {
                "(sink)".into()
            } else {
                outs.join(", ")
            }
        );
        for (k, src) in &n.inputs {
            let _ = writeln!(
                s,
                "      {:<13} <- {}/{}  ({})",
                k.port(),
                src,
                k.port(),
                k.name()
            );
        }
        let _ = writeln!(s, "      config: {:?}", n.config);
    }
    s
}
