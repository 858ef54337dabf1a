//! The LQR behind `clipped-optimal` with `desired = "lqr"`: a per-corner quarter-car
//! state-feedback design, computed offline (at strategy build time) from the 2-DOF model
//! of docs/vehicle-model.md §5 split over the two dampers of a bogie.
//!
//! **Model** (one corner, MR damper replacing the passive secondary damper, so C_s = 0):
//! state s = [x_s, x_p, z'_c, z'_b] with x_s = z_c − z_b (stroke), x_p = z_b − z_r (primary
//! deflection); input F, the damper force (tension positive, the carbody receives −F):
//!
//! ```text
//! x_s'  = z'_c − z'_b
//! x_p'  = z'_b − z'_r                       (z'_r: track rate, a disturbance)
//! z''_c = (−k_s x_s − F) / m_c
//! z''_b = ( k_s x_s + F − k_p x_p − c_p z'_b) / m_b
//! ```
//!
//! with m_c = M_c/2 = 12 625 kg, m_b = M_b/2 = 1 205 kg, k_s = 1.1115 MN/m,
//! k_p = 1.2045 MN/m, c_p = 20 kN s/m.
//!
//! **Cost** J = ∫ q_v z'_c² + q_a z''_c² + q_s x_s² + r F² dt (comfort: carbody velocity
//! and acceleration; stroke to bound the rattle space). The acceleration term couples state
//! and input (z''_c = C_a s + D_a F), handled by the usual cross-term transformation. The
//! continuous algebraic Riccati equation is solved by Newton–Kleinman iteration (each step
//! a Lyapunov equation solved through its Kronecker form), starting from K = 0 (the open
//! loop is stable through the primary damping).
//!
//! **Feedback** F_d = −K s. The rail height is not measured, so x_p is not available to
//! the controller: the run-time law uses the other three gains,
//! F_d = −(k_xs x_s + k_vc z'_c + k_vb z'_b) (output feedback; the dropped term is
//! reported as [`LqrDesign::gains_full`]). The gains can also be given directly.

use nalgebra::{DMatrix, Matrix4, RowVector4, Vector4};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// Quarter-car parameters of one corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// Carbody mass share m_c [kg].
    pub m_c: f64,
    /// Bogie mass share m_b [kg].
    pub m_b: f64,
    /// Secondary stiffness k_s [N/m].
    pub k_s: f64,
    /// Primary stiffness k_p [N/m].
    pub k_p: f64,
    /// Primary damping c_p [N s/m].
    pub c_p: f64,
}

impl Default for QuarterCar {
    /// The 2-DOF half vehicle of docs/vehicle-model.md §5 split over two dampers.
    fn default() -> Self {
        Self {
            m_c: 25_250.0 / 2.0,
            m_b: 2_410.0 / 2.0,
            k_s: 2.223e6 / 2.0,
            k_p: 2.409e6 / 2.0,
            c_p: 40e3 / 2.0,
        }
    }
}

/// LQR weights (`[nodes.<controller>.config.lqr]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LqrWeights {
    /// Weight on the carbody velocity q_v [1/(m/s)^2].
    pub q_body_velocity: f64,
    /// Weight on the carbody acceleration q_a [1/(m/s^2)^2].
    pub q_body_acc: f64,
    /// Weight on the stroke q_s [1/m^2].
    pub q_stroke: f64,
    /// Weight on the damper force r [1/N^2].
    pub r_force: f64,
}

impl Default for LqrWeights {
    /// Bryson-style scales: 0.05 m/s carbody velocity, 1 m/s^2 acceleration, 20 mm
    /// stroke and 5 kN force count equally.
    fn default() -> Self {
        Self {
            q_body_velocity: 1.0 / (0.05 * 0.05),
            q_body_acc: 1.0,
            q_stroke: 1.0 / (0.02 * 0.02),
            r_force: 1.0 / (5000.0 * 5000.0),
        }
    }
}

/// Result of [`design`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrDesign {
    /// Full-state gains on [x_s, x_p, z'_c, z'_b] [N/m, N/m, N s/m, N s/m].
    pub gains_full: [f64; 4],
    /// Run-time gains on [x_s, z'_c, z'_b] [N/m, N s/m, N s/m].
    pub gains: [f64; 3],
    /// Largest |entry| of the Riccati residual relative to the largest |entry| of P.
    pub residual: f64,
    /// Newton–Kleinman iterations used.
    pub iterations: usize,
    /// Largest real part of the closed-loop eigenvalues (full state) [1/s].
    pub max_real_part: f64,
}

/// State matrices of the quarter car: (A, B, C_a, D_a).
pub fn model(q: &QuarterCar) -> (Matrix4<f64>, Vector4<f64>, RowVector4<f64>, f64) {
    let a = Matrix4::new(
        0.0,
        0.0,
        1.0,
        -1.0, //
        0.0,
        0.0,
        0.0,
        1.0, //
        -q.k_s / q.m_c,
        0.0,
        0.0,
        0.0, //
        q.k_s / q.m_b,
        -q.k_p / q.m_b,
        0.0,
        -q.c_p / q.m_b,
    );
    let b = Vector4::new(0.0, 0.0, -1.0 / q.m_c, 1.0 / q.m_b);
    let c_a = RowVector4::new(-q.k_s / q.m_c, 0.0, 0.0, 0.0);
    (a, b, c_a, -1.0 / q.m_c)
}

/// Solves A_k' P + P A_k = −M for symmetric P (Kronecker form, 16 unknowns).
fn lyapunov(ak: &Matrix4<f64>, m: &Matrix4<f64>) -> Option<Matrix4<f64>> {
    let n = 4;
    let mut big = DMatrix::<f64>::zeros(n * n, n * n);
    // vec(A' P + P A) = (I ⊗ A' + A' ⊗ I) vec(P), column-major vec.
    let at = ak.transpose();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                // (I ⊗ A'): block (j, j) = A'
                big[(j * n + i, j * n + k)] += at[(i, k)];
                // (A' ⊗ I): block (j, k) = A'[j, k] I
                big[(j * n + i, k * n + i)] += at[(j, k)];
            }
        }
    }
    let rhs = DMatrix::from_iterator(n * n, 1, m.iter().map(|v| -v));
    let sol = big.lu().solve(&rhs)?;
    let p = Matrix4::from_iterator(sol.iter().copied());
    Some(0.5 * (p + p.transpose()))
}

/// Designs the LQR of the module docs.
pub fn design(q: &QuarterCar, w: &LqrWeights) -> Result<LqrDesign, NodeError> {
    let bad = |m: String| NodeError::Config(format!("LQR design: {m}"));
    for (name, v) in [
        ("m_c", q.m_c),
        ("m_b", q.m_b),
        ("k_s", q.k_s),
        ("k_p", q.k_p),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(format!("{name} must be > 0, got {v}")));
        }
    }
    for (name, v) in [
        ("q_body_velocity", w.q_body_velocity),
        ("q_body_acc", w.q_body_acc),
        ("q_stroke", w.q_stroke),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(format!("{name} must be >= 0, got {v}")));
        }
    }
    let (a, b, c_a, d_a) = model(q);
    let mut qm = Matrix4::<f64>::zeros();
    qm[(0, 0)] = w.q_stroke;
    qm[(2, 2)] = w.q_body_velocity;
    qm += w.q_body_acc * c_a.transpose() * c_a;
    let nm = w.q_body_acc * d_a * c_a.transpose(); // cross term N (4 x 1)
    let r = w.r_force + w.q_body_acc * d_a * d_a;
    if !(r.is_finite() && r > 0.0) {
        return Err(bad(format!("r_force must be > 0, got {}", w.r_force)));
    }
    // Remove the cross term: A_bar = A − B R⁻¹ N', Q_bar = Q − N R⁻¹ N'.
    let a_bar = a - b * nm.transpose() / r;
    let q_bar = qm - nm * nm.transpose() / r;
    let mut k = RowVector4::<f64>::zeros();
    let mut p = Matrix4::<f64>::zeros();
    let mut iterations = 0;
    for it in 1..=100 {
        iterations = it;
        let ak = a_bar - b * k;
        let m = q_bar + k.transpose() * r * k;
        let next = lyapunov(&ak, &m).ok_or_else(|| bad("singular Lyapunov equation".into()))?;
        let k_next = (b.transpose() * next) / r;
        let change = (k_next - k).amax() / k_next.amax().max(1e-300);
        p = next;
        k = k_next;
        if change < 1e-13 {
            break;
        }
    }
    let res = a_bar.transpose() * p + p * a_bar - p * b * b.transpose() * p / r + q_bar;
    let residual = res.amax() / p.amax().max(1e-300);
    // Full gain including the cross term: K = R⁻¹ (B' P + N').
    let k_full = (b.transpose() * p + nm.transpose()) / r;
    let closed = a - b * k_full;
    let max_real_part = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if !(residual.is_finite() && residual < 1e-8 && max_real_part < 0.0) {
        return Err(bad(format!(
            "Riccati iteration did not converge (relative residual {residual:e}, max Re(eig) {max_real_part})"
        )));
    }
    Ok(LqrDesign {
        gains_full: [k_full[0], k_full[1], k_full[2], k_full[3]],
        gains: [k_full[0], k_full[2], k_full[3]],
        residual,
        iterations,
        max_real_part,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn riccati_solution_is_stabilising_and_exact() {
        let d = design(&QuarterCar::default(), &LqrWeights::default()).unwrap();
        assert!(d.residual < 1e-10, "{d:?}");
        assert!(d.max_real_part < 0.0);
        // Comfort weight: the gain on z'_c must oppose the carbody motion (F > 0 when the
        // carbody rises, since the carbody receives −F), i.e. k_vc < 0 in F = −K s.
        assert!(d.gains[1] < 0.0, "{d:?}");
    }

    #[test]
    fn heavier_force_weight_gives_smaller_gains() {
        let q = QuarterCar::default();
        let w = LqrWeights::default();
        let soft = design(
            &q,
            &LqrWeights {
                r_force: 100.0 * w.r_force,
                ..w
            },
        )
        .unwrap();
        let hard = design(&q, &w).unwrap();
        assert!(soft.gains[1].abs() < hard.gains[1].abs());
    }

    #[test]
    fn bad_weights_are_errors() {
        let w = LqrWeights {
            r_force: 0.0,
            q_body_acc: 0.0,
            ..LqrWeights::default()
        };
        assert!(design(&QuarterCar::default(), &w).is_err());
    }
}
