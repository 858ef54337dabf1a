//! `railcosim describe`: the graph of a launch file, or the registered node kinds, as text.

use crate::kinds::NodeKind;
use crate::plan::LaunchPlan;
use railcosim_msgs::MsgKind;
use std::fmt::Write as _;

/// Every registered node kind: what it is, its ports (required inputs marked `*`) and its
/// capabilities, as the kind's crate defines them (`railcosim describe --kinds`).
pub fn describe_kinds() -> String {
    let ports = |ks: &[MsgKind], required: &[MsgKind]| {
        let names: Vec<String> = ks
            .iter()
            .map(|k| {
                let star = if required.contains(k) { "*" } else { "" };
                format!("{}{star} ({})", k.port(), k.name())
            })
            .collect();
        if names.is_empty() {
            "none".to_owned()
        } else {
            names.join(", ")
        }
    };
    let mut s = String::new();
    for &kind in NodeKind::ALL {
        let spec = kind.spec();
        let c = spec.caps;
        let caps: Vec<&str> = [
            (c.summary, "summary"),
            (c.events, "events"),
            (c.joinable, "joinable"),
        ]
        .into_iter()
        .filter_map(|(has, name)| has.then_some(name))
        .collect();
        let _ = writeln!(s, "{}: {}", spec.name, spec.about);
        let _ = writeln!(
            s,
            "    inputs:  {}",
            ports(spec.inputs, spec.required_inputs)
        );
        let _ = writeln!(s, "    outputs: {}", ports(spec.outputs, &[]));
        if !caps.is_empty() {
            let _ = writeln!(s, "    can:     {}", caps.join(", "));
        }
    }
    s
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_are_listed_with_ports_and_capabilities() {
        let s = describe_kinds();
        assert_eq!(
            s.lines().filter(|l| !l.starts_with(' ')).count(),
            NodeKind::ALL.len()
        );
        assert!(s.contains("damper: "), "{s}");
        assert!(
            s.contains("    inputs:  state* (plant state), command (damper command)"),
            "{s}"
        );
        assert!(s.contains("    can:     joinable"), "{s}");
        assert!(s.contains("    can:     summary, events"), "{s}");
    }
}
