//! The plant node: steps a vehicle model over each tick with the rail input of the track
//! message stamped k-1 and the damper forces stamped k-1 (held over the tick), and
//! publishes the plant state at t_k.
//!
//! A launch file picks the model with `model = "two-dof"` or `model = "vehicle"`:
//!
//! ```toml
//! model = "vehicle"
//! substeps = 1                 # RK4 sub-steps per tick
//! damper_mode = "replaces"     # "replaces" | "parallel" | "internal"
//! conicity = 0.15              # optional override of params.wheel_rail.lambda
//! initial = { z_c = 0.01 }     # optional initial displacements by DOF name ("z_c'" for a rate)
//! [params.dampers]             # optional overrides of any VehicleParams key (docs/vehicle-model.md §8 names)
//! szd = { Fmax = 20000.0 }
//! ```

use crate::kind::PlantKind;
use crate::modes::rk4_step_limit;
use crate::rail_input::rail_at;
use crate::two_dof::{TwoDof, TwoDofParams};
use crate::vehicle::geometry::{dof_index, state_name, NDOF, NSTATE};
use crate::vehicle::{DamperMode, VehicleModel, VehicleParams};
use railcosim_damper::SineDamper;
use railcosim_msgs::{MsgKind, PlantState, TrackIrregularity, CORNERS, POINTS};
use railcosim_runtime::{Inbox, Node, NodeError, NodeType, Outbox, TickCtx};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which plant the node runs, as written in a launch file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PlantModelConfig {
    /// The paper's 2-DOF half vehicle (docs/vehicle-model.md §5).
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
    /// The 23-DOF nonlinear vehicle (docs/vehicle-model.md §1-3) with four MR damper corners.
    Vehicle {
        /// RK4 sub-steps per tick (1..=1000); the rail input is sampled at each stage.
        #[serde(default = "one")]
        substeps: u32,
        /// Whether the damper node's corner forces replace the passive secondary vertical
        /// damper (`replaces`, default), act in parallel with it (`parallel`), or are
        /// ignored with the passive damper integrated inside the plant (`internal`: the
        /// monolithic no-delay reference, like the 2-DOF `internal_damper`).
        #[serde(default)]
        damper_mode: DamperMode,
        /// Equivalent conicity override (else `params.wheel_rail.lambda`, 0.10).
        #[serde(default)]
        conicity: Option<f64>,
        /// Parameter overrides (any key of [`VehicleParams`], docs/vehicle-model.md §8 names).
        #[serde(default)]
        params: Box<VehicleParams>,
        /// Initial state by name: DOF names of the spec ("z_c", "y_w1", ...) for
        /// displacements [m] or [rad], with a trailing `'` for rates [m/s] or [rad/s].
        #[serde(default)]
        initial: BTreeMap<String, f64>,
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
    TwoDof {
        m: TwoDof,
        substeps: u32,
    },
    Vehicle {
        m: Box<VehicleModel>,
        substeps: u32,
        /// Largest stable RK4 sub-step at the run speed [s].
        h_max: f64,
    },
}

/// The plant node.
pub struct PlantNode {
    model: Model,
}

impl PlantNode {
    /// Builds the plant for a run at speed `speed` [m/s] (the vehicle model needs it for the
    /// creep forces and rejects speeds below `params.limits.min_speed`; the 2-DOF model
    /// ignores it).
    ///
    /// ```
    /// use railcosim_plant::{PlantModelConfig, PlantNode};
    /// use railcosim_runtime::{Inbox, Node, Outbox, TickCtx};
    /// let cfg = PlantModelConfig::TwoDof { nonlinear: true, substeps: 1, z_c0: 0.01, z_b0: 0.0, internal_damper: true };
    /// let mut plant = PlantNode::new(&cfg, 1.0).unwrap();
    /// let mut out = Outbox::default();
    /// plant.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// for k in 1..=2000 {
    ///     out.clear();
    ///     plant.step(&TickCtx { tick: k, dt: 1e-3 }, &Inbox::default(), &mut out).unwrap();
    /// }
    /// assert!(out.state.unwrap().disp_vertical[0].abs() < 0.01);
    /// ```
    pub fn new(cfg: &PlantModelConfig, speed: f64) -> Result<Self, NodeError> {
        let model = match cfg {
            &PlantModelConfig::TwoDof {
                nonlinear,
                substeps,
                z_c0,
                z_b0,
                internal_damper,
            } => {
                check_substeps(substeps)?;
                let mut m = TwoDof::new(TwoDofParams {
                    nonlinear,
                    ..Default::default()
                });
                m.x[0] = z_c0;
                m.x[1] = z_b0;
                m.internal_damper = internal_damper.then_some(SineDamper::SECONDARY_VERTICAL);
                Model::TwoDof { m, substeps }
            }
            PlantModelConfig::Vehicle {
                substeps,
                damper_mode,
                conicity,
                params,
                initial,
            } => {
                check_substeps(*substeps)?;
                let mut p = **params;
                if let Some(l) = conicity {
                    p.wheel_rail.lambda = *l;
                }
                let mut m = VehicleModel::new(&p, speed, *damper_mode)
                    .map_err(|e| NodeError::Config(e.to_string()))?;
                for (name, &v) in initial {
                    let k = match name.strip_suffix('\'') {
                        Some(base) => dof_index(base).map(|i| i + NDOF),
                        None => dof_index(name),
                    };
                    let Some(k) = k.filter(|&k| k < NSTATE) else {
                        let names: Vec<String> = (0..NDOF).map(state_name).collect();
                        return Err(NodeError::Config(format!(
                            "unknown vehicle DOF {name:?} in `initial` (expected one of {}, with a trailing ' for a rate)",
                            names.join(", ")
                        )));
                    };
                    if !v.is_finite() {
                        return Err(NodeError::Config(format!(
                            "initial {name} = {v} is not finite"
                        )));
                    }
                    m.x[k] = v;
                }
                let h_max = rk4_step_limit(m.params(), speed)
                    .map_err(|e| NodeError::Config(e.to_string()))?;
                Model::Vehicle {
                    m: Box::new(m),
                    substeps: *substeps,
                    h_max,
                }
            }
        };
        Ok(Self { model })
    }

    /// The vehicle model, if this node runs it.
    pub fn vehicle(&self) -> Option<&VehicleModel> {
        match &self.model {
            Model::Vehicle { m, .. } => Some(m),
            Model::TwoDof { .. } => None,
        }
    }

    fn output(&self, t: f64, fd: f64, rail_end: (f64, f64)) -> PlantState {
        match &self.model {
            Model::Vehicle { m, .. } => m.outputs(t, &m.input_at(None, 1.0), &[0.0; CORNERS]),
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
            Model::Vehicle { m, .. } => m
                .check(t, &m.input_at(None, 1.0))
                .map_err(|e| NodeError::Model(e.to_string())),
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

fn check_substeps(substeps: u32) -> Result<(), NodeError> {
    if substeps == 0 || substeps > 1000 {
        return Err(NodeError::Config(format!(
            "substeps must be 1..=1000, got {substeps}"
        )));
    }
    Ok(())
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
        PlantKind::SPEC.name
    }
    fn inputs(&self) -> &'static [MsgKind] {
        PlantKind::SPEC.inputs
    }
    fn outputs(&self) -> &'static [MsgKind] {
        PlantKind::SPEC.outputs
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        self.check(0.0)?;
        out.state = Some(self.output(ctx.t(), 0.0, (0.0, 0.0)));
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        let track = inbox.track.as_ref().map(|m| &m.body);
        if let Model::Vehicle { m, substeps, h_max } = &mut self.model {
            let h = ctx.dt / f64::from(*substeps);
            if h > *h_max {
                return Err(NodeError::Config(format!(
                    "RK4 sub-step {:.3} ms is above the stability limit of {:.3} ms of the vehicle at {:.1} km/h \
                     (creep modes stiffen as 1/V, docs/vehicle-model.md §6.3): set substeps >= {}",
                    h * 1e3,
                    *h_max * 1e3,
                    m.speed() * 3.6,
                    (ctx.dt / *h_max).ceil()
                )));
            }
            if let Some(tr) = track {
                if (tr.speed - m.speed()).abs() > 1e-9 * m.speed().max(1.0) {
                    return Err(NodeError::Model(format!(
                        "track message speed {} m/s differs from the vehicle plant's {} m/s",
                        tr.speed,
                        m.speed()
                    )));
                }
            }
            let f = match inbox.force {
                Some(f) if m.mode().uses_external() => f.body.force,
                _ => [0.0; CORNERS],
            };
            let inp = m.step(ctx.dt, *substeps, &f, track);
            m.check(ctx.t(), &inp)
                .map_err(|e| NodeError::Model(e.to_string()))?;
            out.state = Some(m.outputs(ctx.t(), &inp, &f));
            return Ok(());
        }
        // The 2-DOF model is one bogie: it takes the front corners' dampers (0 and 1).
        let fd = match (&self.model, inbox.force) {
            (Model::TwoDof { m, .. }, _) if m.internal_damper.is_some() => 0.0,
            (_, Some(f)) => f.body.force[0] + f.body.force[1],
            (_, None) => 0.0,
        };
        if let Model::TwoDof { m, substeps } = &mut self.model {
            m.step(ctx.dt, *substeps, fd, |tau| mean_rail(track, tau));
        }
        self.check(ctx.t())?;
        out.state = Some(self.output(ctx.t(), fd, mean_rail(track, 1.0)));
        Ok(())
    }
}
