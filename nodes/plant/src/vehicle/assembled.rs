//! The vehicle's derivative assembled once for the integrator (docs/vehicle-model.md §7.6).
//!
//! The element list ([`super::elements`]) is the model; this is the same model rearranged
//! for speed, built from it at construction:
//!
//! - the elements with a *nonlinear* law (exp-quadratic springs, sine and tanh dampers) or
//!   an external corner force are evaluated one by one, their laws grouped by kind
//!   ([`LawSet`], structure of arrays): each kind takes its elements' deflections or rates
//!   as one sparse product over the gathered vector `z` = (q, u, q', u') ([`SlicedRows`]),
//!   in its own order, so the inlined exp/tanh/sin kernels of [`crate::fastmath`] run as
//!   one vectorisable loop per kind; the elements' forces go into `z`;
//! - every *linear* law (the linear springs and dampers, the preload terms, the linear
//!   Kalker rows of the wheel-rail contact) and the scatter of those element forces,
//!   divided by the masses, are one constant sparse matrix over `z`: q'' = A z, about 200
//!   non-zero terms for the 23 accelerations;
//! - the flange contact (piecewise linear) is added per wheelset.
//!
//! The sparse products run in groups of four rows side by side, and the whole derivative is
//! compiled twice, for the x86-64 baseline and for AVX2, the copy chosen at run time
//! ([`railcosim_simd::multiversion`]; bit-identical results).
//!
//! The result is the same derivative as [`super::VehicleModel::reference_deriv`] up to
//! rounding: the sums are taken in another order (the tests bound the difference).

use super::elements::{DamperLaw, ElementList, SpringLaw};
use super::geometry::{wheelset_dof, Row, NDOF, NINPUT, NSTATE};
use super::model::{State, TrackInput};
use super::sliced::{at, Gathered, SlicedRows, Z_LEN};
use super::wheel_rail::WheelRail;
use crate::fastmath;
use railcosim_msgs::{CORNERS, WHEELSETS};
use std::f64::consts::FRAC_PI_2;

/// The carbody's DOFs (y, z, phi, theta, psi), the first five.
const CARBODY_DOFS: usize = 5;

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

/// The laws of one kind across the elements, structure of arrays: law `i` is `a[i]` and
/// `d[i]` applied to `kernel(b[i] v_i + c[i])`, `v_i` the deflection (or the rate) of
/// element `el[i]`. The set evaluates its elements' `v` itself, as one sparse product
/// whose outputs are in the set's order, so the kernel runs as one loop over contiguous
/// arguments (the compiler vectorises it) instead of one serial chain per element.
#[derive(Debug, Clone, Default, PartialEq)]
struct LawSet {
    el: Vec<usize>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    /// Exp-quadratic springs: c3 [N/m^2]; sine and tanh dampers: sin h or tanh h [-].
    d: Vec<f64>,
    /// 0: the laws take the elements' deflections; [`at::RATE`]: their rates.
    offset: usize,
    /// The elements' rows (index into `z`, coefficient) while the model is built.
    terms: Vec<Vec<(usize, f64)>>,
    rows: SlicedRows,
}

impl LawSet {
    /// A set of laws of the deflections (`rate` false) or of the rates.
    fn new(rate: bool) -> Self {
        LawSet {
            offset: if rate { at::RATE } else { 0 },
            ..Default::default()
        }
    }

    /// Adds the law of element `el`, whose deflection is `row` (over q and u in `z`).
    fn push(&mut self, el: usize, row: Vec<(usize, f64)>, [a, b, c, d]: [f64; 4]) {
        assert!(
            self.el.len() < KIND_MAX,
            "more than {KIND_MAX} laws of one kind"
        );
        self.el.push(el);
        self.a.push(a);
        self.b.push(b);
        self.c.push(c);
        self.d.push(d);
        self.terms.push(row);
        self.rows = SlicedRows::new(&self.terms, KIND_MAX);
    }

    /// Each law's `v` and `kernel(b v + c)`.
    #[inline(always)]
    fn eval(
        &self,
        z: &Gathered,
        kernel: impl Fn(f64) -> f64,
    ) -> ([f64; KIND_MAX + 1], [f64; KIND_MAX]) {
        let mut v = [0.0; KIND_MAX + 1];
        self.rows.apply_at(z, self.offset, &mut v);
        let mut e = [0.0; KIND_MAX];
        for ((e, &v), (&b, &c)) in e.iter_mut().zip(&v).zip(self.b.iter().zip(&self.c)) {
            *e = kernel(b * v + c);
        }
        (v, e)
    }
}

/// The elements evaluated one by one: their external force slots and laws grouped by kind.
/// Their forces reach the accelerations through `z` (at [`at::F`]).
#[derive(Debug, Clone, PartialEq)]
struct Nonlinear {
    /// Index into the external force array (`CORNERS` = none, always 0).
    ext: Vec<usize>,
    /// F = c1 expm1(-c2 d) + c3 d^2 as a = c1, b = -c2, c = 0, d = c3.
    exp_quad: LawSet,
    /// F = Fmax (sin(clamp(g v + h)) - sin h) as a = Fmax, b = g, c = h, d = sin h.
    sine: LawSet,
    /// F = Fmax (tanh(g v + h) - tanh h), likewise.
    tanh: LawSet,
}

impl Default for Nonlinear {
    fn default() -> Self {
        Nonlinear {
            ext: Vec::new(),
            exp_quad: LawSet::new(false),
            sine: LawSet::new(true),
            tanh: LawSet::new(true),
        }
    }
}

impl Nonlinear {
    /// Adds an element; returns its index.
    fn push(&mut self, row: &Row, laws: [Option<Law>; 2], ext: usize) -> usize {
        let k = self.ext.len();
        assert!(
            k < MAX_NONLINEAR,
            "more than {MAX_NONLINEAR} nonlinear elements"
        );
        self.ext.push(ext);
        let terms: Vec<(usize, f64)> = z_terms(row).collect();
        for law in laws.into_iter().flatten() {
            let t = terms.clone();
            match law {
                Law::ExpQuad { c1, c2, c3 } => self.exp_quad.push(k, t, [c1, -c2, 0.0, c3]),
                Law::Sine { fmax, g, h, off } => self.sine.push(k, t, [fmax, g, h, off]),
                Law::Tanh { fmax, g, h, off } => self.tanh.push(k, t, [fmax, g, h, off]),
            }
        }
        k
    }

    /// Each element's force [N] (tension positive), into `z` at [`at::F`].
    #[inline(always)]
    fn forces(&self, fx: &[f64; CORNERS + 1], z: &mut Gathered) {
        let mut f = [0.0; MAX_NONLINEAR];
        for (f, &e) in f.iter_mut().zip(&self.ext) {
            *f = fx[e];
        }
        let s = &self.exp_quad;
        let (d, e) = s.eval(z, fastmath::expm1);
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * e[i] + s.d[i] * d[i] * d[i];
        }
        let s = &self.sine;
        let (_, e) = s.eval(z, |v| fastmath::sin_half_pi(v.clamp(-FRAC_PI_2, FRAC_PI_2)));
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * (e[i] - s.d[i]);
        }
        let s = &self.tanh;
        let (_, e) = s.eval(z, fastmath::tanh);
        for (i, &k) in s.el.iter().enumerate() {
            f[k] += s.a[i] * (e[i] - s.d[i]);
        }
        z[at::F..at::F + MAX_NONLINEAR].copy_from_slice(&f);
    }
}

/// The derivative's constant parts, built once per model.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    /// Every DOF's acceleration: the linear part and the element forces.
    acc: SlicedRows,
    /// The carbody's five, from its own elements.
    carbody_rows: SlicedRows,
    /// Every element evaluated one by one.
    nonlinear: Nonlinear,
    /// Those of them that act on the carbody (the outputs' accelerations).
    carbody: Nonlinear,
    wr: WheelRail,
    inv_m: [f64; NDOF],
    /// Where an external corner force reaches the accelerations: (DOF, force slot,
    /// coefficient [1/kg] or [1/(kg m)]), the external elements' columns of `acc`.
    ext_scatter: Vec<(usize, usize, f64)>,
}

/// Dense accumulator of `A` while assembling, by rows, its columns where `z` holds them.
type Dense = Vec<Gathered>;

/// The terms (index into `z`, coefficient) of the deflection `row`: its DOF terms on q,
/// its input terms on u (its rate: the same indices plus [`at::RATE`]).
fn z_terms(row: &Row) -> impl Iterator<Item = (usize, f64)> + '_ {
    let dofs = row.dof_terms().map(|(i, c)| (at::Q + i, c));
    dofs.chain(row.input_terms().map(|(j, p)| (at::U + j, p)))
}

/// Adds the linear law `F = k Delta` (or `F = c Delta'` when `rate`) of the element with
/// deflection `row` to `a`, divided by the masses.
fn add_linear(a: &mut Dense, row: &Row, k: f64, rate: bool, inv_m: &[f64; NDOF]) {
    let off = if rate { at::RATE } else { 0 };
    for (i, ci) in row.dof_terms() {
        let s = -k * ci * inv_m[i];
        for (c, v) in z_terms(row) {
            a[i][off + c] += s * v;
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

/// Adds element `k`'s force, with the scatter coefficients `-J_e / m`, to the rows of `a`.
fn add_element(a: &mut Dense, row: &Row, k: usize, inv_m: &[f64; NDOF]) {
    for (i, c) in row.dof_terms() {
        if i < a.len() {
            a[i][at::F + k] += -c * inv_m[i];
        }
    }
}

/// The non-zero entries of the dense rows `a`, by groups of rows.
fn sliced(a: &Dense) -> SlicedRows {
    let rows: Vec<Vec<(usize, f64)>> = a
        .iter()
        .map(|row| {
            row.0
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, v)| *v != 0.0)
                .collect()
        })
        .collect();
    SlicedRows::new(&rows, a.len())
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
        let mut a: Dense = vec![Gathered::default(); NDOF];
        let mut body: Dense = vec![Gathered::default(); CARBODY_DOFS];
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
            let n = nonlinear.push(&el.row, [spring, damper], ext);
            add_element(&mut a, &el.row, n, &inv_m);
            if k < list.n_carbody {
                let n = carbody.push(&el.row, [spring, damper], ext);
                add_element(&mut body, &el.row, n, &inv_m);
            }
        }
        for &(i, k) in preload {
            a[i][at::Q + i] += k * inv_m[i];
        }
        for j in 0..WHEELSETS {
            let w = wheelset_dof(j);
            // Columns in wheel_rail::TERMS order: y_w, psi_w, y_w', psi_w', y_t, phi_t, phi_t'.
            let (q, u) = (at::Q + w, at::U + 3 * j);
            let cols = [
                q,
                q + 1,
                at::RATE + q,
                at::RATE + q + 1,
                u + 2,
                u + 1,
                at::RATE + u + 1,
            ];
            for (t, &c) in cols.iter().enumerate() {
                a[w][c] += wr.fy[t] * inv_m[w];
                a[w + 1][c] += wr.mz[t] * inv_m[w + 1];
            }
        }
        // The carbody's linear part is the first rows' (its elements' forces are its own).
        let forces = at::F..at::F + MAX_NONLINEAR;
        for (b, full) in body.iter_mut().zip(&a) {
            b[0..forces.start].copy_from_slice(&full[0..forces.start]);
            b[forces.end..Z_LEN].copy_from_slice(&full[forces.end..Z_LEN]);
        }
        let mut ext_scatter = Vec::new();
        for (n, &slot) in nonlinear.ext.iter().enumerate() {
            if slot < CORNERS {
                let col = a.iter().enumerate().map(|(i, row)| (i, row[at::F + n]));
                ext_scatter.extend(col.filter(|&(_, c)| c != 0.0).map(|(i, c)| (i, slot, c)));
            }
        }
        Self {
            acc: sliced(&a),
            carbody_rows: sliced(&body),
            nonlinear,
            carbody,
            wr: *wr,
            inv_m,
            ext_scatter,
        }
    }

    /// Moves the derivative `d`, taken with the external forces `from`, to the one with
    /// the forces `to` (the forces enter linearly; equal to evaluating it again up to the
    /// rounding of the sums).
    #[inline]
    pub(crate) fn shift_forces(
        &self,
        d: &mut State,
        from: &[f64; CORNERS + 1],
        to: &[f64; CORNERS + 1],
    ) {
        for &(i, slot, c) in &self.ext_scatter {
            d[NDOF + i] += c * (to[slot] - from[slot]);
        }
    }

    /// Non-zero entries of the linear part and of the element forces' scatter.
    pub fn linear_entries(&self) -> usize {
        self.acc.entries()
    }

    /// Elements evaluated one by one (nonlinear laws, external forces).
    pub fn nonlinear_elements(&self) -> usize {
        self.nonlinear.ext.len()
    }

    /// Fills the gathered vector `z` with `x`, `inp` and the forces of the elements `nl`
    /// (the entries it does not fill stay 0).
    #[inline(always)]
    fn gather(
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        nl: &Nonlinear,
        z: &mut Gathered,
    ) {
        z[at::Q..at::Q + NDOF].copy_from_slice(&x[..NDOF]);
        z[at::U..at::U + NINPUT].copy_from_slice(&inp.u);
        z[at::RATE + at::Q..at::RATE + at::Q + NDOF].copy_from_slice(&x[NDOF..]);
        z[at::RATE + at::U..at::RATE + at::U + NINPUT].copy_from_slice(&inp.ud);
        nl.forces(fx, z);
    }

    /// Time derivative of `x` with track input `inp` and external forces `fx` (corner
    /// forces [N], tension positive, then a 0 for elements without one).
    #[inline]
    pub fn deriv(&self, x: &State, inp: &TrackInput, fx: &[f64; CORNERS + 1]) -> State {
        let mut out = [0.0; NSTATE];
        self.deriv_into(x, inp, fx, &mut Gathered::default(), &mut out);
        out
    }

    /// [`Self::deriv`] into `out`, with the caller's gathered vector `z` (all 0, or as
    /// the last call left it).
    #[inline]
    pub(crate) fn deriv_into(
        &self,
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        z: &mut Gathered,
        out: &mut State,
    ) {
        deriv(self, x, inp, fx, z, out);
    }

    /// Carbody accelerations (y'', z'', phi'', theta'', psi'') [m/s^2], [rad/s^2].
    #[inline]
    pub fn carbody_acc(&self, x: &State, inp: &TrackInput, fx: &[f64; CORNERS + 1]) -> [f64; 5] {
        carbody_acc(self, x, inp, fx)
    }
}

railcosim_simd::multiversion! {
    /// [`Assembled::deriv_into`].
    fn deriv(
        a: &Assembled,
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        z: &mut Gathered,
        out: &mut State,
    ) {
        Assembled::gather(x, inp, fx, &a.nonlinear, z);
        let mut acc = [0.0; NDOF + 1];
        a.acc.apply(z, &mut acc);
        for j in 0..WHEELSETS {
            let w = wheelset_dof(j);
            acc[w] += a.wr.flange(x[w] - inp.u[3 * j + 2]) * a.inv_m[w];
        }
        out[..NDOF].copy_from_slice(&x[NDOF..]);
        out[NDOF..].copy_from_slice(&acc[..NDOF]);
    }
}

railcosim_simd::multiversion! {
    /// [`Assembled::carbody_acc`].
    fn carbody_acc(a: &Assembled, x: &State, inp: &TrackInput, fx: &[f64; CORNERS + 1]) -> [f64; 5] {
        let mut z = Gathered::default();
        Assembled::gather(x, inp, fx, &a.carbody, &mut z);
        let mut acc = [0.0; CARBODY_DOFS + 1];
        a.carbody_rows.apply(&z, &mut acc);
        [acc[0], acc[1], acc[2], acc[3], acc[4]]
    }
}
