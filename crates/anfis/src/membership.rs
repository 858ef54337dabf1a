//! Generalized bell membership function (ANFIS layer 1) and its analytic derivatives.
//!
//! `μ(x) = 1 / (1 + |(x − c)/a|^(2b))` (Jang 1993; MATLAB `gbellmf`).
//! `a` is the half-width (μ = 0.5 at `x = c ± a`), `b` controls the slope (at
//! `x = c ± a` the slope is `∓ b/(2a)`), `c` is the centre. All three are in the units of
//! the input. Because `b` is trained, `|t|^(2b)` is evaluated as `exp(b · ln t²)`: one
//! `ln` and one `exp` per MF, no `powf`.

use serde::{Deserialize, Serialize};

/// Parameters `a`, `b`, `c` of one generalized bell MF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GBell {
    /// Half-width (input units); must be finite and non-zero.
    pub a: f64,
    /// Slope exponent (dimensionless); `b > 0` for a bell shape.
    pub b: f64,
    /// Centre (input units).
    pub c: f64,
}

/// Membership value and the pieces the derivatives need, for one input value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GBellEval {
    /// μ(x).
    pub mu: f64,
    /// `x − c`.
    pub d: f64,
    /// `ln t²` with `t = (x − c)/a`; unused (set to 0) when `d == 0`.
    pub ln_t2: f64,
}

/// `∂μ/∂a`, `∂μ/∂b`, `∂μ/∂c` at one input value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GBellGrad {
    /// ∂μ/∂a.
    pub da: f64,
    /// ∂μ/∂b.
    pub db: f64,
    /// ∂μ/∂c.
    pub dc: f64,
}

impl GBell {
    /// Builds an MF from its parameters.
    pub const fn new(a: f64, b: f64, c: f64) -> Self {
        Self { a, b, c }
    }

    /// μ(x), in [0, 1].
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.eval_parts(x).mu
    }

    /// μ(x) together with `x − c` and `ln t²` for [`GBell::grad`].
    ///
    /// At `x = c` (t = 0) μ is 1 for `b > 0`, ½ for `b = 0`, 0 for `b < 0`, without
    /// evaluating `ln 0`. Very large `|t|^(2b)` overflows to +∞ and gives μ = 0.
    #[inline]
    pub fn eval_parts(&self, x: f64) -> GBellEval {
        let d = x - self.c;
        let t = d / self.a;
        let t2 = t * t;
        if t2 == 0.0 {
            let mu = if self.b > 0.0 {
                1.0
            } else if self.b == 0.0 {
                0.5
            } else {
                0.0
            };
            return GBellEval { mu, d, ln_t2: 0.0 };
        }
        let ln_t2 = t2.ln();
        let mu = 1.0 / (1.0 + (self.b * ln_t2).exp());
        GBellEval { mu, d, ln_t2 }
    }

    /// Analytic derivatives, never dividing by μ (docs/anfis.md §3.1):
    /// with `q = μ(1 − μ)`: `∂μ/∂a = (2b/a) q`, `∂μ/∂b = −q ln t²`, `∂μ/∂c = 2b q/(x − c)`;
    /// the last two are 0 at `x = c`.
    #[inline]
    pub fn grad(&self, e: &GBellEval) -> GBellGrad {
        let q = e.mu * (1.0 - e.mu);
        let two_b_q = 2.0 * self.b * q;
        if e.d == 0.0 {
            return GBellGrad {
                da: two_b_q / self.a,
                db: 0.0,
                dc: 0.0,
            };
        }
        GBellGrad {
            da: two_b_q / self.a,
            db: -q * e.ln_t2,
            dc: two_b_q / e.d,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_closed_form() {
        let m = GBell::new(0.7, 1.3, -0.2);
        for &x in &[-3.0, -0.9, -0.2, 0.0, 0.5, 4.0] {
            let t: f64 = (x - m.c) / m.a;
            let expect = 1.0 / (1.0 + t.abs().powf(2.0 * m.b));
            assert!((m.eval(x) - expect).abs() < 1e-15, "x = {x}");
        }
        assert_eq!(m.eval(m.c), 1.0);
        assert!((m.eval(m.c + m.a) - 0.5).abs() < 1e-15);
        assert!((m.eval(m.c - m.a) - 0.5).abs() < 1e-15);
        assert_eq!(GBell::new(1.0, 0.0, 0.0).eval(0.0), 0.5);
        assert_eq!(GBell::new(1.0, -1.0, 0.0).eval(0.0), 0.0);
        assert_eq!(GBell::new(1e-200, 2.0, 0.0).eval(1e200), 0.0);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let base = GBell::new(0.8, 1.7, 0.3);
        let h = 1e-6;
        for &x in &[-2.0, -0.1, 0.3 + 1e-3, 0.9, 2.5] {
            let g = base.grad(&base.eval_parts(x));
            let fd = |f: &dyn Fn(f64) -> GBell| (f(h).eval(x) - f(-h).eval(x)) / (2.0 * h);
            let da = fd(&|e| GBell::new(base.a + e, base.b, base.c));
            let db = fd(&|e| GBell::new(base.a, base.b + e, base.c));
            let dc = fd(&|e| GBell::new(base.a, base.b, base.c + e));
            for (an, num) in [(g.da, da), (g.db, db), (g.dc, dc)] {
                assert!(
                    (an - num).abs() < 1e-7 * (1.0 + num.abs()),
                    "x={x}: {an} vs {num}"
                );
            }
        }
        let g = base.grad(&base.eval_parts(base.c));
        assert_eq!((g.da, g.db, g.dc), (0.0, 0.0, 0.0));
    }
}
