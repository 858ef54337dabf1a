//! Linearisation of the 23-DOF vehicle about static equilibrium, from the same element
//! list as the time-domain model, with each law's tangent slope at equilibrium
//! (springs -a1 a2 / -b1 b2 or k; dampers Fmax g cos h, Fmax g (1 - tanh^2 h), or c):
//!
//! ```text
//! M q'' + C q' + K q = K_u u + C_u u' + B_f f
//! K = sum_e k_e J_e^T J_e - diag(preload) - d(wheel-rail)/dq,   K_u = -sum_e k_e J_e^T P_e + ...
//! ```
//!
//! with u, u' the track inputs of [`TrackInput`] and f the four external corner forces.

use crate::vehicle::geometry::{wheelset_dof, NDOF, NINPUT, NSTATE};
use crate::vehicle::{State, TrackInput, VehicleModel};
use nalgebra::{DMatrix, SMatrix};
use railcosim_msgs::{CORNERS, WHEELSETS};

/// Linear model M q'' + C q' + K q = K_u u + C_u u' + B_f f.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// Diagonal mass matrix [kg], [kg m^2].
    pub mass: [f64; NDOF],
    /// Stiffness K [N/m], [N m/rad] (not symmetric: creep forces are circulatory).
    pub k: SMatrix<f64, NDOF, NDOF>,
    /// Damping C [N s/m], [N m s/rad].
    pub c: SMatrix<f64, NDOF, NDOF>,
    /// Input stiffness K_u.
    pub k_u: SMatrix<f64, NDOF, NINPUT>,
    /// Input damping C_u.
    pub c_u: SMatrix<f64, NDOF, NINPUT>,
    /// External corner force distribution B_f (zero in `internal` mode).
    pub b_f: SMatrix<f64, NDOF, CORNERS>,
}

/// Linearises `model` about static equilibrium.
pub fn linearise(model: &VehicleModel) -> LinearModel {
    let mut k = SMatrix::<f64, NDOF, NDOF>::zeros();
    let mut c = SMatrix::<f64, NDOF, NDOF>::zeros();
    let mut k_u = SMatrix::<f64, NDOF, NINPUT>::zeros();
    let mut c_u = SMatrix::<f64, NDOF, NINPUT>::zeros();
    let mut b_f = SMatrix::<f64, NDOF, CORNERS>::zeros();
    for el in model.elements() {
        let (ke, ce) = (el.spring.k0(), el.damper.c0());
        for (a, ca) in el.row.dof_terms() {
            for (b, cb) in el.row.dof_terms() {
                k[(a, b)] += ke * ca * cb;
                c[(a, b)] += ce * ca * cb;
            }
            for (m, pm) in el.row.input_terms() {
                k_u[(a, m)] -= ke * ca * pm;
                c_u[(a, m)] -= ce * ca * pm;
            }
            if let (Some(cn), true) = (el.corner, model.mode().uses_external()) {
                b_f[(a, cn)] -= ca;
            }
        }
    }
    for &(i, kp) in model.preload() {
        k[(i, i)] -= kp;
    }
    let wr = model.wheel_rail();
    for j in 0..WHEELSETS {
        let w = wheelset_dof(j);
        for (row, co) in [(w, &wr.fy), (w + 1, &wr.mz)] {
            k[(row, w)] -= co[0];
            k[(row, w + 1)] -= co[1];
            c[(row, w)] -= co[2];
            c[(row, w + 1)] -= co[3];
            k_u[(row, 3 * j + 2)] += co[4];
            k_u[(row, 3 * j + 1)] += co[5];
            c_u[(row, 3 * j + 1)] += co[6];
        }
    }
    LinearModel {
        mass: *model.mass(),
        k,
        c,
        k_u,
        c_u,
        b_f,
    }
}

impl LinearModel {
    /// First-order state matrix A (46 x 46) of x' = A x + ..., x = (q, q').
    pub fn state_matrix(&self) -> DMatrix<f64> {
        let mut a = DMatrix::<f64>::zeros(NSTATE, NSTATE);
        for i in 0..NDOF {
            a[(i, NDOF + i)] = 1.0;
            let im = 1.0 / self.mass[i];
            for j in 0..NDOF {
                a[(NDOF + i, j)] = -self.k[(i, j)] * im;
                a[(NDOF + i, NDOF + j)] = -self.c[(i, j)] * im;
            }
        }
        a
    }

    /// Time derivative of the linear model's state (the counterpart of
    /// [`VehicleModel::deriv`]).
    pub fn deriv(&self, x: &State, inp: &TrackInput, f_ext: &[f64; CORNERS]) -> State {
        let mut out = [0.0; NSTATE];
        for i in 0..NDOF {
            out[i] = x[NDOF + i];
            let mut f = 0.0;
            for j in 0..NDOF {
                f -= self.k[(i, j)] * x[j] + self.c[(i, j)] * x[NDOF + j];
            }
            for m in 0..NINPUT {
                f += self.k_u[(i, m)] * inp.u[m] + self.c_u[(i, m)] * inp.ud[m];
            }
            for (cn, fc) in f_ext.iter().enumerate() {
                f += self.b_f[(i, cn)] * fc;
            }
            out[NDOF + i] = f / self.mass[i];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{DamperMode, VehicleParams};

    /// The analytic linearisation equals central differences of the nonlinear derivative.
    #[test]
    fn matches_central_differences_of_the_time_domain_model() {
        for mode in [DamperMode::Internal, DamperMode::Replaces] {
            let m = VehicleModel::new(&VehicleParams::default(), 60.0, mode).unwrap();
            let lin = linearise(&m);
            let f = [0.0; CORNERS];
            let h = 1e-7;
            let zero = TrackInput::default();
            for k in 0..NSTATE {
                let mut xp = [0.0; NSTATE];
                let mut xm = [0.0; NSTATE];
                xp[k] = h;
                xm[k] = -h;
                let (dp, dm) = (m.deriv(&xp, &zero, &f), m.deriv(&xm, &zero, &f));
                let (lp, lm) = (lin.deriv(&xp, &zero, &f), lin.deriv(&xm, &zero, &f));
                for i in 0..NSTATE {
                    let num = (dp[i] - dm[i]) / (2.0 * h);
                    let ana = (lp[i] - lm[i]) / (2.0 * h);
                    assert!(
                        (num - ana).abs() <= 1e-5 * ana.abs().max(1.0),
                        "d{i}/d{k}: {num} vs {ana}"
                    );
                }
            }
            for m_in in 0..NINPUT {
                for rate in [false, true] {
                    let mut ip = TrackInput::default();
                    let mut im = TrackInput::default();
                    if rate {
                        ip.ud[m_in] = h;
                        im.ud[m_in] = -h;
                    } else {
                        ip.u[m_in] = h;
                        im.u[m_in] = -h;
                    }
                    let x0 = [0.0; NSTATE];
                    let (dp, dm) = (m.deriv(&x0, &ip, &f), m.deriv(&x0, &im, &f));
                    let (lp, lm) = (lin.deriv(&x0, &ip, &f), lin.deriv(&x0, &im, &f));
                    for i in 0..NSTATE {
                        let num = (dp[i] - dm[i]) / (2.0 * h);
                        let ana = (lp[i] - lm[i]) / (2.0 * h);
                        assert!(
                            (num - ana).abs() <= 1e-5 * ana.abs().max(1.0),
                            "d{i}/du{m_in} (rate {rate}): {num} vs {ana}"
                        );
                    }
                }
            }
            let mut fp = [0.0; CORNERS];
            fp[2] = 1000.0;
            let (d, l) = (
                m.deriv(&[0.0; NSTATE], &zero, &fp),
                lin.deriv(&[0.0; NSTATE], &zero, &fp),
            );
            for i in 0..NSTATE {
                assert!((d[i] - l[i]).abs() < 1e-12);
            }
        }
    }
}
