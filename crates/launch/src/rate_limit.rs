//! Rate limits the embedded router puts on what each session sends the run's nodes
//! (docs/cosim-protocol.md §10): queries to every node, and, without access control
//! (`--insecure`), puts on the hot-path keys.
//!
//! **Why.** Zenoh's receive thread does its own work for each sample or query before the
//! node's admission gate can refuse it: a put on a key the node's session has not declared
//! (a made-up controller's `<run>/flood7/command`) costs a route computation, about 7.5 us
//! on the 2-core development host, and a query beyond the 64 waiting costs an error reply.
//! A session sending 100 such messages per tick to the subscribers of `<run>/*/command` (the
//! damper and the recorder), or 100 summary queries per tick to the recorder, fills the two
//! cores, and the tick threads miss their deadlines (README, Security: floods). With the
//! run's access control the router drops puts a session may not make; queries a monitor
//! may send it forwards.
//!
//! **What.** Zenoh 1.10.2's downsampling interceptor (config key `downsampling`) on the
//! router's ingress keeps one timestamp per rule and session (transport), and drops a
//! message that comes less than `1 / freq` after the last one it let through by that rule:
//! - summary and admin queries: one rule per node and kind (`<run>/<node>/summary`,
//!   `<run>/<node>/admin/**`) at [`QUERIES_PER_S`], in every run: a monitor asks a node
//!   for its summary now and then, an operator makes one request at a time of a node;
//! - without access control, in a realtime run, puts on `<run>/*/<port>` of each hot-path
//!   port at [`PUTS_PER_TICK`] times the tick rate. A publisher sends one message a tick on
//!   a port, so what is thinned is a flood, or a session catching up several ticks back to
//!   back (a foreign controller after a stall gets the first command of its burst through,
//!   not the newest). The run's own nodes link to each other directly, not through the
//!   router, so their inputs are never thinned; a monitor may miss messages of a node's
//!   catch-up burst. A lockstep run runs faster than any rate fixed in advance, and has no
//!   deadline a flood could make it miss (a flood can only slow it), so it has no such limit.
//!
//! A dropped query gets no reply: its client sees its own timeout.

use crate::LaunchPlan;
use railcosim_msgs::{keys, MsgKind};
use railcosim_runtime::ClockMode;
use serde_json::{json, Value};

/// Puts per tick a session may make on one hot-path port key of the run, at the router:
/// one per tick is what any publisher sends, the rest leaves room for jitter.
pub const PUTS_PER_TICK: f64 = 4.0;

/// Queries a second a session may send one node of one kind (summary, admin) [1/s]: half
/// the 2 000 a second a node answers of each kind (`railcosim_runtime::shell::replies`).
pub const QUERIES_PER_S: f64 = 1000.0;

/// The `downsampling` section of the embedded router of `plan`'s run `run`, with or
/// without the run's access control.
pub fn downsampling(plan: &LaunchPlan, run: &str, access_control: bool) -> Value {
    let mut items = vec![queries(plan, run)];
    let r = &plan.launch.run;
    if !access_control && r.mode == ClockMode::Realtime {
        items.push(hot_path_puts(run, PUTS_PER_TICK / r.dt));
    }
    Value::Array(items)
}

fn queries(plan: &LaunchPlan, run: &str) -> Value {
    let rules: Vec<Value> = plan
        .nodes
        .iter()
        .flat_map(|n| {
            [
                keys::port(run, &n.name, "summary"),
                keys::admin(run, &n.name, "**"),
            ]
        })
        .map(|k| json!({ "key_expr": k, "freq": QUERIES_PER_S }))
        .collect();
    json!({ "id": "queries", "flows": ["ingress"], "messages": ["query"], "rules": rules })
}

fn hot_path_puts(run: &str, freq: f64) -> Value {
    let rules: Vec<Value> = MsgKind::ALL
        .iter()
        .map(|k| json!({ "key_expr": keys::any_node_port(run, k.port()), "freq": freq }))
        .collect();
    json!({ "id": "hot-path-puts", "flows": ["ingress"], "messages": ["put"], "rules": rules })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(mode: &str) -> LaunchPlan {
        crate::quarter_bump_plan("", &[format!("run.mode={mode}")])
    }

    fn item<'a>(d: &'a Value, id: &str) -> Option<&'a Value> {
        d.as_array().unwrap().iter().find(|i| i["id"] == id)
    }

    #[test]
    fn without_access_control_a_realtime_run_limits_each_hot_path_port_to_four_puts_per_tick() {
        let d = downsampling(&plan("realtime"), "r1", false);
        let puts = item(&d, "hot-path-puts").unwrap();
        assert_eq!(puts["flows"], json!(["ingress"]));
        assert_eq!(puts["messages"], json!(["put"]));
        let rules = puts["rules"].as_array().unwrap();
        assert_eq!(rules.len(), MsgKind::ALL.len());
        assert!(rules
            .iter()
            .any(|r| r["key_expr"] == "railcosim/r1/*/command" && r["freq"] == 4000.0));
        // Zenoh reads the section as its own config.
        let mut c = zenoh::Config::default();
        c.insert_json5("downsampling", &d.to_string()).unwrap();
    }

    #[test]
    fn queries_are_limited_per_node_in_every_run_and_puts_only_without_access_control() {
        for (mode, acl) in [("lockstep", false), ("lockstep", true), ("realtime", true)] {
            let d = downsampling(&plan(mode), "r1", acl);
            assert!(item(&d, "hot-path-puts").is_none(), "{mode} {acl}");
            let q = item(&d, "queries").unwrap();
            assert_eq!(q["messages"], json!(["query"]));
            let keys: Vec<&str> = q["rules"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["key_expr"].as_str().unwrap())
                .collect();
            assert!(keys.contains(&"railcosim/r1/recorder/summary"), "{keys:?}");
            assert!(keys.contains(&"railcosim/r1/damper/admin/**"), "{keys:?}");
            let mut c = zenoh::Config::default();
            c.insert_json5("downsampling", &d.to_string()).unwrap();
        }
    }
}
