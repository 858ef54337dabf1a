//! No strategy allocates in `command`, and neither does the controller node's `step`:
//! counted with a wrapping global allocator (per thread, so the harness's threads do not
//! interfere).

use railcosim_controller::{ControllerNode, StrategyConfig, StrategyInput, STRATEGY_NAMES};
use railcosim_msgs::{DamperForce, PlantState, SenderId};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use railcosim_test_support::alloc::{allocations, CountingAlloc};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn states() -> Vec<(PlantState, DamperForce)> {
    (0..500)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let w = 2.0 * std::f64::consts::PI;
            let s = PlantState {
                t,
                stroke: [0.01 * (w * t).sin(); 4],
                stroke_rate: [0.06 * (7.0 * w * t).cos(), -0.05, 0.04 * (w * t).sin(), 0.0],
                body_velocity: [0.05 * (w * t).cos(), 0.03, -0.02, 0.0],
                body_acc: [-0.3 * (w * t).sin(); 4],
                body_disp: [0.01 * (w * t).sin(); 4],
                bogie_velocity: [0.02 * (3.0 * w * t).cos(); 4],
                ..Default::default()
            };
            let f = DamperForce {
                force: [3000.0 * (7.0 * w * t).cos(), -1500.0, 800.0, 0.0],
                ..Default::default()
            };
            (s, f)
        })
        .collect()
}

#[test]
fn strategies_and_the_node_step_allocate_nothing() {
    let data = states();
    for name in STRATEGY_NAMES {
        let mut cfgs = vec![StrategyConfig::defaults(name).unwrap()];
        if name == "clipped-optimal" {
            cfgs.push(
                serde_json::from_str(r#"{"strategy": "clipped-optimal", "desired": "lqr"}"#)
                    .unwrap(),
            );
        }
        if matches!(
            name,
            "pi" | "pid" | "skyhook-continuous" | "hybrid" | "groundhook"
        ) {
            for r in ["clipped", "inverse-anfis"] {
                cfgs.push(
                    serde_json::from_value(serde_json::json!({"strategy": name, "realise": r}))
                        .unwrap(),
                );
            }
        }
        for cfg in cfgs {
            let mut s = cfg.build().unwrap();
            let input = |k: usize| StrategyInput {
                dt: 1e-3,
                state: &data[k].0,
                force: Some(&data[k].1),
            };
            s.command(&input(0));
            s.take_over(&[0.2; 4]);
            let before = allocations();
            let mut acc = 0.0;
            for k in 0..data.len() {
                let c = s.command(&input(k));
                assert!(c.iter().all(|v| (0.0..=1.0).contains(v)), "{cfg:?}: {c:?}");
                acc += c[0];
            }
            assert_eq!(allocations() - before, 0, "{cfg:?} allocated in command");
            std::hint::black_box(acc);
        }
    }
    // The node's step, strategy swap aside, allocates nothing either.
    let mut node = ControllerNode::new(&StrategyConfig::defaults("sa-c").unwrap()).unwrap();
    let mut out = Outbox::default();
    node.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    let plant = SenderId::new("plant").unwrap();
    let damper = SenderId::new("damper").unwrap();
    let before = allocations();
    for (k, (s, f)) in data.iter().enumerate() {
        let inbox = Inbox {
            state: Some(Stamped {
                tick: k as u64,
                sender: plant,
                stale: false,
                body: *s,
            }),
            force: Some(Stamped {
                tick: k as u64,
                sender: damper,
                stale: false,
                body: *f,
            }),
            ..Default::default()
        };
        out.clear();
        node.step(
            &TickCtx {
                tick: k as u64 + 1,
                dt: 1e-3,
            },
            &inbox,
            &mut out,
        )
        .unwrap();
    }
    assert_eq!(allocations() - before, 0, "ControllerNode::step allocated");
}
