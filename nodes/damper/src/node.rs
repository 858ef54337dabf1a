//! The damper actuator node: one force per corner from the plant's corner strokes and
//! the active controller's commands.

use crate::passive::SineDamper;
use railcosim_msgs::{DamperForce, MsgKind, SenderId, CORNERS};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use serde::{Deserialize, Serialize};

/// Which damper model the node runs, as written in a launch file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DamperModelConfig {
    /// The paper's passive secondary vertical damper (sine law, clamp, offset removed);
    /// commands are read and reported but do not change the force.
    Passive {
        /// Force scale Fmax [N].
        #[serde(default = "default_fmax")]
        fmax: f64,
        /// Velocity gain g [s/m].
        #[serde(default = "default_g")]
        g: f64,
        /// Phase h [rad].
        #[serde(default = "default_h")]
        h: f64,
    },
}

fn default_fmax() -> f64 {
    SineDamper::SECONDARY_VERTICAL.fmax
}
fn default_g() -> f64 {
    SineDamper::SECONDARY_VERTICAL.g
}
fn default_h() -> f64 {
    SineDamper::SECONDARY_VERTICAL.h
}

impl Default for DamperModelConfig {
    fn default() -> Self {
        DamperModelConfig::Passive {
            fmax: default_fmax(),
            g: default_g(),
            h: default_h(),
        }
    }
}

/// Damper node configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct DamperConfig {
    /// Model per corner.
    pub model: DamperModelConfig,
    /// Controller whose commands are applied at the start.
    pub active: SenderId,
}

/// Four secondary vertical dampers, one per bogie side.
pub struct DamperNode {
    law: SineDamper,
    active: SenderId,
    last_command: [f64; CORNERS],
}

impl DamperNode {
    /// Builds the node.
    ///
    /// ```
    /// use railcosim_damper::{DamperConfig, DamperModelConfig, DamperNode};
    /// use railcosim_msgs::{PlantState, SenderId};
    /// use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
    /// let cfg = DamperConfig { model: DamperModelConfig::default(), active: SenderId::new("controller").unwrap() };
    /// let mut damper = DamperNode::new(&cfg).unwrap();
    /// let mut out = Outbox::default();
    /// damper.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// let mut state = PlantState::default();
    /// let mut inbox = Inbox::default();
    /// for k in 1..=10 {
    ///     state.stroke_rate = [0.1; 4];
    ///     inbox.state = Some(Stamped { tick: k - 1, sender: SenderId::new("plant").unwrap(), stale: false, body: state });
    ///     out.clear();
    ///     damper.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out).unwrap();
    /// }
    /// assert!(out.force.unwrap().force[0] > 2900.0); // about 30 kN s/m x 0.1 m/s
    /// ```
    pub fn new(cfg: &DamperConfig) -> Result<Self, NodeError> {
        let law = match cfg.model {
            DamperModelConfig::Passive { fmax, g, h } => {
                if !(fmax > 0.0 && g > 0.0 && h.is_finite()) {
                    return Err(NodeError::Config(format!(
                        "passive damper needs fmax > 0 and g > 0, got fmax = {fmax}, g = {g}, h = {h}"
                    )));
                }
                SineDamper { fmax, g, h }
            }
        };
        Ok(Self {
            law,
            active: cfg.active,
            last_command: [0.0; CORNERS],
        })
    }
}

impl Node for DamperNode {
    fn kind(&self) -> &'static str {
        "damper"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State, MsgKind::Command]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Force]
    }
    fn expected_sender(&self, kind: MsgKind) -> Option<SenderId> {
        (kind == MsgKind::Command).then_some(self.active)
    }
    fn init(&mut self, _ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        out.force = Some(DamperForce {
            active: self.active,
            ..Default::default()
        });
        Ok(())
    }
    fn step(&mut self, _ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        if let Some(c) = inbox.command {
            self.last_command = c.body.command.map(|u| u.clamp(0.0, 1.0));
        }
        let mut f = DamperForce {
            command: self.last_command,
            active: self.active,
            ..Default::default()
        };
        if let Some(s) = inbox.state {
            for (c, force) in f.force.iter_mut().enumerate() {
                *force = self.law.force(s.body.stroke_rate[c]);
            }
        }
        out.force = Some(f);
        Ok(())
    }
}
