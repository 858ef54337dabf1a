//! The controller node.

use crate::strategy::{Strategy, StrategyConfig, StrategyInput};
use railcosim_msgs::{DamperCommand, MsgKind, PlantState, CORNERS};
use railcosim_runtime::{AdminReply, Inbox, Node, NodeError, NodeEvent, Outbox, TickCtx};

/// Steps the active strategy and publishes its commands.
pub struct ControllerNode {
    strategy: Box<dyn Strategy>,
    last: [f64; CORNERS],
    swap_event: Option<NodeEvent>,
}

impl ControllerNode {
    /// Node running `strategy`.
    ///
    /// ```
    /// use railcosim_controller::{ControllerNode, StrategyConfig};
    /// use railcosim_msgs::{PlantState, SenderId};
    /// use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
    /// let mut c = ControllerNode::new(&StrategyConfig::Passive { command: 0.2 }).unwrap();
    /// let mut out = Outbox::default();
    /// c.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// let mut inbox = Inbox::default();
    /// for k in 1..=5 {
    ///     inbox.state = Some(Stamped { tick: k - 1, sender: SenderId::new("plant").unwrap(), stale: false, body: PlantState::default() });
    ///     out.clear();
    ///     c.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out).unwrap();
    /// }
    /// assert_eq!(out.command.unwrap().command, [0.2; 4]);
    /// ```
    pub fn new(cfg: &StrategyConfig) -> Result<Self, NodeError> {
        Ok(Self {
            strategy: cfg.build()?,
            last: [0.0; CORNERS],
            swap_event: None,
        })
    }

    /// Name of the running strategy.
    pub fn strategy_name(&self) -> &'static str {
        self.strategy.name()
    }
}

impl Node for ControllerNode {
    fn kind(&self) -> &'static str {
        "controller"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State, MsgKind::Force]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Command]
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        let state = PlantState::default();
        let input = StrategyInput { dt: ctx.dt, state: &state, force: None };
        self.last = self.strategy.command(&input);
        out.command = Some(DamperCommand { command: self.last });
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        if let Some(e) = self.swap_event.take() {
            out.events.push(e);
        }
        if let Some(s) = inbox.state.as_ref() {
            let input = StrategyInput {
                dt: ctx.dt,
                state: &s.body,
                force: inbox.force.as_ref().map(|f| &f.body),
            };
            self.last = self.strategy.command(&input);
        }
        out.command = Some(DamperCommand { command: self.last });
        Ok(())
    }
    fn admin(&mut self, what: &str, request: &serde_json::Value, _ctx: &TickCtx) -> Result<AdminReply, NodeError> {
        match what {
            "strategy" => {
                let cfg_json = request.get("config").cloned().unwrap_or_else(|| request.clone());
                let mut cfg_json = cfg_json;
                if let Some(o) = cfg_json.as_object_mut() {
                    o.remove("at_tick");
                }
                let cfg: StrategyConfig = serde_json::from_value(cfg_json)
                    .map_err(|e| NodeError::Admin(format!("strategy request: {e}")))?;
                let mut next = cfg.build()?;
                next.take_over(&self.last);
                let from = self.strategy.name();
                self.strategy = next;
                self.swap_event = Some(NodeEvent::StrategySwap { from, to: self.strategy.name() });
                Ok(serde_json::json!({ "from": from, "to": self.strategy.name() }))
            }
            "status" => Ok(serde_json::json!({ "strategy": self.strategy.name(), "command": self.last })),
            other => Err(NodeError::Admin(format!(
                "controller has no admin request {other:?} (known: strategy, status)"
            ))),
        }
    }
}
