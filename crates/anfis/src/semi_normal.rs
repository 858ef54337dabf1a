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

use crate::dot::{dot, dot_tile};
use crate::lse::{cholesky_upper, GivensLse};
use crate::simd;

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

    /// `cols` from `rows`, eight rows at a time, so that each column receives a run of
    /// eight consecutive values (one cache line) instead of one scattered store per value.
    fn transpose(&mut self) {
        const BLOCK: usize = 8;
        let (n, m) = (self.n, self.ys.len());
        self.cols.resize(n * m, 0.0);
        for (b, block) in self.rows.chunks(BLOCK * n).enumerate() {
            let s0 = b * BLOCK;
            for (j, col) in self.cols.chunks_exact_mut(m).enumerate() {
                for (dst, row) in col[s0..].iter_mut().zip(block.chunks_exact(n)) {
                    *dst = row[j];
                }
            }
        }
    }

    /// Gram matrix plus ridge, factored in place; `false` on a non-positive pivot.
    fn factor(&mut self) -> bool {
        let (n, m) = (self.n, self.ys.len());
        let u = &mut self.u;
        gram_upper(&self.cols, n, m, u);
        for i in 0..n {
            u[i * n + i] += self.ridge;
        }
        cholesky_upper(u, n).is_ok()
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
            dots_with(&self.cols, m, &self.resid, &mut self.rhs);
            for (g, t) in self.rhs.iter_mut().zip(&self.theta) {
                // The ridge's part of the gradient at the current θ: γ⁻¹ θ_i.
                let rt = if ridge == 0.0 { 0.0 } else { ridge * t };
                *g -= rt;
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
            dots_with(&self.rows, self.n, &self.theta, &mut self.resid);
            for (r, &y) in self.resid.iter_mut().zip(&self.ys) {
                *r = y - *r;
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

simd::multiversion! {
    /// Upper triangle of the Gram matrix of the `n` columns of length `m` in `cols`
    /// (column-major) into `u` (row-major, stride `n`): `u_ij = cᵢ · c_j` for `j ≥ i`, each
    /// entry exactly [`dot`]'s sum (same partial sums, same order). Computed in tiles of
    /// two by four columns, so every loaded column value serves several products.
    fn gram_upper(cols: &[f64], n: usize, m: usize, u: &mut [f64]) {
        let col = |k: usize| &cols[k * m..(k + 1) * m];
        let mut i = 0;
        while i + 2 <= n {
            let mut j = i;
            while j + 4 <= n {
                let t = dot_tile([col(i), col(i + 1)], [col(j), col(j + 1), col(j + 2), col(j + 3)]);
                for (ii, row) in t.iter().enumerate() {
                    for (jj, &v) in row.iter().enumerate() {
                        if j + jj >= i + ii {
                            u[(i + ii) * n + j + jj] = v;
                        }
                    }
                }
                j += 4;
            }
            for ii in i..i + 2 {
                for jj in j.max(ii)..n {
                    u[ii * n + jj] = dot(col(ii), col(jj));
                }
            }
            i += 2;
        }
        for jj in i..n {
            u[i * n + jj] = dot(col(i), col(jj));
        }
    }
}

simd::multiversion! {
    /// `out_k = v_k · x` for the consecutive vectors `v_k` of length `len` in `vs`, each
    /// exactly [`dot`]'s sum, four at a time.
    fn dots_with(vs: &[f64], len: usize, x: &[f64], out: &mut [f64]) {
        if len == 0 {
            out.fill(0.0);
            return;
        }
        let mut outs = out.chunks_exact_mut(4);
        let mut blocks = vs.chunks_exact(4 * len);
        for (o, v) in outs.by_ref().zip(blocks.by_ref()) {
            let (v0, rest) = v.split_at(len);
            let (v1, rest) = rest.split_at(len);
            let (v2, v3) = rest.split_at(len);
            let [t] = dot_tile([x], [v0, v1, v2, v3]);
            o.copy_from_slice(&t);
        }
        for (o, v) in outs.into_remainder().iter_mut().zip(blocks.remainder().chunks_exact(len)) {
            *o = dot(v, x);
        }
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
    fn the_tiled_gram_matrix_is_the_column_dot_products_to_the_bit() {
        let mut st = 11;
        for n in 1..12 {
            for m in [0usize, 1, 3, 4, 9, 37] {
                let cols: Vec<f64> = (0..n * m).map(|_| lcg(&mut st)).collect();
                let mut u = vec![f64::NAN; n * n];
                gram_upper(&cols, n, m, &mut u);
                for i in 0..n {
                    for j in i..n {
                        let expect = dot(&cols[i * m..(i + 1) * m], &cols[j * m..(j + 1) * m]);
                        assert_eq!(
                            u[i * n + j].to_bits(),
                            expect.to_bits(),
                            "n {n} m {m} ({i}, {j})"
                        );
                    }
                }
            }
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
