//! Node figures of a realtime run, for every node: stale ticks per input port, deadline
//! misses (of which ticks caught up after a stall), ticks shed, p99 release jitter,
//! outputs dropped for a full shared-memory ring, and from the recorder's summary the
//! fail-safe ticks and the recorder's gap ticks (ticks without fresh input, summed over its
//! inputs). Printed by a realtime `launch` and by `bench`, which both run the nodes through
//! the launcher.

use crate::launcher::Outcome;
use serde_json::{json, Value};

/// One JSON object per node, keyed by node name.
pub fn figures(o: &Outcome) -> Value {
    let mut m = serde_json::Map::new();
    for (n, r) in &o.reports {
        let mut v = json!({
            "ticks": r.ticks,
            "stale": r.stale,
            "stale_max_pct": stale_max_pct(&r.stale, r.ticks),
            "deadline_misses": r.deadline_misses,
            "ticks_caught_up": r.ticks_caught_up,
            "ticks_shed": r.ticks_shed,
            "jitter_p50_us": r.jitter_p50_us,
            "jitter_p99_us": r.jitter_p99_us,
            "jitter_max_us": r.jitter_max_us,
            "ring_drops": r.ring_drops.values().sum::<u64>(),
        });
        if let Some(s) = r.summary.as_object().filter(|s| !s.is_empty()) {
            v["failsafe_ticks"] = s.get("failsafe_ticks").cloned().unwrap_or(Value::Null);
            v["gap_ticks"] = json!(gap_ticks(&r.summary["gaps"]));
        }
        m.insert(n.clone(), v);
    }
    Value::Object(m)
}

/// Largest share of stale ticks over the node's ports [%].
fn stale_max_pct(stale: &std::collections::BTreeMap<String, u64>, ticks: u64) -> f64 {
    let worst = stale.values().copied().max().unwrap_or(0);
    100.0 * worst as f64 / ticks.max(1) as f64
}

/// Total ticks of all gaps (`{"port": [{"from_tick", "ticks"}, ...]}`).
fn gap_ticks(gaps: &Value) -> u64 {
    gaps.as_object()
        .map(|m| {
            m.values()
                .filter_map(Value::as_array)
                .flatten()
                .filter_map(|g| g["ticks"].as_u64())
                .sum()
        })
        .unwrap_or(0)
}

/// `"; the hypervisor took N ms of CPU time (steal)"` for a run's host steal time [ms]
/// ([`railcosim_runtime::host_steal`]), nothing where the kernel does not say.
pub fn steal_note(ms: &Value) -> String {
    ms.as_f64().map_or(String::new(), |ms| {
        format!("; the hypervisor took {ms:.0} ms of CPU time (steal)")
    })
}

/// Prints the table of [`figures`].
pub fn print(title: &str, figs: &Value) {
    println!("  {title}:");
    println!(
        "    {:<12} {:>8} {:>9} {:>6} {:>6} {:>9} {:>8} {:>9} {:>9} {:>9}  stale per port",
        "node",
        "misses",
        "caught up",
        "shed",
        "drops",
        "p50 [us]",
        "p99 [us]",
        "max [us]",
        "failsafe",
        "gap ticks"
    );
    let Some(m) = figs.as_object() else { return };
    for (n, r) in m {
        let u = |k: &str| r[k].as_u64().map_or("-".to_owned(), |x| x.to_string());
        let stale: Vec<String> = r["stale"]
            .as_object()
            .map(|s| s.iter().map(|(p, c)| format!("{p} {c}")).collect())
            .unwrap_or_default();
        println!(
            "    {:<12} {:>8} {:>9} {:>6} {:>6} {:>9} {:>8} {:>9} {:>9} {:>9}  {}",
            n,
            u("deadline_misses"),
            u("ticks_caught_up"),
            u("ticks_shed"),
            u("ring_drops"),
            u("jitter_p50_us"),
            u("jitter_p99_us"),
            u("jitter_max_us"),
            u("failsafe_ticks"),
            u("gap_ticks"),
            stale.join(", ")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_ticks_are_summed_over_ports() {
        let g = json!({"state": [{"from_tick": 3, "ticks": 2}], "force": [{"from_tick": 9, "ticks": 5}, {"from_tick": 20, "ticks": 1}]});
        assert_eq!(gap_ticks(&g), 8);
        assert_eq!(gap_ticks(&Value::Null), 0);
        let s = [("a".to_owned(), 5u64), ("b".to_owned(), 20)].into();
        assert!((stale_max_pct(&s, 1000) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_steal_note_is_said_only_when_known() {
        assert_eq!(
            steal_note(&json!(30.0)),
            "; the hypervisor took 30 ms of CPU time (steal)"
        );
        assert_eq!(steal_note(&Value::Null), "");
    }
}
