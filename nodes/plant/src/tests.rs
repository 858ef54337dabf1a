//! Acceptance tests of the 23-DOF vehicle against the spec (docs/vehicle-model.md §6) and of its
//! plant node.

use crate::critical_speed::critical_speed;
use crate::linear::linearise;
use crate::modes::ModesReport;
use crate::node::{PlantModelConfig, PlantNode};
use crate::vehicle::geometry::{
    bogie_dof, wheelset_dof, NDOF, NSTATE, PHI_C, PSI_C, THETA_C, Y_C, Z_C,
};
use crate::vehicle::model::rk4;
use crate::vehicle::{DamperMode, TrackInput, VehicleError, VehicleModel, VehicleParams};
use railcosim_msgs::{DamperForce, RailSample, SenderId, TrackIrregularity, CORNERS, STAGES};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, Stamped, TickCtx};
use std::f64::consts::PI;

const DT: f64 = 1e-3;

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

fn vehicle_cfg(mode: DamperMode) -> PlantModelConfig {
    PlantModelConfig::Vehicle {
        substeps: 1,
        damper_mode: mode,
        conicity: None,
        params: Box::default(),
        initial: Default::default(),
    }
}

/// Eq. 19 (docs/vehicle-model.md §4.1), re-implemented here: Z(x) = (4A/pi)[cos(W x)/3 - cos(2W x)/15
/// + cos(3W x)/35], W = 2 pi / 25 m, with a linear fade-in over the first 50 m of travel.
fn eq19(a: f64, x: f64, travelled: f64) -> (f64, f64) {
    let w = 2.0 * PI / 25.0;
    let c = 4.0 * a / PI;
    let z = c * ((w * x).cos() / 3.0 - (2.0 * w * x).cos() / 15.0 + (3.0 * w * x).cos() / 35.0);
    let dz = c
        * w
        * (-(w * x).sin() / 3.0 + 2.0 * (2.0 * w * x).sin() / 15.0
            - 3.0 * (3.0 * w * x).sin() / 35.0);
    let fade = 50.0;
    if travelled >= fade {
        (z, dz)
    } else if travelled <= 0.0 {
        (0.0, 0.0)
    } else {
        (z * travelled / fade, dz * travelled / fade + z / fade)
    }
}

/// Track message over [t, t + dt]: wheelset j at x = x0 + V t - l_j, l = (0, 2.56, 14.90,
/// 17.46) m, x0 = l_4, both rails the same.
fn eq19_msg(t: f64, v: f64, a: f64) -> TrackIrregularity {
    const L: [f64; 4] = [0.0, 2.56, 14.90, 17.46];
    let mut m = TrackIrregularity {
        t,
        dt: DT,
        speed: v,
        ..Default::default()
    };
    for (j, st) in m.wheelset.iter_mut().enumerate() {
        for (s, r) in st.iter_mut().enumerate().take(STAGES) {
            let travelled = v * (t + 0.5 * DT * s as f64) - L[j];
            let (z, dz) = eq19(a, L[3] + travelled, travelled);
            *r = RailSample {
                z_left: z,
                z_right: z,
                dz_left: v * dz,
                dz_right: v * dz,
                ..Default::default()
            };
        }
    }
    m
}

fn stamped<T>(k: u64, body: T) -> Stamped<T> {
    Stamped {
        tick: k,
        sender: SenderId::default(),
        stale: false,
        body,
    }
}

#[test]
fn carbody_and_bogie_modes_match_spec_table() {
    // docs/vehicle-model.md §6.2 at 300 km/h, lambda = 0.10, kappa = 1: compared on f_n (the table's
    // undamped column; bounce 1.066 is the bold anchor).
    let r = ModesReport::new(&VehicleParams::default(), 300.0 / 3.6).unwrap();
    for (name, f_n, zeta, tol) in [
        ("carbody lower sway", 0.394, 0.072, 0.02),
        ("carbody yaw", 0.83, 0.33, 0.02),
        ("carbody bounce", 1.066, 0.073, 0.02),
        ("carbody upper sway", 1.21, 0.26, 0.02),
        ("carbody pitch", 1.537, 0.104, 0.02),
        ("bogie bounce (in-phase)", 7.05, 0.48, 0.03),
        ("bogie bounce (anti-phase)", 7.14, 0.50, 0.03),
    ] {
        let m = r
            .find(name)
            .unwrap_or_else(|| panic!("no {name} mode in\n{r}"));
        assert!(
            rel(m.f_n_hz, f_n) < tol,
            "{name}: f_n {} vs {f_n}\n{r}",
            m.f_n_hz
        );
        assert!(
            (m.zeta - zeta).abs() < 0.01,
            "{name}: zeta {} vs {zeta}",
            m.zeta
        );
    }
    // Damped frequencies of the table too, and the roll centres of the sway modes.
    let lower = r.find("carbody lower sway").unwrap();
    assert!(rel(lower.f_d_hz, 0.393) < 0.02);
    assert!((lower.roll_centre_m.unwrap() + 0.63).abs() < 0.05);
    assert!((r.find("carbody upper sway").unwrap().roll_centre_m.unwrap() - 2.6).abs() < 0.1);
    assert!(rel(r.find("carbody bounce").unwrap().f_d_hz, 1.063) < 0.02);
    assert!(rel(r.find("bogie pitch").unwrap().f_n_hz, 8.44) < 0.03);
    assert!(rel(r.find("bogie roll").unwrap().f_n_hz, 7.34) < 0.03);
    assert!(rel(r.find("bogie lateral").unwrap().f_n_hz, 14.7) < 0.03);
    assert!(rel(r.find("wheelset yaw").unwrap().f_n_hz, 37.4) < 0.03);
    assert!(rel(r.find("bogie yaw").unwrap().f_n_hz, 49.3) < 0.03);
    let kin = r.find("kinematic").unwrap();
    assert!(
        rel(kin.f_d_hz, 3.47) < 0.03 && (kin.zeta - 0.048).abs() < 0.01,
        "{r}"
    );
    // Carbody modes are speed-independent from 120 to 300 km/h.
    let r120 = ModesReport::new(&VehicleParams::default(), 120.0 / 3.6).unwrap();
    assert!(rel(r120.find("carbody bounce").unwrap().f_n_hz, 1.066) < 0.01);
    assert!(rel(r120.find("carbody lower sway").unwrap().f_n_hz, 0.394) < 0.01);
    // The report prints and serialises.
    assert!(r.to_string().contains("carbody bounce"));
}

#[test]
fn critical_speeds_match_spec_table() {
    for (lambda, v, f) in [(0.10, 348.0, 3.81), (0.20, 285.0, 4.98)] {
        let p = VehicleParams {
            wheel_rail: crate::vehicle::WheelRailParams {
                lambda,
                ..Default::default()
            },
            ..Default::default()
        };
        let c = critical_speed(&p, Some(1.0)).unwrap();
        assert!(rel(c.v_kmh, v) < 0.03, "lambda {lambda}: {c}");
        assert!(rel(c.hunting_freq_hz, f) < 0.05, "lambda {lambda}: {c}");
        assert_eq!(c.mode, "kinematic");
        // Just below V_crit every oscillatory mode is damped, just above one is not.
        let below = crate::modes::modes(&p, (c.v_kmh - 1.0) / 3.6).unwrap();
        assert!(below.iter().all(|m| m.re < 0.0));
        let above = crate::modes::modes(&p, (c.v_kmh + 1.0) / 3.6).unwrap();
        assert!(above.iter().any(|m| m.re > 0.0 && m.name == "kinematic"));
    }
}

#[test]
fn zero_input_keeps_the_vehicle_exactly_at_equilibrium() {
    let v = 250.0 / 3.6;
    for mode in [
        DamperMode::Replaces,
        DamperMode::Parallel,
        DamperMode::Internal,
    ] {
        let mut node = PlantNode::new(&vehicle_cfg(mode), v).unwrap();
        let mut out = Outbox::default();
        node.init(&TickCtx { tick: 0, dt: DT }, &mut out).unwrap();
        let inbox = Inbox {
            track: Some(stamped(
                0,
                TrackIrregularity {
                    dt: DT,
                    speed: v,
                    ..Default::default()
                },
            )),
            force: Some(stamped(0, DamperForce::default())),
            ..Default::default()
        };
        for k in 1..=2000 {
            out.clear();
            node.step(&TickCtx { tick: k, dt: DT }, &inbox, &mut out)
                .unwrap();
        }
        assert!(
            node.vehicle().unwrap().x.iter().all(|&x| x == 0.0),
            "{mode:?}"
        );
        let s = out.state.unwrap();
        assert_eq!(
            s,
            railcosim_msgs::PlantState {
                t: s.t,
                ..Default::default()
            }
        );
    }
}

/// RMS of the carbody CG vertical acceleration over [t_skip, t_end] for the nonlinear model
/// and its linearisation on the Eq. 19 input of amplitude `a`.
fn nonlinear_and_linear_rms(v: f64, a: f64, t_skip: f64, t_end: f64) -> (f64, f64) {
    let mut nl = VehicleModel::new(&VehicleParams::default(), v, DamperMode::Internal).unwrap();
    let lin = linearise(&nl);
    let mut xl = [0.0; NSTATE];
    let zero = [0.0; CORNERS];
    let geom_a = nl.params().geometry.a;
    let (mut s_nl, mut s_l, mut n) = (0.0, 0.0, 0usize);
    let ticks = (t_end / DT).round() as u64;
    for k in 0..ticks {
        let msg = eq19_msg(k as f64 * DT, v, a);
        nl.step(DT, 1, &zero, Some(&msg));
        let inputs = [0.0, 0.5, 1.0].map(|tau| TrackInput::from_track(&msg, tau, geom_a));
        rk4(&mut xl, DT, |x, s| lin.deriv(x, &inputs[s], &zero));
        let t = (k + 1) as f64 * DT;
        let end = nl.input_at(Some(&msg), 1.0);
        nl.check(t, &end).unwrap();
        if t >= t_skip {
            let acc_nl = nl.outputs(t, &end, &zero).acc_vertical[0];
            let acc_l = lin.deriv(&xl, &inputs[2], &zero)[NDOF + Z_C];
            s_nl += acc_nl * acc_nl;
            s_l += acc_l * acc_l;
            n += 1;
        }
    }
    ((s_nl / n as f64).sqrt(), (s_l / n as f64).sqrt())
}

#[test]
fn nonlinear_and_linearised_models_agree_for_small_input() {
    for kmh in [120.0, 300.0] {
        let (r_nl, r_l) = nonlinear_and_linear_rms(kmh / 3.6, 0.001, 10.0, 30.0);
        assert!(r_l > 1e-3, "no response at {kmh} km/h: {r_l}");
        assert!(
            rel(r_nl, r_l) < 0.03,
            "{kmh} km/h: nonlinear rms {r_nl} vs linear {r_l} m/s^2"
        );
        eprintln!("Eq.19 A = 1 mm, {kmh} km/h: carbody CG vertical rms nonlinear {r_nl:.5} linear {r_l:.5} m/s^2 ({:+.2} %)", 100.0 * (r_nl / r_l - 1.0));
    }
}

#[test]
fn sub_steps_converge() {
    let v = 200.0 / 3.6;
    let run = |substeps: u32| {
        let mut m = VehicleModel::new(&VehicleParams::default(), v, DamperMode::Internal).unwrap();
        for k in 0..5000 {
            m.step(
                DT,
                substeps,
                &[0.0; CORNERS],
                Some(&eq19_msg(k as f64 * DT, v, 0.01)),
            );
        }
        m.x
    };
    let (a, b) = (run(1), run(4));
    let scale = b.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for k in 0..NSTATE {
        assert!(
            (a[k] - b[k]).abs() < 1e-3 * scale,
            "state {k}: {} vs {}",
            a[k],
            b[k]
        );
    }
}

#[test]
fn free_response_dissipates_energy() {
    let zero_in = TrackInput::default();
    // Vertical plane (bounce, pitch): decoupled from the creep forces, so the energy must
    // fall monotonically (nonlinear springs and dampers, preload terms included).
    let mut m =
        VehicleModel::new(&VehicleParams::default(), 200.0 / 3.6, DamperMode::Internal).unwrap();
    m.x[Z_C] = 0.010;
    m.x[THETA_C] = 0.002;
    m.x[bogie_dof(0) + 1] = 0.004;
    m.x[bogie_dof(1) + 3] = 0.003;
    let e0 = m.energy(&zero_in);
    let mut e = e0;
    for _ in 0..1000 {
        for _ in 0..10 {
            m.step(DT, 1, &[0.0; CORNERS], None);
        }
        let e2 = m.energy(&zero_in);
        assert!(e2 <= e * (1.0 + 1e-12), "energy grew: {e} -> {e2}");
        e = e2;
    }
    assert!(e < 0.01 * e0, "{e} of {e0} J left after 10 s");
    assert_eq!(m.x[Y_C], 0.0);
    // Whole vehicle, lateral too, below V_crit: the energy decays (not necessarily
    // monotonically: creep forces are circulatory).
    let mut m =
        VehicleModel::new(&VehicleParams::default(), 200.0 / 3.6, DamperMode::Internal).unwrap();
    m.x[Y_C] = 0.005;
    m.x[PHI_C] = 0.002;
    m.x[PSI_C] = 0.001;
    m.x[wheelset_dof(0)] = 0.002;
    m.x[bogie_dof(1) + 4] = 0.001;
    let e0 = m.energy(&zero_in);
    for _ in 0..15_000 {
        m.step(DT, 1, &[0.0; CORNERS], None);
    }
    assert!(m.energy(&zero_in) < 0.01 * e0);
}

#[test]
fn hunting_above_critical_speed_ends_the_run_naming_the_dof() {
    // Without flange contact, hunting grows until the derailment guard stops the run.
    let mut params = Box::<VehicleParams>::default();
    params.wheel_rail.flange_stiffness = 0.0;
    let cfg = PlantModelConfig::Vehicle {
        substeps: 1,
        damper_mode: DamperMode::Internal,
        conicity: None,
        params,
        initial: [("y_w1".to_owned(), 0.0005)].into_iter().collect(),
    };
    let v = 450.0 / 3.6;
    let mut node = PlantNode::new(&cfg, v).unwrap();
    let mut out = Outbox::default();
    node.init(&TickCtx { tick: 0, dt: DT }, &mut out).unwrap();
    let inbox = Inbox {
        track: Some(stamped(
            0,
            TrackIrregularity {
                dt: DT,
                speed: v,
                ..Default::default()
            },
        )),
        ..Default::default()
    };
    let err = (1..=30_000)
        .find_map(|k| {
            node.step(&TickCtx { tick: k, dt: DT }, &inbox, &mut out)
                .err()
        })
        .expect("hunting at 450 km/h must leave the derailment guard");
    let NodeError::Model(msg) = err else {
        panic!("not a model error: {err}")
    };
    assert!(
        msg.contains("wheelset") && msg.contains("y_w") && msg.contains("t = "),
        "{msg}"
    );
    // A non-finite state is named by its DOF.
    let mut m = VehicleModel::new(&VehicleParams::default(), v, DamperMode::Internal).unwrap();
    m.x[NDOF + bogie_dof(1) + 2] = f64::NAN;
    let e = m.check(1.5, &TrackInput::default()).unwrap_err();
    assert!(
        matches!(&e, VehicleError::Diverged { dof, .. } if dof == "phi_b2'"),
        "{e}"
    );
    assert!(e.to_string().contains("phi_b2'") && e.to_string().contains("t = 1.5"));
}

#[test]
fn speed_below_minimum_is_a_clear_error() {
    let e = PlantNode::new(&vehicle_cfg(DamperMode::Replaces), 3.0)
        .err()
        .expect("3 m/s accepted");
    assert!(
        matches!(&e, NodeError::Config(m) if m.contains("below the vehicle model's minimum of 5 m/s")),
        "{e}"
    );
    assert!(matches!(
        crate::modes::modes(&VehicleParams::default(), 0.0),
        Err(VehicleError::SpeedTooLow { .. })
    ));
    // The 2-DOF model takes any speed (its bump runs at 1 m/s).
    assert!(PlantNode::new(&PlantModelConfig::default(), 1.0).is_ok());
}

#[test]
fn launch_config_overrides_and_rejects_unknown_keys() {
    let cfg: PlantModelConfig = toml::from_str(
        "model = \"vehicle\"\nsubsteps = 2\ndamper_mode = \"parallel\"\nconicity = 0.2\ninitial = { z_c = 0.01, \"y_c'\" = 0.1 }\n\
         [params.bogie]\nm = 2500.0\n[params.dampers]\nszd = { Fmax = 20000.0 }\n",
    )
    .unwrap();
    let PlantModelConfig::Vehicle {
        substeps,
        damper_mode,
        conicity,
        params,
        ..
    } = &cfg
    else {
        panic!("{cfg:?}")
    };
    assert_eq!(
        (*substeps, *damper_mode, *conicity),
        (2, DamperMode::Parallel, Some(0.2))
    );
    assert_eq!(
        (
            params.bogie.m,
            params.bogie.ix,
            params.dampers.szd.fmax,
            params.dampers.szd.g
        ),
        (2500.0, 2159.0, 20000.0, 2.621)
    );
    let node = PlantNode::new(&cfg, 50.0).unwrap();
    let m = node.vehicle().unwrap();
    assert_eq!(
        (m.x[Z_C], m.x[NDOF + Y_C], m.params().wheel_rail.lambda),
        (0.01, 0.1, 0.2)
    );
    for (bad, key) in [
        ("model = \"vehicle\"\n[params.bogie]\nmas = 2500.0\n", "mas"),
        (
            "model = \"vehicle\"\n[params.wheel_rail]\nf11 = 1.0\n",
            "f11",
        ),
        ("model = \"vehicle\"\nsubstep = 2\n", "substep"),
        (
            "model = \"vehicle\"\n[params]\nconicity = 0.2\n",
            "conicity",
        ),
    ] {
        let e = toml::from_str::<PlantModelConfig>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field") && e.contains(key), "{bad}: {e}");
    }
    let bad_dof = PlantModelConfig::Vehicle {
        substeps: 1,
        damper_mode: DamperMode::Replaces,
        conicity: None,
        params: Box::default(),
        initial: [("z_w1".to_owned(), 0.01)].into_iter().collect(),
    };
    let e = PlantNode::new(&bad_dof, 50.0)
        .err()
        .expect("z_w1 is an input, not a DOF")
        .to_string();
    assert!(e.contains("z_w1") && e.contains("psi_w4"), "{e}");
    let two: PlantModelConfig =
        toml::from_str("model = \"two-dof\"\ninternal_damper = true\n").unwrap();
    assert!(matches!(
        two,
        PlantModelConfig::TwoDof {
            internal_damper: true,
            ..
        }
    ));
}

#[test]
fn corner_forces_act_on_carbody_and_bogie_with_the_message_sign() {
    let p = VehicleParams::default();
    let m = VehicleModel::new(&p, 50.0, DamperMode::Replaces).unwrap();
    let (l, bs) = (p.geometry.l, p.geometry.b_s);
    let f = 1000.0;
    // Tension at corner 0 (front-left): carbody pulled down at (+L, +b_s), bogie 1 up.
    let d = m.deriv(&[0.0; NSTATE], &TrackInput::default(), &[f, 0.0, 0.0, 0.0]);
    let acc = |i: usize| d[NDOF + i];
    assert!((acc(Z_C) + f / p.carbody.m).abs() < 1e-12);
    assert!((acc(PHI_C) + f * bs / p.carbody.ix).abs() < 1e-12); // left side down
    assert!((acc(THETA_C) - f * l / p.carbody.iy).abs() < 1e-12); // front down = +theta
    assert!((acc(bogie_dof(0) + 1) - f / p.bogie.m).abs() < 1e-12);
    assert!((acc(bogie_dof(0) + 2) - f * bs / p.bogie.ix).abs() < 1e-12);
    assert_eq!(acc(bogie_dof(1) + 1), 0.0);
    // Rear-right corner acts on the rear bogie.
    let d = m.deriv(&[0.0; NSTATE], &TrackInput::default(), &[0.0, 0.0, 0.0, f]);
    assert!((d[NDOF + bogie_dof(1) + 1] - f / p.bogie.m).abs() < 1e-12);
    assert!((d[NDOF + THETA_C] + f * l / p.carbody.iy).abs() < 1e-12);
    // Internal mode ignores them; parallel with zero force is internal.
    let mi = VehicleModel::new(&p, 50.0, DamperMode::Internal).unwrap();
    assert!(mi
        .deriv(&[0.0; NSTATE], &TrackInput::default(), &[f; 4])
        .iter()
        .all(|&x| x == 0.0));
    let mut a = mi.clone();
    let mut b = VehicleModel::new(&p, 50.0, DamperMode::Parallel).unwrap();
    for k in 0..1000 {
        let msg = eq19_msg(k as f64 * DT, 50.0, 0.01);
        a.step(DT, 1, &[0.0; 4], Some(&msg));
        b.step(DT, 1, &[0.0; 4], Some(&msg));
    }
    assert_eq!(a.x, b.x);
}

#[test]
fn outputs_follow_the_body_point_kinematics() {
    let p = VehicleParams::default();
    let mut m = VehicleModel::new(&p, 50.0, DamperMode::Internal).unwrap();
    let g = p.geometry;
    let (y, z, phi, th, psi) = (0.003, 0.004, 0.001, 0.0005, 0.0002);
    m.x[..5].copy_from_slice(&[y, z, phi, th, psi]);
    m.x[NDOF + Z_C] = 0.1;
    m.x[NDOF + PHI_C] = 0.01;
    m.x[NDOF + THETA_C] = 0.02;
    m.x[bogie_dof(1) + 1] = 0.002;
    m.x[NDOF + bogie_dof(1) + 1] = 0.05;
    m.x[NDOF + bogie_dof(1) + 2] = 0.03;
    let s = m.outputs(2.0, &TrackInput::default(), &[0.0; 4]);
    let arm = g.h_c() - g.h_floor;
    assert!((s.disp_lateral[1] - (y + g.l * psi + arm * phi)).abs() < 1e-15);
    assert!((s.disp_lateral[2] - (y - g.l * psi + arm * phi)).abs() < 1e-15);
    assert!((s.disp_vertical[1] - (z - g.l * th)).abs() < 1e-15);
    // Corner 3 = rear-right (x = -L, y = -b_s).
    assert!((s.body_disp[3] - (z + g.l * th - g.b_s * phi)).abs() < 1e-15);
    assert!((s.stroke[3] - (z + g.l * th - g.b_s * phi - 0.002)).abs() < 1e-15);
    assert!((s.body_velocity[3] - (0.1 + g.l * 0.02 - g.b_s * 0.01)).abs() < 1e-15);
    assert!((s.stroke_rate[3] - (s.body_velocity[3] - (0.05 - g.b_s * 0.03))).abs() < 1e-15);
    assert!((s.bogie_velocity[2] - (0.05 + g.b_s * 0.03)).abs() < 1e-15);
    // Accelerations are those of the full derivative.
    let d = m.deriv(&m.x, &TrackInput::default(), &[0.0; 4]);
    assert!((s.acc_vertical[0] - d[NDOF + Z_C]).abs() < 1e-12);
    let lat = d[NDOF + Y_C] + g.l * d[NDOF + PSI_C] + arm * d[NDOF + PHI_C];
    assert!((s.acc_lateral[1] - lat).abs() < 1e-12);
    assert!(
        (s.body_acc[0] - (d[NDOF + Z_C] - g.l * d[NDOF + THETA_C] + g.b_s * d[NDOF + PHI_C])).abs()
            < 1e-12
    );
}

#[test]
fn track_speed_must_match_the_plant() {
    let mut node = PlantNode::new(&vehicle_cfg(DamperMode::Replaces), 50.0).unwrap();
    let inbox = Inbox {
        track: Some(stamped(
            0,
            TrackIrregularity {
                dt: DT,
                speed: 40.0,
                ..Default::default()
            },
        )),
        ..Default::default()
    };
    let e = node
        .step(&TickCtx { tick: 1, dt: DT }, &inbox, &mut Outbox::default())
        .unwrap_err();
    assert!(e.to_string().contains("differs"), "{e}");
}

#[test]
fn benchmark_runs_and_counts_transcendentals() {
    let b = crate::bench::bench_step(300.0 / 3.6, 20_000).unwrap();
    // Parallel mode: 30 laws x 4 evaluations (three RK4 stages and the end of the tick,
    // which is the outputs' and the next tick's first stage; 134 with its own outputs' pass).
    assert_eq!(b.transcendentals_per_tick, 120);
    eprintln!("{b}");
    assert!(b.ns_per_tick > 0.0 && b.sim_seconds_per_wall_second > 0.0);
}

#[test]
fn rk4_step_limit_matches_spec_and_guards_the_node() {
    let p = VehicleParams::default();
    // docs/vehicle-model.md §6.3: h_max = 1.07 ms at 20 km/h, 3.45 ms at 60 km/h, 9.27 ms at 300 km/h.
    for (kmh, h_ms) in [(20.0, 1.07), (60.0, 3.45), (300.0, 9.27)] {
        let h = crate::modes::rk4_step_limit(&p, kmh / 3.6).unwrap();
        assert!(
            rel(h * 1e3, h_ms) < 0.05,
            "{kmh} km/h: {} ms vs {h_ms} ms",
            h * 1e3
        );
    }
    // At 18 km/h a 1 ms step is unstable: the node says so instead of diverging.
    let v = 5.0;
    let mut node = PlantNode::new(&vehicle_cfg(DamperMode::Replaces), v).unwrap();
    let inbox = Inbox {
        track: Some(stamped(
            0,
            TrackIrregularity {
                dt: DT,
                speed: v,
                ..Default::default()
            },
        )),
        ..Default::default()
    };
    let e = node
        .step(&TickCtx { tick: 1, dt: DT }, &inbox, &mut Outbox::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("stability limit") && e.contains("substeps >= 2"),
        "{e}"
    );
    let cfg = PlantModelConfig::Vehicle {
        substeps: 2,
        damper_mode: DamperMode::Replaces,
        conicity: None,
        params: Box::default(),
        initial: Default::default(),
    };
    let mut node = PlantNode::new(&cfg, v).unwrap();
    for k in 1..=100 {
        node.step(&TickCtx { tick: k, dt: DT }, &inbox, &mut Outbox::default())
            .unwrap();
    }
}

#[test]
fn flange_contact_is_one_sided_beyond_the_gap() {
    let wr = crate::vehicle::wheel_rail::WheelRail::new(&VehicleParams::default(), 50.0);
    assert_eq!(wr.flange(0.0085), 0.0);
    assert_eq!(wr.flange(-0.0085), 0.0);
    assert!((wr.flange(0.010) + 10.0e6 * 0.001).abs() < 1e-6);
    assert!((wr.flange(-0.010) - 10.0e6 * 0.001).abs() < 1e-6);
}
