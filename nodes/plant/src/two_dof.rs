//! The paper's 2-DOF model (§3, Eq. 32-33) in the consistent form of docs/vehicle-model.md §5:
//!
//! ```text
//! M_c z''_c = -F_s(x) - F_d                       x = z_c - z_b (extension positive)
//! M_b z''_b =  F_s(x) + F_d - F_p(z_b - z_r, z'_b - z'_r)
//! ```
//!
//! F_s is the secondary spring force (2 springs), F_p the primary suspension (4 springs and
//! 4 dampers), F_d the secondary vertical damper force from the damper node (tension
//! positive). One bogie, "half vehicle": M_c = m_c/2.

use crate::springs::ExpQuadSpring;
use railcosim_damper::SineDamper;

/// Parameters of the half vehicle (docs/vehicle-model.md §5 table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoDofParams {
    /// Carbody mass share M_c = m_c / 2 [kg].
    pub m_c: f64,
    /// Bogie mass M_b [kg].
    pub m_b: f64,
    /// Per-element nonlinear laws (true) or the linear equivalents (false).
    pub nonlinear: bool,
    /// Linear secondary stiffness k_s = 2 (-b1 b2) [N/m].
    pub k_s: f64,
    /// Linear primary stiffness k_p = 4 (-a1 a2) [N/m].
    pub k_p: f64,
    /// Linear primary damping C_p = 4 c_pz [N s/m].
    pub c_p: f64,
    /// Secondary spring law, per spring (2 per bogie).
    pub secondary_spring: ExpQuadSpring,
    /// Primary spring law, per axle-box (4 per bogie).
    pub primary_spring: ExpQuadSpring,
    /// Primary damper law, per axle-box (4 per bogie).
    pub primary_damper: SineDamper,
}

impl Default for TwoDofParams {
    fn default() -> Self {
        let s = ExpQuadSpring::SECONDARY;
        let p = ExpQuadSpring::PRIMARY;
        Self {
            m_c: 25_250.0,
            m_b: 2_410.0,
            nonlinear: true,
            k_s: 2.0 * s.stiffness(0.0),
            k_p: 4.0 * p.stiffness(0.0),
            c_p: 4.0 * SineDamper::PRIMARY_VERTICAL.c0(),
            secondary_spring: s,
            primary_spring: p,
            primary_damper: SineDamper::PRIMARY_VERTICAL,
        }
    }
}

/// State of the 2-DOF model: [z_c, z_b, z'_c, z'_b] in [m] and [m/s].
pub type TwoDofState = [f64; 4];

/// The 2-DOF plant with its state.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoDof {
    /// Parameters.
    pub p: TwoDofParams,
    /// State [z_c, z_b, z'_c, z'_b].
    pub x: TwoDofState,
    /// Optional passive secondary damper integrated inside the plant (2 per bogie), with no
    /// coupling delay: the monolithic reference for quantifying the co-simulation's error.
    pub internal_damper: Option<SineDamper>,
}

impl TwoDof {
    /// Model at rest.
    ///
    /// ```
    /// use railcosim_plant::{TwoDof, TwoDofParams};
    /// let mut m = TwoDof::new(TwoDofParams::default());
    /// m.x[0] = 0.01; // carbody 10 mm up
    /// for _ in 0..1000 {
    ///     m.step(1e-3, 1, 0.0, |_| (0.0, 0.0));
    /// }
    /// assert!(m.x[0].abs() < 0.01);
    /// ```
    pub fn new(p: TwoDofParams) -> Self {
        Self {
            p,
            x: [0.0; 4],
            internal_damper: None,
        }
    }

    /// Secondary suspension force (springs, plus the internal damper if any), tension
    /// positive [N].
    #[inline]
    fn secondary(&self, s: &TwoDofState) -> f64 {
        let x = s[0] - s[1];
        let xd = s[2] - s[3];
        let spring = if self.p.nonlinear {
            2.0 * self.p.secondary_spring.force(x)
        } else {
            self.p.k_s * x
        };
        spring + self.internal_damper.map_or(0.0, |d| 2.0 * d.force(xd))
    }

    /// Primary suspension force for rail height `zr` [m] and rate `dzr` [m/s] [N].
    #[inline]
    fn primary(&self, s: &TwoDofState, zr: f64, dzr: f64) -> f64 {
        let d = s[1] - zr;
        let dd = s[3] - dzr;
        if self.p.nonlinear {
            4.0 * (self.p.primary_spring.force(d) + self.p.primary_damper.force(dd))
        } else {
            self.p.k_p * d + self.p.c_p * dd
        }
    }

    /// Time derivative of the state with damper force `fd` [N] and rail input (zr, dzr).
    #[inline]
    pub fn deriv(&self, s: &TwoDofState, fd: f64, zr: f64, dzr: f64) -> TwoDofState {
        let fs = self.secondary(s) + fd;
        let fp = self.primary(s, zr, dzr);
        [s[2], s[3], -fs / self.p.m_c, (fs - fp) / self.p.m_b]
    }

    /// Advances by `dt` [s] in `substeps` RK4 steps with damper force `fd` [N] held and the
    /// rail given by `rail(tau) -> (z [m], z' [m/s])` for tau in [0, 1] across the tick.
    pub fn step(&mut self, dt: f64, substeps: u32, fd: f64, rail: impl Fn(f64) -> (f64, f64)) {
        let n = substeps.max(1);
        let h = dt / n as f64;
        for i in 0..n {
            let t0 = i as f64 / n as f64;
            let tm = (i as f64 + 0.5) / n as f64;
            let t1 = (i as f64 + 1.0) / n as f64;
            let (z0, d0) = rail(t0);
            let (zm, dm) = rail(tm);
            let (z1, d1) = rail(t1);
            let x = self.x;
            let k1 = self.deriv(&x, fd, z0, d0);
            let k2 = self.deriv(&add(&x, &k1, 0.5 * h), fd, zm, dm);
            let k3 = self.deriv(&add(&x, &k2, 0.5 * h), fd, zm, dm);
            let k4 = self.deriv(&add(&x, &k3, h), fd, z1, d1);
            for j in 0..4 {
                self.x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
    }
}

#[inline]
fn add(x: &TwoDofState, k: &TwoDofState, h: f64) -> TwoDofState {
    [
        x[0] + h * k[0],
        x[1] + h * k[1],
        x[2] + h * k[2],
        x[3] + h * k[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_parameters_match_spec_table() {
        let p = TwoDofParams::default();
        assert!((p.k_s / 2.223e6 - 1.0).abs() < 1e-3);
        assert!((p.k_p / 2.409e6 - 1.0).abs() < 1e-3);
        assert!((p.c_p / 40e3 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn free_response_loses_energy() {
        // Linear springs, so that the quadratic form below is the exact stored energy.
        let mut m = TwoDof::new(TwoDofParams {
            nonlinear: false,
            ..Default::default()
        });
        m.internal_damper = Some(SineDamper::SECONDARY_VERTICAL);
        m.x[0] = 0.005;
        let energy = |m: &TwoDof| {
            let s = &m.x;
            0.5 * m.p.m_c * s[2] * s[2]
                + 0.5 * m.p.m_b * s[3] * s[3]
                + 0.5 * m.p.k_s * (s[0] - s[1]).powi(2)
                + 0.5 * m.p.k_p * s[1] * s[1]
        };
        let mut e = energy(&m);
        for _ in 0..20 {
            for _ in 0..100 {
                m.step(1e-3, 1, 0.0, |_| (0.0, 0.0));
            }
            let e2 = energy(&m);
            assert!(e2 < e, "energy grew: {e} -> {e2}");
            e = e2;
        }
        assert!(e < 0.2 * 0.5 * m.p.k_s * 0.005f64.powi(2));
    }
}
