//! The suspension element list (docs/vehicle-model.md §3.3-3.4), built once at construction.
//!
//! Each element is a deflection (a [`Row`]: upper-body point minus lower-body point along
//! the element axis, extension positive) and a force law F(Delta, dDelta) (tension
//! positive), applied to both bodies as the generalised force -F J^T (docs/vehicle-model.md §3 "general
//! rule"). Adding an element is one `push` line in [`build`]; nothing else changes: the
//! time-domain model, the linearisation and the energy all read the same list.

use super::geometry::{
    axle_x, bogie_x, corner, side_sign, Body, Row, PHI_C, PSI_C, THETA_C, Y_C, Z_C,
};
use super::params::VehicleParams;
use crate::springs::ExpQuadSpring;
use railcosim_damper::{SineDamper, TanhDamper};
use railcosim_msgs::BOGIES;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// How the secondary vertical damping is provided (docs/vehicle-model.md §3.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamperMode {
    /// The external (MR) damper force replaces the passive d_sz: the plant has no
    /// internal secondary vertical damping (default, docs/vehicle-model.md §3.7 recommendation).
    #[default]
    Replaces,
    /// The external force acts in parallel with the passive d_sz.
    Parallel,
    /// The passive d_sz is integrated inside the plant and the external force is ignored:
    /// the monolithic, no-delay reference.
    Internal,
}

impl DamperMode {
    /// Whether the plant integrates the passive secondary vertical damper itself.
    pub fn has_internal_szd(self) -> bool {
        !matches!(self, DamperMode::Replaces)
    }
    /// Whether the external corner forces are applied.
    pub fn uses_external(self) -> bool {
        !matches!(self, DamperMode::Internal)
    }
}

/// Elastic part of an element's law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpringLaw {
    /// None.
    None,
    /// F = k Delta, k [N/m].
    Linear(f64),
    /// Incremental exponential-quadratic law (Eq. 1-2, Option A).
    ExpQuad(ExpQuadSpring),
}

impl SpringLaw {
    /// Force [N] at deflection `x` [m].
    #[inline(always)]
    pub fn force(&self, x: f64) -> f64 {
        match self {
            SpringLaw::None => 0.0,
            SpringLaw::Linear(k) => k * x,
            SpringLaw::ExpQuad(s) => s.force(x),
        }
    }
    /// Tangent stiffness at equilibrium [N/m].
    pub fn k0(&self) -> f64 {
        match self {
            SpringLaw::None => 0.0,
            SpringLaw::Linear(k) => *k,
            SpringLaw::ExpQuad(s) => s.stiffness(0.0),
        }
    }
    /// Stored energy at deflection `x` [J] (integral of F from 0 to x).
    pub fn energy(&self, x: f64) -> f64 {
        match self {
            SpringLaw::None => 0.0,
            SpringLaw::Linear(k) => 0.5 * k * x * x,
            SpringLaw::ExpQuad(s) => {
                s.c1 * ((1.0 - (-s.c2 * x).exp()) / s.c2 - x) + s.c3 * x * x * x / 3.0
            }
        }
    }
    /// Transcendental calls per evaluation.
    pub fn transcendentals(&self) -> usize {
        usize::from(matches!(self, SpringLaw::ExpQuad(_)))
    }
}

/// [`SineDamper`] with its v = 0 offset Fmax sin h computed once: one `sin` per call
/// instead of two, bit-identical forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedSine {
    /// The law.
    pub law: SineDamper,
    offset: f64,
}

impl PreparedSine {
    /// Prepares `law`.
    pub fn new(law: SineDamper) -> Self {
        Self {
            law,
            offset: law.h.sin(),
        }
    }
    /// Force [N] at extension velocity `v` [m/s]: Fmax (sin(clamp(g v + h)) - sin h).
    #[inline(always)]
    pub fn force(&self, v: f64) -> f64 {
        let arg = (self.law.g * v + self.law.h).clamp(-FRAC_PI_2, FRAC_PI_2);
        self.law.fmax * (arg.sin() - self.offset)
    }
}

/// [`TanhDamper`] with tanh h computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedTanh {
    /// The law.
    pub law: TanhDamper,
    offset: f64,
}

impl PreparedTanh {
    /// Prepares `law`.
    pub fn new(law: TanhDamper) -> Self {
        Self {
            law,
            offset: law.h.tanh(),
        }
    }
    /// Force [N] at extension velocity `v` [m/s]: Fmax (tanh(g v + h) - tanh h).
    #[inline(always)]
    pub fn force(&self, v: f64) -> f64 {
        self.law.fmax * ((self.law.g * v + self.law.h).tanh() - self.offset)
    }
}

/// Dissipative part of an element's law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DamperLaw {
    /// None.
    None,
    /// F = c dDelta, c [N s/m].
    Linear(f64),
    /// Sine law with the clamp at the knee and offset removal.
    Sine(PreparedSine),
    /// Tanh law (yaw damper) with offset removal.
    Tanh(PreparedTanh),
}

impl DamperLaw {
    /// Force [N] at deflection rate `v` [m/s].
    #[inline(always)]
    pub fn force(&self, v: f64) -> f64 {
        match self {
            DamperLaw::None => 0.0,
            DamperLaw::Linear(c) => c * v,
            DamperLaw::Sine(d) => d.force(v),
            DamperLaw::Tanh(d) => d.force(v),
        }
    }
    /// Linearised coefficient at v = 0 [N s/m] (Fmax g cos h; Fmax g (1 - tanh^2 h)).
    pub fn c0(&self) -> f64 {
        match self {
            DamperLaw::None => 0.0,
            DamperLaw::Linear(c) => *c,
            DamperLaw::Sine(d) => d.law.c0(),
            DamperLaw::Tanh(d) => d.law.c0(),
        }
    }
    /// Transcendental calls per evaluation.
    pub fn transcendentals(&self) -> usize {
        usize::from(matches!(self, DamperLaw::Sine(_) | DamperLaw::Tanh(_)))
    }
}

/// Which suspension an element belongs to (for reports and the energy split).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementKind {
    /// Secondary vertical spring (+ d_sz, + MR corner), per bogie side.
    SecondaryVertical,
    /// Secondary lateral spring, per bogie side.
    SecondaryLateralSpring,
    /// Secondary lateral damper, per bogie.
    SecondaryLateralDamper,
    /// Secondary longitudinal spring, per bogie side (yaw stiffness).
    SecondaryLongitudinal,
    /// Yaw damper, per bogie side.
    YawDamper,
    /// Primary vertical spring + damper, per axle-box.
    PrimaryVertical,
    /// Primary lateral spring (+ damper), per axle-box.
    PrimaryLateral,
    /// Primary longitudinal spring (+ damper), per axle-box.
    PrimaryLongitudinal,
}

/// One suspension element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// Deflection Delta = J q + P u, extension positive [m].
    pub row: Row,
    /// Elastic law.
    pub spring: SpringLaw,
    /// Dissipative law.
    pub damper: DamperLaw,
    /// MR damper corner whose external force adds to this element (tension positive).
    pub corner: Option<usize>,
}

impl Element {
    fn new(kind: ElementKind, row: Row) -> Self {
        Self {
            kind,
            row,
            spring: SpringLaw::None,
            damper: DamperLaw::None,
            corner: None,
        }
    }
    fn spring(mut self, s: SpringLaw) -> Self {
        self.spring = s;
        self
    }
    fn damper(mut self, d: DamperLaw) -> Self {
        self.damper = d;
        self
    }
    fn linear_damper(self, c: f64) -> Self {
        if c == 0.0 {
            self
        } else {
            self.damper(DamperLaw::Linear(c))
        }
    }
    fn at_corner(mut self, c: usize) -> Self {
        self.corner = Some(c);
        self
    }
    /// Whether the element acts on the carbody.
    pub fn touches_carbody(&self) -> bool {
        [Y_C, Z_C, PHI_C, THETA_C, PSI_C]
            .iter()
            .any(|&i| self.row.touches(i))
    }
    /// Transcendental calls per evaluation.
    pub fn transcendentals(&self) -> usize {
        self.spring.transcendentals() + self.damper.transcendentals()
    }
}

/// The element list: carbody-attached elements first (indices `..n_carbody`), so the
/// carbody accelerations for the outputs need only that prefix.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementList {
    /// Elements.
    pub elements: Vec<Element>,
    /// Number of leading elements that act on the carbody.
    pub n_carbody: usize,
    /// Element index of each corner's secondary vertical element.
    pub corner_element: [usize; 4],
}

/// Builds the 42 elements of the vehicle (docs/vehicle-model.md §2.1 counts, §3.3 deflections).
pub fn build(p: &VehicleParams, mode: DamperMode) -> ElementList {
    let g = &p.geometry;
    let lin = &p.linear;
    let d = &p.dampers;
    let c = Body::carbody();
    let szd = if mode.has_internal_szd() {
        DamperLaw::Sine(PreparedSine::new(d.szd.law()))
    } else {
        DamperLaw::None
    };
    let mut e: Vec<Element> = Vec::with_capacity(42);
    use ElementKind::*;
    for i in 0..BOGIES {
        let (xi, b) = (bogie_x(i, g.l), Body::bogie(i));
        for side in 0..2 {
            let s = side_sign(side);
            let sv = c
                .vertical_at(xi, s * g.b_s)
                .minus(b.vertical_at(0.0, s * g.b_s));
            e.push(
                Element::new(SecondaryVertical, sv)
                    .spring(SpringLaw::ExpQuad(p.secondary_spring.law()))
                    .damper(szd)
                    .at_corner(corner(i, side)),
            );
            let sy = c.lateral_at(xi, -g.h_cs).minus(b.lateral_at(0.0, g.h_bs));
            e.push(Element::new(SecondaryLateralSpring, sy).spring(SpringLaw::Linear(lin.k_sy)));
            let sx = c
                .longitudinal_at(s * g.b_s)
                .minus(b.longitudinal_at(s * g.b_s));
            e.push(Element::new(SecondaryLongitudinal, sx).spring(SpringLaw::Linear(lin.k_sx)));
            let yd = c
                .longitudinal_at(s * g.b_yd)
                .minus(b.longitudinal_at(s * g.b_yd));
            e.push(
                Element::new(YawDamper, yd).damper(DamperLaw::Tanh(PreparedTanh::new(d.sxd.law()))),
            );
        }
        let sy = c.lateral_at(xi, -g.h_cs).minus(b.lateral_at(0.0, g.h_bs));
        e.push(
            Element::new(SecondaryLateralDamper, sy)
                .damper(DamperLaw::Sine(PreparedSine::new(d.syd.law()))),
        );
    }
    let n_carbody = e.len();
    for i in 0..BOGIES {
        let b = Body::bogie(i);
        for j in 2 * i..2 * i + 2 {
            let (ej, w) = (axle_x(j, g.d), Body::wheelset(j));
            for side in 0..2 {
                let s = side_sign(side);
                let pz = b
                    .vertical_at(ej, s * g.b_p)
                    .minus(w.vertical_at(0.0, s * g.b_p));
                e.push(
                    Element::new(PrimaryVertical, pz)
                        .spring(SpringLaw::ExpQuad(p.primary_spring.law()))
                        .damper(DamperLaw::Sine(PreparedSine::new(d.pzd.law()))),
                );
                let py = b.lateral_at(ej, g.h_bp).minus(w.lateral_at(0.0, g.h_wp));
                e.push(
                    Element::new(PrimaryLateral, py)
                        .spring(SpringLaw::Linear(lin.k_py))
                        .linear_damper(lin.c_py),
                );
                let px = b
                    .longitudinal_at(s * g.b_p)
                    .minus(w.longitudinal_at(s * g.b_p));
                e.push(
                    Element::new(PrimaryLongitudinal, px)
                        .spring(SpringLaw::Linear(lin.k_px))
                        .linear_damper(lin.c_px),
                );
            }
        }
    }
    let mut corner_element = [0; 4];
    for (k, el) in e.iter().enumerate() {
        if let Some(cn) = el.corner {
            corner_element[cn] = k;
        }
    }
    debug_assert!(e[..n_carbody].iter().all(Element::touches_carbody));
    debug_assert!(!e[n_carbody..].iter().any(Element::touches_carbody));
    ElementList {
        elements: e,
        n_carbody,
        corner_element,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::geometry::{bogie_dof, NDOF, NINPUT};

    #[test]
    fn prepared_laws_are_bit_identical_to_the_damper_crate() {
        for d in [
            SineDamper::PRIMARY_VERTICAL,
            SineDamper::SECONDARY_VERTICAL,
            SineDamper::SECONDARY_LATERAL,
        ] {
            let p = PreparedSine::new(d);
            for k in -200..=200 {
                let v = f64::from(k) * 0.005;
                assert_eq!(p.force(v).to_bits(), d.force(v).to_bits(), "v = {v}");
            }
        }
        let p = PreparedTanh::new(TanhDamper::YAW);
        for k in -200..=200 {
            let v = f64::from(k) * 0.001;
            assert_eq!(p.force(v).to_bits(), TanhDamper::YAW.force(v).to_bits());
        }
    }

    #[test]
    fn element_counts_and_corner_order() {
        let l = build(&VehicleParams::default(), DamperMode::Internal);
        assert_eq!(l.elements.len(), 42);
        assert_eq!(l.n_carbody, 18);
        // Corner 1 is front-right: carbody point at x = +L, y = -b_s.
        let r = l.elements[l.corner_element[1]].row;
        let mut q = [0.0; NDOF];
        q[PHI_C] = 0.01; // raises the left side: the right corner compresses
        q[THETA_C] = 0.01; // lowers the front
        q[bogie_dof(0) + 1] = 0.002; // front bogie up: compresses the front corners
        let v = r.eval(&q, &[0.0; NINPUT]);
        assert!((v - (-0.01 - 7.45 * 0.01 - 0.002)).abs() < 1e-15);
        let r3 = l.elements[l.corner_element[3]].row;
        assert!((r3.eval(&q, &[0.0; NINPUT]) - (-0.01 + 7.45 * 0.01)).abs() < 1e-15);
        let tr: usize = l.elements.iter().map(Element::transcendentals).sum();
        assert_eq!(tr, 30);
        let tr: usize = build(&VehicleParams::default(), DamperMode::Replaces)
            .elements
            .iter()
            .map(Element::transcendentals)
            .sum();
        assert_eq!(tr, 26);
    }
}
