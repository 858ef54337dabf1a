//! The paper's controller comparison (§3, Table 3): the 2-DOF half vehicle with the MR
//! damper on the Eq. 34 event, in-process, for each controller, with the first-peak
//! metrics of the carbody velocity (`railcosim_controller::transient`).

use anyhow::{bail, Context};
use railcosim_controller::transient::{first_peak, FirstPeak};
use railcosim_launch::{build_node, BuildContext, LaunchPlan};
use railcosim_msgs::MsgKind;
use railcosim_runtime::inproc::{self, InprocNode};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use serde::Serialize;

pub mod figure;

/// The 2-DOF MR launch file the comparison runs.
pub const LAUNCH: &str = include_str!("../launch/quarter-bump-mr.toml");

/// One controller of the table: a row label and the launch-file overrides selecting it.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Row label.
    pub label: &'static str,
    /// `--set` overrides.
    pub sets: &'static [&'static str],
}

/// The paper's five: passive (the paper's passive secondary damper, PSS), PI, PID, fuzzy
/// and ANFIS (Sa-C), the semi-active ones on the MR damper.
pub const PAPER: [Controller; 5] = [
    Controller {
        label: "passive",
        sets: &[
            "damper.model=\"passive\"",
            "controller.strategy=\"passive\"",
        ],
    },
    Controller {
        label: "pi",
        sets: &["controller.strategy=\"pi\""],
    },
    Controller {
        label: "pid",
        sets: &["controller.strategy=\"pid\""],
    },
    Controller {
        label: "fuzzy",
        sets: &["controller.strategy=\"fuzzy\""],
    },
    Controller {
        label: "anfis (sa-c)",
        sets: &["controller.strategy=\"sa-c\""],
    },
];

/// The other laws, for `--all`.
pub const OTHERS: [Controller; 8] = [
    Controller {
        label: "mr 0 A",
        sets: &["controller.strategy=\"passive\""],
    },
    Controller {
        label: "sa-low",
        sets: &["controller.strategy=\"sa-low\""],
    },
    Controller {
        label: "sa-high",
        sets: &["controller.strategy=\"sa-high\""],
    },
    Controller {
        label: "skyhook-onoff",
        sets: &["controller.strategy=\"skyhook-onoff\""],
    },
    Controller {
        label: "skyhook-continuous",
        sets: &["controller.strategy=\"skyhook-continuous\""],
    },
    Controller {
        label: "groundhook",
        sets: &["controller.strategy=\"groundhook\""],
    },
    Controller {
        label: "hybrid",
        sets: &["controller.strategy=\"hybrid\""],
    },
    Controller {
        label: "clipped-optimal (lqr)",
        sets: &[
            "controller.strategy=\"clipped-optimal\"",
            "controller.desired=\"lqr\"",
        ],
    },
];

/// The two track cases: the paper's 0.1 Hz dip as Eq. 34 is written, and the 1 Hz case
/// (a 0.5 s bump, docs/damper-and-control.md §5.1).
pub const CASES: [(&str, &[&str]); 2] = [
    ("0.1 Hz", &[]),
    ("1 Hz", &["track.duration=0.5", "track.sign=1.0"]),
];

/// Bump onset of the launch file [s].
pub const ONSET_S: f64 = 5.0;

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Track case.
    pub case: &'static str,
    /// Controller label.
    pub controller: &'static str,
    /// First-peak metrics of the carbody velocity.
    pub metrics: FirstPeak,
    /// Largest |total secondary damper force| [N].
    pub max_force_n: f64,
    /// rms carbody acceleration over the run [m/s^2].
    pub rms_acc: f64,
    /// The carbody velocity the metrics come from (for Fig. 12; not in the JSON).
    #[serde(skip)]
    pub trace: Trace,
}

/// Carbody velocity above the front damper, every tick.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Time [s].
    pub t: Vec<f64>,
    /// Velocity [m/s].
    pub v: Vec<f64>,
}

/// Keeps the carbody velocity, acceleration and the total damper force of every tick.
struct Probe {
    t: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    f: Vec<f64>,
}

impl Node for Probe {
    fn kind(&self) -> &'static str {
        "probe"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State, MsgKind::Force]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[]
    }
    fn init(&mut self, _ctx: &TickCtx, _out: &mut Outbox) -> Result<(), NodeError> {
        Ok(())
    }
    fn step(&mut self, _ctx: &TickCtx, inbox: &Inbox, _out: &mut Outbox) -> Result<(), NodeError> {
        if let (Some(s), Some(f)) = (inbox.state.as_ref(), inbox.force.as_ref()) {
            // Buffers are sized for the run: these pushes never reallocate.
            self.t.push(s.body.t);
            self.v.push(s.body.body_velocity[0]);
            self.a.push(s.body.body_acc[0]);
            self.f.push(f.body.force[0] + f.body.force[1]);
        }
        Ok(())
    }
    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        Ok(serde_json::json!({ "t": self.t, "v": self.v, "a": self.a, "f": self.f }))
    }
}

fn floats(v: &serde_json::Value, key: &str) -> anyhow::Result<Vec<f64>> {
    v[key]
        .as_array()
        .with_context(|| format!("probe summary has no {key}"))?
        .iter()
        .map(|x| x.as_f64().context("non-numeric probe value"))
        .collect()
}

/// Runs the launch file with `sets` in-process and returns the row.
fn run_one(case: &'static str, c: &Controller, case_sets: &[&str]) -> anyhow::Result<Row> {
    let sets: Vec<String> = case_sets
        .iter()
        .chain(c.sets)
        .map(|s| s.to_string())
        .collect();
    let plan = LaunchPlan::from_text("launch/quarter-bump-mr.toml", LAUNCH, &sets)?;
    let ctx = BuildContext {
        out_dir: std::env::temp_dir(),
        meta: serde_json::Value::Null,
    };
    let end = plan.clock().end_tick as usize + 1;
    let mut nodes = Vec::new();
    for n in plan.nodes.iter().filter(|n| !n.kind.spec().is_sink()) {
        let model = build_node(&plan, n, &ctx)?;
        nodes.push((n.name.clone(), n.sender(), model, n.inputs.clone()));
    }
    let index = |name: &str| nodes.iter().position(|(n, ..)| n == name);
    let mut graph = Vec::with_capacity(nodes.len() + 1);
    let mut wiring = Vec::new();
    for (_, _, _, inputs) in &nodes {
        let mut sources = Vec::new();
        for (kind, src) in inputs {
            sources.push((
                *kind,
                vec![index(src).with_context(|| format!("no node {src}"))?],
            ));
        }
        wiring.push(sources);
    }
    for ((name, sender, model, _), sources) in nodes.into_iter().zip(wiring) {
        graph.push(InprocNode {
            name,
            sender,
            node: model,
            sources,
        });
    }
    let (Some(plant), Some(damper)) = (
        graph.iter().position(|n| n.name == "plant"),
        graph.iter().position(|n| n.name == "damper"),
    ) else {
        bail!("the comparison launch file needs nodes 'plant' and 'damper'");
    };
    graph.push(InprocNode {
        name: "probe".into(),
        sender: railcosim_msgs::SenderId::new("probe")?,
        node: Box::new(Probe {
            t: Vec::with_capacity(end),
            v: Vec::with_capacity(end),
            a: Vec::with_capacity(end),
            f: Vec::with_capacity(end),
        }),
        sources: vec![
            (MsgKind::State, vec![plant]),
            (MsgKind::Force, vec![damper]),
        ],
    });
    let summaries = inproc::run(&mut graph, plan.clock(), &[], &mut |_| {}, &mut |_| {})?;
    let probe = &summaries.last().context("no probe summary")?.1;
    let (t, v, a, f) = (
        floats(probe, "t")?,
        floats(probe, "v")?,
        floats(probe, "a")?,
        floats(probe, "f")?,
    );
    let metrics = first_peak(&t, &v, ONSET_S)
        .with_context(|| format!("{case} / {}: no carbody response", c.label))?;
    let max_force_n = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let rms_acc = (a.iter().map(|x| x * x).sum::<f64>() / a.len().max(1) as f64).sqrt();
    Ok(Row {
        case,
        controller: c.label,
        metrics,
        max_force_n,
        rms_acc,
        trace: Trace { t, v },
    })
}

/// The table: every case x controller (the paper's five, or every law with `all`).
pub fn compare(all: bool) -> anyhow::Result<Vec<Row>> {
    let mut list: Vec<&Controller> = PAPER.iter().collect();
    if all {
        list.extend(OTHERS.iter());
    }
    let mut rows = Vec::new();
    for (case, sets) in CASES {
        for c in &list {
            rows.push(run_one(case, c, sets)?);
        }
    }
    Ok(rows)
}
