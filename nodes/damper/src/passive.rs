//! The paper's nonlinear passive damper laws (Eq. 3-6, Table 1 as read by docs/vehicle-model.md
//! §2.2-2.4): F = Fmax (sin(clamp(g v + h, -pi/2, pi/2)) - sin h) and the yaw damper's
//! F = Fmax (tanh(g v + h) - tanh h). Tension (extension-resisting) positive.

use std::f64::consts::FRAC_PI_2;

/// Sine-law damper with the clamp at the knee v_sat = (pi/2 - h)/g and the v = 0 offset
/// removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineDamper {
    /// Force scale Fmax [N] (not in the paper; proposed values from docs/vehicle-model.md §2.4).
    pub fmax: f64,
    /// Velocity gain g [s/m] (Table 1 "a" column of the damper rows).
    pub g: f64,
    /// Phase h [rad] (Table 1 "b" column).
    pub h: f64,
}

impl SineDamper {
    /// Primary vertical damper, per axle-box (8): Fmax 2110 N, g 4.739 s/m, h 7.63e-5 rad;
    /// c0 = 10.0 kN s/m.
    pub const PRIMARY_VERTICAL: SineDamper = SineDamper {
        fmax: 2110.0,
        g: 4.739,
        h: 7.63e-5,
    };
    /// Secondary vertical damper, per bogie side (4): Fmax 11450 N, g 2.621 s/m,
    /// h -0.00202 rad; c0 = 30.0 kN s/m.
    pub const SECONDARY_VERTICAL: SineDamper = SineDamper {
        fmax: 11450.0,
        g: 2.621,
        h: -0.00202,
    };
    /// Secondary lateral damper, per bogie (2): Fmax 6680 N, g 4.791 s/m, h -0.00357 rad;
    /// c0 = 32.0 kN s/m.
    pub const SECONDARY_LATERAL: SineDamper = SineDamper {
        fmax: 6680.0,
        g: 4.791,
        h: -0.00357,
    };

    /// Force at extension velocity `v` [m/s] -> [N].
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        let arg = (self.g * v + self.h).clamp(-FRAC_PI_2, FRAC_PI_2);
        self.fmax * (arg.sin() - self.h.sin())
    }

    /// Linearised coefficient at v = 0, Fmax g cos h [N s/m].
    pub fn c0(&self) -> f64 {
        self.fmax * self.g * self.h.cos()
    }
}

/// Tanh-law (yaw) damper with the v = 0 offset removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhDamper {
    /// Force scale Fmax [N] (proposed 10 kN, docs/vehicle-model.md §2.4).
    pub fmax: f64,
    /// Velocity gain g [s/m] (the duplicated Table 1 row: 26.929).
    pub g: f64,
    /// Phase h [rad] (0.016387).
    pub h: f64,
}

impl TanhDamper {
    /// Yaw damper, per bogie side (4): c0 = 269 kN s/m.
    pub const YAW: TanhDamper = TanhDamper {
        fmax: 10_000.0,
        g: 26.929,
        h: 0.016387,
    };

    /// Force at extension velocity `v` [m/s] -> [N].
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        self.fmax * ((self.g * v + self.h).tanh() - self.h.tanh())
    }

    /// Linearised coefficient at v = 0, Fmax g (1 - tanh^2 h) [N s/m].
    pub fn c0(&self) -> f64 {
        let t = self.h.tanh();
        self.fmax * self.g * (1.0 - t * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_coefficients_match_spec() {
        assert!((SineDamper::PRIMARY_VERTICAL.c0() - 10_000.0).abs() < 10.0);
        assert!((SineDamper::SECONDARY_VERTICAL.c0() - 30_000.0).abs() < 30.0);
        assert!((SineDamper::SECONDARY_LATERAL.c0() - 32_000.0).abs() < 40.0);
        assert!((TanhDamper::YAW.c0() - 269_000.0).abs() < 300.0);
    }

    #[test]
    fn zero_at_rest_dissipative_and_clamped() {
        for d in [
            SineDamper::PRIMARY_VERTICAL,
            SineDamper::SECONDARY_VERTICAL,
            SineDamper::SECONDARY_LATERAL,
        ] {
            assert_eq!(d.force(0.0), 0.0);
            for &v in &[-1.0, -0.3, -0.01, 0.01, 0.3, 1.0] {
                assert!(d.force(v) * v > 0.0, "v = {v}");
            }
            // Past the knee the force stays on its plateau instead of falling.
            let vsat = (FRAC_PI_2 - d.h) / d.g;
            assert_eq!(d.force(vsat * 1.5), d.force(vsat * 3.0));
            assert!(d.force(vsat * 1.5) >= d.force(vsat * 0.9));
        }
        assert!((SineDamper::SECONDARY_VERTICAL.force(0.0)).abs() < 1e-12);
        assert_eq!(TanhDamper::YAW.force(0.0), 0.0);
        // v_sat of the secondary vertical damper is 0.600 m/s (docs/vehicle-model.md §2.4).
        let d = SineDamper::SECONDARY_VERTICAL;
        assert!(((FRAC_PI_2 - d.h) / d.g - 0.600).abs() < 1e-3);
    }
}
