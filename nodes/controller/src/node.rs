//! The controller node: steps the active [`Strategy`] on the plant state (and damper force)
//! stamped k-1 and publishes the commands stamped k, clipped to [0, 1].
//!
//! **Live swap.** `admin("strategy", {"strategy": "<name>", <params>..., "at_tick": K})`
//! builds the new law (errors leave the running one untouched), lets it take over from the
//! last command ([`Strategy::take_over`]: PI/PID start bumplessly) and raises
//! [`NodeEvent::StrategySwap`]. The shell applies the request at the boundary of tick K,
//! before the inputs of K are gathered, so the command stamped K is the new law's; the
//! reply carries `from`, `to` and (from the shell) `effective_tick`. The parameters may also
//! be nested as `{"config": {...}}`.

use crate::corner::clip01;
use crate::kind::ControllerKind;
use crate::strategy::{Strategy, StrategyConfig, StrategyInput};
use railcosim_msgs::{DamperCommand, MsgKind, PlantState, CORNERS};
use railcosim_runtime::{AdminReply, Inbox, Node, NodeError, NodeEvent, NodeType, Outbox, TickCtx};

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
    /// let mut c = ControllerNode::new(&StrategyConfig::Passive(railcosim_controller::passive::Params { command: 0.2 })).unwrap();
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
        ControllerKind::SPEC.name
    }
    fn inputs(&self) -> &'static [MsgKind] {
        ControllerKind::SPEC.inputs
    }
    fn outputs(&self) -> &'static [MsgKind] {
        ControllerKind::SPEC.outputs
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        let state = PlantState::default();
        let input = StrategyInput {
            dt: ctx.dt,
            state: &state,
            force: None,
        };
        self.last = self.strategy.command(&input).map(clip01);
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
            self.last = self.strategy.command(&input).map(clip01);
        }
        out.command = Some(DamperCommand { command: self.last });
        Ok(())
    }
    fn admin(
        &mut self,
        what: &str,
        request: &serde_json::Value,
        _ctx: &TickCtx,
    ) -> Result<AdminReply, NodeError> {
        match what {
            "strategy" => {
                let mut cfg_json = request
                    .get("config")
                    .cloned()
                    .unwrap_or_else(|| request.clone());
                if let Some(o) = cfg_json.as_object_mut() {
                    o.remove("at_tick");
                }
                let cfg: StrategyConfig = serde_json::from_value(cfg_json)
                    .map_err(|e| NodeError::Admin(format!("strategy request: {e}")))?;
                let mut next = cfg.build()?;
                next.take_over(&self.last);
                let from = self.strategy.name();
                self.strategy = next;
                self.swap_event = Some(NodeEvent::StrategySwap {
                    from,
                    to: self.strategy.name(),
                });
                Ok(serde_json::json!({ "from": from, "to": self.strategy.name() }))
            }
            "status" => {
                Ok(serde_json::json!({ "strategy": self.strategy.name(), "command": self.last }))
            }
            other => Err(NodeError::Admin(format!(
                "controller has no admin request {other:?} (known: strategy, status)"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::SenderId;
    use railcosim_runtime::Stamped;

    fn run_to(node: &mut ControllerNode, from: u64, to: u64, state: &PlantState) -> Outbox {
        let mut out = Outbox::default();
        let inbox = Inbox {
            state: Some(Stamped {
                tick: 0,
                sender: SenderId::new("plant").unwrap(),
                stale: false,
                body: *state,
            }),
            ..Default::default()
        };
        for k in from..=to {
            out.clear();
            node.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out)
                .unwrap();
        }
        out
    }

    #[test]
    fn strategy_swap_takes_effect_at_the_next_step_and_reports_it() {
        let mut c = ControllerNode::new(&StrategyConfig::Passive(crate::passive::Params {
            command: 0.3,
        }))
        .unwrap();
        let mut out = Outbox::default();
        c.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
        let st = PlantState {
            body_velocity: [0.1, -0.1, 0.1, -0.1],
            stroke_rate: [0.1, 0.1, -0.1, -0.1],
            ..Default::default()
        };
        assert_eq!(run_to(&mut c, 1, 3, &st).command.unwrap().command, [0.3; 4]);
        let ctx = TickCtx { tick: 4, dt: 1e-3 };
        let reply = c
            .admin("strategy", &serde_json::json!({"strategy": "skyhook-onoff", "high": 0.9, "low": 0.1, "at_tick": 4}), &ctx)
            .unwrap();
        assert_eq!(reply["from"], "passive");
        assert_eq!(reply["to"], "skyhook-onoff");
        let out = run_to(&mut c, 4, 4, &st);
        assert_eq!(out.command.unwrap().command, [0.9, 0.1, 0.1, 0.9]);
        let ev: Vec<NodeEvent> = out.events.iter().collect();
        assert_eq!(
            ev,
            vec![NodeEvent::StrategySwap {
                from: "passive",
                to: "skyhook-onoff"
            }]
        );
        assert!(run_to(&mut c, 5, 5, &st).events.is_empty());
        assert_eq!(
            c.admin("status", &serde_json::Value::Null, &ctx).unwrap()["strategy"],
            "skyhook-onoff"
        );
    }

    #[test]
    fn bad_swap_requests_leave_the_running_law() {
        let mut c = ControllerNode::new(&StrategyConfig::Passive(crate::passive::Params {
            command: 0.3,
        }))
        .unwrap();
        let ctx = TickCtx { tick: 4, dt: 1e-3 };
        for bad in [
            serde_json::json!({"strategy": "warp-drive"}),
            serde_json::json!({"strategy": "fuzzy", "v_s": -1.0}),
            serde_json::json!({"strategy": "pid", "kq": 1.0}),
            serde_json::json!(null),
        ] {
            let e = c.admin("strategy", &bad, &ctx).unwrap_err().to_string();
            assert!(
                e.contains("admin request refused") || e.contains("bad configuration"),
                "{e}"
            );
        }
        assert_eq!(c.strategy_name(), "passive");
        assert!(c.admin("reboot", &serde_json::Value::Null, &ctx).is_err());
    }
}
