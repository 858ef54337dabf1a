//! Rate limits the embedded router puts on what each session publishes on the run's
//! hot-path keys when it has no access control (`--insecure`; docs/cosim-protocol.md §10).
//!
//! **Why.** A put on a key a node's session has not declared itself (a made-up
//! controller's `<run>/flood7/command`) costs that session's Zenoh receive thread a full
//! route computation, about 7.5 us on the 2-core development host, before the admission gate
//! can refuse it. Without access control, a session publishing 100 such commands per tick
//! fills both cores with the receive threads of every subscriber of `<run>/*/command` (the
//! damper and the recorder), and the tick threads miss their deadlines (README, Security:
//! floods). With the run's access control the router drops such puts itself.
//!
//! **What.** In a realtime run the embedded router drops, on ingress from each session (each
//! Zenoh transport has its own state), a put on `<run>/*/<port>` of a hot-path port that
//! comes less than `1 / (PUTS_PER_TICK * tick rate)` after the last one it let through on
//! that port: Zenoh 1.10.2's downsampling interceptor (config key `downsampling`), which
//! keeps one timestamp per rule and transport. A node, a foreign controller or a monitor
//! publishes one message per tick on a port, so what the router thins out are bursts: a
//! flood, or a session catching up several ticks back to back (a foreign controller after a
//! stall then gets the first command of its burst through, not the newest). The run's own
//! nodes link to each other directly, not through the router, so their inputs are never
//! thinned; a monitor may miss messages of a node's catch-up burst.
//!
//! A lockstep run has no deadline a flood could make it miss and runs faster than any rate
//! fixed in advance, so it has no such limit (a flood can only slow it).

use crate::LaunchPlan;
use railcosim_msgs::{keys, MsgKind};
use railcosim_runtime::ClockMode;
use serde_json::{json, Value};

/// Puts per tick a session may make on one hot-path port key of the run, at the router:
/// one per tick is what any publisher sends, the rest leaves room for jitter.
pub const PUTS_PER_TICK: f64 = 4.0;

/// The `downsampling` section of the embedded router without access control of `plan`'s
/// run `run`, or `None` when the run has no deadline (lockstep).
pub fn downsampling(plan: &LaunchPlan, run: &str) -> Option<Value> {
    let r = &plan.launch.run;
    if r.mode != ClockMode::Realtime {
        return None;
    }
    let freq = PUTS_PER_TICK / r.dt;
    let rules: Vec<Value> = MsgKind::ALL
        .iter()
        .map(|k| json!({ "key_expr": keys::any_node_port(run, k.port()), "freq": freq }))
        .collect();
    Some(json!([{
        "id": "hot-path-puts",
        "flows": ["ingress"],
        "messages": ["put"],
        "rules": rules,
    }]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(mode: &str) -> LaunchPlan {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../launch/quarter-bump.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let set = [format!("run.mode={mode}")];
        LaunchPlan::from_text("quarter-bump.toml", &text, &set).unwrap()
    }

    #[test]
    fn a_realtime_run_limits_each_hot_path_port_to_four_puts_per_tick() {
        let d = downsampling(&plan("realtime"), "r1").unwrap();
        let item = &d[0];
        assert_eq!(item["flows"], json!(["ingress"]));
        assert_eq!(item["messages"], json!(["put"]));
        let rules = item["rules"].as_array().unwrap();
        assert_eq!(rules.len(), MsgKind::ALL.len());
        assert!(rules
            .iter()
            .any(|r| r["key_expr"] == "railcosim/r1/*/command" && r["freq"] == 4000.0));
        // Zenoh reads the section as its own config.
        let mut c = zenoh::Config::default();
        c.insert_json5("downsampling", &d.to_string()).unwrap();
    }

    #[test]
    fn a_lockstep_run_has_no_limit() {
        assert!(downsampling(&plan("lockstep"), "r1").is_none());
    }
}
