//! The damper actuator node: one force per corner from the plant's corner strokes and the
//! active controller's commands, with fail-safe, clamping and live controller swap.
//!
//! **Timing.** At tick k the node gets the plant state stamped k−1 (stroke x and rate at
//! t_{k−1}) and publishes the force stamped k, which the plant holds over [t_k, t_{k+1}].
//! The node integrates each damper across [t_{k−1}, t_k] and outputs the force at t_k, the
//! end of the integrated interval (not the force at t_{k−1}, which would add a tick of
//! delay to the loop). The stroke over [t_{k−1}, t_k] is extrapolated from the two newest
//! states, (x, ẋ) at t_{k−2} and t_{k−1}: their cubic Hermite interpolant continued one
//! tick ahead ([`Cubic::hermite_from_previous`]). Against a quadratic extrapolation
//! (x_{k−1}, ẋ_{k−1} and a backward-difference acceleration) it cuts the error at
//! 10 Hz / 6.35 mm from 0.33 % to 0.02 % of the peak force (0 V); interpolating over
//! [t_{k−2}, t_{k−1}] instead would be exact data but a force one tick older. With only one
//! state yet (tick 1), or a state older than k−1 (realtime, held input), the stroke is
//! extrapolated at constant rate for up to [`EXTRAPOLATION_TICKS`] ticks past that state,
//! then held. The passive model uses the same extrapolated stroke rate at t_k.
//!
//! **Commands.** Only the active controller's commands are used (the shell selects them
//! through [`Node::expected_sender`]; the node checks the sender again). A command is
//! fresh when it is newer than the last one applied and at most `failsafe_after_ticks`
//! ticks older than k−1 (in lockstep it is always stamped k−1; in realtime a command that
//! arrived a tick or two late still comes from a live controller and holds the fail-safe
//! off, one older than the fail-safe limit does not; a repeated one counts as missing),
//! all four values are finite
//! (non-finite values cannot pass the codec; here they make the message count as missing)
//! and, after a liveliness loss, it was stamped after the loss was seen (in realtime after
//! the wall clock's tick then, in lockstep after this node's last tick; a token that comes
//! back does not lift this: only a command stamped later does). Values outside
//! [0, 1] are clamped, counted, flagged with [`STATUS_CLAMPED`] in that tick's force and
//! reported by one [`NodeEvent::CommandClamped`] (running total) at the start of each run
//! of clamped ticks. Missing commands hold the last fresh command; before the first one the
//! fail-safe command is applied (without the fail-safe flag).
//!
//! **Fail-safe.** More than `failsafe_after_ticks` consecutive ticks without a fresh
//! command, or the loss of the active controller's liveliness token, switch every damper
//! to `failsafe_command` ([`NodeEvent::FailSafeEnter`], [`STATUS_FAILSAFE`]); the first
//! fresh command brings the controller back ([`NodeEvent::FailSafeExit`]), including a
//! restarted controller after a token loss. [`Node::must_wait_for`] answers `false` for
//! commands while in fail-safe or while the token is known lost.
//!
//! **Swap.** `admin("active-controller", {"controller": "<id>", "at_tick": k})` changes the
//! active controller at tick k (default: the tick of the call); see [`DamperNode::admin`].

use crate::failsafe::{FailSafe, LostTokens, Transition};
use crate::integrate::{Cubic, Motion, TickPlan};
use crate::kind::DamperKind;
use crate::mr::{MrConfig, MrDamper};
use crate::passive::SineDamper;
use crate::spencer::SpencerState;
use railcosim_msgs::command_map::{CommandMap, CommandValue};
use railcosim_msgs::force::{STATUS_CLAMPED, STATUS_FAILSAFE};
use railcosim_msgs::{DamperCommand, DamperForce, MsgKind, SenderId, CORNERS};
use railcosim_runtime::{
    AdminReply, Inbox, Node, NodeError, NodeEvent, NodeType, Outbox, Stamped, TickCtx,
};
use serde::{Deserialize, Serialize};

/// Default watchdog: fail-safe after more than 30 consecutive ticks without a fresh command
/// (30 ms at the shipped 1 ms tick).
///
/// It is the runtime's catch-up window ([`railcosim_runtime::schedule::CONTROL_CATCH_UP_S`],
/// 30 ms), so a controller stall that the runtime replays without loss holds the last command
/// instead of tripping the fail-safe; a controller that stops or lags longer does. With the
/// earlier 5 ticks, an idle 30-minute realtime soak tripped it 4 times (9 ticks): commands
/// came 6 ticks late while the damper ran on (at the worst, the plant's and the controller's
/// processes stalled 14.6 ms at the same tick, the damper's did not). A 30 ms hold is 3 % of
/// the carbody's bounce period (1.07 Hz) and a fifth of the bogie's (7.05 Hz;
/// docs/vehicle-model.md §6.2). A killed controller is not detected by this watchdog but
/// by its liveliness token, at once.
pub const DEFAULT_FAILSAFE_AFTER_TICKS: u64 = 30;

/// Ticks past the newest plant state over which its stroke rate is extrapolated when
/// states are late; beyond, the stroke is held.
pub const EXTRAPOLATION_TICKS: u64 = 4;

/// Which damper model the node runs, as written in a launch file (`model = "..."`).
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
    /// Spencer's modified Bouc-Wen MR damper, scaled (`model = "mr"`; keys in [`MrConfig`]).
    Mr(MrConfig),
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

impl DamperModelConfig {
    /// The map that turns received commands into the model's volts, if commands drive the
    /// model: the MR damper's `command_map`; `None` for the passive law, whose force no
    /// command changes (docs/damper-and-control.md §1.3).
    pub fn command_map(&self) -> Option<&CommandMap> {
        match self {
            DamperModelConfig::Passive { .. } => None,
            DamperModelConfig::Mr(mr) => Some(&mr.command_map),
        }
    }
}

/// Damper node configuration.
///
/// Launch-file keys besides the model's: `active` (controller id), `failsafe_after_ticks`
/// (default [`DEFAULT_FAILSAFE_AFTER_TICKS`]) and `failsafe_command` (a normalised number
/// or a string such as `"0.25A"` or `"0.3V"`; default Sa-L, 0.25 A = 0.0833 with the
/// default command map).
#[derive(Debug, Clone, PartialEq)]
pub struct DamperConfig {
    /// Model of the four dampers.
    pub model: DamperModelConfig,
    /// Controller whose commands are applied at the start.
    pub active: SenderId,
    /// Fail-safe after more than this many consecutive ticks without a fresh command.
    pub failsafe_after_ticks: u64,
    /// Command applied in fail-safe (resolved with the model's command map).
    pub failsafe_command: CommandValue,
}

impl Default for DamperConfig {
    fn default() -> Self {
        Self {
            model: DamperModelConfig::default(),
            active: SenderId::new("controller").unwrap_or_default(),
            failsafe_after_ticks: DEFAULT_FAILSAFE_AFTER_TICKS,
            failsafe_command: CommandValue::default(),
        }
    }
}

/// Four MR dampers: one model, four states.
#[derive(Debug, Clone)]
struct MrBank {
    damper: MrDamper,
    states: [SpencerState; CORNERS],
    plan: TickPlan,
}

/// The four dampers' law.
#[derive(Debug, Clone)]
enum Law {
    Passive(SineDamper),
    Mr(Box<MrBank>),
}

/// A plant state sample kept for the stroke extrapolation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    tick: u64,
    x: [f64; CORNERS],
    v: [f64; CORNERS],
}

/// Swap requested for a later tick.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PendingSwap {
    to: SenderId,
    at_tick: u64,
}

/// Four secondary vertical dampers, one per bogie side (corners 0 FL, 1 FR, 2 RL, 3 RR).
pub struct DamperNode {
    law: Law,
    map: CommandMap,
    active: SenderId,
    pending: Option<PendingSwap>,
    failsafe: FailSafe,
    failsafe_command: f64,
    lost: LostTokens,
    /// Last step's tick (for the token-loss stamp).
    last_tick: u64,
    /// Commands stamped at or before this tick do not prove a lost controller alive.
    lost_at: Option<u64>,
    /// Stamp of the last fresh command applied (`None` before the first and after a swap).
    applied_stamp: Option<u64>,
    held: [f64; CORNERS],
    clamped_total: u64,
    clamped_prev: bool,
    swaps: u64,
    queued: [Option<NodeEvent>; 4],
    last: Option<Sample>,
    prev: Option<Sample>,
}

impl DamperNode {
    /// Builds the node.
    ///
    /// ```
    /// use railcosim_damper::{DamperConfig, DamperModelConfig, DamperNode, MrConfig};
    /// use railcosim_msgs::{DamperCommand, PlantState, SenderId};
    /// use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
    /// let ctl = SenderId::new("controller").unwrap();
    /// let cfg = DamperConfig { model: DamperModelConfig::Mr(MrConfig::default()), active: ctl, ..Default::default() };
    /// let mut damper = DamperNode::new(&cfg).unwrap();
    /// let mut out = Outbox::default();
    /// damper.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// let mut state = PlantState::default();
    /// let mut inbox = Inbox::default();
    /// for k in 1..=200 {
    ///     let t = (k - 1) as f64 * 1e-3;
    ///     state.stroke = [0.1 * t; 4]; // 0.1 m/s extension
    ///     state.stroke_rate = [0.1; 4];
    ///     inbox.state = Some(Stamped { tick: k - 1, sender: SenderId::new("plant").unwrap(), stale: false, body: state });
    ///     inbox.command = Some(Stamped { tick: k - 1, sender: ctl, stale: false, body: DamperCommand { command: [1.0; 4] } });
    ///     out.clear();
    ///     damper.step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut out).unwrap();
    /// }
    /// let f = out.force.unwrap();
    /// assert!(f.force[0] > 6000.0 && f.command == [1.0; 4]); // S = 6, 2.25 V, 0.1 m/s
    /// ```
    pub fn new(cfg: &DamperConfig) -> Result<Self, NodeError> {
        let (law, map) = match &cfg.model {
            DamperModelConfig::Passive { fmax, g, h } => {
                let (fmax, g, h) = (*fmax, *g, *h);
                if !(fmax > 0.0 && g > 0.0 && h.is_finite() && fmax.is_finite() && g.is_finite()) {
                    return Err(NodeError::Config(format!(
                        "passive damper needs fmax > 0 and g > 0, got fmax = {fmax}, g = {g}, h = {h}"
                    )));
                }
                (
                    Law::Passive(SineDamper { fmax, g, h }),
                    CommandMap::default(),
                )
            }
            DamperModelConfig::Mr(mr) => {
                let damper = MrDamper::new(mr).map_err(|e| NodeError::Config(e.to_string()))?;
                let plan = damper.plan(1e-3);
                let map = *damper.command_map();
                let states = [SpencerState::default(); CORNERS];
                (
                    Law::Mr(Box::new(MrBank {
                        damper,
                        states,
                        plan,
                    })),
                    map,
                )
            }
        };
        let failsafe_command = map.resolve(cfg.failsafe_command);
        if !(0.0..=1.0).contains(&failsafe_command) {
            return Err(NodeError::Config(format!(
                "failsafe_command {} is {failsafe_command:.4} as a normalised command, outside [0, 1] \
                 (v_max = {} V, i_max = {} A)",
                cfg.failsafe_command, map.v_max, map.i_max
            )));
        }
        let mut node = Self {
            law,
            map,
            active: cfg.active,
            pending: None,
            failsafe: FailSafe::new(cfg.failsafe_after_ticks),
            failsafe_command,
            lost: LostTokens::default(),
            last_tick: 0,
            lost_at: None,
            applied_stamp: None,
            held: [failsafe_command; CORNERS],
            clamped_total: 0,
            clamped_prev: false,
            swaps: 0,
            queued: [None; 4],
            last: None,
            prev: None,
        };
        node.reset_states();
        Ok(node)
    }

    /// The controller whose commands are applied.
    pub fn active(&self) -> SenderId {
        self.active
    }

    /// The fail-safe command, normalised [-].
    pub fn failsafe_command(&self) -> f64 {
        self.failsafe_command
    }

    /// Whether the fail-safe command is applied.
    pub fn in_failsafe(&self) -> bool {
        self.failsafe.engaged()
    }

    /// Command values clamped so far.
    pub fn clamped_total(&self) -> u64 {
        self.clamped_total
    }

    /// The command map (volts and amperes of a normalised command).
    pub fn command_map(&self) -> &CommandMap {
        &self.map
    }

    fn reset_states(&mut self) {
        let c = self.held;
        if let Law::Mr(bank) = &mut self.law {
            let MrBank { damper, states, .. } = bank.as_mut();
            for (s, c) in states.iter_mut().zip(c) {
                *s = damper.initial_state(c);
            }
        }
    }

    fn queue(&mut self, e: NodeEvent) {
        if let Some(slot) = self.queued.iter_mut().find(|s| s.is_none()) {
            *slot = Some(e);
        }
    }

    fn apply_swap(&mut self, to: SenderId) {
        let from = self.active;
        if from == to {
            return;
        }
        self.active = to;
        self.swaps += 1;
        self.failsafe.reset_missing();
        self.applied_stamp = None;
        let lost = self.lost.contains(to);
        self.failsafe.set_token_lost(lost);
        self.lost_at = lost.then_some(self.last_tick);
        self.queue(NodeEvent::ControllerSwap { from, to });
    }

    /// Applies a pending swap due at or before `tick`.
    fn apply_due_swap(&mut self, tick: u64) {
        if let Some(p) = self.pending.filter(|p| p.at_tick <= tick) {
            self.pending = None;
            self.apply_swap(p.to);
        }
    }

    fn fresh_command(
        &self,
        k: u64,
        c: Option<Stamped<DamperCommand>>,
    ) -> Option<(u64, [f64; CORNERS])> {
        let c = c?;
        let newer = self.applied_stamp.is_none_or(|s| c.tick > s);
        let recent = c.tick < k && k - 1 - c.tick <= self.failsafe.after_ticks();
        let alive = self.lost_at.is_none_or(|t| c.tick > t);
        let finite = c.body.command.iter().all(|u| u.is_finite());
        let ok = c.sender == self.active && newer && recent && alive && finite;
        ok.then_some((c.tick, c.body.command))
    }

    /// Stroke motion of `corner` over [t_{k−1}, t_k] (τ from t_{k−1}).
    fn motion(&self, corner: usize, k: u64, dt: f64) -> Cubic {
        let Some(last) = self.last else {
            return Cubic::default();
        };
        let (x1, v1) = (last.x[corner], last.v[corner]);
        let age = k.saturating_sub(1).saturating_sub(last.tick);
        match self.prev {
            Some(p) if age == 0 && p.tick + 1 == last.tick => {
                Cubic::hermite_from_previous(p.x[corner], p.v[corner], x1, v1, dt)
            }
            _ if age < EXTRAPOLATION_TICKS => Cubic::linear(x1 + v1 * age as f64 * dt, v1),
            _ => Cubic::linear(x1 + v1 * EXTRAPOLATION_TICKS as f64 * dt, 0.0),
        }
    }
}

impl Node for DamperNode {
    fn kind(&self) -> &'static str {
        DamperKind::SPEC.name
    }
    fn inputs(&self) -> &'static [MsgKind] {
        DamperKind::SPEC.inputs
    }
    fn outputs(&self) -> &'static [MsgKind] {
        DamperKind::SPEC.outputs
    }
    fn expected_sender(&self, kind: MsgKind) -> Option<SenderId> {
        (kind == MsgKind::Command).then_some(self.active)
    }
    fn must_wait_for(&self, kind: MsgKind) -> bool {
        kind != MsgKind::Command || !(self.failsafe.engaged() || self.failsafe.token_lost())
    }
    fn on_liveliness(&mut self, sender: SenderId, alive: bool, seen_at: Option<u64>) {
        self.lost.set(sender, alive);
        if sender == self.active {
            self.failsafe.set_token_lost(!alive);
            // A token that comes back (a restarted process) does not clear `lost_at`: the
            // dead process's last command, still held by the shell, stays stale; the first
            // command stamped after the loss clears it. In realtime the loss counts from the
            // wall clock's tick: a damper lagging behind when the controller died may still
            // be handed that controller's commands stamped past its own last tick.
            if !alive {
                self.lost_at = Some(self.last_tick.max(seen_at.unwrap_or(0)));
            }
        }
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        self.last_tick = ctx.tick;
        self.reset_states();
        let mut force = [0.0; CORNERS];
        match &mut self.law {
            Law::Passive(_) => {}
            Law::Mr(bank) => {
                let MrBank {
                    damper,
                    states,
                    plan,
                } = bank.as_mut();
                *plan = damper.plan(ctx.dt);
                for (f, s) in force.iter_mut().zip(states.iter()) {
                    *f = damper.force(s, 0.0, 0.0);
                }
            }
        }
        out.force = Some(DamperForce {
            force,
            command: self.held,
            active: self.active,
            status: 0,
        });
        Ok(())
    }

    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        let k = ctx.tick;
        self.apply_due_swap(k);
        for e in self.queued.iter_mut().filter_map(Option::take) {
            out.events.push(e);
        }
        let mut status = 0;

        // Commands: clamp, count, fail-safe.
        let fresh = self.fresh_command(k, inbox.command);
        let mut clamped_now = 0u64;
        if let Some((stamp, cmd)) = fresh {
            self.applied_stamp = Some(stamp);
            self.lost_at = None;
            self.lost.set(self.active, true);
            for (h, u) in self.held.iter_mut().zip(cmd) {
                let c = u.clamp(0.0, 1.0);
                if c != u {
                    clamped_now += 1;
                }
                *h = c;
            }
        }
        if clamped_now > 0 {
            self.clamped_total += clamped_now;
            status |= STATUS_CLAMPED;
            if !self.clamped_prev {
                out.events.push(NodeEvent::CommandClamped {
                    count: self.clamped_total,
                });
            }
        }
        self.clamped_prev = clamped_now > 0;
        match self.failsafe.tick(fresh.is_some()) {
            Some(Transition::Enter {
                token_lost,
                missing_ticks,
            }) => out.events.push(NodeEvent::FailSafeEnter {
                token_lost,
                missing_ticks,
            }),
            Some(Transition::Exit) => out.events.push(NodeEvent::FailSafeExit),
            None => {}
        }
        let applied = if self.failsafe.engaged() {
            status |= STATUS_FAILSAFE;
            [self.failsafe_command; CORNERS]
        } else {
            self.held
        };

        // Plant state history for the stroke extrapolation.
        if let Some(s) = inbox.state {
            if self.last.is_none_or(|l| s.tick > l.tick) && s.tick < k {
                self.prev = self.last;
                self.last = Some(Sample {
                    tick: s.tick,
                    x: s.body.stroke,
                    v: s.body.stroke_rate,
                });
            }
        }

        // Forces at t_k.
        let dt = ctx.dt;
        let mut force = [0.0; CORNERS];
        let motions: [Cubic; CORNERS] = std::array::from_fn(|c| self.motion(c, k, dt));
        match &mut self.law {
            Law::Passive(law) => {
                for (f, m) in force.iter_mut().zip(&motions) {
                    *f = law.force(m.at(dt).1);
                }
            }
            Law::Mr(bank) => {
                let MrBank {
                    damper,
                    states,
                    plan,
                } = bank.as_mut();
                if plan.dt != dt {
                    *plan = damper.plan(dt);
                }
                for c in 0..CORNERS {
                    let m = &motions[c];
                    damper.advance(plan, &mut states[c], applied[c], m);
                    let (x, v) = m.at(plan.dt);
                    force[c] = damper.force(&states[c], x, v);
                }
            }
        }
        if force.iter().any(|f| !f.is_finite()) {
            return Err(NodeError::Model(format!(
                "damper force is not finite at tick {k}: {force:?}"
            )));
        }
        out.force = Some(DamperForce {
            force,
            command: applied,
            active: self.active,
            status,
        });
        self.last_tick = k;
        // A swap due at k+1 takes effect now, so that the next inputs come from the new id.
        self.apply_due_swap(k + 1);
        Ok(())
    }

    fn finish(&mut self) -> Result<serde_json::Value, NodeError> {
        Ok(serde_json::json!({
            "model": match self.law { Law::Passive(_) => "passive", Law::Mr(_) => "mr" },
            "active_controller": self.active.as_string(),
            "clamped_values": self.clamped_total,
            "failsafe_entries": self.failsafe.entries(),
            "failsafe_ticks": self.failsafe.engaged_ticks(),
            "controller_swaps": self.swaps,
        }))
    }

    /// `what = "active-controller"`, request `{"controller": "<id>", "at_tick": <u64>}`
    /// (`at_tick` optional, default the tick of the call, `ctx.tick`). A tick in the future
    /// is kept pending and applied at that tick boundary (before the inputs of `at_tick`
    /// are gathered); a tick in the past applies now. Replies
    /// `{"effective_tick", "previous", "controller", "pending"}`.
    fn admin(
        &mut self,
        what: &str,
        request: &serde_json::Value,
        ctx: &TickCtx,
    ) -> Result<AdminReply, NodeError> {
        if what != "active-controller" {
            return Err(NodeError::Admin(format!(
                "the damper node knows only \"active-controller\", not {what:?}"
            )));
        }
        let name = request
            .get("controller")
            .and_then(|v| v.as_str())
            .ok_or_else(|| {
                NodeError::Admin(format!(
                    "expected {{\"controller\": \"<id>\"}}, got {request}"
                ))
            })?;
        let to = SenderId::new(name).map_err(|e| NodeError::Admin(e.to_string()))?;
        let at_tick = match request.get("at_tick") {
            None | Some(serde_json::Value::Null) => ctx.tick,
            Some(v) => v.as_u64().ok_or_else(|| {
                NodeError::Admin(format!("at_tick must be a tick number, got {v}"))
            })?,
        };
        let previous = self.active;
        let effective = at_tick.max(ctx.tick);
        let pending = effective > ctx.tick;
        if pending {
            self.pending = Some(PendingSwap {
                to,
                at_tick: effective,
            });
        } else {
            self.pending = None;
            self.apply_swap(to);
        }
        Ok(serde_json::json!({
            "effective_tick": effective,
            "previous": previous.as_string(),
            "controller": to.as_string(),
            "pending": pending,
        }))
    }
}
