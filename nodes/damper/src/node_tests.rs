//! Tests of the damper node through the `Node` trait (no Zenoh), plus one run in the
//! in-process scheduler for the live swap.

use crate::mr::MrConfig;
use crate::node::{DamperConfig, DamperModelConfig, DamperNode};
use railcosim_msgs::command_map::CommandValue;
use railcosim_msgs::force::{STATUS_CLAMPED, STATUS_FAILSAFE};
use railcosim_msgs::{DamperCommand, DamperForce, MsgKind, PlantState, SenderId};
use railcosim_runtime::inproc::{run, InprocNode, ScheduledAdmin};
use railcosim_runtime::{Inbox, Node, NodeError, NodeEvent, Outbox, RunClock, Stamped, TickCtx};
use railcosim_test_support::alloc::{allocations, CountingAlloc};
use std::sync::{Arc, Mutex};

/// Counts allocations per thread, so a test can check that `step` allocates nothing.
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn id(s: &str) -> SenderId {
    SenderId::new(s).unwrap()
}

/// The rig's watchdog [ticks]: short, so that the tests below spell out every tick.
const RIG_FAILSAFE_AFTER_TICKS: u64 = 5;

struct Rig {
    node: DamperNode,
    out: Outbox,
    k: u64,
}

impl Rig {
    fn new(model: DamperModelConfig) -> Self {
        let cfg = DamperConfig {
            model,
            active: id("ctl-a"),
            failsafe_after_ticks: RIG_FAILSAFE_AFTER_TICKS,
            ..Default::default()
        };
        let mut node = DamperNode::new(&cfg).unwrap();
        let mut out = Outbox::default();
        node.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
        Self { node, out, k: 0 }
    }
    fn mr() -> Self {
        Self::new(DamperModelConfig::Mr(MrConfig::default()))
    }
    /// An MR rig after `ticks` ticks of fresh commands `c` from `ctl-a`.
    fn mr_commanded(ticks: u64, c: f64) -> Self {
        let mut r = Self::mr();
        for _ in 0..ticks {
            r.step(c);
        }
        r
    }
    /// Steps tick k+1 with an optional command (sender, stamp offset from k, values).
    fn step_with(&mut self, cmd: Option<(SenderId, u64, [f64; 4])>) -> DamperForce {
        self.k += 1;
        let k = self.k;
        let t = (k - 1) as f64 * 1e-3;
        let w = 2.0 * std::f64::consts::PI * 2.0;
        let state = PlantState {
            stroke: [0.01 * (w * t).sin(); 4],
            stroke_rate: [0.01 * w * (w * t).cos(); 4],
            ..Default::default()
        };
        let inbox = Inbox {
            state: Some(Stamped {
                tick: k - 1,
                sender: id("plant"),
                stale: false,
                body: state,
            }),
            command: cmd.map(|(s, age, c)| Stamped {
                tick: k - age,
                sender: s,
                stale: age > 1,
                body: DamperCommand { command: c },
            }),
            ..Default::default()
        };
        self.out.clear();
        self.node
            .step(&TickCtx { tick: k, dt: 1e-3 }, &inbox, &mut self.out)
            .unwrap();
        self.out.force.unwrap()
    }
    fn step(&mut self, c: f64) -> DamperForce {
        self.step_with(Some((id("ctl-a"), 1, [c; 4])))
    }
    fn events(&self) -> Vec<NodeEvent> {
        self.out.events.iter().collect()
    }
}

#[test]
fn the_default_watchdog_outlasts_the_runtimes_catch_up_window() {
    use railcosim_runtime::schedule::CONTROL_CATCH_UP_S;
    let after = DamperConfig::default().failsafe_after_ticks;
    assert_eq!(after, crate::node::DEFAULT_FAILSAFE_AFTER_TICKS);
    // At the shipped 1 ms tick, a stall the runtime catches up does not trip the fail-safe.
    assert!(
        after as f64 * 1e-3 >= CONTROL_CATCH_UP_S - 1e-12,
        "{after} ticks"
    );
}

#[test]
fn failsafe_after_n_missing_ticks_and_exit_on_resume() {
    let mut r = Rig::mr();
    let fs = r.node.failsafe_command();
    assert!(
        (fs - 0.25 / 3.0).abs() < 1e-12,
        "default fail-safe = Sa-L 0.25 A"
    );
    for _ in 0..10 {
        assert_eq!(r.step(0.7).command, [0.7; 4]);
    }
    for i in 1..=5 {
        let f = r.step_with(None);
        assert_eq!(f.status & STATUS_FAILSAFE, 0, "missing tick {i}");
        assert_eq!(f.command, [0.7; 4], "held");
        assert!(r.events().is_empty());
        assert!(r.node.must_wait_for(MsgKind::Command));
    }
    let f = r.step_with(None);
    assert_eq!(f.status & STATUS_FAILSAFE, STATUS_FAILSAFE);
    assert_eq!(f.command, [fs; 4]);
    assert_eq!(
        r.events(),
        vec![NodeEvent::FailSafeEnter {
            token_lost: false,
            missing_ticks: 6
        }]
    );
    assert!(!r.node.must_wait_for(MsgKind::Command));
    assert!(r.node.must_wait_for(MsgKind::State));
    // A command older than the limit (stamped k-7, 6 ticks before k-1) does not count.
    let f = r.step_with(Some((id("ctl-a"), 7, [0.9; 4])));
    assert!(f.status & STATUS_FAILSAFE != 0 && r.events().is_empty());
    // A late one within it (stamped k-2), newer than the last applied, resumes.
    let f = r.step_with(Some((id("ctl-a"), 2, [0.4; 4])));
    assert_eq!((f.status, f.command), (0, [0.4; 4]));
    assert_eq!(r.events(), vec![NodeEvent::FailSafeExit]);
    assert!(r.node.must_wait_for(MsgKind::Command));
    let s = r.node.finish().unwrap();
    assert_eq!(
        (s["failsafe_entries"].as_u64(), s["failsafe_ticks"].as_u64()),
        (Some(1), Some(2))
    );
}

#[test]
fn late_commands_hold_the_failsafe_off_and_a_repeated_one_does_not() {
    let mut r = Rig::mr();
    for _ in 0..10 {
        r.step(0.7);
    }
    // From now on every command arrives a tick late (stamped k-2): a live controller, each
    // command applied as it comes. The first repeats the stamp already applied: held.
    let f = r.step_with(Some((id("ctl-a"), 2, [0.1; 4])));
    assert_eq!(
        (f.status, f.command),
        (0, [0.7; 4]),
        "a repeated stamp is not fresh"
    );
    for i in 1..50 {
        let c = 0.1 + 0.01 * i as f64;
        let f = r.step_with(Some((id("ctl-a"), 2, [c; 4])));
        assert_eq!((f.status, f.command), (0, [c; 4]), "late command {i}");
        assert!(r.events().is_empty());
    }
    // The same command again and again (its stamp stays put): missing from the first repeat.
    for age in 3..=7 {
        let f = r.step_with(Some((id("ctl-a"), age, [0.9; 4])));
        assert_eq!(f.status & STATUS_FAILSAFE, 0, "repeat {}", age - 2);
        assert_eq!(
            f.command,
            [0.1 + 0.01 * 49.0; 4],
            "the last fresh command is held"
        );
    }
    let f = r.step_with(Some((id("ctl-a"), 8, [0.9; 4])));
    assert_eq!(f.status & STATUS_FAILSAFE, STATUS_FAILSAFE);
    assert_eq!(
        r.events(),
        vec![NodeEvent::FailSafeEnter {
            token_lost: false,
            missing_ticks: 6
        }]
    );
}

#[test]
fn token_loss_engages_failsafe_and_a_restarted_controller_resumes() {
    let mut r = Rig::mr_commanded(5, 0.6);
    r.node.on_liveliness(id("someone-else"), false, None);
    assert!(r.node.must_wait_for(MsgKind::Command));
    r.node.on_liveliness(id("ctl-a"), false, None);
    assert!(
        !r.node.must_wait_for(MsgKind::Command),
        "stop waiting as soon as the token is gone"
    );
    // The last command in flight (stamped before the loss was seen) does not count.
    let f = r.step(0.6);
    assert!(f.status & STATUS_FAILSAFE != 0);
    assert_eq!(
        r.events(),
        vec![NodeEvent::FailSafeEnter {
            token_lost: true,
            missing_ticks: 1
        }]
    );
    r.step_with(None);
    // A restarted controller with the same id: its fresh commands bring it back.
    let f = r.step(0.3);
    assert_eq!((f.status, f.command), (0, [0.3; 4]));
    assert_eq!(r.events(), vec![NodeEvent::FailSafeExit]);
    assert!(r.node.must_wait_for(MsgKind::Command));
}

/// Seen in CI: the restarted controller's token appeared before its first command, and the
/// dead process's last command (still the shell's newest) ended the fail-safe a few ticks
/// before the new process joined; the watchdog then never saw a gap.
#[test]
fn a_returning_token_does_not_revive_the_dead_process_command() {
    let mut r = Rig::mr_commanded(5, 0.6);
    r.node.on_liveliness(id("ctl-a"), false, None);
    let stale = |r: &mut Rig, age| r.step_with(Some((id("ctl-a"), age, [0.9; 4])));
    let safe = stale(&mut r, 1);
    assert!(safe.status & STATUS_FAILSAFE != 0);
    assert_ne!(safe.command, [0.9; 4]);
    r.node.on_liveliness(id("ctl-a"), true, None);
    for age in 2..5 {
        let f = stale(&mut r, age);
        assert_eq!(
            (f.status, f.command),
            (safe.status, safe.command),
            "age {age}"
        );
    }
    let f = r.step(0.3);
    assert_eq!((f.status, f.command), (0, [0.3; 4]));
    assert_eq!(r.events(), vec![NodeEvent::FailSafeExit]);
}

/// Realtime: a damper that lags behind when its controller dies can still be handed that
/// controller's commands stamped past its own last tick; the wall clock's tick at the loss
/// bounds every stamp the dead process can have sent.
#[test]
fn a_lagging_damper_takes_no_command_stamped_before_the_wall_clock_loss() {
    let mut r = Rig::mr_commanded(5, 0.6);
    // Seen when the damper's last tick is 5 and the wall clock is at tick 8.
    r.node.on_liveliness(id("ctl-a"), false, Some(8));
    let dead = |r: &mut Rig, age| r.step_with(Some((id("ctl-a"), age, [0.9; 4])));
    assert!(
        dead(&mut r, 1).status & STATUS_FAILSAFE != 0,
        "tick 6, stamp 5"
    );
    // The new process's token; ticks 7 and 8 are handed the dead one's stamps 6 and 7.
    r.node.on_liveliness(id("ctl-a"), true, Some(9));
    for k in [7, 8] {
        assert!(dead(&mut r, 1).status & STATUS_FAILSAFE != 0, "tick {k}");
    }
    // Tick 10, handed the new process's first command, stamped 9: back.
    r.step_with(None);
    let f = r.step_with(Some((id("ctl-a"), 1, [0.3; 4])));
    assert_eq!((f.status, f.command), (0, [0.3; 4]));
    assert_eq!(r.events(), vec![NodeEvent::FailSafeExit]);
}

#[test]
fn clamping_is_counted_and_flagged() {
    let mut r = Rig::mr();
    let f = r.step_with(Some((id("ctl-a"), 1, [1.5, -0.2, 0.5, 1.0])));
    assert_eq!(f.command, [1.0, 0.0, 0.5, 1.0]);
    assert_eq!(f.status, STATUS_CLAMPED);
    assert_eq!(r.events(), vec![NodeEvent::CommandClamped { count: 2 }]);
    let f = r.step_with(Some((id("ctl-a"), 1, [2.0, 0.0, 0.0, 0.0])));
    assert_eq!(f.status, STATUS_CLAMPED);
    assert!(r.events().is_empty(), "one event per run of clamped ticks");
    assert_eq!(r.step(0.5).status, 0);
    r.step_with(Some((id("ctl-a"), 1, [0.0, 0.0, 0.0, 7.0])));
    assert_eq!(r.events(), vec![NodeEvent::CommandClamped { count: 4 }]);
    assert_eq!(r.node.clamped_total(), 4);
    // Non-finite values make the message count as missing: the last command is held.
    let f = r.step_with(Some((id("ctl-a"), 1, [f64::NAN, 0.2, 0.2, 0.2])));
    assert_eq!(f.command, [0.0, 0.0, 0.0, 1.0]);
    assert_eq!(f.status, 0);
    assert_eq!(r.node.finish().unwrap()["clamped_values"].as_u64(), Some(4));
}

#[test]
fn commands_from_a_non_active_sender_are_ignored() {
    let mut r = Rig::mr();
    r.step(0.2);
    for _ in 0..6 {
        let f = r.step_with(Some((id("ctl-b"), 1, [0.9; 4])));
        assert_eq!(f.active, id("ctl-a"));
        if f.status & STATUS_FAILSAFE == 0 {
            assert_eq!(f.command, [0.2; 4]);
        }
    }
    assert!(
        r.node.in_failsafe(),
        "commands of another id count as missing"
    );
    assert_eq!(r.node.expected_sender(MsgKind::Command), Some(id("ctl-a")));
    assert_eq!(r.node.expected_sender(MsgKind::State), None);
}

#[test]
fn swap_at_a_tick() {
    let mut r = Rig::mr();
    for _ in 0..40 {
        r.step(0.2);
    }
    let ctx = TickCtx { tick: 41, dt: 1e-3 };
    let reply = r
        .node
        .admin(
            "active-controller",
            &serde_json::json!({"controller": "ctl-b", "at_tick": 50}),
            &ctx,
        )
        .unwrap();
    assert_eq!(reply["effective_tick"], 50);
    assert_eq!(reply["previous"], "ctl-a");
    assert_eq!(reply["pending"], true);
    while r.k < 48 {
        r.step(0.2);
        assert_eq!(r.node.expected_sender(MsgKind::Command), Some(id("ctl-a")));
    }
    r.step(0.2); // tick 49: afterwards the shell gathers tick 50's inputs from ctl-b
    assert_eq!(r.node.expected_sender(MsgKind::Command), Some(id("ctl-b")));
    let f = r.step_with(Some((id("ctl-b"), 1, [0.8; 4]))); // tick 50
    assert_eq!((f.active, f.command), (id("ctl-b"), [0.8; 4]));
    assert_eq!(
        r.events(),
        vec![NodeEvent::ControllerSwap {
            from: id("ctl-a"),
            to: id("ctl-b")
        }]
    );
    // ctl-a is now ignored.
    let f = r.step_with(Some((id("ctl-a"), 1, [0.1; 4])));
    assert_eq!(f.command, [0.8; 4]);
    // Immediate swap (no at_tick) back to ctl-a, effective at the call's tick.
    let ctx = TickCtx {
        tick: r.k + 1,
        dt: 1e-3,
    };
    let reply = r
        .node
        .admin(
            "active-controller",
            &serde_json::json!({"controller": "ctl-a"}),
            &ctx,
        )
        .unwrap();
    assert_eq!(
        (reply["effective_tick"].as_u64(), reply["pending"].as_bool()),
        (Some(ctx.tick), Some(false))
    );
    assert_eq!(r.node.expected_sender(MsgKind::Command), Some(id("ctl-a")));
    assert_eq!(r.step(0.3).command, [0.3; 4]);
    assert_eq!(
        r.node.finish().unwrap()["controller_swaps"].as_u64(),
        Some(2)
    );
}

#[test]
fn swap_to_a_controller_whose_token_is_gone() {
    let mut r = Rig::mr();
    r.step(0.2);
    r.node.on_liveliness(id("ctl-b"), false, None);
    let ctx = TickCtx { tick: 2, dt: 1e-3 };
    r.node
        .admin(
            "active-controller",
            &serde_json::json!({"controller": "ctl-b"}),
            &ctx,
        )
        .unwrap();
    assert!(!r.node.must_wait_for(MsgKind::Command));
    r.step_with(None);
    assert!(r.events().contains(&NodeEvent::FailSafeEnter {
        token_lost: true,
        missing_ticks: 1
    }));
}

#[test]
fn admin_errors() {
    let mut r = Rig::mr();
    let ctx = TickCtx { tick: 1, dt: 1e-3 };
    for (what, req) in [
        ("strategy", serde_json::json!({"controller": "x"})),
        ("active-controller", serde_json::json!({})),
        (
            "active-controller",
            serde_json::json!({"controller": "has space"}),
        ),
        (
            "active-controller",
            serde_json::json!({"controller": "ok", "at_tick": -3}),
        ),
    ] {
        assert!(
            matches!(r.node.admin(what, &req, &ctx), Err(NodeError::Admin(_))),
            "{what} {req}"
        );
    }
    assert_eq!(r.node.active(), id("ctl-a"));
}

#[test]
fn passive_model_ignores_commands() {
    let mut a = Rig::new(DamperModelConfig::default());
    let mut b = Rig::new(DamperModelConfig::default());
    for _ in 0..100 {
        let (fa, fb) = (a.step(0.0), b.step(1.0));
        assert_eq!(fa.force, fb.force);
        assert_eq!(fb.command, [1.0; 4]);
    }
    assert!(a.out.force.unwrap().force[0].abs() > 100.0);
}

#[test]
fn mr_force_follows_the_command() {
    let (mut lo, mut hi) = (Rig::mr(), Rig::mr());
    let (mut elo, mut ehi) = (0.0, 0.0);
    for _ in 0..1000 {
        let (fl, fh) = (lo.step(0.0), hi.step(1.0));
        elo += fl.force[0].abs();
        ehi += fh.force[0].abs();
    }
    assert!(ehi > 2.0 * elo, "{ehi} vs {elo}");
}

#[test]
fn step_allocates_nothing() {
    let mut r = Rig::mr();
    let ctx = TickCtx { tick: 0, dt: 1e-3 };
    r.node
        .admin(
            "active-controller",
            &serde_json::json!({"controller": "ctl-a", "at_tick": 500}),
            &ctx,
        )
        .unwrap();
    let before = allocations();
    for k in 0..1000 {
        match k % 100 {
            0..=9 => r.step_with(None),
            10 => r.step_with(Some((id("ctl-a"), 1, [3.0; 4]))),
            _ => r.step(0.5),
        };
    }
    r.node.on_liveliness(id("ctl-a"), false, None);
    r.step(0.5);
    r.step(0.5);
    assert_eq!(allocations() - before, 0);
}

#[test]
fn config_serde() {
    let m: DamperModelConfig = serde_json::from_str(
        r#"{"model": "mr", "scale": 5.0, "substep_us": 100, "static_preload": "include",
            "params": {"A": 250.0}, "command_map": {"i_max": 2.0}}"#,
    )
    .unwrap();
    let DamperModelConfig::Mr(c) = &m else {
        panic!("{m:?}")
    };
    assert_eq!(
        (
            c.scale,
            c.substep_us(),
            c.params.a,
            c.params.c0a,
            c.command_map.i_max
        ),
        (5.0, 100.0, 250.0, 2100.0, 2.0)
    );
    let m: DamperModelConfig = serde_json::from_str(r#"{"model": "mr"}"#).unwrap();
    assert_eq!(m, DamperModelConfig::Mr(MrConfig::default()));
    let m: DamperModelConfig = serde_json::from_str(r#"{"model": "passive"}"#).unwrap();
    assert_eq!(m, DamperModelConfig::default());
    assert!(serde_json::from_str::<DamperModelConfig>(r#"{"model": "mr", "sclae": 5}"#).is_err());
    assert!(
        serde_json::from_str::<DamperModelConfig>(r#"{"model": "mr", "scheme": "euler"}"#).is_err()
    );
    // Bad values are refused by the node with the reason.
    let bad = DamperConfig {
        model: DamperModelConfig::Mr(MrConfig {
            scale: -1.0,
            ..Default::default()
        }),
        ..Default::default()
    };
    assert!(matches!(DamperNode::new(&bad), Err(NodeError::Config(m)) if m.contains("scale")));
    let bad = DamperConfig {
        failsafe_command: CommandValue::Amps(4.0),
        ..Default::default()
    };
    assert!(matches!(DamperNode::new(&bad), Err(NodeError::Config(m)) if m.contains("outside")));
}

/// A controller stub that publishes a constant command.
struct ConstController(f64);

impl Node for ConstController {
    fn kind(&self) -> &'static str {
        "controller"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Command]
    }
    fn init(&mut self, _: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        out.command = Some(DamperCommand {
            command: [self.0; 4],
        });
        Ok(())
    }
    fn step(&mut self, _: &TickCtx, _: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        out.command = Some(DamperCommand {
            command: [self.0; 4],
        });
        Ok(())
    }
}

/// A plant stub that records the forces it receives (tick, force message).
struct Probe(Arc<Mutex<Vec<(u64, DamperForce)>>>);

impl Node for Probe {
    fn kind(&self) -> &'static str {
        "plant"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Force]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::State]
    }
    fn init(&mut self, _: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        out.state = Some(PlantState::default());
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        if let (Some(f), Ok(mut v)) = (inbox.force, self.0.lock()) {
            v.push((f.tick, f.body));
        }
        let t = ctx.t();
        let w = 2.0 * std::f64::consts::PI * 2.0;
        out.state = Some(PlantState {
            stroke: [0.01 * (w * t).sin(); 4],
            stroke_rate: [0.01 * w * (w * t).cos(); 4],
            ..Default::default()
        });
        Ok(())
    }
}

#[test]
fn live_swap_in_the_inprocess_scheduler() {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let damper = DamperNode::new(&DamperConfig {
        model: DamperModelConfig::Mr(MrConfig::default()),
        active: id("ctl-a"),
        ..Default::default()
    })
    .unwrap();
    let mut nodes = vec![
        InprocNode {
            name: "plant".into(),
            sender: id("plant"),
            node: Box::new(Probe(seen.clone())),
            sources: vec![(MsgKind::Force, vec![1])],
        },
        InprocNode {
            name: "damper".into(),
            sender: id("damper"),
            node: Box::new(damper),
            sources: vec![(MsgKind::State, vec![0]), (MsgKind::Command, vec![2, 3])],
        },
        InprocNode {
            name: "ctl-a".into(),
            sender: id("ctl-a"),
            node: Box::new(ConstController(0.2)),
            sources: vec![],
        },
        InprocNode {
            name: "ctl-b".into(),
            sender: id("ctl-b"),
            node: Box::new(ConstController(0.9)),
            sources: vec![],
        },
    ];
    let admin = [ScheduledAdmin {
        tick: 100,
        node: 1,
        what: "active-controller".into(),
        request: serde_json::json!({"controller": "ctl-b"}),
    }];
    let mut events = Vec::new();
    let clock = RunClock {
        dt: 1e-3,
        end_tick: 200,
    };
    run(
        &mut nodes,
        clock,
        &admin,
        &mut |e| events.push(e.clone()),
        &mut |_| {},
    )
    .unwrap();
    let seen = seen.lock().unwrap();
    for (tick, f) in seen.iter() {
        let want = match tick {
            0 => (id("ctl-a"), 0.25 / 3.0), // init: the fail-safe level until a command arrives
            1..=99 => (id("ctl-a"), 0.2),
            _ => (id("ctl-b"), 0.9),
        };
        assert_eq!((f.active, f.command[0]), want, "force stamped {tick}");
        assert_eq!(f.status & STATUS_FAILSAFE, 0);
    }
    let swaps: Vec<_> = events.iter().filter(|e| e.node == "damper").collect();
    assert_eq!(swaps.len(), 1);
    assert_eq!(swaps[0].tick, 100);
}
