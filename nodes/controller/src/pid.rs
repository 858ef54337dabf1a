//! `pid`: PID regulation of the carbody velocity above each damper (docs/damper-and-control.md §5.3), with
//! anti-windup and a bumpless take-over.
//!
//! The error is e = 0 − z'_c. The ideal control force on the carbody is
//! u = K_p e + K_i ∫e dt + K_d ė, so the desired damper force (tension positive, the
//! carbody receives −F) is F_d = −u = K_p z'_c + K_i I + K_d z''_c with I = ∫ z'_c dt, the
//! integrator state (z''_c is the measured carbody acceleration, so nothing is
//! differentiated numerically). F_d is realised by a [`Realiser`].
//!
//! **Anti-windup** (clamping): the integrator is frozen while the realised command is
//! saturated and the increment would drive it deeper: at the upper end when |F_d| ≥ f_max
//! and K_i dI has the sign of F_d; at the lower end (a semi-active damper cannot push) when
//! F_d · x' ≤ 0 and K_i dI has the sign opposite to x'.
//!
//! **Bumpless take-over** (live swap): after [`Strategy::take_over`], the first step with a
//! force measurement sets I so that F_d equals the measured damper force, so the law starts
//! from what the damper is doing instead of from an empty integrator.

use crate::corner::Corner;
use crate::realise::Realiser;
use crate::skyhook_continuous::check_gain;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// Default proportional gain per corner [N s/m] (half the spec's 2-DOF prototype, which
/// has two dampers).
pub const DEFAULT_KP: f64 = 40_000.0;
/// Default integral gain per corner [N/m].
pub const DEFAULT_KI: f64 = 100_000.0;
/// Default derivative gain per corner [kg] (N per m/s^2).
pub const DEFAULT_KD: f64 = 1_000.0;

/// PID core shared by `pi` and `pid`.
#[derive(Debug, Clone)]
pub struct Pid {
    kp: f64,
    ki: f64,
    kd: f64,
    f_max: f64,
    realiser: Realiser,
    integral: [f64; CORNERS],
    take_over_pending: bool,
    /// Ticks with the integrator frozen by the anti-windup, all corners.
    frozen: u64,
}

impl Pid {
    /// Gains `kp` [N s/m], `ki` [N/m], `kd` [kg]; saturation force `f_max` [N].
    pub fn new(
        kp: f64,
        ki: f64,
        kd: f64,
        f_max: f64,
        realiser: Realiser,
    ) -> Result<Self, NodeError> {
        check_gain("kp", kp)?;
        check_gain("ki", ki)?;
        check_gain("kd", kd)?;
        if !(f_max.is_finite() && f_max > 0.0) {
            return Err(NodeError::Config(format!(
                "f_max must be > 0 N, got {f_max}"
            )));
        }
        Ok(Self {
            kp,
            ki,
            kd,
            f_max,
            realiser,
            integral: [0.0; CORNERS],
            take_over_pending: false,
            frozen: 0,
        })
    }

    /// Integrator state I = ∫ z'_c dt per corner [m].
    pub fn integral(&self) -> &[f64; CORNERS] {
        &self.integral
    }

    /// Integrator updates skipped by the anti-windup so far (corner-ticks).
    pub fn frozen_updates(&self) -> u64 {
        self.frozen
    }

    /// Desired damper force of corner `i` with the current integrator [N].
    #[inline]
    pub fn desired(&self, i: usize, c: &Corner) -> f64 {
        self.kp * c.zc_dot + self.ki * self.integral[i] + self.kd * c.zc_ddot
    }

    /// One step: commands for every corner, then the integrator update.
    pub fn step(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        let bumpless = self.take_over_pending && input.force.is_some();
        if bumpless {
            self.take_over_pending = false;
        }
        std::array::from_fn(|i| {
            let c = Corner::of(input, i);
            if bumpless && self.ki > 0.0 {
                self.integral[i] = (c.force - self.kp * c.zc_dot - self.kd * c.zc_ddot) / self.ki;
            }
            let fd = self.desired(i, &c);
            let cmd = self.realiser.command(fd, &c);
            let d_i = c.zc_dot * input.dt;
            let push = self.ki * d_i;
            let high = fd.abs() >= self.f_max && push * fd > 0.0;
            let low = fd * c.xd <= 0.0 && push * c.xd < 0.0;
            if high || low {
                self.frozen += 1;
            } else {
                self.integral[i] += d_i;
            }
            cmd
        })
    }

    /// Arms the bumpless initialisation of the integrator.
    pub fn arm_take_over(&mut self) {
        self.take_over_pending = true;
    }
}

impl Strategy for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        self.step(input)
    }
    fn take_over(&mut self, _previous_command: &[f64; CORNERS]) {
        self.arm_take_over();
    }
}

crate::realise::realised_params! {
    "pid",
    /// Proportional gain [N s/m] ([`DEFAULT_KP`]).
    kp: f64 = DEFAULT_KP,
    /// Integral gain [N/m] ([`DEFAULT_KI`]).
    ki: f64 = DEFAULT_KI,
    /// Derivative gain [kg] ([`DEFAULT_KD`]).
    kd: f64 = DEFAULT_KD,
}

impl Law for Pid {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.kp, p.ki, p.kd, p.f_max, p.realiser()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realise::Realisation;
    use railcosim_msgs::{DamperForce, PlantState};

    fn input<'a>(s: &'a PlantState, f: Option<&'a DamperForce>) -> StrategyInput<'a> {
        StrategyInput {
            dt: 1e-3,
            state: s,
            force: f,
        }
    }

    fn pid(kd: f64) -> Pid {
        let r = Realiser::new(Realisation::ModifiedClipped, 8000.0, None).unwrap();
        Pid::new(40_000.0, 100_000.0, kd, 8000.0, r).unwrap()
    }

    #[test]
    fn desired_force_is_kp_v_plus_ki_integral_plus_kd_a() {
        let mut p = pid(1000.0);
        let s = PlantState {
            body_velocity: [0.02; 4],
            stroke_rate: [0.05; 4],
            body_acc: [0.3; 4],
            ..Default::default()
        };
        for _ in 0..100 {
            p.step(&input(&s, None));
        }
        // I = 100 steps x 0.02 m/s x 1 ms = 2 mm.
        assert!((p.integral()[0] - 0.002).abs() < 1e-15);
        let c = Corner::of(&input(&s, None), 0);
        let fd = p.desired(0, &c);
        assert!((fd - (40_000.0 * 0.02 + 100_000.0 * 0.002 + 1000.0 * 0.3)).abs() < 1e-9);
    }

    #[test]
    fn integrator_freezes_while_the_damper_cannot_follow() {
        let mut p = pid(0.0);
        // Carbody going up while the stroke closes: skyhook-type demand F_d > 0 is
        // infeasible (the damper would have to push), and integrating z'_c > 0 makes it worse.
        let mut s = PlantState {
            body_velocity: [0.05; 4],
            stroke_rate: [-0.05; 4],
            ..Default::default()
        };
        for _ in 0..200 {
            let c = p.step(&input(&s, None));
            assert_eq!(c, [0.0; 4]);
        }
        assert_eq!(p.integral(), &[0.0; 4]);
        assert_eq!(p.frozen_updates(), 800);
        // Upper saturation: a large demand in the feasible direction stops growing.
        s.stroke_rate = [0.05; 4];
        s.body_velocity = [0.5; 4]; // kp v = 20 kN > f_max
        p.step(&input(&s, None));
        assert_eq!(p.integral(), &[0.0; 4]);
        // Unsaturated: integrates.
        s.body_velocity = [0.01; 4];
        p.step(&input(&s, None));
        assert!((p.integral()[0] - 1e-5).abs() < 1e-18);
    }

    #[test]
    fn take_over_starts_from_the_measured_force() {
        let mut p = pid(500.0);
        let s = PlantState {
            body_velocity: [0.01; 4],
            stroke_rate: [0.03; 4],
            body_acc: [0.2; 4],
            ..Default::default()
        };
        let f = DamperForce {
            force: [2500.0; 4],
            ..Default::default()
        };
        p.take_over(&[0.3; 4]);
        let i = input(&s, Some(&f));
        p.step(&i);
        // The first demand equalled the measured force; the integrator then moved by z'_c dt.
        let c = Corner::of(&i, 0);
        let fd = p.desired(0, &c) - p.ki * 0.01 * 1e-3;
        assert!((fd - 2500.0).abs() < 1e-6, "{fd}");
    }
}
