//! Time integration of the Spencer state over one co-simulation tick.
//!
//! The z-equation is stiff: explicit RK4 needs sub-steps below about 0.28 ms to be stable
//! and 50 µs to be accurate (docs/damper-and-control.md §1.1, docs/vehicle-model.md §7.2). Two
//! schemes are offered:
//!
//! * [`Scheme::Exponential`] (default, 4 sub-steps of 250 µs per 1 ms tick, or a single
//!   step for a tick that stays saturated, see [`SATURATED_SLOPE`]): u is advanced
//!   exactly (u̇ = −η(u − v) with v held over the tick) and the coefficients are taken at
//!   the sub-step mean of u. The hysteretic displacement Δξ = ∫(ẋ − ẏ) dt of the sub-step
//!   is found from ξ̇ = R(t) − κ z with R = [c1 ẋ − k0 (x − y)]/(c0 + c1) taken linear in
//!   t and κ = α/(c0 + c1), with z linearised along ξ (slope G = dz/dξ): an exponential
//!   (φ-function) update, Δξ = h φ1(−λh) b0 + h² φ2(−λh) R', λ = κ G, with φ1, φ2 from the
//!   (2,2) Padé approximant of the exponential (A-stable, correct limits for large λh).
//!   Then z is advanced over Δξ by the exact closed form of [`crate::hysteretic`], which
//!   removes the stiffness, and y by Δx − Δξ. When r = ẋ − ẏ changes sign inside a sub-step
//!   (a stroke reversal), the sub-step is split at the estimated zero of r, because the
//!   closed form assumes ξ monotonic. Cost: one `exp` and two or three divisions per
//!   sub-step. Only n = 1 and n = 2 have the closed form.
//! * [`Scheme::Rk4`]: classical RK4 on (y, z, u) with sub-steps of at most 100 µs (50 µs
//!   default), any n: the reference the tests compare against at 1 µs.
//!
//! The relative motion over the tick is a [`Motion`] (for the co-simulation the cubic
//! extrapolation of [`Cubic`], for the characterisation the analytic sinusoid).

use crate::error::DamperError;
use crate::hysteretic::HystereticMap;
use crate::spencer::{Coefficients, SpencerParams, SpencerState};
use serde::{Deserialize, Serialize};

/// Integration scheme of the Spencer state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Exact z(ξ) with an exponential update of ξ (n = 1 or 2); default sub-step 250 µs.
    #[default]
    Exponential,
    /// Classical RK4; default sub-step 50 µs, at most 100 µs.
    Rk4,
}

impl Scheme {
    /// Default sub-step [µs].
    pub fn default_substep_us(self) -> f64 {
        match self {
            Scheme::Exponential => 250.0,
            Scheme::Rk4 => 50.0,
        }
    }
    /// Largest sub-step accepted [µs].
    pub fn max_substep_us(self) -> f64 {
        match self {
            Scheme::Exponential => 1000.0,
            Scheme::Rk4 => 100.0,
        }
    }
}

/// Relative motion across an integration interval: `at(τ)` = (x [m], ẋ [m/s]) at time τ [s]
/// from the interval start.
pub trait Motion {
    /// Displacement and velocity at τ.
    fn at(&self, tau: f64) -> (f64, f64);
}

impl<F: Fn(f64) -> (f64, f64)> Motion for F {
    #[inline]
    fn at(&self, tau: f64) -> (f64, f64) {
        self(tau)
    }
}

/// x(τ) = x + v τ + a τ² + b τ³ (τ from the interval start).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cubic {
    /// x(0) [m].
    pub x: f64,
    /// ẋ(0) [m/s].
    pub v: f64,
    /// Quadratic coefficient [m/s²].
    pub a: f64,
    /// Cubic coefficient [m/s³].
    pub b: f64,
}

impl Cubic {
    /// Constant velocity from (x, v).
    pub fn linear(x: f64, v: f64) -> Self {
        Self {
            x,
            v,
            a: 0.0,
            b: 0.0,
        }
    }

    /// The cubic Hermite interpolant of (x0, v0) at −`span` and (x1, v1) at 0, re-expanded
    /// at 0 so that τ ≥ 0 extrapolates it beyond the newer sample.
    pub fn hermite_from_previous(x0: f64, v0: f64, x1: f64, v1: f64, span: f64) -> Self {
        let inv = 1.0 / span;
        let d = (x1 - x0) * inv;
        let c2 = (3.0 * d - 2.0 * v0 - v1) * inv;
        let c3 = (v0 + v1 - 2.0 * d) * inv * inv;
        Self {
            x: x1,
            v: v1,
            a: c2 + 3.0 * c3 * span,
            b: c3,
        }
    }
}

impl Motion for Cubic {
    #[inline]
    fn at(&self, t: f64) -> (f64, f64) {
        (
            self.x + t * (self.v + t * (self.a + t * self.b)),
            self.v + t * (2.0 * self.a + 3.0 * t * self.b),
        )
    }
}

/// Sub-step constants for one tick length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickPlan {
    /// Tick length [s].
    pub dt: f64,
    /// Sub-steps per tick.
    pub substeps: u32,
    /// Sub-step [s].
    pub h: f64,
    /// 1/h [1/s].
    inv_h: f64,
    /// e^(−η h).
    decay: f64,
    /// Mean of e^(−η τ) over a sub-step, (1 − e^(−η h))/(η h).
    mean: f64,
    /// 1/dt [1/s].
    inv_dt: f64,
    /// e^(−η dt).
    decay_tick: f64,
    /// (1 − e^(−η dt))/(η dt).
    mean_tick: f64,
}

/// A tick whose start and end states are saturated, |z| > 0.99 z_s (dz/dξ below this
/// fraction of A), moving away from zero, without a reversal of ẋ − ẏ, is integrated in one
/// exponential step instead of sub-steps: there z hardly moves and the update of ξ is
/// exact up to the variation of u.
pub const SATURATED_SLOPE: f64 = 0.02;

/// A Spencer model with its integration scheme: advances one damper's state across a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Integrator {
    /// Model parameters (already scaled).
    pub params: SpencerParams,
    /// Scheme.
    pub scheme: Scheme,
    /// Largest sub-step [s].
    pub substep: f64,
    map: Option<HystereticMap>,
}

impl Integrator {
    /// Checks the parameters and the sub-step for the scheme.
    pub fn new(
        params: SpencerParams,
        scheme: Scheme,
        substep_us: f64,
    ) -> Result<Self, DamperError> {
        params.validate()?;
        if !(substep_us.is_finite() && substep_us > 0.0 && substep_us <= scheme.max_substep_us()) {
            return Err(DamperError::Config(format!(
                "substep_us must be in (0, {}] for the {scheme:?} scheme, got {substep_us}",
                scheme.max_substep_us()
            )));
        }
        let map = HystereticMap::new(&params);
        if scheme == Scheme::Exponential && map.is_none() {
            return Err(DamperError::Config(format!(
                "the exponential scheme needs n = 1 or n = 2 (got n = {}); use scheme = \"rk4\"",
                params.n
            )));
        }
        Ok(Self {
            params,
            scheme,
            substep: substep_us * 1e-6,
            map,
        })
    }

    /// Like [`Integrator::new`] without the sub-step limit (tests of unstable steps).
    #[cfg(test)]
    pub(crate) fn unchecked(params: SpencerParams, scheme: Scheme, substep_us: f64) -> Self {
        Self {
            params,
            scheme,
            substep: substep_us * 1e-6,
            map: HystereticMap::new(&params),
        }
    }

    /// Sub-step constants for ticks of `dt` [s] (n = ⌈dt / substep⌉ equal sub-steps).
    pub fn plan(&self, dt: f64) -> TickPlan {
        let dt = if dt.is_finite() && dt > 0.0 {
            dt
        } else {
            self.substep
        };
        let n = ((dt / self.substep) * (1.0 - 1e-12)).ceil().max(1.0);
        let h = dt / n;
        let (eh, et) = (self.params.eta * h, self.params.eta * dt);
        TickPlan {
            dt,
            substeps: n as u32,
            h,
            inv_h: 1.0 / h,
            decay: (-eh).exp(),
            mean: -(-eh).exp_m1() / eh,
            inv_dt: 1.0 / dt,
            decay_tick: (-et).exp(),
            mean_tick: -(-et).exp_m1() / et,
        }
    }

    /// Advances `s` across one tick of `plan` with the command voltage `volts` [V] held and
    /// the relative motion `m` (τ in [0, plan.dt]).
    #[inline]
    pub fn advance<M: Motion>(&self, plan: &TickPlan, s: &mut SpencerState, volts: f64, m: &M) {
        match (self.scheme, &self.map) {
            (Scheme::Exponential, Some(map)) => self.advance_exponential(map, plan, s, volts, m),
            _ => {
                let h = plan.h;
                let mut a = m.at(0.0);
                for i in 0..plan.substeps {
                    let t0 = i as f64 * h;
                    let b = m.at(t0 + h);
                    self.rk4_substep(s, volts, t0, h, a, b, m);
                    a = b;
                }
            }
        }
    }

    /// Exponential scheme: one step for a saturated tick, else `plan.substeps` sub-steps.
    #[inline]
    fn advance_exponential<M: Motion>(
        &self,
        map: &HystereticMap,
        plan: &TickPlan,
        s: &mut SpencerState,
        volts: f64,
        m: &M,
    ) {
        let mut a = m.at(0.0);
        if plan.substeps > 1 {
            let co = self
                .params
                .coefficients(volts + (s.u - volts) * plan.mean_tick);
            let ra = self.r(&co, s.y, s.z, a);
            if s.z * ra > 0.0 && map.saturated(s.z, ra, SATURATED_SLOPE) {
                let b = m.at(plan.dt);
                let (y, z) = self.xi_update(map, &co, s.y, s.z, a, b, plan.dt, plan.inv_dt);
                let rb = self.r(&co, y, z, b);
                if ra * rb > 0.0 && map.saturated(z, rb, SATURATED_SLOPE) {
                    s.y = y;
                    s.z = z;
                    s.u = volts + (s.u - volts) * plan.decay_tick;
                    return;
                }
            }
        }
        let h = plan.h;
        for i in 0..plan.substeps {
            let t0 = i as f64 * h;
            let b = m.at(t0 + h);
            let co = self.params.coefficients(volts + (s.u - volts) * plan.mean);
            let (y, z) = self.exp_substep(map, &co, s.y, s.z, t0, a, b, h, plan.inv_h, m);
            s.y = y;
            s.z = z;
            s.u = volts + (s.u - volts) * plan.decay;
            a = b;
        }
    }

    /// r = ẋ − ẏ [m/s] at (x, ẋ) = `p`.
    #[inline]
    fn r(&self, co: &Coefficients, y: f64, z: f64, p: (f64, f64)) -> f64 {
        (co.c1 * p.1 - co.alpha * z - self.params.k0 * (p.0 - y)) * co.inv
    }

    /// One exponential sub-step, split at a reversal of r = ẋ − ẏ.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn exp_substep<M: Motion>(
        &self,
        map: &HystereticMap,
        co: &Coefficients,
        y: f64,
        z: f64,
        t0: f64,
        a: (f64, f64),
        b: (f64, f64),
        h: f64,
        inv_h: f64,
        m: &M,
    ) -> (f64, f64) {
        let ra = self.r(co, y, z, a);
        let (y1, z1) = self.xi_update(map, co, y, z, a, b, h, inv_h);
        let rb = self.r(co, y1, z1, b);
        if ra * rb < 0.0 {
            let tau = h * ra / (ra - rb);
            if tau > 1e-9 * h && tau < h * (1.0 - 1e-9) {
                let mid = m.at(t0 + tau);
                let (ym, zm) = self.xi_update(map, co, y, z, a, mid, tau, 1.0 / tau);
                return self.xi_update(map, co, ym, zm, mid, b, h - tau, 1.0 / (h - tau));
            }
        }
        (y1, z1)
    }

    /// Exponential update of ξ over [0, h] from the end points `a` and `b` (x, ẋ).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn xi_update(
        &self,
        map: &HystereticMap,
        co: &Coefficients,
        y: f64,
        z: f64,
        a: (f64, f64),
        b: (f64, f64),
        h: f64,
        inv_h: f64,
    ) -> (f64, f64) {
        let k0 = self.params.k0;
        let dx = b.0 - a.0;
        // ∫R dt over the sub-step (k0 term with y at the start: k0/(c0+c1) ≈ 0.15 s^-1).
        let r_int = (co.c1 * dx - k0 * h * (0.5 * (a.0 + b.0) - y)) * co.inv;
        let r_slope = co.c1 * (b.1 - a.1) * co.inv * inv_h;
        let kappa = co.alpha * co.inv;
        let drive = r_int * inv_h - kappa * z;
        let b0 = drive - 0.5 * r_slope * h;
        let lh = kappa * map.slope(z, drive) * h;
        // (2,2) Padé: φ1(−λh) = 1/D, φ2(−λh) = (1/2 + λh/12)/D, D = 1 + λh/2 + (λh)²/12.
        let q = 0.5 + lh / 12.0;
        let dxi = h * (b0 + h * r_slope * q) / (1.0 + lh * q);
        (y + dx - dxi, map.advance(z, dxi))
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn rk4_substep<M: Motion>(
        &self,
        s: &mut SpencerState,
        volts: f64,
        t0: f64,
        h: f64,
        a: (f64, f64),
        b: (f64, f64),
        m: &M,
    ) {
        let p = &self.params;
        let mid = m.at(t0 + 0.5 * h);
        let add = |s: &SpencerState, k: &SpencerState, f: f64| SpencerState {
            y: s.y + f * k.y,
            z: s.z + f * k.z,
            u: s.u + f * k.u,
        };
        let k1 = p.rates(s, a.0, a.1, volts);
        let k2 = p.rates(&add(s, &k1, 0.5 * h), mid.0, mid.1, volts);
        let k3 = p.rates(&add(s, &k2, 0.5 * h), mid.0, mid.1, volts);
        let k4 = p.rates(&add(s, &k3, h), b.0, b.1, volts);
        let w = h / 6.0;
        s.y += w * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y);
        s.z += w * (k1.z + 2.0 * k2.z + 2.0 * k3.z + k4.z);
        s.u += w * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u);
    }
}
