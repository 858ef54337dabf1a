//! Plain least squares by the corrected semi-normal equations (CSNE, Björck 1987,
//! "Stability analysis of the method of seminormal equations"): the rows of `A` are kept,
//! `AᵀA + γ⁻¹I = UᵀU` is factored once by Cholesky, and the solution of `UᵀU θ = Aᵀy` is
//! refined with the residual computed from `A` itself,
//!
//! ```text
//! r = y − Aθ,   UᵀU δ = Aᵀr,   θ ← θ + δ
//! ```
//!
//! until the correction is at round-off level (or stops shrinking there). Each refinement divides the error by about
//! `1/(ε κ(A)²)`, so while `ε κ(A)² ≪ 1` the result has the accuracy of a QR solution
//! (the Mackey–Glass benchmark: κ ≈ 10⁵, `ε κ² ≈ 10⁻⁶`, two or three refinements), at the
//! cost of the Gram matrix: column dot products that vectorise, about a third of the
//! row-by-row Givens rotations' multiply-adds and none of their square roots and
//! divisions. When the Cholesky factorisation meets a non-positive pivot or the
//! refinement does not converge (κ near 1/√ε, or a column without data), the rows are
//! rotated into a [`GivensLse`] instead, whose answer is then returned.

use crate::dot::dot;
use crate::lse::GivensLse;

/// Most refinement steps before the Givens fallback.
const MAX_REFINEMENTS: usize = 8;

/// Least squares `min ‖Aθ − y‖² + γ⁻¹‖θ‖²` by CSNE, rows streamed in.
#[derive(Debug, Clone)]
pub struct SemiNormalLse {
    n: usize,
    ridge: f64,
    /// Rows of A (row-major, `m × n`).
    rows: Vec<f64>,
    /// y.
    ys: Vec<f64>,
    /// Columns of A (column-major copy, `n × m`).
    cols: Vec<f64>,
    /// Cholesky factor U, upper triangle (row-major, stride n).
    u: Vec<f64>,
    theta: Vec<f64>,
    resid: Vec<f64>,
    rhs: Vec<f64>,
    fallback: GivensLse,
}

impl SemiNormalLse {
    /// A fresh estimator for `n` parameters with ridge `1/gamma` (`f64::INFINITY`: none).
    pub fn new(n: usize, gamma: f64) -> Self {
        Self {
            n,
            ridge: 1.0 / gamma,
            rows: Vec::new(),
            ys: Vec::new(),
            cols: Vec::new(),
            u: vec![0.0; n * n],
            theta: vec![0.0; n],
            resid: Vec::new(),
            rhs: vec![0.0; n],
            fallback: GivensLse::new(n, gamma),
        }
    }

    /// Forgets every row (keeps the buffers).
    pub fn reset(&mut self) {
        self.rows.clear();
        self.ys.clear();
        self.theta.fill(0.0);
    }

    /// Adds one equation `aᵀ θ ≈ y`.
    ///
    /// # Panics
    /// If `a.len()` differs from the size given to [`SemiNormalLse::new`].
    pub fn update(&mut self, a: &[f64], y: f64) {
        assert_eq!(a.len(), self.n, "SemiNormalLse::update: row length");
        self.rows.extend_from_slice(a);
        self.ys.push(y);
    }

    /// The solution for the rows added since the last [`SemiNormalLse::reset`].
    pub fn solve(&mut self) -> &[f64] {
        self.transpose();
        if self.factor() && self.refine() {
            return &self.theta;
        }
        self.fallback.reset();
        for (a, &y) in self.rows.chunks_exact(self.n).zip(&self.ys) {
            self.fallback.update(a, y);
        }
        self.theta.copy_from_slice(self.fallback.solve());
        &self.theta
    }

    fn transpose(&mut self) {
        let (n, m) = (self.n, self.ys.len());
        self.cols.resize(n * m, 0.0);
        for (s, row) in self.rows.chunks_exact(n).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                self.cols[j * m + s] = v;
            }
        }
    }

    /// Gram matrix plus ridge, factored in place; `false` on a non-positive pivot.
    fn factor(&mut self) -> bool {
        let (n, m) = (self.n, self.ys.len());
        let u = &mut self.u;
        for i in 0..n {
            let ci = &self.cols[i * m..(i + 1) * m];
            for j in i..n {
                u[i * n + j] = dot(ci, &self.cols[j * m..(j + 1) * m]);
            }
            u[i * n + i] += self.ridge;
        }
        for i in 0..n {
            let mut d = u[i * n + i];
            for k in 0..i {
                d -= u[k * n + i] * u[k * n + i];
            }
            if !(d.is_finite() && d > 0.0) {
                return false;
            }
            let d = d.sqrt();
            u[i * n + i] = d;
            for j in i + 1..n {
                let mut v = u[i * n + j];
                for k in 0..i {
                    v -= u[k * n + i] * u[k * n + j];
                }
                u[i * n + j] = v / d;
            }
        }
        true
    }

    /// θ from Aᵀy, then corrections until they stop mattering; `false` if they do not.
    fn refine(&mut self) -> bool {
        let m = self.ys.len();
        self.theta.fill(0.0);
        self.resid.clear();
        self.resid.extend_from_slice(&self.ys);
        let mut prev = f64::INFINITY;
        for _ in 0..=MAX_REFINEMENTS {
            let ridge = self.ridge;
            for (i, (g, t)) in self.rhs.iter_mut().zip(&self.theta).enumerate() {
                // The ridge's part of the gradient at the current θ: γ⁻¹ θ_i.
                let rt = if ridge == 0.0 { 0.0 } else { ridge * t };
                *g = dot(&self.cols[i * m..(i + 1) * m], &self.resid) - rt;
            }
            cholesky_solve(&self.u, self.n, &mut self.rhs);
            let (mut step, mut size) = (0.0f64, 0.0f64);
            for (t, d) in self.theta.iter_mut().zip(&self.rhs) {
                *t += d;
                step = step.max(d.abs());
                size = size.max(t.abs());
            }
            if !(step.is_finite() && size.is_finite()) {
                return false;
            }
            for ((r, row), &y) in self
                .resid
                .iter_mut()
                .zip(self.rows.chunks_exact(self.n))
                .zip(&self.ys)
            {
                *r = y - dot(row, &self.theta);
            }
            // Converged, or stalled at the round-off floor of the residual (a correction
            // no longer halving, and below sqrt(eps) of the solution).
            if step <= 4.0 * f64::EPSILON * size
                || (step > 0.5 * prev && step <= f64::EPSILON.sqrt() * size)
            {
                return true;
            }
            prev = step;
        }
        false
    }
}

/// Solves `UᵀU x = b` in place (U upper, row-major, stride n).
fn cholesky_solve(u: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= u[k * n + i] * b[k];
        }
        b[i] = v / u[i * n + i];
    }
    for i in (0..n).rev() {
        let v = b[i] - dot(&u[i * n + i + 1..(i + 1) * n], &b[i + 1..]);
        b[i] = v / u[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn matches_givens_on_an_ill_conditioned_problem() {
        // Nearly collinear columns (kappa ~ 1e5) and a noisy right-hand side.
        let n = 5;
        let mut st = 3;
        let mut csne = SemiNormalLse::new(n, f64::INFINITY);
        let mut qr = GivensLse::new(n, f64::INFINITY);
        for k in 0..300 {
            let t = k as f64 / 299.0;
            let a: Vec<f64> = (0..n)
                .map(|j| 1.0 + 1e-2 * t.powi(j as i32) + 1e-5 * lcg(&mut st))
                .collect();
            let y = 0.3 + t + 1e-3 * lcg(&mut st);
            csne.update(&a, y);
            qr.update(&a, y);
        }
        let q = qr.solve().to_vec();
        let c = csne.solve();
        let scale = q.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for (x, y) in c.iter().zip(&q) {
            assert!((x - y).abs() < 1e-7 * scale, "{x} vs {y}");
        }
    }

    #[test]
    fn ridge_and_reset_and_fallback() {
        // One equation, two unknowns with a ridge: the minimum-norm ridge solution.
        let mut s = SemiNormalLse::new(2, 1e6);
        s.update(&[1.0, 1.0], 2.0);
        let expect = 2.0 / (2.0 + 1e-6);
        for v in s.solve() {
            assert!((v - expect).abs() < 1e-9, "{v}");
        }
        // Without a ridge the Gram matrix is singular: the Givens fallback answers, with
        // 0 for the column that never saw data.
        let mut s = SemiNormalLse::new(2, f64::INFINITY);
        s.update(&[1.0, 0.0], 3.0);
        assert_eq!(s.solve(), &[3.0, 0.0]);
        s.reset();
        s.update(&[2.0, 0.0], 4.0);
        s.update(&[0.0, 1.0], 5.0);
        assert_eq!(s.solve(), &[2.0, 5.0]);
    }
}
