//! Degrees of freedom, track inputs, and the small-rotation kinematics of body-fixed points
//! (docs/vehicle-model.md §1): every suspension element's deflection is built here as a sparse linear form
//! Delta = J q + P u (P = -U of the spec's Delta_e = J_e q - U_e u).

use railcosim_msgs::{BOGIES, WHEELSETS};

/// Mechanical degrees of freedom (docs/vehicle-model.md §1 table).
pub const NDOF: usize = 23;
/// First-order states: q then q'.
pub const NSTATE: usize = 2 * NDOF;
/// Track inputs: per wheelset j, `3j` = z_wj [m], `3j+1` = phi_wj [rad], `3j+2` = y_tj [m].
pub const NINPUT: usize = 3 * WHEELSETS;

/// Carbody lateral y_c [m].
pub const Y_C: usize = 0;
/// Carbody bounce z_c [m].
pub const Z_C: usize = 1;
/// Carbody roll phi_c [rad].
pub const PHI_C: usize = 2;
/// Carbody pitch theta_c [rad].
pub const THETA_C: usize = 3;
/// Carbody yaw psi_c [rad].
pub const PSI_C: usize = 4;

/// Index of the first DOF (y) of bogie `i` (0 front, 1 rear); then z, phi, theta, psi.
pub const fn bogie_dof(i: usize) -> usize {
    5 + 5 * i
}

/// Index of y_wj of wheelset `j` (0 = leading); psi_wj follows.
pub const fn wheelset_dof(j: usize) -> usize {
    15 + 2 * j
}

/// DOF names as in the spec's state table (ASCII: phi, theta, psi).
pub const DOF_NAMES: [&str; NDOF] = [
    "y_c", "z_c", "phi_c", "theta_c", "psi_c", "y_b1", "z_b1", "phi_b1", "theta_b1", "psi_b1",
    "y_b2", "z_b2", "phi_b2", "theta_b2", "psi_b2", "y_w1", "psi_w1", "y_w2", "psi_w2", "y_w3",
    "psi_w3", "y_w4", "psi_w4",
];

/// Name of state `k` (0..46): the DOF name, with a trailing `'` for rates.
pub fn state_name(k: usize) -> String {
    match (DOF_NAMES.get(k), DOF_NAMES.get(k.wrapping_sub(NDOF))) {
        (Some(n), _) => (*n).to_owned(),
        (None, Some(n)) => format!("{n}'"),
        _ => format!("state {k}"),
    }
}

/// Index of the DOF called `name` (spec table names).
pub fn dof_index(name: &str) -> Option<usize> {
    DOF_NAMES.iter().position(|n| *n == name)
}

/// Bogie of wheelset `j`: i(j) = floor(j/2) (0-based).
pub const fn bogie_of(j: usize) -> usize {
    j / 2
}

/// Where a body coordinate comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coord {
    /// A mechanical DOF (index into q).
    Dof(usize),
    /// A track input (index into u): the wheelset's z and phi follow the rails.
    Input(usize),
    /// Not modelled (wheelset pitch): always zero.
    Fixed,
}

/// Most DOF terms in one deflection (secondary lateral has 5).
pub const MAX_TERMS: usize = 6;
/// Most input terms in one deflection (primary vertical: z_w and phi_w).
pub const MAX_INPUTS: usize = 2;

/// Sparse linear form in the DOFs and inputs: value = sum c_k q[i_k] + sum p_k u[j_k].
/// Unused slots carry a zero coefficient (index 0), so evaluation is branch-free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// DOF indices.
    pub dof: [usize; MAX_TERMS],
    /// DOF coefficients (J_e) [m/m or m/rad].
    pub c: [f64; MAX_TERMS],
    /// Input indices.
    pub inp: [usize; MAX_INPUTS],
    /// Input coefficients (-U_e).
    pub p: [f64; MAX_INPUTS],
    n_dof: usize,
    n_inp: usize,
}

impl Default for Row {
    fn default() -> Self {
        Self {
            dof: [0; MAX_TERMS],
            c: [0.0; MAX_TERMS],
            inp: [0; MAX_INPUTS],
            p: [0.0; MAX_INPUTS],
            n_dof: 0,
            n_inp: 0,
        }
    }
}

impl Row {
    /// Adds `coef` times coordinate `at` (merging with an existing term).
    pub fn add(mut self, at: Coord, coef: f64) -> Self {
        if coef == 0.0 {
            return self;
        }
        match at {
            Coord::Fixed => {}
            Coord::Dof(i) => {
                if let Some(k) = self.dof[..self.n_dof].iter().position(|&d| d == i) {
                    self.c[k] += coef;
                } else {
                    assert!(
                        self.n_dof < MAX_TERMS,
                        "element row has more than {MAX_TERMS} DOF terms"
                    );
                    self.dof[self.n_dof] = i;
                    self.c[self.n_dof] = coef;
                    self.n_dof += 1;
                }
            }
            Coord::Input(j) => {
                if let Some(k) = self.inp[..self.n_inp].iter().position(|&d| d == j) {
                    self.p[k] += coef;
                } else {
                    assert!(
                        self.n_inp < MAX_INPUTS,
                        "element row has more than {MAX_INPUTS} input terms"
                    );
                    self.inp[self.n_inp] = j;
                    self.p[self.n_inp] = coef;
                    self.n_inp += 1;
                }
            }
        }
        self
    }

    /// `self - other`: upper-body point minus lower-body point.
    pub fn minus(self, other: Row) -> Row {
        let mut r = self;
        for k in 0..other.n_dof {
            r = r.add(Coord::Dof(other.dof[k]), -other.c[k]);
        }
        for k in 0..other.n_inp {
            r = r.add(Coord::Input(other.inp[k]), -other.p[k]);
        }
        r
    }

    /// Value of the form for DOFs `q` and inputs `u`.
    #[inline(always)]
    pub fn eval(&self, q: &[f64], u: &[f64; NINPUT]) -> f64 {
        let mut s = 0.0;
        for k in 0..MAX_TERMS {
            s += self.c[k] * q[self.dof[k]];
        }
        for k in 0..MAX_INPUTS {
            s += self.p[k] * u[self.inp[k]];
        }
        s
    }

    /// (value, rate) of the form: for (q, u) and for (q', u') in one pass.
    #[inline(always)]
    pub fn eval2(
        &self,
        q: &[f64],
        qd: &[f64],
        u: &[f64; NINPUT],
        ud: &[f64; NINPUT],
    ) -> (f64, f64) {
        let (mut s, mut r) = (0.0, 0.0);
        for k in 0..MAX_TERMS {
            let i = self.dof[k];
            s += self.c[k] * q[i];
            r += self.c[k] * qd[i];
        }
        for k in 0..MAX_INPUTS {
            let j = self.inp[k];
            s += self.p[k] * u[j];
            r += self.p[k] * ud[j];
        }
        (s, r)
    }

    /// The DOF terms in use.
    pub fn dof_terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.n_dof).map(|k| (self.dof[k], self.c[k]))
    }

    /// The input terms in use.
    pub fn input_terms(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.n_inp).map(|k| (self.inp[k], self.p[k]))
    }

    /// Whether the form involves DOF `i`.
    pub fn touches(&self, i: usize) -> bool {
        self.dof_terms().any(|(d, _)| d == i)
    }
}

/// A rigid body's five coordinates y, z, phi, theta, psi (about its CG).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Lateral [m].
    pub y: Coord,
    /// Vertical [m].
    pub z: Coord,
    /// Roll [rad].
    pub phi: Coord,
    /// Pitch [rad].
    pub theta: Coord,
    /// Yaw [rad].
    pub psi: Coord,
}

impl Body {
    /// The carbody.
    pub const fn carbody() -> Self {
        Self {
            y: Coord::Dof(Y_C),
            z: Coord::Dof(Z_C),
            phi: Coord::Dof(PHI_C),
            theta: Coord::Dof(THETA_C),
            psi: Coord::Dof(PSI_C),
        }
    }

    /// Bogie `i` (0 front, 1 rear).
    pub const fn bogie(i: usize) -> Self {
        let b = bogie_dof(i);
        Self {
            y: Coord::Dof(b),
            z: Coord::Dof(b + 1),
            phi: Coord::Dof(b + 2),
            theta: Coord::Dof(b + 3),
            psi: Coord::Dof(b + 4),
        }
    }

    /// Wheelset `j`: y and psi are DOFs; z and phi follow the rails (inputs); no pitch.
    pub const fn wheelset(j: usize) -> Self {
        let w = wheelset_dof(j);
        Self {
            y: Coord::Dof(w),
            z: Coord::Input(3 * j),
            phi: Coord::Input(3 * j + 1),
            theta: Coord::Fixed,
            psi: Coord::Dof(w + 1),
        }
    }

    /// Vertical displacement of the body point (x_p, y_p): dz = z + y_p phi - x_p theta.
    pub fn vertical_at(&self, x_p: f64, y_p: f64) -> Row {
        Row::default()
            .add(self.z, 1.0)
            .add(self.phi, y_p)
            .add(self.theta, -x_p)
    }

    /// Lateral displacement of the body point (x_p, z_p): dy = y + x_p psi - z_p phi.
    pub fn lateral_at(&self, x_p: f64, z_p: f64) -> Row {
        Row::default()
            .add(self.y, 1.0)
            .add(self.psi, x_p)
            .add(self.phi, -z_p)
    }

    /// Longitudinal displacement of the body point at y_p: dx = -y_p psi. The z_p theta term
    /// of the full kinematics is dropped: no body has a longitudinal DOF, so keeping it
    /// would tie pitch to ground through the longitudinal springs (docs/vehicle-model.md §3.3 deflections).
    pub fn longitudinal_at(&self, y_p: f64) -> Row {
        Row::default().add(self.psi, -y_p)
    }
}

/// Bogie pivot positions x_i [m]: +L (front), -L (rear).
pub fn bogie_x(i: usize, l: f64) -> f64 {
    if i == 0 {
        l
    } else {
        -l
    }
}

/// Axle offset in its bogie e_j [m]: +D for the leading axle of the bogie, -D trailing.
pub fn axle_x(j: usize, d: f64) -> f64 {
    if j.is_multiple_of(2) {
        d
    } else {
        -d
    }
}

/// Side sign s of corner/side index 0 (left, +1) or 1 (right, -1).
pub fn side_sign(side: usize) -> f64 {
    if side == 0 {
        1.0
    } else {
        -1.0
    }
}

/// MR damper corner: 0 front-left, 1 front-right, 2 rear-left, 3 rear-right.
pub const fn corner(bogie: usize, side: usize) -> usize {
    2 * bogie + side
}

const _: () = assert!(BOGIES == 2 && WHEELSETS == 4);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_merge_and_evaluate() {
        let c = Body::carbody();
        let b = Body::bogie(0);
        // Secondary lateral, bogie 1: (y_c + L psi_c + h_cs phi_c) - (y_b1 - h_bs phi_b1).
        let r = c.lateral_at(7.45, -1.36).minus(b.lateral_at(0.0, 0.217));
        let mut q = [0.0; NDOF];
        q[Y_C] = 1.0;
        q[PSI_C] = 2.0;
        q[PHI_C] = 3.0;
        q[bogie_dof(0)] = 4.0;
        q[bogie_dof(0) + 2] = 5.0;
        let v = r.eval(&q, &[0.0; NINPUT]);
        assert!((v - (1.0 + 7.45 * 2.0 + 1.36 * 3.0 - (4.0 - 0.217 * 5.0))).abs() < 1e-12);
        // Primary vertical, wheelset 2 left: inputs z_w2 and phi_w2 with minus signs.
        let w = Body::wheelset(1);
        let r = b.vertical_at(-1.28, 1.0).minus(w.vertical_at(0.0, 1.0));
        let mut u = [0.0; NINPUT];
        u[3] = 0.01;
        u[4] = 0.002;
        assert!((r.eval(&[0.0; NDOF], &u) + 0.012).abs() < 1e-15);
        assert_eq!(state_name(24), "z_c'");
        assert_eq!(dof_index("psi_w4"), Some(22));
    }
}
