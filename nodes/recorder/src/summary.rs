//! The run summary (`summary.json`): rms values and ride indices after the settling time,
//! gaps, fail-safe intervals, events and their counts, the launch file and the software
//! version.

use crate::ride::PointRide;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// rms values at one carbody point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStats {
    /// rms vertical acceleration [m/s^2].
    pub rms_acc_vertical: f64,
    /// rms lateral acceleration [m/s^2].
    pub rms_acc_lateral: f64,
    /// rms vertical displacement [m].
    pub rms_disp_vertical: f64,
    /// rms lateral displacement [m].
    pub rms_disp_lateral: f64,
    /// Peak |vertical acceleration| [m/s^2].
    pub peak_acc_vertical: f64,
}

/// A detected gap in one input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// First tick without (fresh) input.
    pub from_tick: u64,
    /// Ticks without it.
    pub ticks: u64,
}

/// One contiguous interval in which the damper node applied its fail-safe command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// First tick [-].
    pub from_tick: u64,
    /// Last tick [-].
    pub to_tick: u64,
    /// Start [s].
    pub from_s: f64,
    /// End [s].
    pub to_s: f64,
}

/// Counts of rejected messages, stale inputs and deadline misses.
///
/// The recorder fills them from the events it receives (which report running totals at
/// powers of two, so these are lower bounds: `source = "events"`); after a process run the
/// launcher replaces them with the exact totals of every node's report
/// (`source = "node reports"`, see [`merge_node_reports`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Where the numbers come from: `events` or `node reports`.
    pub source: String,
    /// Rejected payloads per `node/port:reason`.
    pub rejected: BTreeMap<String, u64>,
    /// Stale (held) inputs per `node/port`.
    pub stale_inputs: BTreeMap<String, u64>,
    /// Deadline misses per node.
    pub deadline_misses: BTreeMap<String, u64>,
    /// Events received, per kind.
    pub events: BTreeMap<String, u64>,
}

impl Counts {
    /// Total rejected payloads.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.values().sum()
    }
    /// Total stale inputs.
    pub fn stale_total(&self) -> u64 {
        self.stale_inputs.values().sum()
    }

    /// Accounts for one event (JSON of [`railcosim_msgs::events::Event`]).
    pub fn count_event(&mut self, e: &serde_json::Value) {
        let kind = e["kind"].as_str().unwrap_or("unknown").to_owned();
        let node = e["node"].as_str().unwrap_or("?");
        let total = e["count"].as_u64();
        let keep_max = |m: &mut BTreeMap<String, u64>, key: String| {
            if let Some(c) = total {
                let v = m.entry(key).or_insert(0);
                *v = (*v).max(c);
            }
        };
        match kind.as_str() {
            "rejected" => {
                let key = format!(
                    "{node}/{}:{}",
                    e["port"].as_str().unwrap_or("?"),
                    e["reason"].as_str().unwrap_or("?")
                );
                keep_max(&mut self.rejected, key);
            }
            "stale-input" => keep_max(
                &mut self.stale_inputs,
                format!("{node}/{}", e["port"].as_str().unwrap_or("?")),
            ),
            "deadline-miss" => keep_max(&mut self.deadline_misses, node.to_owned()),
            _ => {}
        }
        *self.events.entry(kind).or_insert(0) += 1;
    }
}

/// Gaps listed per input port in `summary.json`. A run with more is badly broken (its first
/// gaps say where it started to fail); the list is capped, like the events, so that the
/// summary and the recorder's memory stay bounded over hours.
pub const SUMMARY_GAPS_MAX: usize = 1000;

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Summary of one run (`summary.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Software version that wrote it.
    pub version: String,
    /// Whether every tick of the run was recorded (false after a failed or stopped run).
    pub complete: bool,
    /// Ticks recorded.
    pub ticks_recorded: u64,
    /// Ticks the run was to last.
    pub end_tick: u64,
    /// Tick length [s].
    pub dt: f64,
    /// Settling time discarded before the statistics [s].
    pub settle_s: f64,
    /// Record length after settling [s].
    pub record_s: f64,
    /// Statistics at the CG, above the front bogie and above the rear bogie.
    pub points: [PointStats; 3],
    /// Ride indices at the CG, above the front bogie and above the rear bogie.
    pub ride: Vec<PointRide>,
    /// Ride-index settings used.
    pub ride_config: serde_json::Value,
    /// Gaps per input port: the first [`SUMMARY_GAPS_MAX`] of each port, in tick order
    /// (every gap is also a `gap` event in `run.mcap` while the events are listed; the
    /// totals below are exact). Add them with [`RunSummary::add_gap`].
    pub gaps: std::collections::BTreeMap<String, Vec<Gap>>,
    /// Gaps per port past [`SUMMARY_GAPS_MAX`], counted but not listed (absent when none).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub gaps_dropped: BTreeMap<String, u64>,
    /// Ticks without (fresh) input per port, over every gap, listed or dropped: exact.
    #[serde(default)]
    pub gap_ticks: BTreeMap<String, u64>,
    /// Ticks with a stale (held) input.
    pub stale_ticks: u64,
    /// Fail-safe intervals reported by the damper node's status bits.
    pub failsafe: Vec<Interval>,
    /// Ticks in fail-safe.
    pub failsafe_ticks: u64,
    /// Controllers that were active, with the first tick of each.
    pub active_controllers: Vec<(String, u64)>,
    /// Events received from every node: the first
    /// [`SUMMARY_EVENTS_MAX`](crate::node::SUMMARY_EVENTS_MAX) (all are in `run.mcap`).
    pub events: Vec<serde_json::Value>,
    /// Events past that number, counted but not listed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub events_dropped: u64,
    /// Counts of rejected messages, stale inputs, deadline misses and events.
    pub counts: Counts,
    /// Live windows computed (published on `recorder/indices` in process runs).
    pub windows: u64,
    /// Files written into the run folder.
    pub files: Vec<String>,
    /// With `rotate_s`: the parts of the per-tick files, in time order, each with the ticks
    /// it holds (absent without rotation).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<FilePart>,
    /// Run metadata from the launcher (launch file, seed, speed, ...).
    pub meta: serde_json::Value,
    /// The run against its baseline (`[run] baseline`): added by the launcher after the
    /// recorder wrote the summary; absent without a baseline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<BaselineComparison>,
    /// Keys other writers add to `summary.json` (the launcher's `nodes`, `mcap_error`),
    /// kept as they are when the summary is read and written back.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

impl RunSummary {
    /// Accounts for a gap of `ticks` ticks from `from_tick` on `port`: listed while the port
    /// has fewer than [`SUMMARY_GAPS_MAX`], else counted in `gaps_dropped`; always added to
    /// `gap_ticks`. Returns whether it was listed.
    pub fn add_gap(&mut self, port: &str, from_tick: u64, ticks: u64) -> bool {
        *self.gap_ticks.entry(port.to_owned()).or_insert(0) += ticks;
        let list = self.gaps.entry(port.to_owned()).or_default();
        if list.len() < SUMMARY_GAPS_MAX {
            list.push(Gap { from_tick, ticks });
            return true;
        }
        *self.gaps_dropped.entry(port.to_owned()).or_insert(0) += 1;
        false
    }
}

/// One part of the rotated per-tick files (`recorder.rotate_s`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FilePart {
    /// Its CSV file (absent with `csv = "off"`).
    pub csv: Option<String>,
    /// Its MCAP file (absent with `mcap = false`, or when writing it failed).
    pub mcap: Option<String>,
    /// First tick it holds.
    pub from_tick: u64,
    /// One past the last tick it holds.
    pub to_tick: u64,
}

/// The ride of a run against its baseline suspension on the same track and seed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BaselineComparison {
    /// Baseline name (`passive`).
    pub baseline: String,
    /// What the run itself is (`mr/sa-c`: damper model / controller strategy).
    pub run: String,
    /// Folder of the baseline run, relative to the run folder.
    pub folder: String,
    /// One row per point and index.
    pub rows: Vec<ComparedValue>,
}

/// One index at one point, in the run and in the baseline, with its PRI.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ComparedValue {
    /// Point (`cg`, `front`, `rear`).
    pub point: String,
    /// Index key, as in the ride headline (`rms_acc_vertical`, `n_mv`, ...).
    pub index: String,
    /// Unit of the values.
    pub unit: String,
    /// Value in the run (absent when it could not be computed).
    pub run: Option<f64>,
    /// Value in the baseline.
    pub baseline: Option<f64>,
    /// PRI = (baseline - run) / baseline x 100 [%], positive when the run is better
    /// (docs/ride-indices.md §4).
    pub pri: Option<f64>,
}

/// Reads `<out_dir>/summary.json`.
pub fn read_summary(out_dir: &Path) -> std::io::Result<RunSummary> {
    let text = std::fs::read_to_string(out_dir.join("summary.json"))?;
    serde_json::from_str(&text).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Writes `summary` to `<out_dir>/summary.json`.
pub fn write_summary(out_dir: &Path, summary: &RunSummary) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(summary)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    std::fs::write(out_dir.join("summary.json"), text)
}

/// Replaces the counts in `<out_dir>/summary.json` by the exact totals of the nodes'
/// done reports (`reports`: node name -> report JSON with `rejected`, `stale` and
/// `deadline_misses`, as the launcher collects them) and adds a `nodes` section with each
/// report's counters and timing. Returns the merged counts.
pub fn merge_node_reports(out_dir: &Path, reports: &serde_json::Value) -> std::io::Result<Counts> {
    let path = out_dir.join("summary.json");
    let text = std::fs::read_to_string(&path)?;
    let mut doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    let mut counts: Counts = serde_json::from_value(doc["counts"].clone()).unwrap_or_default();
    counts.source = "node reports".into();
    counts.rejected.clear();
    counts.stale_inputs.clear();
    counts.deadline_misses.clear();
    let mut nodes = serde_json::Map::new();
    if let Some(m) = reports.as_object() {
        for (name, r) in m {
            for (key, v) in r["rejected"].as_object().into_iter().flatten() {
                counts
                    .rejected
                    .insert(format!("{name}/{key}"), v.as_u64().unwrap_or(0));
            }
            for (port, v) in r["stale"].as_object().into_iter().flatten() {
                counts
                    .stale_inputs
                    .insert(format!("{name}/{port}"), v.as_u64().unwrap_or(0));
            }
            let misses = r["deadline_misses"].as_u64().unwrap_or(0);
            if misses > 0 {
                counts.deadline_misses.insert(name.clone(), misses);
            }
            // Every figure of the node's report except its own summary (the recorder's
            // is this file) and the name (the key).
            let mut brief = r.as_object().cloned().unwrap_or_default();
            brief.remove("summary");
            brief.remove("node");
            nodes.insert(name.clone(), serde_json::Value::Object(brief));
        }
    }
    if let Some(o) = doc.as_object_mut() {
        o.insert(
            "counts".into(),
            serde_json::to_value(&counts).unwrap_or_default(),
        );
        o.insert("nodes".into(), serde_json::Value::Object(nodes));
    }
    let text = serde_json::to_string_pretty(&doc)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
    std::fs::write(&path, text)?;
    Ok(counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_keep_the_running_totals() {
        let mut c = Counts::default();
        for n in [1, 2, 4] {
            c.count_event(&serde_json::json!({"kind": "rejected", "node": "plant", "port": "force", "reason": "too-short", "count": n}));
        }
        c.count_event(&serde_json::json!({"kind": "stale-input", "node": "damper", "port": "state", "count": 8}));
        c.count_event(
            &serde_json::json!({"kind": "fail-safe-enter", "node": "damper", "reason": "x"}),
        );
        assert_eq!(c.rejected["plant/force:too-short"], 4);
        assert_eq!(c.stale_total(), 8);
        assert_eq!(c.events["rejected"], 3);
        assert_eq!(c.events["fail-safe-enter"], 1);
    }

    #[test]
    fn gaps_past_the_cap_are_counted_and_their_ticks_exact() {
        let mut s = RunSummary::default();
        let n = SUMMARY_GAPS_MAX as u64 + 250;
        for i in 0..n {
            // Gap i is i % 7 + 1 ticks long, from tick 10 i.
            s.add_gap("command", 10 * i, i % 7 + 1);
        }
        s.add_gap("state", 5, 3);
        let listed = &s.gaps["command"];
        assert_eq!(listed.len(), SUMMARY_GAPS_MAX);
        assert_eq!(
            listed[0],
            Gap {
                from_tick: 0,
                ticks: 1
            }
        );
        assert_eq!(
            listed.last().unwrap().from_tick,
            10 * (SUMMARY_GAPS_MAX as u64 - 1)
        );
        assert_eq!(s.gaps_dropped["command"], 250);
        assert_eq!(
            s.gap_ticks["command"],
            (0..n).map(|i| i % 7 + 1).sum::<u64>()
        );
        assert_eq!((s.gaps["state"].len(), s.gap_ticks["state"]), (1, 3));
        assert!(!s.gaps_dropped.contains_key("state"));
        // The JSON names them; a summary without drops has no `gaps_dropped` key.
        let doc = serde_json::to_value(&s).unwrap();
        assert_eq!(doc["gaps_dropped"]["command"], 250);
        let clean = serde_json::to_value(RunSummary::default()).unwrap();
        assert!(clean.get("gaps_dropped").is_none());
    }

    #[test]
    fn merge_uses_the_exact_report_totals() {
        let dir = std::env::temp_dir().join(format!("railcosim-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = RunSummary {
            version: "x".into(),
            ..Default::default()
        };
        std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        let reports = serde_json::json!({
            "plant": {"ok": true, "rejected": {"force:too-short": 37}, "stale": {}, "deadline_misses": 0},
            "damper": {"ok": true, "rejected": {}, "stale": {"state": 3}, "deadline_misses": 2,
                       "ticks_shed": 4, "jitter_p999_us": 900, "jitter_max_tick": 1234,
                       "summary": {"big": [1, 2, 3]}}
        });
        let c = merge_node_reports(&dir, &reports).unwrap();
        assert_eq!(c.rejected_total(), 37);
        let doc: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(doc["counts"]["source"], "node reports");
        assert_eq!(doc["counts"]["stale_inputs"]["damper/state"], 3);
        assert_eq!(doc["counts"]["deadline_misses"]["damper"], 2);
        assert_eq!(doc["nodes"]["plant"]["rejected"]["force:too-short"], 37);
        assert_eq!(doc["version"], "x");
        let damper = &doc["nodes"]["damper"];
        assert_eq!(damper["ticks_shed"], 4);
        assert_eq!(damper["jitter_p999_us"], 900);
        assert_eq!(damper["jitter_max_tick"], 1234);
        assert!(
            damper.get("summary").is_none(),
            "the node's own summary stays out"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
