//! The plant node: steps a vehicle model over each tick with the rail input of the track
//! message stamped k-1 and the damper forces stamped k-1 (held over the tick), and
//! publishes the plant state at t_k.

use crate::rail_input::rail_at;
use crate::two_dof::{TwoDof, TwoDofParams};
use railcosim_damper::SineDamper;
use railcosim_msgs::{MsgKind, PlantState, TrackIrregularity, CORNERS, POINTS};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use serde::{Deserialize, Serialize};

/// Which plant the node runs, as written in a launch file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PlantModelConfig {
    /// The paper's 2-DOF half vehicle (vehicle-model.md §5).
    TwoDof {
        /// Per-element nonlinear springs and primary dampers (true) or linear equivalents.
        #[serde(default = "yes")]
        nonlinear: bool,
        /// RK4 sub-steps per tick.
        #[serde(default = "one")]
        substeps: u32,
        /// Initial carbody displacement from equilibrium [m] (free-response tests).
        #[serde(default)]
        z_c0: f64,
        /// Initial bogie displacement from equilibrium [m].
        #[serde(default)]
        z_b0: f64,
        /// Integrate the passive secondary damper inside the plant (monolithic reference,
        /// no coupling delay); the damper node's forces are then ignored.
        #[serde(default)]
        internal_damper: bool,
    },
}

fn yes() -> bool {
    true
}
fn one() -> u32 {
    1
}

impl Default for PlantModelConfig {
    fn default() -> Self {
        PlantModelConfig::TwoDof {
            nonlinear: true,
            substeps: 1,
            z_c0: 0.0,
            z_b0: 0.0,
            internal_damper: false,
        }
    }
}

/// |displacement| beyond which a 2-DOF run is declared diverged [m].
const DIVERGED_2DOF: f64 = 1.0;

enum Model {
    TwoDof { m: TwoDof, substeps: u32 },
}

/// The plant node.
pub struct PlantNode {
    model: Model,
}

impl PlantNode {
    /// Builds the plant.
    ///
    /// ```
    /// use railcosim_plant::{PlantModelConfig, PlantNode};
    /// use railcosim_runtime::{Inbox, Node, Outbox, TickCtx};
    /// let cfg = PlantModelConfig::TwoDof { nonlinear: true, substeps: 1, z_c0: 0.01, z_b0: 0.0, internal_damper: true };
    /// let mut plant = PlantNode::new(&cfg).unwrap();
    /// let mut out = Outbox::default();
    /// plant.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// for k in 1..=2000 {
    ///     out.clear();
    ///     plant.step(&TickCtx { tick: k, dt: 1e-3 }, &Inbox::default(), &mut out).unwrap();
    /// }
    /// assert!(out.state.unwrap().disp_vertical[0].abs() < 0.01);
    /// ```
    pub fn new(cfg: &PlantModelConfig) -> Result<Self, NodeError> {
        let model = match *cfg {
            PlantModelConfig::TwoDof { nonlinear, substeps, z_c0, z_b0, internal_damper } => {
                if substeps == 0 || substeps > 1000 {
                    return Err(NodeError::Config(format!("substeps must be 1..=1000, got {substeps}")));
                }
                let mut m = TwoDof::new(TwoDofParams { nonlinear, ..Default::default() });
                m.x[0] = z_c0;
                m.x[1] = z_b0;
                m.internal_damper = internal_damper.then_some(SineDamper::SECONDARY_VERTICAL);
                Model::TwoDof { m, substeps }
            }
        };
        Ok(Self { model })
    }

    fn output(&self, t: f64, fd: f64, rail_end: (f64, f64)) -> PlantState {
        match &self.model {
            Model::TwoDof { m, .. } => {
                let s = m.x;
                let d = m.deriv(&s, fd, rail_end.0, rail_end.1);
                PlantState {
                    t,
                    acc_vertical: [d[2]; POINTS],
                    disp_vertical: [s[0]; POINTS],
                    stroke: [s[0] - s[1]; CORNERS],
                    stroke_rate: [s[2] - s[3]; CORNERS],
                    body_velocity: [s[2]; CORNERS],
                    body_acc: [d[2]; CORNERS],
                    body_disp: [s[0]; CORNERS],
                    bogie_velocity: [s[3]; CORNERS],
                    ..Default::default()
                }
            }
        }
    }

    fn check(&self, t: f64) -> Result<(), NodeError> {
        match &self.model {
            Model::TwoDof { m, .. } => {
                const NAMES: [&str; 4] = ["z_c", "z_b", "z'_c", "z'_b"];
                for (i, v) in m.x.iter().enumerate() {
                    if !v.is_finite() || (i < 2 && v.abs() > DIVERGED_2DOF) {
                        return Err(NodeError::Model(format!(
                            "2-DOF plant diverged at t = {t:.4} s: {} = {v}",
                            NAMES[i]
                        )));
                    }
                }
                Ok(())
            }
        }
    }
}

/// Mean rail height and rate under the leading wheelset at `tau` of the tick.
fn mean_rail(track: Option<&TrackIrregularity>, tau: f64) -> (f64, f64) {
    match track {
        None => (0.0, 0.0),
        Some(tr) => {
            let r = rail_at(tr, 0, tau);
            (0.5 * (r.z_left + r.z_right), 0.5 * (r.dz_left + r.dz_right))
        }
    }
}

impl Node for PlantNode {
    fn kind(&self) -> &'static str {
        "plant"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Track, MsgKind::Force]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State]
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        self.check(0.0)?;
        out.state = Some(self.output(ctx.t(), 0.0, (0.0, 0.0)));
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        let track = inbox.track.as_ref().map(|m| &m.body);
        // The 2-DOF model is one bogie: it takes the front corners' dampers (0 and 1).
        let fd = match (&self.model, inbox.force) {
            (Model::TwoDof { m, .. }, _) if m.internal_damper.is_some() => 0.0,
            (_, Some(f)) => f.body.force[0] + f.body.force[1],
            (_, None) => 0.0,
        };
        match &mut self.model {
            Model::TwoDof { m, substeps } => {
                m.step(ctx.dt, *substeps, fd, |tau| mean_rail(track, tau));
            }
        }
        self.check(ctx.t())?;
        out.state = Some(self.output(ctx.t(), fd, mean_rail(track, 1.0)));
        Ok(())
    }
}
