//! Model-level acceptance tests: golden values (docs/damper-and-control.md §1.2) through [`hysteresis`], exact
//! scaling, dissipation, the choice of S, and the integration error of every scheme against
//! a 1 µs RK4 reference.

use crate::hysteresis::{hysteresis, HysteresisOptions};
use crate::integrate::{Integrator, Scheme};
use crate::mr::{MrConfig, StaticPreload};
use crate::node::{DamperConfig, DamperModelConfig, DamperNode};
use crate::passive::SineDamper;
use crate::spencer::{SpencerParams, SpencerState};
use railcosim_msgs::command_map::CommandValue;
use railcosim_msgs::{DamperCommand, PlantState, SenderId};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use std::f64::consts::PI;

/// Spencer 1997 at 2.5 Hz / 15 mm, docs/damper-and-control.md §1.2: (V, F_max, F_min, F(v_max), F(v_min), E).
const GOLDEN: [(f64, f64, f64, f64, f64, f64); 4] = [
    (0.0, 478.1, -622.1, 473.2, -617.1, 26.77),
    (0.75, 839.8, -983.8, 835.9, -979.8, 47.82),
    (1.5, 1196.2, -1340.0, 1193.0, -1336.9, 68.49),
    (2.25, 1547.4, -1691.2, 1544.9, -1688.6, 88.74),
];

fn rel(a: f64, b: f64) -> f64 {
    100.0 * (a - b).abs() / b.abs()
}

fn check_golden(opts: &HysteresisOptions) {
    let r = hysteresis(opts).unwrap();
    println!("{r}");
    for (c, g) in r.curves.iter().zip(GOLDEN) {
        assert_eq!(c.volts, g.0);
        let errs = [
            rel(c.f_max, g.1),
            rel(c.f_min, g.2),
            rel(c.f_at_v_max, g.3),
            rel(c.f_at_v_min, g.4),
            rel(c.energy, g.5),
        ];
        println!(
            "golden {} V (sample {} ms): F_max {:.4} %, F_min {:.4} %, F(v_max) {:.4} %, F(v_min) {:.4} %, energy {:.4} %",
            g.0,
            opts.sample_dt * 1e3,
            errs[0],
            errs[1],
            errs[2],
            errs[3],
            errs[4]
        );
        assert!(errs.iter().all(|&e| e < 0.5), "{} V: {errs:?}", g.0);
    }
}

#[test]
fn golden_values_through_hysteresis() {
    check_golden(&HysteresisOptions::default());
}

#[test]
fn golden_values_with_the_vehicle_step() {
    // 1 ms samples: four 250 µs exponential sub-steps per sample, as in the co-simulation.
    check_golden(&HysteresisOptions {
        sample_dt: 1e-3,
        ..Default::default()
    });
}

#[test]
fn force_scales_exactly_and_dissipates() {
    let base = HysteresisOptions {
        commands: (0..=8)
            .map(|i| CommandValue::Normalised(i as f64 / 8.0))
            .collect(),
        ..Default::default()
    };
    for opts in [
        base.clone(),
        HysteresisOptions {
            commands: base.commands.clone(),
            ..HysteresisOptions::paper_fig15()
        },
    ] {
        let r1 = hysteresis(&opts).unwrap();
        let r6 = hysteresis(&HysteresisOptions {
            mr: MrConfig {
                scale: 6.0,
                ..opts.mr
            },
            ..opts.clone()
        })
        .unwrap();
        for (a, b) in r1.curves.iter().zip(&r6.curves) {
            assert!(a.energy > 0.0, "{}: energy {}", a.label, a.energy);
            for (fa, fb) in a.force.iter().zip(&b.force) {
                assert!(
                    (fb - 6.0 * fa).abs() <= 1e-9 * fa.abs().max(1.0),
                    "{fa} vs {fb}"
                );
            }
            assert!((b.energy / a.energy - 6.0).abs() < 1e-9);
        }
        // More field, more force and more energy.
        for w in r1.curves.windows(2) {
            assert!(w[1].energy > w[0].energy && w[1].f_max > w[0].f_max);
        }
    }
}

#[test]
fn default_scale_brackets_the_passive_damper() {
    // At S = 6 (preload removed), 0 V is softer and 2.25 V stiffer than the passive
    // secondary damper over 0.05-0.3 m/s, at carbody and bogie frequencies.
    let passive = SineDamper::SECONDARY_VERTICAL;
    for f in [1.0, 2.0, 5.0] {
        for v in [0.05, 0.1, 0.2, 0.3] {
            let opts = HysteresisOptions {
                amplitude: v / (2.0 * PI * f),
                frequency: f,
                commands: vec![CommandValue::Normalised(0.0), CommandValue::Normalised(1.0)],
                mr: MrConfig::default(),
                cycles: 3,
                sample_dt: 1e-3,
            };
            let r = hysteresis(&opts).unwrap();
            let p = passive.force(v);
            let (lo, hi) = (r.curves[0].f_max, r.curves[1].f_max);
            println!("S = 6, {f} Hz, {v} m/s: 0 V {lo:.0} N < passive {p:.0} N < 2.25 V {hi:.0} N");
            assert!(lo < p && p < hi);
        }
    }
}

/// Steady-state force error [% of peak] of `candidate` under the analytic stroke, output
/// every 1 ms tick, against RK4 at 1 µs. Infinite if the candidate diverges.
fn analytic_error(
    p: &SpencerParams,
    candidate: &Integrator,
    amp: f64,
    freq: f64,
    volts: f64,
) -> f64 {
    let reference = Integrator::new(*p, Scheme::Rk4, 1.0).unwrap();
    let dt = 1e-3;
    let (rp, cp) = (reference.plan(dt), candidate.plan(dt));
    let w = 2.0 * PI * freq;
    let ticks = (3.0 / freq / dt).round() as u64;
    let settle = ticks / 3;
    let (mut sr, mut sc) = (
        SpencerState {
            u: volts,
            ..Default::default()
        },
        SpencerState {
            u: volts,
            ..Default::default()
        },
    );
    let (mut emax, mut peak) = (0.0f64, 0.0f64);
    let preload = p.static_preload();
    for k in 0..ticks {
        let t0 = k as f64 * dt;
        let m = |tau: f64| {
            (
                amp * (w * (t0 + tau)).sin(),
                amp * w * (w * (t0 + tau)).cos(),
            )
        };
        reference.advance(&rp, &mut sr, volts, &m);
        candidate.advance(&cp, &mut sc, volts, &m);
        let (x, v) = m(dt);
        let (fr, fc) = (p.force(&sr, x, v) - preload, p.force(&sc, x, v) - preload);
        if !fc.is_finite() || fc.abs() > 1e9 {
            return f64::INFINITY;
        }
        if k >= settle {
            emax = emax.max((fc - fr).abs());
            peak = peak.max(fr.abs());
        }
    }
    100.0 * emax / peak
}

/// The same through the damper node: the plant states at the ticks are the analytic stroke,
/// the node extrapolates them (cubic Hermite) and outputs F(t_k) at tick k.
fn node_error(cfg: MrConfig, amp: f64, freq: f64, command: f64) -> f64 {
    let ctl = SenderId::new("controller").unwrap();
    let plant = SenderId::new("plant").unwrap();
    let mut node = DamperNode::new(&DamperConfig {
        model: DamperModelConfig::Mr(cfg),
        active: ctl,
        failsafe_command: CommandValue::Normalised(command),
        ..Default::default()
    })
    .unwrap();
    let p = cfg.params.scaled(cfg.scale);
    let reference = Integrator::new(p, Scheme::Rk4, 1.0).unwrap();
    let dt = 1e-3;
    let rp = reference.plan(dt);
    let volts = 2.25 * command;
    let w = 2.0 * PI * freq;
    let ticks = (3.0 / freq / dt).round() as u64;
    let mut sr = SpencerState {
        u: volts,
        ..Default::default()
    };
    let mut out = Outbox::default();
    node.init(&TickCtx { tick: 0, dt }, &mut out).unwrap();
    let mut inbox = Inbox::default();
    let (mut emax, mut peak) = (0.0f64, 0.0f64);
    for k in 1..=ticks {
        let t0 = (k - 1) as f64 * dt;
        let m = |tau: f64| {
            (
                amp * (w * (t0 + tau)).sin(),
                amp * w * (w * (t0 + tau)).cos(),
            )
        };
        reference.advance(&rp, &mut sr, volts, &m);
        let (x, v) = m(dt);
        let fr = p.force(&sr, x, v) - p.static_preload();
        let (x0, v0) = m(0.0);
        let state = PlantState {
            stroke: [x0; 4],
            stroke_rate: [v0; 4],
            ..Default::default()
        };
        inbox.state = Some(Stamped {
            tick: k - 1,
            sender: plant,
            stale: false,
            body: state,
        });
        inbox.command = Some(Stamped {
            tick: k - 1,
            sender: ctl,
            stale: false,
            body: DamperCommand {
                command: [command; 4],
            },
        });
        out.clear();
        node.step(&TickCtx { tick: k, dt }, &inbox, &mut out)
            .unwrap();
        let fc = out.force.map(|f| f.force[0]).unwrap_or(f64::NAN);
        if k >= ticks / 3 {
            emax = emax.max((fc - fr).abs());
            peak = peak.max(fr.abs());
        }
    }
    100.0 * emax / peak
}

fn fmt_err(e: f64) -> String {
    if e.is_finite() {
        format!("{e:.3e} %")
    } else {
        "diverges".to_owned()
    }
}

#[test]
fn integration_error_against_1us_reference() {
    let p = SpencerParams::default();
    let cases = [(0.00635, 10.0), (0.015, 2.5)];
    let commands = [0.0, 0.5, 1.0];
    for (amp, freq) in cases {
        for c in commands {
            let volts = 2.25 * c;
            let mut line = format!("{freq} Hz / {:.2} mm, {volts} V:", amp * 1e3);
            for us in [1000.0, 500.0, 250.0, 100.0, 50.0, 20.0] {
                let e = analytic_error(
                    &p,
                    &Integrator::unchecked(p, Scheme::Rk4, us),
                    amp,
                    freq,
                    volts,
                );
                line += &format!(" RK4 {us} us {};", fmt_err(e));
                if us == 1000.0 {
                    assert!(e > 100.0, "RK4 at 1 ms should be useless, got {e} %");
                }
                if us <= 50.0 {
                    assert!(e < 0.5, "RK4 {us} us: {e} %");
                }
            }
            for us in [1000.0, 500.0, 250.0, 100.0] {
                let e = analytic_error(
                    &p,
                    &Integrator::new(p, Scheme::Exponential, us).unwrap(),
                    amp,
                    freq,
                    volts,
                );
                line += &format!(" exponential {us} us {};", fmt_err(e));
                if us <= 250.0 {
                    assert!(e < 0.5, "exponential {us} us: {e} %");
                }
            }
            let cfg = MrConfig::default();
            let e = node_error(cfg, amp, freq, c);
            line += &format!(
                " node (exponential 250 us, Hermite extrapolation, S = 6) {};",
                fmt_err(e)
            );
            assert!(e < 0.5, "node path: {e} %");
            let e = node_error(
                MrConfig {
                    scheme: Scheme::Rk4,
                    substep_us: Some(50.0),
                    ..cfg
                },
                amp,
                freq,
                c,
            );
            line += &format!(" node (RK4 50 us) {}", fmt_err(e));
            assert!(e < 0.5, "node path RK4: {e} %");
            println!("{line}");
        }
    }
}

#[test]
fn command_changes_are_followed_accurately() {
    // A command switching 0 -> 1 -> 0.2 every 30 ms at 10 Hz / 6.35 mm: the u-filter and
    // the sub-step mean coefficients stay within 0.5 % of the 1 µs reference.
    let p = SpencerParams::default().scaled(6.0);
    let reference = Integrator::new(p, Scheme::Rk4, 1.0).unwrap();
    let cand = Integrator::new(p, Scheme::Exponential, 250.0).unwrap();
    let dt = 1e-3;
    let (rp, cp) = (reference.plan(dt), cand.plan(dt));
    let w = 2.0 * PI * 10.0;
    let (mut sr, mut sc) = (SpencerState::default(), SpencerState::default());
    let (mut emax, mut peak) = (0.0f64, 0.0f64);
    for k in 0..400u64 {
        let volts = 2.25 * [0.0, 1.0, 0.2][((k / 30) % 3) as usize];
        let t0 = k as f64 * dt;
        let m = |tau: f64| {
            (
                0.00635 * (w * (t0 + tau)).sin(),
                0.00635 * w * (w * (t0 + tau)).cos(),
            )
        };
        reference.advance(&rp, &mut sr, volts, &m);
        cand.advance(&cp, &mut sc, volts, &m);
        let (x, v) = m(dt);
        emax = emax.max((p.force(&sr, x, v) - p.force(&sc, x, v)).abs());
        peak = peak.max((p.force(&sr, x, v) - p.static_preload()).abs());
    }
    println!("switching command: {:.3} %", 100.0 * emax / peak);
    assert!(100.0 * emax / peak < 0.5);
}

#[test]
fn preload_policy() {
    let opts = HysteresisOptions {
        mr: MrConfig {
            static_preload: StaticPreload::Remove,
            ..MrConfig::spencer_1997()
        },
        ..Default::default()
    };
    let r = hysteresis(&opts).unwrap();
    for (c, g) in r.curves.iter().zip(GOLDEN) {
        // Removing k1 (0 − x0) shifts the loop by +71.5 N: symmetric peaks.
        assert!((c.f_max - (g.1 + 71.5)).abs() < 1.0 && (c.f_min - (g.2 + 71.5)).abs() < 1.0);
    }
}

#[test]
fn exponential_scheme_handles_n1_and_unequal_shape_parameters() {
    let base = SpencerParams::default();
    for p in [
        SpencerParams {
            n: 1.0,
            a: 1.2,
            beta: 300.0,
            gamma: 300.0,
            ..base
        },
        SpencerParams {
            n: 1.0,
            a: 1.2,
            beta: 450.0,
            gamma: 150.0,
            ..base
        },
        SpencerParams {
            beta: 5.0e6,
            gamma: 2.26e6,
            ..base
        },
        SpencerParams {
            beta: 2.26e6,
            gamma: 5.0e6,
            ..base
        },
    ] {
        let cand = Integrator::new(p, Scheme::Exponential, 250.0).unwrap();
        for volts in [0.0, 2.25] {
            let e = analytic_error(&p, &cand, 0.00635, 10.0, volts);
            println!(
                "n = {}, beta = {}, gamma = {}, {volts} V: {e:.3e} %",
                p.n, p.beta, p.gamma
            );
            assert!(e < 0.5, "{p:?} {volts} V: {e} %");
        }
    }
}
