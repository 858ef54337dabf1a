//! The vehicle's derivative assembled once for the integrator (docs/vehicle-model.md §7.6).
//!
//! The element list ([`super::elements`]) is the model; this is the same model rearranged
//! for speed, built from it at construction:
//!
//! - every *linear* law (the linear springs and dampers, the preload terms, the linear
//!   Kalker rows of the wheel-rail contact) is summed into one constant matrix `A`,
//!   already divided by the masses, so that q'' = A [q, q', u, u'] + ...; it is stored by
//!   rows, zeros dropped (about 300 of the 23 x 70 entries are non-zero);
//! - the *nonlinear* laws (exp-quadratic springs, sine and tanh dampers) and the external
//!   corner forces stay element by element, each with its scatter coefficients divided by
//!   the masses; the laws are grouped by kind ([`LawSet`], structure of arrays), so the
//!   inlined exp/tanh/sin kernels of [`crate::fastmath`] run as one vectorisable loop per
//!   kind (docs/vehicle-model.md §7.6);
//! - the flange contact (piecewise linear) is added per wheelset.
//!
//! The result is the same derivative as [`super::VehicleModel::reference_deriv`] up to
//! rounding: the sums are taken in another order (the tests bound the difference).

use super::elements::{DamperLaw, ElementList, SpringLaw};
use super::geometry::{wheelset_dof, Row, MAX_TERMS, NDOF, NINPUT, NSTATE};
use super::model::{State, TrackInput};
use super::wheel_rail::WheelRail;
use crate::fastmath;
use railcosim_msgs::{CORNERS, WHEELSETS};
use std::f64::consts::FRAC_PI_2;

/// Columns of the linear part: q (23), q' (23), u (12), u' (12).
pub const NCOL: usize = NSTATE + 2 * NINPUT;
/// Accelerations, then one sink per unused scatter slot (no false dependency chains).
const ACC_LEN: usize = NDOF + MAX_TERMS;

/// A nonlinear law of one element, with its exp/tanh/sin arguments prepared.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// F = c1 expm1(-c2 x) + c3 x^2 (exp-quadratic spring) [N].
    ExpQuad { c1: f64, c2: f64, c3: f64 },
    /// F = Fmax (sin(clamp(g v + h)) - sin h) [N].
    Sine { fmax: f64, g: f64, h: f64, off: f64 },
    /// F = Fmax (tanh(g v + h) - tanh h) [N].
    Tanh { fmax: f64, g: f64, h: f64, off: f64 },
}

/// Most elements evaluated one by one (18 in every damper mode of the default vehicle).
pub const MAX_NONLINEAR: usize = 32;
/// Most laws of one kind (checked when the model is built; the default vehicle's 26-30
/// laws per derivative are spread over the three kinds).
const KIND_MAX: usize = 16;

/// The laws of one kind across the elements, structure of arrays: the law of element
/// `el[i]` is `a[i]` and `d[i]` applied to `kernel(b[i] v + c[i])`, `v` that element's
/// deflection or rate, so the kernel runs as one loop over the set (the compiler
/// vectorises it) instead of one serial chain per element.
#[derive(Debug, Clone, Default, PartialEq)]
struct LawSet {
    el: Vec<usize>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    /// Exp-quadratic springs: c3 [N/m^2]; sine and tanh dampers: sin h or tanh h [-].
    d: Vec<f64>,
}

impl LawSet {
    fn push(&mut self, el: usize, a: f64, b: f64, c: f64, d: f64) {
        assert!(
            self.el.len() < KIND_MAX,
            "more than {KIND_MAX} laws of one kind"
        );
        self.el.push(el);
        self.a.push(a);
        self.b.push(b);
        self.c.push(c);
        self.d.push(d);
    }

    /// `kernel(b v + c)` per law of the set, with `v` the deflection or rate of each
    /// element: the arguments gathered first, then the kernel in one loop.
    #[inline(always)]
    fn eval(&self, v: &[f64; MAX_NONLINEAR], kernel: impl Fn(f64) -> f64) -> [f64; KIND_MAX] {
        let mut e = [0.0; KIND_MAX];
        for ((e, &el), (&b, &c)) in e.iter_mut().zip(&self.el).zip(self.b.iter().zip(&self.c)) {
            *e = b * v[el] + c;
        }
        for e in &mut e[..self.el.len()] {
            *e = kernel(*e);
        }
        e
    }
}

/// The elements evaluated one by one: their deflection rows, external force slots and
/// scatter, and their laws grouped by kind.
#[derive(Debug, Clone, Default, PartialEq)]
struct Nonlinear {
    rows: Vec<Row>,
    /// Index into the external force array (`CORNERS` = none, always 0).
    ext: Vec<usize>,
    /// Where each generalised-force term goes (unused slots: scratch sinks past NDOF).
    sink: Vec<[usize; MAX_TERMS]>,
    /// -J_e / m per term [1/kg or 1/(kg m)] (0 in unused slots).
    coef: Vec<[f64; MAX_TERMS]>,
    /// F = c1 expm1(-c2 d) + c3 d^2 as a = c1, b = -c2, c = 0, d = c3.
    exp_quad: LawSet,
    /// F = Fmax (sin(clamp(g v + h)) - sin h) as a = Fmax, b = g, c = h, d = sin h.
    sine: LawSet,
    /// F = Fmax (tanh(g v + h) - tanh h), likewise.
    tanh: LawSet,
}

impl Nonlinear {
    fn push(&mut self, row: Row, laws: [Option<Law>; 2], ext: usize, inv_m: &[f64; NDOF]) {
        let k = self.rows.len();
        assert!(
            k < MAX_NONLINEAR,
            "more than {MAX_NONLINEAR} nonlinear elements"
        );
        let mut sink: [usize; MAX_TERMS] = core::array::from_fn(|t| NDOF + t);
        let mut coef = [0.0; MAX_TERMS];
        for (t, (i, c)) in row.dof_terms().enumerate() {
            sink[t] = i;
            coef[t] = -c * inv_m[i];
        }
        self.rows.push(row);
        self.ext.push(ext);
        self.sink.push(sink);
        self.coef.push(coef);
        for law in laws.into_iter().flatten() {
            match law {
                Law::ExpQuad { c1, c2, c3 } => self.exp_quad.push(k, c1, -c2, 0.0, c3),
                Law::Sine { fmax, g, h, off } => self.sine.push(k, fmax, g, h, off),
                Law::Tanh { fmax, g, h, off } => self.tanh.push(k, fmax, g, h, off),
            }
        }
    }

    /// Adds the elements' generalised forces, divided by the masses, to `acc`.
    #[inline(always)]
    fn add_forces(
        &self,
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        acc: &mut [f64; ACC_LEN],
    ) {
        let (q, qd) = x.split_at(NDOF);
        let (mut d, mut dd, mut f) = (
            [0.0; MAX_NONLINEAR],
            [0.0; MAX_NONLINEAR],
            [0.0; MAX_NONLINEAR],
        );
        for (k, row) in self.rows.iter().enumerate() {
            (d[k], dd[k]) = row.eval2(q, qd, &inp.u, &inp.ud);
            f[k] = fx[self.ext[k]];
        }
        let s = &self.exp_quad;
        let e = s.eval(&d, fastmath::expm1);
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * e[i] + s.d[i] * d[k] * d[k];
        }
        let s = &self.sine;
        let e = s.eval(&dd, |v| {
            fastmath::sin_half_pi(v.clamp(-FRAC_PI_2, FRAC_PI_2))
        });
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * (e[i] - s.d[i]);
        }
        let s = &self.tanh;
        let e = s.eval(&dd, fastmath::tanh);
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * (e[i] - s.d[i]);
        }
        for (k, (sink, coef)) in self.sink.iter().zip(&self.coef).enumerate() {
            for t in 0..MAX_TERMS {
                acc[sink[t]] += f[k] * coef[t];
            }
        }
    }
}

/// The derivative's constant parts, built once per model.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    /// Row r of `A` is `cols[start[r]..start[r + 1]]`, `vals[..]`.
    start: [usize; NDOF + 1],
    cols: Vec<usize>,
    vals: Vec<f64>,
    /// Every element evaluated one by one.
    nonlinear: Nonlinear,
    /// Those of them that act on the carbody (the outputs' accelerations).
    carbody: Nonlinear,
    wr: WheelRail,
    inv_m: [f64; NDOF],
}

/// Dense accumulator of `A` while assembling.
type Dense = Vec<[f64; NCOL]>;

/// Adds the linear law `F = k Delta` (or `F = c Delta'` when `rate`) of the element with
/// deflection `row` to `a`, divided by the masses.
fn add_linear(a: &mut Dense, row: &Row, k: f64, rate: bool, inv_m: &[f64; NDOF]) {
    let (q_col, u_col) = if rate {
        (NDOF, NSTATE + NINPUT)
    } else {
        (0, NSTATE)
    };
    for (i, ci) in row.dof_terms() {
        let s = -k * ci * inv_m[i];
        for (j, cj) in row.dof_terms() {
            a[i][q_col + j] += s * cj;
        }
        for (j, pj) in row.input_terms() {
            a[i][u_col + j] += s * pj;
        }
    }
}

fn nonlinear_law(spring: &SpringLaw, damper: &DamperLaw) -> (Option<Law>, Option<Law>) {
    let s = match spring {
        SpringLaw::ExpQuad(e) => Some(Law::ExpQuad {
            c1: e.c1,
            c2: e.c2,
            c3: e.c3,
        }),
        SpringLaw::None | SpringLaw::Linear(_) => None,
    };
    let d = match damper {
        DamperLaw::Sine(p) => Some(Law::Sine {
            fmax: p.law.fmax,
            g: p.law.g,
            h: p.law.h,
            off: fastmath::sin_half_pi(p.law.h.clamp(-FRAC_PI_2, FRAC_PI_2)),
        }),
        DamperLaw::Tanh(p) => Some(Law::Tanh {
            fmax: p.law.fmax,
            g: p.law.g,
            h: p.law.h,
            off: fastmath::tanh(p.law.h),
        }),
        DamperLaw::None | DamperLaw::Linear(_) => None,
    };
    (s, d)
}

impl Assembled {
    /// Assembles `list` (external corner forces applied when `external`), the wheel-rail
    /// rows `wr`, the preload terms and the masses.
    pub fn new(
        list: &ElementList,
        external: bool,
        wr: &WheelRail,
        preload: &[(usize, f64)],
        mass: &[f64; NDOF],
    ) -> Self {
        let inv_m: [f64; NDOF] = core::array::from_fn(|i| 1.0 / mass[i]);
        let mut a: Dense = vec![[0.0; NCOL]; NDOF];
        let (mut nonlinear, mut carbody) = (Nonlinear::default(), Nonlinear::default());
        for (k, el) in list.elements.iter().enumerate() {
            if let SpringLaw::Linear(ks) = el.spring {
                add_linear(&mut a, &el.row, ks, false, &inv_m);
            }
            if let DamperLaw::Linear(c) = el.damper {
                add_linear(&mut a, &el.row, c, true, &inv_m);
            }
            let (spring, damper) = nonlinear_law(&el.spring, &el.damper);
            let ext = el.corner.filter(|_| external).unwrap_or(CORNERS);
            if spring.is_none() && damper.is_none() && ext == CORNERS {
                continue;
            }
            nonlinear.push(el.row, [spring, damper], ext, &inv_m);
            if k < list.n_carbody {
                carbody.push(el.row, [spring, damper], ext, &inv_m);
            }
        }
        for &(i, k) in preload {
            a[i][i] += k * inv_m[i];
        }
        for j in 0..WHEELSETS {
            let w = wheelset_dof(j);
            // Columns in wheel_rail::TERMS order: y_w, psi_w, y_w', psi_w', y_t, phi_t, phi_t'.
            let cols = [
                w,
                w + 1,
                NDOF + w,
                NDOF + w + 1,
                NSTATE + 3 * j + 2,
                NSTATE + 3 * j + 1,
                NSTATE + NINPUT + 3 * j + 1,
            ];
            for (t, &c) in cols.iter().enumerate() {
                a[w][c] += wr.fy[t] * inv_m[w];
                a[w + 1][c] += wr.mz[t] * inv_m[w + 1];
            }
        }
        let (mut start, mut cols, mut vals) = ([0; NDOF + 1], Vec::new(), Vec::new());
        for (r, row) in a.iter().enumerate() {
            for (c, &v) in row.iter().enumerate().filter(|(_, v)| **v != 0.0) {
                cols.push(c);
                vals.push(v);
            }
            start[r + 1] = cols.len();
        }
        Self {
            start,
            cols,
            vals,
            nonlinear,
            carbody,
            wr: *wr,
            inv_m,
        }
    }

    /// Non-zero entries of the linear part.
    pub fn linear_entries(&self) -> usize {
        self.vals.len()
    }

    /// Elements evaluated one by one (nonlinear laws, external forces).
    pub fn nonlinear_elements(&self) -> usize {
        self.nonlinear.rows.len()
    }

    /// Accelerations of rows `rows` from the linear part and the elements `nl` (all DOFs
    /// in `acc`, only `rows` complete).
    #[inline(always)]
    fn accelerations(
        &self,
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        rows: usize,
        nl: &Nonlinear,
    ) -> [f64; ACC_LEN] {
        let mut z = [0.0; NCOL];
        z[..NSTATE].copy_from_slice(x);
        z[NSTATE..NSTATE + NINPUT].copy_from_slice(&inp.u);
        z[NSTATE + NINPUT..].copy_from_slice(&inp.ud);
        let mut acc = [0.0; ACC_LEN];
        for (r, a) in acc.iter_mut().enumerate().take(rows) {
            let (s, e) = (self.start[r], self.start[r + 1]);
            let mut sum = 0.0;
            for (&c, &v) in self.cols[s..e].iter().zip(&self.vals[s..e]) {
                sum += v * z[c];
            }
            *a = sum;
        }
        nl.add_forces(x, inp, fx, &mut acc);
        acc
    }

    /// Time derivative of `x` with track input `inp` and external forces `fx` (corner
    /// forces [N], tension positive, then a 0 for elements without one).
    #[inline]
    pub fn deriv(&self, x: &State, inp: &TrackInput, fx: &[f64; CORNERS + 1]) -> State {
        let mut acc = self.accelerations(x, inp, fx, NDOF, &self.nonlinear);
        for j in 0..WHEELSETS {
            let w = wheelset_dof(j);
            acc[w] += self.wr.flange(x[w] - inp.u[3 * j + 2]) * self.inv_m[w];
        }
        let mut out = [0.0; NSTATE];
        out[..NDOF].copy_from_slice(&x[NDOF..]);
        out[NDOF..].copy_from_slice(&acc[..NDOF]);
        out
    }

    /// Carbody accelerations (y'', z'', phi'', theta'', psi'') [m/s^2], [rad/s^2].
    #[inline]
    pub fn carbody_acc(&self, x: &State, inp: &TrackInput, fx: &[f64; CORNERS + 1]) -> [f64; 5] {
        let acc = self.accelerations(x, inp, fx, 5, &self.carbody);
        [acc[0], acc[1], acc[2], acc[3], acc[4]]
    }
}
