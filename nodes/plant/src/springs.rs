//! The paper's fitted spring laws (Eq. 1-2, Table 1) in the incremental form about static
//! equilibrium (docs/vehicle-model.md §2.3, "Option A"): F(x) = c1 (e^{-c2 x} - 1) + c3 x^2,
//! tension positive, x = extension from equilibrium. Gravity is dropped: it balances the
//! preload.

/// F(x) = c1 (exp(-c2 x) - 1) + c3 x^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpQuadSpring {
    /// c1 [N] (a1 or b1 of Table 1: the preload, negative = compressive).
    pub c1: f64,
    /// c2 [1/m].
    pub c2: f64,
    /// c3 [N/m^2].
    pub c3: f64,
}

impl ExpQuadSpring {
    /// Primary vertical spring, per axle-box (8): a1 = -70 032.9 N, a2 = 8.60 1/m,
    /// a3 = 1 182 302.18 N/m^2; tangent stiffness at equilibrium 602 kN/m.
    pub const PRIMARY: ExpQuadSpring = ExpQuadSpring {
        c1: -70_032.9,
        c2: 8.60,
        c3: 1_182_302.18,
    };
    /// Secondary vertical spring, per bogie side (4): b1 = -40 703.7 N, b2 = 27.31 1/m,
    /// b3 = 4 898 875.651 N/m^2; tangent stiffness at equilibrium 1.112 MN/m.
    pub const SECONDARY: ExpQuadSpring = ExpQuadSpring {
        c1: -40_703.7,
        c2: 27.31,
        c3: 4_898_875.651,
    };

    /// Incremental force at extension `x` [m] -> [N].
    #[inline]
    pub fn force(&self, x: f64) -> f64 {
        self.c1 * ((-self.c2 * x).exp() - 1.0) + self.c3 * x * x
    }

    /// Tangent stiffness at `x` [N/m].
    #[inline]
    pub fn stiffness(&self, x: f64) -> f64 {
        -self.c1 * self.c2 * (-self.c2 * x).exp() + 2.0 * self.c3 * x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_table_of_tangent_stiffness_and_force() {
        let p = ExpQuadSpring::PRIMARY;
        let s = ExpQuadSpring::SECONDARY;
        assert!((p.stiffness(0.0) - 602_283.0).abs() < 1.0);
        assert!((s.stiffness(0.0) - 1_111_618.0).abs() < 1.0);
        // docs/vehicle-model.md §2.2 table (x = +-10, +-20 mm).
        for (x, kp, fp, ks, fs) in [
            (-0.020, 668e3, -12.67e3, 1.723e6, -27.6e3),
            (-0.010, 633e3, -6.17e3, 1.363e6, -12.3e3),
            (0.010, 576e3, 5.89e3, 0.944e6, 10.2e3),
            (0.020, 554e3, 11.54e3, 0.840e6, 19.1e3),
        ] {
            assert!((p.stiffness(x) / kp - 1.0).abs() < 2e-3, "kp at {x}");
            assert!((p.force(x) / fp - 1.0).abs() < 2e-3, "fp at {x}");
            assert!((s.stiffness(x) / ks - 1.0).abs() < 3e-3, "ks at {x}");
            assert!((s.force(x) / fs - 1.0).abs() < 5e-3, "fs at {x}");
        }
        assert_eq!(p.force(0.0), 0.0);
    }
}
