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
//! All three keep an `n × n` matrix in a flat row-major `Vec<f64>` and touch only its
//! upper triangle (`j ≥ i`): `S` and `AᵀA` are symmetric, `R` is triangular.

use crate::dot::dot;
use crate::error::{AnfisError, Result};

/// Recursive least squares with `S_0 = γ I`, `θ_0 = 0` (docs/anfis.md §3.2 step 1).
#[derive(Debug, Clone)]
pub struct SequentialLse {
    n: usize,
    gamma: f64,
    /// Upper triangle of S (row-major, full stride n).
    s: Vec<f64>,
    theta: Vec<f64>,
    sa: Vec<f64>,
}

impl SequentialLse {
    /// A fresh estimator for `n` parameters with `S_0 = gamma · I` (`gamma` finite and
    /// > 0; [`crate::TrainOptions::validate`] checks it for training).
    pub fn new(n: usize, gamma: f64) -> Self {
        let mut lse = Self {
            n,
            gamma,
            s: vec![0.0; n * n],
            theta: vec![0.0; n],
            sa: vec![0.0; n],
        };
        lse.reset();
        lse
    }

    /// Back to `S = γ I`, `θ = 0` (MATLAB resets every epoch).
    pub fn reset(&mut self) {
        self.s.fill(0.0);
        for i in 0..self.n {
            self.s[i * self.n + i] = self.gamma;
        }
        self.theta.fill(0.0);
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
        // sa = S a with S symmetric and only its upper triangle stored.
        let sa = &mut self.sa;
        sa.fill(0.0);
        for i in 0..n {
            let row = &self.s[i * n + i..(i + 1) * n];
            let ai = a[i];
            let (diag, rest) = (row[0], &row[1..]);
            let tail_a = &a[i + 1..];
            let dot = dot(rest, tail_a);
            let (head, tail_sa) = sa.split_at_mut(i + 1);
            head[i] += diag * ai + dot;
            for (dst, &sij) in tail_sa.iter_mut().zip(rest) {
                *dst += sij * ai;
            }
        }
        let denom = 1.0 + dot(a, sa);
        let err = y - dot(a, &self.theta);
        // S ← S − sa saᵀ / denom (upper triangle).
        let inv = 1.0 / denom;
        for i in 0..n {
            let f = sa[i] * inv;
            let row = &mut self.s[i * n + i..(i + 1) * n];
            for (dst, &saj) in row.iter_mut().zip(&sa[i..]) {
                *dst -= f * saj;
            }
        }
        // θ ← θ + S_{p+1} a e,  S_{p+1} a = S_p a / denom.
        let g = err * inv;
        for (t, &v) in self.theta.iter_mut().zip(sa.iter()) {
            *t += g * v;
        }
    }

    /// Current estimate θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }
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
        // In-place upper Cholesky, AᵀA + ridge = Uᵀ U, U stored in the upper triangle.
        for i in 0..n {
            let mut d = m[i * n + i];
            for k in 0..i {
                d -= m[k * n + i] * m[k * n + i];
            }
            let positive = d.is_finite() && d > 0.0;
            if !positive {
                return Err(AnfisError::SingularNormalMatrix { pivot: i });
            }
            let d = d.sqrt();
            m[i * n + i] = d;
            for j in i + 1..n {
                let mut v = m[i * n + j];
                for k in 0..i {
                    v -= m[k * n + i] * m[k * n + j];
                }
                m[i * n + j] = v / d;
            }
        }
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
