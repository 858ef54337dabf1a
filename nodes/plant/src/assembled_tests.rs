//! The assembled derivative ([`crate::vehicle::assembled`]) against the element-by-element
//! reference ([`VehicleModel::reference_deriv`], the integrator as it was before the
//! assembly): the same derivative up to rounding, and the same trajectories on the paper's
//! Eq. 19 input and on German high-interference random track (docs/vehicle-model.md §7.6).

use crate::vehicle::geometry::{NDOF, NSTATE, Z_C};
use crate::vehicle::model::rk4;
use crate::vehicle::{DamperMode, TrackInput, VehicleModel, VehicleParams};
use railcosim_msgs::{TrackIrregularity, CORNERS};
use railcosim_runtime::{Inbox, Node, Outbox, TickCtx};
use railcosim_track::{ProfileConfig, TrackConfig, TrackNode};

const DT: f64 = 1e-3;

/// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG; the test needs spread,
/// not quality).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[test]
fn assembled_derivative_is_the_element_form_up_to_rounding() {
    let mut rng = Lcg(7);
    for mode in [
        DamperMode::Replaces,
        DamperMode::Parallel,
        DamperMode::Internal,
    ] {
        let m = VehicleModel::new(&VehicleParams::default(), 200.0 / 3.6, mode).unwrap();
        assert_eq!(m.assembled().nonlinear_elements(), 18, "{mode:?}");
        for _ in 0..200 {
            // Displacements of centimetres (milliradians), rates of 0.3 m/s, rails of 10 mm,
            // corner forces of 5 kN, wheelsets up to 12 mm off the track centre (flange).
            let mut x = [0.0; NSTATE];
            for (k, v) in x.iter_mut().enumerate() {
                *v = rng.next() * if k < NDOF { 0.012 } else { 0.3 };
            }
            let mut inp = TrackInput::default();
            for k in 0..inp.u.len() {
                inp.u[k] = 0.01 * rng.next();
                inp.ud[k] = 0.3 * rng.next();
            }
            let f = [0; CORNERS].map(|_| 5e3 * rng.next());
            let (a, b) = (m.deriv(&x, &inp, &f), m.reference_deriv(&x, &inp, &f));
            // The largest acceleration sets the scale: the sums of some rows cancel, so a
            // per-row relative bound would measure the cancellation, not the assembly.
            let scale = b[NDOF..].iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for k in 0..NSTATE {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-12 * scale,
                    "{mode:?} state {k}: {} vs {} (scale {scale})",
                    a[k],
                    b[k]
                );
            }
            let (ca, cb) = (
                m.carbody_acc(&x, &inp, &f),
                m.reference_carbody_acc(&x, &inp, &f),
            );
            for k in 0..5 {
                assert!((ca[k] - cb[k]).abs() <= 1e-12 * scale, "carbody {k}");
                assert!((ca[k] - a[NDOF + k]).abs() <= 1e-12 * scale, "carbody {k}");
            }
        }
    }
}

/// Track messages of `profile` at `v` [m/s], one per tick, from the track node.
fn messages(profile: &ProfileConfig, v: f64, ticks: u64) -> Vec<TrackIrregularity> {
    let cfg = TrackConfig::for_run(v, ticks as f64 * DT, 1);
    let mut node = TrackNode::new(profile.build(&cfg).unwrap(), cfg);
    let mut out = Outbox::default();
    (0..ticks)
        .map(|k| {
            out.clear();
            let ctx = TickCtx { tick: k, dt: DT };
            node.step(&ctx, &Inbox::default(), &mut out).unwrap();
            out.track.unwrap()
        })
        .collect()
}

/// Largest differences between a trajectory and its reference: of the carbody CG vertical
/// acceleration relative to the reference's rms, and of every displacement relative to the
/// reference's largest.
#[derive(Default)]
struct Difference {
    acc: f64,
    sum2: f64,
    disp: f64,
    disp_max: f64,
    ticks: usize,
}

impl Difference {
    /// Adds one tick: accelerations `a` and `a_ref`, states `x` and `x_ref`.
    fn add(&mut self, a: f64, a_ref: f64, x: &[f64; NSTATE], x_ref: &[f64; NSTATE]) {
        self.acc = self.acc.max((a - a_ref).abs());
        self.sum2 += a_ref * a_ref;
        for (p, q) in x[..NDOF].iter().zip(&x_ref[..NDOF]) {
            self.disp = self.disp.max((p - q).abs());
            self.disp_max = self.disp_max.max(q.abs());
        }
        self.ticks += 1;
    }

    /// (acceleration difference / rms, displacement difference / largest, rms).
    fn relative(&self) -> (f64, f64, f64) {
        let rms = (self.sum2 / self.ticks as f64).sqrt();
        (self.acc / rms, self.disp / self.disp_max, rms)
    }
}

/// The trajectory cases: profile name, profile, speed [km/h].
fn cases() -> [(&'static str, ProfileConfig, f64); 3] {
    let german = ProfileConfig::from_spec("german-high").unwrap();
    [
        ("Eq. 19", ProfileConfig::default(), 120.0),
        ("Eq. 19", ProfileConfig::default(), 300.0),
        ("German high", german, 180.0),
    ]
}

/// Largest difference of the carbody CG vertical acceleration and of every displacement
/// between the assembled and the reference integration, relative to the reference's rms
/// acceleration and largest displacement, over `secs` seconds at `kmh`, and that rms.
fn trajectory_difference(profile: &ProfileConfig, kmh: f64, secs: f64) -> (f64, f64, f64) {
    let v = kmh / 3.6;
    let p = VehicleParams::default();
    let mut fast = VehicleModel::new(&p, v, DamperMode::Internal).unwrap();
    let reference = fast.clone();
    let mut x_ref = [0.0; NSTATE];
    let zero = [0.0; CORNERS];
    let mut diff = Difference::default();
    for msg in &messages(profile, v, (secs / DT).round() as u64) {
        fast.step(DT, 1, &zero, Some(msg));
        let inputs = [0.0, 0.5, 1.0].map(|tau| TrackInput::from_track(msg, tau, p.geometry.a));
        rk4(&mut x_ref, DT, |x, s| {
            reference.reference_deriv(x, &inputs[s], &zero)
        });
        let a_fast = fast.carbody_acc(&fast.x, &inputs[2], &zero)[1];
        let a_ref = reference.reference_carbody_acc(&x_ref, &inputs[2], &zero)[1];
        diff.add(a_fast, a_ref, &fast.x, &x_ref);
    }
    let (acc, disp, rms) = diff.relative();
    assert!(fast.x[Z_C].is_finite() && rms > 0.0);
    (acc, disp, rms)
}

#[test]
fn trajectories_match_the_reference_on_eq19_and_german_high() {
    for (name, profile, kmh) in cases() {
        let (acc, disp, rms) = trajectory_difference(&profile, kmh, 20.0);
        eprintln!(
            "{name} {kmh} km/h, 20 s: assembled vs reference integrator: carbody CG vertical acceleration \
             max difference {acc:.2e} of its rms ({rms:.4} m/s^2), displacements {disp:.2e} of the largest"
        );
        assert!(
            acc < 1e-9 && disp < 1e-9,
            "{name} {kmh} km/h: {acc:e}, {disp:e}"
        );
    }
}

/// The derivative kept from the end of each tick (docs/vehicle-model.md §7.6) against the
/// integrator that evaluates all four stages every tick ("before"), with corner forces
/// that change every tick, as an MR damper's do: the outputs of a step are those of the
/// state to the bit, and the trajectories agree up to rounding on Eq. 19 (120 and
/// 300 km/h) and German high (180 km/h) over 20 s.
#[test]
fn the_kept_boundary_derivative_changes_neither_outputs_nor_trajectories() {
    let p = VehicleParams::default();
    for (name, profile, kmh) in cases() {
        let v = kmh / 3.6;
        let mut kept = VehicleModel::new(&p, v, DamperMode::Replaces).unwrap();
        let mut before = kept.clone();
        let mut rng = Lcg(11);
        let mut diff = Difference::default();
        for (k, msg) in messages(&profile, v, 20_000).iter().enumerate() {
            let f = [0; CORNERS].map(|_| 3e3 * rng.next());
            let t = (k + 1) as f64 * DT;
            let inp = kept.step(DT, 1, &f, Some(msg));
            before.forget_boundary();
            before.step(DT, 1, &f, Some(msg));
            let out = kept.outputs(t, &inp, &f);
            let mut cold = kept.clone();
            cold.forget_boundary();
            assert_eq!(out, cold.outputs(t, &inp, &f), "{name} tick {k}");
            let (a, b) = (
                out.acc_vertical[0],
                before.outputs(t, &inp, &f).acc_vertical[0],
            );
            diff.add(a, b, &kept.x, &before.x);
        }
        let (acc, disp, rms) = diff.relative();
        eprintln!(
            "{name} {kmh} km/h, 20 s, corner forces changing every tick: kept boundary derivative vs \
             four stages: carbody CG vertical acceleration max difference {acc:.2e} of its rms \
             ({rms:.4} m/s^2), displacements {disp:.2e} of the largest"
        );
        assert!(
            rms > 0.0 && acc < 1e-9 && disp < 1e-9,
            "{name} {kmh}: {acc:e}, {disp:e}"
        );
    }
}
