//! Least-squares estimators for the consequent parameters (ANFIS forward pass).
//!
//! [`SequentialLse`] is the recursive (Kalman-filter) form of Jang 1993 (sequential LSE),
//! as in MATLAB `learning.c` (`anfisKalman`):
//!
//! ```text
//! S_{p+1} = S_p − S_p a aᵀ S_p / (1 + aᵀ S_p a)
//! θ_{p+1} = θ_p + S_{p+1} a (y_p − aᵀ θ_p),      θ_0 = 0,  S_0 = γ I,  γ = 10⁶
//! ```
//!
//! which equals batch least squares with a ridge `1/γ`:
//! `θ = (AᵀA + γ⁻¹ I)⁻¹ Aᵀ y`. [`NormalEquations`] computes that batch form directly
//! (accumulate the upper triangle of `AᵀA`, then Cholesky), which costs about a third
//! of the recursive form per sample. [`GivensLse`] rotates each row into a triangular
//! factor (square-root information form): same cost as the recursive form, and with no
//! ridge it gives the plain least-squares solution accurately.
//!
//! All three touch only the upper triangle (`j ≥ i`) of an `n × n` matrix: `S` and `AᵀA`
//! are symmetric, `R` is triangular. [`SequentialLse`] packs it; the other two keep the
//! full row-major stride.

use crate::dot::dot;
use crate::error::{AnfisError, Result};
use crate::simd;

/// Recursive least squares with `S_0 = γ I`, `θ_0 = 0` (docs/anfis.md §3.2 step 1).
///
/// `S` is symmetric, so only its upper triangle is kept, packed row by row (`n(n+1)/2`
/// values: 47 kB for the damper's 108 parameters, which stays in the L1 cache). Each
/// [`SequentialLse::update`] makes **one** pass over it: row `i` first receives the
/// previous sample's rank-one downdate `S ← S − (S a)(S a)ᵀ/(1 + aᵀS a)` and is then
/// multiplied into this sample's `S a`. Every element sees exactly the operations, in
/// the same order, of the two-pass form (downdate after the sample, product before the
/// next), so the estimates are the same to the bit; only the memory traffic halves.
#[derive(Debug, Clone)]
pub struct SequentialLse {
    n: usize,
    gamma: f64,
    /// Upper triangle of S, packed: row `i` holds `S_ii … S_i,n−1`.
    s: Vec<f64>,
    theta: Vec<f64>,
    /// `S a` of the sample being added.
    sa: Vec<f64>,
    /// `S a` of the previous sample, whose downdate of `S` is still to be applied
    /// (all zero when none is pending).
    pending: Vec<f64>,
    /// `1/(1 + aᵀ S a)` of the previous sample (0 when none is pending).
    pending_inv: f64,
}

impl SequentialLse {
    /// A fresh estimator for `n` parameters with `S_0 = gamma · I` (`gamma` finite and
    /// > 0; [`crate::TrainOptions::validate`] checks it for training).
    pub fn new(n: usize, gamma: f64) -> Self {
        let mut lse = Self {
            n,
            gamma,
            s: vec![0.0; n * (n + 1) / 2],
            theta: vec![0.0; n],
            sa: vec![0.0; n],
            pending: vec![0.0; n],
            pending_inv: 0.0,
        };
        lse.reset();
        lse
    }

    /// Back to `S = γ I`, `θ = 0` (MATLAB resets every epoch).
    pub fn reset(&mut self) {
        self.s.fill(0.0);
        let mut start = 0;
        for i in 0..self.n {
            self.s[start] = self.gamma;
            start += self.n - i;
        }
        self.theta.fill(0.0);
        self.pending.fill(0.0);
        self.pending_inv = 0.0;
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` for an estimator of zero parameters.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Adds one equation `aᵀ θ ≈ y`.
    ///
    /// # Panics
    /// If `a.len() != self.len()`.
    pub fn update(&mut self, a: &[f64], y: f64) {
        let n = self.n;
        assert_eq!(a.len(), n, "SequentialLse::update: row length");
        self.sa.fill(0.0);
        fused_pass(
            &mut self.s,
            &self.pending,
            self.pending_inv,
            a,
            &mut self.sa,
        );
        let denom = 1.0 + dot(a, &self.sa);
        let err = y - dot(a, &self.theta);
        let inv = 1.0 / denom;
        // θ ← θ + S_{p+1} a e,  S_{p+1} a = S_p a / denom.
        let g = err * inv;
        for (t, &v) in self.theta.iter_mut().zip(&self.sa) {
            *t += g * v;
        }
        // This sample's downdate of S waits for the next pass.
        std::mem::swap(&mut self.sa, &mut self.pending);
        self.pending_inv = inv;
    }

    /// Current estimate θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }
}

simd::multiversion! {
    /// The pass of [`SequentialLse::update`] over the packed `S`: every row receives the
    /// pending downdate (`pending`, `pending_inv`) and adds its part of `S a` to `sa`
    /// (zeroed by the caller).
    fn fused_pass(s: &mut [f64], pending: &[f64], pending_inv: f64, a: &[f64], sa: &mut [f64]) {
        let n = a.len();
        let mut rows = s;
        for i in 0..n {
            let (row, rest) = rows.split_at_mut(n - i);
            rows = rest;
            let f = pending[i] * pending_inv;
            downdate_and_multiply(row, &pending[i..], f, &a[i..], &mut sa[i..]);
        }
    }
}

/// One packed row `i` of `S` (`row = S_ii … S_i,n−1`): applies the pending downdate
/// `row_j −= f · p_j` (`f = p_i/(1 + aᵀSa)` of the previous sample), then adds the row's
/// part of `S a` for the symmetric `S`: `row_j a_i` to `sa_j` (`j > i`) and
/// `S_ii a_i + Σ_{j>i} S_ij a_j` to `sa_i`. `p`, `a`, `sa` start at index `i`.
///
/// The sum over `j > i` uses four partial sums exactly as [`dot`] does, so the result
/// is that of the plain two-pass loops to the bit.
#[inline(always)]
fn downdate_and_multiply(row: &mut [f64], p: &[f64], f: f64, a: &[f64], sa: &mut [f64]) {
    let len = row.len();
    let (p, a, sa) = (&p[..len], &a[..len], &mut sa[..len]);
    let ai = a[0];
    let diag = row[0] - f * p[0];
    row[0] = diag;
    let (row_c, row_t) = row[1..].as_chunks_mut::<4>();
    let (p_c, p_t) = p[1..].as_chunks::<4>();
    let (a_c, a_t) = a[1..].as_chunks::<4>();
    let (sa_i, sa_r) = sa.split_at_mut(1);
    let (sa_c, sa_t) = sa_r.as_chunks_mut::<4>();
    let mut acc = [0.0f64; 4];
    for (((r, p), a), s) in row_c.iter_mut().zip(p_c).zip(a_c).zip(sa_c.iter_mut()) {
        let v = [
            r[0] - f * p[0],
            r[1] - f * p[1],
            r[2] - f * p[2],
            r[3] - f * p[3],
        ];
        *r = v;
        acc = [
            acc[0] + v[0] * a[0],
            acc[1] + v[1] * a[1],
            acc[2] + v[2] * a[2],
            acc[3] + v[3] * a[3],
        ];
        *s = [
            s[0] + v[0] * ai,
            s[1] + v[1] * ai,
            s[2] + v[2] * ai,
            s[3] + v[3] * ai,
        ];
    }
    // Through memory, so that the compiler keeps the four lanes in order in the loop
    // above instead of regrouping them for this reduction (which costs shuffles).
    let acc = std::hint::black_box(acc);
    let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (((r, p), a), s) in row_t.iter_mut().zip(p_t).zip(a_t).zip(sa_t.iter_mut()) {
        let v = *r - f * p;
        *r = v;
        sum += v * a;
        *s += v * ai;
    }
    sa_i[0] += diag * ai + sum;
}

/// Batch least squares with ridge `1/γ` via the normal equations and Cholesky.
#[derive(Debug, Clone)]
pub struct NormalEquations {
    n: usize,
    gamma: f64,
    /// Upper triangle of AᵀA (row-major, full stride n).
    ata: Vec<f64>,
    aty: Vec<f64>,
    theta: Vec<f64>,
}

impl NormalEquations {
    /// A fresh accumulator for `n` parameters; the solve adds `1/gamma` on the diagonal
    /// (`gamma > 0`).
    pub fn new(n: usize, gamma: f64) -> Self {
        Self {
            n,
            gamma,
            ata: vec![0.0; n * n],
            aty: vec![0.0; n],
            theta: vec![0.0; n],
        }
    }

    /// Clears the accumulated sums.
    pub fn reset(&mut self) {
        self.ata.fill(0.0);
        self.aty.fill(0.0);
        self.theta.fill(0.0);
    }

    /// Adds one equation `aᵀ θ ≈ y`.
    ///
    /// # Panics
    /// If `a.len()` differs from the size given to [`NormalEquations::new`].
    pub fn update(&mut self, a: &[f64], y: f64) {
        let n = self.n;
        assert_eq!(a.len(), n, "NormalEquations::update: row length");
        for i in 0..n {
            let ai = a[i];
            if ai == 0.0 {
                continue;
            }
            self.aty[i] += ai * y;
            let row = &mut self.ata[i * n + i..(i + 1) * n];
            for (dst, &aj) in row.iter_mut().zip(&a[i..]) {
                *dst += ai * aj;
            }
        }
    }

    /// Solves `(AᵀA + γ⁻¹ I) θ = Aᵀ y` and returns θ. Consumes the accumulated matrix
    /// (call [`NormalEquations::reset`] before accumulating again).
    ///
    /// # Errors
    /// [`AnfisError::SingularNormalMatrix`] if the factorisation meets a non-positive pivot.
    pub fn solve(&mut self) -> Result<&[f64]> {
        let n = self.n;
        let ridge = 1.0 / self.gamma;
        let m = &mut self.ata;
        for i in 0..n {
            m[i * n + i] += ridge;
        }
        cholesky_upper(m, n).map_err(|pivot| AnfisError::SingularNormalMatrix { pivot })?;
        // Uᵀ z = Aᵀ y, then U θ = z.
        let t = &mut self.theta;
        t.copy_from_slice(&self.aty);
        for i in 0..n {
            let mut v = t[i];
            for k in 0..i {
                v -= m[k * n + i] * t[k];
            }
            t[i] = v / m[i * n + i];
        }
        for i in (0..n).rev() {
            let mut v = t[i];
            for k in i + 1..n {
                v -= m[i * n + k] * t[k];
            }
            t[i] = v / m[i * n + i];
        }
        Ok(&self.theta)
    }
}

/// In-place upper Cholesky factorisation `M = UᵀU` of the symmetric `n × n` matrix whose
/// upper triangle is in `m` (row-major, stride `n`); `U` replaces it. `Err(i)` if pivot `i`
/// is not positive and finite.
///
/// Row `i` of `U` is `(m_ij − Σ_{k<i} u_ki u_kj) / u_ii`, the sum subtracted term by term
/// in increasing `k`. It is formed by subtracting `u_ki` times the finished row `k` from
/// row `i` for `k = 0, 1, …`: the same operations in the same order as the column-wise
/// inner products, but over contiguous rows, which vectorise, instead of strided
/// columns.
pub(crate) fn cholesky_upper(m: &mut [f64], n: usize) -> std::result::Result<(), usize> {
    for i in 0..n {
        let (done, rest) = m.split_at_mut(i * n);
        let row = &mut rest[i..n];
        for row_k in done.chunks_exact(n) {
            let (f, tail) = (row_k[i], &row_k[i..]);
            for (dst, &ukj) in row.iter_mut().zip(tail) {
                *dst -= f * ukj;
            }
        }
        let d = row[0];
        if !(d.is_finite() && d > 0.0) {
            return Err(i);
        }
        let d = d.sqrt();
        row[0] = d;
        for v in &mut row[1..] {
            *v /= d;
        }
    }
    Ok(())
}

/// Least squares by a Givens QR factorisation updated one row at a time (the
/// square-root information form of RLS): `R` starts as `γ^{-1/2} I` and every row is
/// rotated into it, so `RᵀR = AᵀA + γ⁻¹I` without ever forming `AᵀA`. With `γ = ∞`
/// (`ridge = 0`) this is the plain least-squares solution, accurate to about machine
/// precision times cond(A) (the recursive form loses about cond(A)² and needs the
/// ridge). Cost per row ≈ 2n² multiply-adds, like [`SequentialLse`].
#[derive(Debug, Clone)]
pub struct GivensLse {
    n: usize,
    ridge_sqrt: f64,
    /// Upper-triangular R (row-major, full stride n).
    r: Vec<f64>,
    /// Qᵀ y.
    z: Vec<f64>,
    v: Vec<f64>,
    theta: Vec<f64>,
}

impl GivensLse {
    /// A fresh estimator for `n` parameters with ridge `1/gamma` (`gamma > 0`;
    /// `f64::INFINITY` for none).
    pub fn new(n: usize, gamma: f64) -> Self {
        let mut lse = Self {
            n,
            ridge_sqrt: (1.0 / gamma).sqrt(),
            r: vec![0.0; n * n],
            z: vec![0.0; n],
            v: vec![0.0; n],
            theta: vec![0.0; n],
        };
        lse.reset();
        lse
    }

    /// Back to `R = γ^{-1/2} I`, `Qᵀy = 0`.
    pub fn reset(&mut self) {
        self.r.fill(0.0);
        for i in 0..self.n {
            self.r[i * self.n + i] = self.ridge_sqrt;
        }
        self.z.fill(0.0);
        self.theta.fill(0.0);
    }

    /// Adds one equation `aᵀ θ ≈ y`.
    ///
    /// # Panics
    /// If `a.len()` differs from the size given to [`GivensLse::new`].
    pub fn update(&mut self, a: &[f64], y: f64) {
        let n = self.n;
        assert_eq!(a.len(), n, "GivensLse::update: row length");
        self.v.copy_from_slice(a);
        let mut yv = y;
        for k in 0..n {
            let vk = self.v[k];
            if vk == 0.0 {
                continue;
            }
            let row = &mut self.r[k * n + k..(k + 1) * n];
            let rkk = row[0];
            let h = (rkk * rkk + vk * vk).sqrt();
            let (c, s) = (rkk / h, vk / h);
            row[0] = h;
            for (rj, vj) in row[1..].iter_mut().zip(&mut self.v[k + 1..]) {
                let (r0, v0) = (*rj, *vj);
                *rj = c * r0 + s * v0;
                *vj = c * v0 - s * r0;
            }
            let z0 = self.z[k];
            self.z[k] = c * z0 + s * yv;
            yv = c * yv - s * z0;
        }
    }

    /// Solves `R θ = Qᵀy` by back substitution. A parameter whose column never received
    /// a non-zero value (zero pivot) is set to 0.
    pub fn solve(&mut self) -> &[f64] {
        let n = self.n;
        for i in (0..n).rev() {
            let row = &self.r[i * n..(i + 1) * n];
            let v = self.z[i] - dot(&row[i + 1..], &self.theta[i + 1..]);
            self.theta[i] = if row[i] == 0.0 { 0.0 } else { v / row[i] };
        }
        &self.theta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic pseudo-random generator for test matrices.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn sequential_and_batch_agree_and_recover_the_truth() {
        let n = 7;
        let truth: Vec<f64> = (0..n).map(|k| 0.5 * k as f64 - 1.0).collect();
        let mut rls = SequentialLse::new(n, 1e6);
        let mut ne = NormalEquations::new(n, 1e6);
        let mut st = 42;
        let mut a = vec![0.0; n];
        for _ in 0..200 {
            for v in a.iter_mut() {
                *v = lcg(&mut st);
            }
            let y: f64 =
                a.iter().zip(&truth).map(|(x, t)| x * t).sum::<f64>() + 1e-3 * lcg(&mut st);
            rls.update(&a, y);
            ne.update(&a, y);
        }
        let batch = ne.solve().unwrap().to_vec();
        for k in 0..n {
            assert!((rls.theta()[k] - batch[k]).abs() < 1e-9, "{k}");
            assert!((batch[k] - truth[k]).abs() < 1e-3, "{k}");
        }
        rls.reset();
        assert!(rls.theta().iter().all(|&t| t == 0.0));
    }

    /// The recursive form as two plain passes per sample over the full-stride upper
    /// triangle (S a, then the downdate): the reference for the fused, packed pass.
    fn two_pass_rls(rows: &[(Vec<f64>, f64)], n: usize, gamma: f64) -> Vec<Vec<f64>> {
        let mut s = vec![0.0; n * n];
        for i in 0..n {
            s[i * n + i] = gamma;
        }
        let mut theta = vec![0.0; n];
        let mut out = Vec::new();
        for (a, y) in rows {
            let mut sa = vec![0.0; n];
            for i in 0..n {
                let row = &s[i * n + i..(i + 1) * n];
                let d = dot(&row[1..], &a[i + 1..]);
                sa[i] += row[0] * a[i] + d;
                for (dst, &sij) in sa[i + 1..].iter_mut().zip(&row[1..]) {
                    *dst += sij * a[i];
                }
            }
            let inv = 1.0 / (1.0 + dot(a, &sa));
            let err = y - dot(a, &theta);
            for i in 0..n {
                let f = sa[i] * inv;
                for j in i..n {
                    s[i * n + j] -= f * sa[j];
                }
            }
            for (t, &v) in theta.iter_mut().zip(&sa) {
                *t += err * inv * v;
            }
            out.push(theta.clone());
        }
        out
    }

    #[test]
    fn the_fused_pass_is_the_two_pass_recursion_to_the_bit() {
        for n in [1usize, 2, 5, 8, 13, 27] {
            let mut st = n as u64;
            let rows: Vec<(Vec<f64>, f64)> = (0..3 * n + 4)
                .map(|_| ((0..n).map(|_| lcg(&mut st)).collect(), lcg(&mut st)))
                .collect();
            let expect = two_pass_rls(&rows, n, 1e6);
            let mut rls = SequentialLse::new(n, 1e6);
            for _ in 0..2 {
                rls.reset();
                for ((a, y), e) in rows.iter().zip(&expect) {
                    rls.update(a, *y);
                    assert_eq!(rls.theta(), e.as_slice(), "n = {n}");
                }
            }
        }
    }

    #[test]
    fn row_wise_cholesky_is_the_column_wise_one_to_the_bit() {
        let n = 9;
        let mut st = 5;
        let b: Vec<f64> = (0..n * n).map(|_| lcg(&mut st)).collect();
        // M = BᵀB + I, symmetric positive definite.
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                m[i * n + j] = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        let mut expect = m.clone();
        for i in 0..n {
            let mut d = expect[i * n + i];
            for k in 0..i {
                d -= expect[k * n + i] * expect[k * n + i];
            }
            let d = d.sqrt();
            expect[i * n + i] = d;
            for j in i + 1..n {
                let mut v = expect[i * n + j];
                for k in 0..i {
                    v -= expect[k * n + i] * expect[k * n + j];
                }
                expect[i * n + j] = v / d;
            }
        }
        cholesky_upper(&mut m, n).unwrap();
        for i in 0..n {
            for j in i..n {
                assert_eq!(
                    m[i * n + j].to_bits(),
                    expect[i * n + j].to_bits(),
                    "({i}, {j})"
                );
            }
        }
        let mut singular = vec![1.0, 1.0, 1.0, 1.0];
        assert_eq!(cholesky_upper(&mut singular, 2), Err(1));
    }

    #[test]
    fn ridge_regularises_an_underdetermined_system() {
        // One equation, two unknowns: θ = aᵀ y / (aᵀa + 1/γ) · a, the minimum-norm solution.
        let mut rls = SequentialLse::new(2, 1e6);
        rls.update(&[1.0, 1.0], 2.0);
        let mut ne = NormalEquations::new(2, 1e6);
        ne.update(&[1.0, 1.0], 2.0);
        let b = ne.solve().unwrap();
        let expect = 2.0 / (2.0 + 1e-6);
        for (r, b) in rls.theta().iter().zip(b) {
            assert!((r - expect).abs() < 1e-12);
            assert!((b - expect).abs() < 1e-9);
        }
    }

    #[test]
    fn givens_matches_the_ridge_solution_and_is_exact_without_ridge() {
        let n = 6;
        let mut st = 7;
        let mut rows = Vec::new();
        for _ in 0..40 {
            let a: Vec<f64> = (0..n).map(|_| lcg(&mut st)).collect();
            let y = lcg(&mut st);
            rows.push((a, y));
        }
        let mut qr = GivensLse::new(n, 1e2);
        let mut ne = NormalEquations::new(n, 1e2);
        for (a, y) in &rows {
            qr.update(a, *y);
            ne.update(a, *y);
        }
        let b = ne.solve().unwrap().to_vec();
        for (x, y) in qr.solve().iter().zip(&b) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
        // Ill-conditioned columns (nearly collinear): with γ = ∞ the exact solution of a
        // consistent system is recovered, the recursive form with γ = 1e6 is biased.
        let truth = [1.0, -2.0, 0.5];
        let mut exact = GivensLse::new(3, f64::INFINITY);
        let mut rls = SequentialLse::new(3, 1e6);
        for k in 0..50 {
            let t = k as f64 / 49.0;
            let a = [1.0, 1.0 + 1e-3 * t, 1.0 + 1e-3 * t * t];
            let y: f64 = a.iter().zip(&truth).map(|(x, c)| x * c).sum();
            exact.update(&a, y);
            rls.update(&a, y);
        }
        let th = exact.solve();
        for (x, t) in th.iter().zip(&truth) {
            assert!((x - t).abs() < 1e-6, "{x} vs {t}");
        }
        assert!((rls.theta()[0] - truth[0]).abs() > 1e-2);
        // A column that never receives data gets 0.
        let mut qr = GivensLse::new(2, f64::INFINITY);
        qr.update(&[1.0, 0.0], 3.0);
        assert_eq!(qr.solve(), &[3.0, 0.0]);
    }

    #[test]
    fn non_positive_pivot_is_reported() {
        let mut ne = NormalEquations::new(2, f64::INFINITY);
        ne.update(&[1.0, 1.0], 1.0);
        assert!(matches!(
            ne.solve(),
            Err(AnfisError::SingularNormalMatrix { pivot: 1 })
        ));
    }
}
