//! The 23-DOF nonlinear vehicle: state, derivative, RK4 step, outputs and run guards.
//!
//! Newton-Euler about static equilibrium (docs/vehicle-model.md §3, Option A). The mass matrix is diagonal
//! (principal axes, no products of inertia), so q'' = M^-1 Q with the generalised force
//! Q = -sum_e F_e J_e^T (suspension elements), plus the preload geometric stiffness
//! (docs/vehicle-model.md §3.6), plus the wheel-rail forces (docs/vehicle-model.md §3.5). The four corner forces of the
//! external (MR) damper add to the secondary vertical elements (tension positive: carbody
//! -F, bogie +F).
//!
//! The integrator calls [`VehicleModel::deriv`], the assembled form of the same equations
//! ([`super::assembled`], docs/vehicle-model.md §7.6): the linear laws as one sparse
//! matrix, the nonlinear laws element by element with exactly
//! [`VehicleModel::transcendentals_per_derivative`] exp/sin/tanh evaluations, one per law
//! (26 in `replaces` mode, 30 with the internal d_sz). [`VehicleModel::reference_deriv`]
//! keeps the element-by-element form with the platform libm, the reference the assembled
//! one is tested against. Nothing allocates.

use super::assembled::Assembled;
use super::elements::{build, DamperMode, Element, ElementList};
use super::geometry::{
    bogie_dof, bogie_x, corner, side_sign, state_name, wheelset_dof, MAX_TERMS, NDOF, NINPUT,
    NSTATE, PHI_C, PSI_C, THETA_C, Y_C, Z_C,
};
use super::params::VehicleParams;
use super::sliced::Gathered;
use super::wheel_rail::WheelRail;
use crate::rail_input::rail_at;
use railcosim_msgs::{PlantState, TrackIrregularity, BOGIES, CORNERS, POINTS, WHEELSETS};

/// Generalised-force scratch: the 23 DOFs, then one sink per unused element term slot.
const GF_LEN: usize = NDOF + MAX_TERMS;

/// State vector: q (23 DOF, [m] and [rad]) then q' ([m/s], [rad/s]), docs/vehicle-model.md §1 order.
pub type State = [f64; NSTATE];

/// Errors of the vehicle model and its analyses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// The run speed is below [`crate::vehicle::Limits::min_speed`].
    #[error(
        "speed {speed} m/s ({:.1} km/h) is below the vehicle model's minimum of {min} m/s ({:.1} km/h): \
         the creep damping grows as 1/V and the model is not valid near standstill (docs/vehicle-model.md §7.1); start at speed",
        speed * 3.6, min * 3.6
    )]
    SpeedTooLow {
        /// Requested speed [m/s].
        speed: f64,
        /// Minimum [m/s].
        min: f64,
    },
    /// A state is not finite or beyond [`crate::vehicle::Limits::max_displacement`].
    #[error("vehicle model diverged at t = {t:.4} s: {dof} = {value:e}")]
    Diverged {
        /// Name of the state (spec DOF name, `'` for a rate).
        dof: String,
        /// Time [s].
        t: f64,
        /// Its value.
        value: f64,
    },
    /// A wheelset's lateral displacement relative to the track left the flange clearance.
    #[error(
        "vehicle model diverged at t = {t:.4} s: wheelset {wheelset} lateral y_w{wheelset} - y_t{wheelset} = {rel:.5} m \
         is beyond the derailment guard of {clearance} m (flange climb or hunting above the critical speed?)"
    )]
    FlangeClearance {
        /// Wheelset number, 1 = leading.
        wheelset: usize,
        /// Time [s].
        t: f64,
        /// y_w - y_t [m].
        rel: f64,
        /// The limit [m].
        clearance: f64,
    },
    /// A parameter or option is unusable.
    #[error("{0}")]
    Invalid(String),
    /// The eigen-analysis could not be completed.
    #[error("eigen-analysis failed: {0}")]
    Eigen(String),
    /// No instability in the searched speed range.
    #[error("no hunting instability found between {lo_kmh} and {hi_kmh} km/h (conicity {lambda}, kappa {kappa})")]
    NoCriticalSpeed {
        /// Lower end of the search [km/h].
        lo_kmh: f64,
        /// Upper end [km/h].
        hi_kmh: f64,
        /// Conicity.
        lambda: f64,
        /// Creep factor.
        kappa: f64,
    },
}

/// Track inputs at one instant (docs/vehicle-model.md §3.2): per wheelset j, `u[3j]` = z_wj = (z_L + z_R)/2
/// [m], `u[3j+1]` = phi_wj = (z_L - z_R)/(2a) [rad], `u[3j+2]` = y_tj [m]; `ud` their rates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackInput {
    /// Inputs.
    pub u: [f64; NINPUT],
    /// Their time derivatives.
    pub ud: [f64; NINPUT],
}

impl TrackInput {
    /// Inputs at fraction `tau` of the message's tick, for half contact distance `a` [m].
    pub fn from_track(track: &TrackIrregularity, tau: f64, a: f64) -> Self {
        let mut inp = TrackInput::default();
        inp.fill_from_track(track, tau, a);
        inp
    }

    /// [`Self::from_track`] in place (the integrator's stage inputs are filled where they
    /// live, not built and moved).
    #[inline]
    pub fn fill_from_track(&mut self, track: &TrackIrregularity, tau: f64, a: f64) {
        let inv2a = 0.5 / a;
        for j in 0..WHEELSETS {
            let r = rail_at(track, j, tau);
            self.u[3 * j] = 0.5 * (r.z_left + r.z_right);
            self.u[3 * j + 1] = (r.z_left - r.z_right) * inv2a;
            self.u[3 * j + 2] = r.y_align;
            self.ud[3 * j] = 0.5 * (r.dz_left + r.dz_right);
            self.ud[3 * j + 1] = (r.dz_left - r.dz_right) * inv2a;
            self.ud[3 * j + 2] = r.dy_align;
        }
    }
}

/// One classical RK4 step of length `h` for x' = f(x, stage), where `stage` is 0 at the
/// start, 1 at the midpoint (k2 and k3) and 2 at the end of the step (k4), so the caller
/// can supply the input at each stage time.
#[inline(always)]
pub fn rk4<const N: usize>(
    x: &mut [f64; N],
    h: f64,
    mut f: impl FnMut(&[f64; N], usize) -> [f64; N],
) {
    rk4_into(x, h, |y, stage, k| *k = f(y, stage));
}

/// [`rk4`] with `f(x, stage, k)` writing the derivative into `k`.
#[inline(always)]
pub fn rk4_into<const N: usize>(
    x: &mut [f64; N],
    h: f64,
    mut f: impl FnMut(&[f64; N], usize, &mut [f64; N]),
) {
    let mut k1 = [0.0; N];
    f(x, 0, &mut k1);
    rk4_from(x, h, &k1, f);
}

/// [`rk4_into`] with the first stage's derivative `k1` = f(x, 0) already known; `f` is
/// called for the other three.
#[inline(always)]
pub fn rk4_from<const N: usize>(
    x: &mut [f64; N],
    h: f64,
    k1: &[f64; N],
    mut f: impl FnMut(&[f64; N], usize, &mut [f64; N]),
) {
    let (mut k2, mut k3, mut k4) = ([0.0; N], [0.0; N], [0.0; N]);
    let mut y = *x;
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k1[i];
    }
    f(&y, 1, &mut k2);
    for i in 0..N {
        y[i] = x[i] + 0.5 * h * k2[i];
    }
    f(&y, 1, &mut k3);
    for i in 0..N {
        y[i] = x[i] + h * k3[i];
    }
    f(&y, 2, &mut k4);
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// The derivative at the end of the last step (docs/vehicle-model.md §7.6): evaluated once
/// there, with the end state, the input at the end of the tick and the tick's corner
/// forces, it gives the outputs' carbody accelerations and, shifted by the change of the
/// corner forces, the next step's first RK4 stage (which starts from the same state and,
/// when the next track message's first sample equals this one's last, the same input).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Boundary {
    /// `d` holds the derivative at `x`, `input` and `fx` (false before the first step, and
    /// while `d` serves as the first stage of a step).
    valid: bool,
    x: State,
    input: TrackInput,
    fx: [f64; CORNERS + 1],
    d: State,
}

/// Bit-equality of two float arrays, every element compared (no early exit, so the
/// compiler vectorises it). A NaN state matches itself: its derivative is NaN either way.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).fold(a.len() == b.len(), |all, (p, q)| {
        all & (p.to_bits() == q.to_bits())
    })
}

impl Default for Boundary {
    fn default() -> Self {
        Boundary {
            valid: false,
            x: [0.0; NSTATE],
            input: TrackInput::default(),
            fx: [0.0; CORNERS + 1],
            d: [0.0; NSTATE],
        }
    }
}

impl Boundary {
    /// Whether `d` is the derivative at state `x` and input `input`.
    fn at(&self, x: &State, input: &TrackInput) -> bool {
        self.valid
            & same_bits(&self.x, x)
            & same_bits(&self.input.u, &input.u)
            & same_bits(&self.input.ud, &input.ud)
    }
}

/// The 23-DOF vehicle with its state.
///
/// ```
/// use railcosim_plant::vehicle::{DamperMode, VehicleModel, VehicleParams};
/// use railcosim_msgs::TrackIrregularity;
/// let v = 300.0 / 3.6;
/// let mut model = VehicleModel::new(&VehicleParams::default(), v, DamperMode::Internal).unwrap();
/// model.x[1] = 0.01; // carbody 10 mm up
/// let track = TrackIrregularity { dt: 1e-3, speed: v, ..Default::default() }; // level track
/// let n = 3000;
/// for k in 0..n {
///     model.step(1e-3, 1, &[0.0; 4], Some(&track));
///     model.check(k as f64 * 1e-3, &model.input_at(Some(&track), 1.0)).unwrap();
/// }
/// assert!(model.x[1].abs() < 0.003); // bounce, zeta = 0.07: decays to < 30 % in 3 s
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleModel {
    /// State (q, q'), from static equilibrium.
    pub x: State,
    params: VehicleParams,
    speed: f64,
    mode: DamperMode,
    list: ElementList,
    /// Per element: index into the 5-slot external force array (4 = none, always 0).
    ext: Vec<usize>,
    /// Per element: where each of its [`MAX_TERMS`] generalised-force terms goes; unused
    /// slots go to distinct scratch entries past NDOF, so the scatter has no
    /// read-after-write chain through one padded entry.
    sink: Vec<[usize; MAX_TERMS]>,
    wr: WheelRail,
    mass: [f64; NDOF],
    inv_m: [f64; NDOF],
    preload: [(usize, f64); 6],
    fast: Assembled,
    /// The gathered vector the derivative evaluations of [`Self::step`] share (its unused
    /// entries stay 0, so it is zeroed once, not per tick).
    scratch: Gathered,
    /// The derivative at the end of the last step.
    boundary: Boundary,
}

impl VehicleModel {
    /// The vehicle at rest in static equilibrium, at speed `speed` [m/s].
    pub fn new(params: &VehicleParams, speed: f64, mode: DamperMode) -> Result<Self, VehicleError> {
        params.validate().map_err(VehicleError::Invalid)?;
        let min = params.limits.min_speed;
        if !(speed.is_finite() && speed >= min) {
            return Err(VehicleError::SpeedTooLow { speed, min });
        }
        let list = build(params, mode);
        let sink = list
            .elements
            .iter()
            .map(|e| {
                let mut s: [usize; MAX_TERMS] = core::array::from_fn(|k| NDOF + k);
                for (k, (i, _)) in e.row.dof_terms().enumerate() {
                    s[k] = i;
                }
                s
            })
            .collect();
        let ext = list
            .elements
            .iter()
            .map(|e| e.corner.filter(|_| mode.uses_external()).unwrap_or(CORNERS))
            .collect();
        let (c, b, w) = (&params.carbody, &params.bogie, &params.wheelset);
        let mut mass = [0.0; NDOF];
        mass[..5].copy_from_slice(&[c.m, c.m, c.ix, c.iy, c.iz]);
        for i in 0..BOGIES {
            mass[bogie_dof(i)..bogie_dof(i) + 5].copy_from_slice(&[b.m, b.m, b.ix, b.iy, b.iz]);
        }
        for j in 0..WHEELSETS {
            mass[wheelset_dof(j)..wheelset_dof(j) + 2].copy_from_slice(&[w.m, w.iz]);
        }
        let mut inv_m = [0.0; NDOF];
        for i in 0..NDOF {
            inv_m[i] = 1.0 / mass[i];
        }
        let kc = c.m * params.g * params.geometry.h_cs;
        let kb = params.bogie_preload_stiffness();
        let (b1, b2) = (bogie_dof(0), bogie_dof(1));
        let preload = [
            (PHI_C, kc),
            (THETA_C, kc),
            (b1 + 2, kb),
            (b1 + 3, kb),
            (b2 + 2, kb),
            (b2 + 3, kb),
        ];
        let wr = WheelRail::new(params, speed);
        let fast = Assembled::new(&list, mode.uses_external(), &wr, &preload, &mass);
        Ok(Self {
            x: [0.0; NSTATE],
            params: *params,
            speed,
            mode,
            list,
            ext,
            sink,
            wr,
            mass,
            inv_m,
            preload,
            fast,
            scratch: Gathered::default(),
            boundary: Boundary::default(),
        })
    }

    /// Parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }
    /// Speed V [m/s].
    pub fn speed(&self) -> f64 {
        self.speed
    }
    /// Damper mode.
    pub fn mode(&self) -> DamperMode {
        self.mode
    }
    /// The suspension elements.
    pub fn elements(&self) -> &[Element] {
        &self.list.elements
    }
    /// Element index of each corner's secondary vertical element.
    pub fn corner_elements(&self) -> [usize; CORNERS] {
        self.list.corner_element
    }
    /// Wheel-rail coefficient rows at this speed.
    pub fn wheel_rail(&self) -> &WheelRail {
        &self.wr
    }
    /// Diagonal mass matrix [kg] / [kg m^2].
    pub fn mass(&self) -> &[f64; NDOF] {
        &self.mass
    }
    /// Preload geometric stiffness terms (DOF, k [N m/rad]); positive = destabilising.
    pub fn preload(&self) -> &[(usize, f64); 6] {
        &self.preload
    }

    /// Calls of exp/sin/tanh per derivative evaluation (one per nonlinear law).
    pub fn transcendentals_per_derivative(&self) -> usize {
        self.list
            .elements
            .iter()
            .map(Element::transcendentals)
            .sum()
    }

    /// Calls of exp/sin/tanh per tick with `substeps` RK4 sub-steps, outputs included, once
    /// the derivative kept at the end of a tick is reused as the next tick's first stage
    /// (every tick after the first on a track message): 4 `substeps` derivative
    /// evaluations, the one at the end of the tick serving the outputs too.
    pub fn transcendentals_per_tick(&self, substeps: u32) -> usize {
        4 * substeps as usize * self.transcendentals_per_derivative()
    }

    /// Adds the generalised forces of `elements` to `gf`.
    #[inline(always)]
    fn element_forces(
        &self,
        range: core::ops::Range<usize>,
        x: &State,
        inp: &TrackInput,
        fx: &[f64; CORNERS + 1],
        gf: &mut [f64; GF_LEN],
    ) {
        let (q, qd) = x.split_at(NDOF);
        let els = &self.list.elements[range.clone()];
        for ((el, &ext), sink) in els
            .iter()
            .zip(&self.ext[range.clone()])
            .zip(&self.sink[range])
        {
            let (d, dd) = el.row.eval2(q, qd, &inp.u, &inp.ud);
            let f = el.spring.force(d) + el.damper.force(dd) + fx[ext];
            for k in 0..MAX_TERMS {
                gf[sink[k]] -= f * el.row.c[k];
            }
        }
    }

    #[inline(always)]
    fn ext_forces(&self, f_ext: &[f64; CORNERS]) -> [f64; CORNERS + 1] {
        [f_ext[0], f_ext[1], f_ext[2], f_ext[3], 0.0]
    }

    /// The assembled derivative's constant parts.
    pub fn assembled(&self) -> &Assembled {
        &self.fast
    }

    /// Time derivative of state `x` with track input `inp` and external corner forces
    /// `f_ext` [N] (tension positive; ignored in `internal` mode).
    #[inline]
    pub fn deriv(&self, x: &State, inp: &TrackInput, f_ext: &[f64; CORNERS]) -> State {
        self.fast.deriv(x, inp, &self.ext_forces(f_ext))
    }

    /// [`Self::deriv`] element by element, in the order of docs/vehicle-model.md §3.6,
    /// with the platform's exp/sin/tanh: the form the assembled derivative is checked
    /// against (about four times slower).
    pub fn reference_deriv(&self, x: &State, inp: &TrackInput, f_ext: &[f64; CORNERS]) -> State {
        let fx = self.ext_forces(f_ext);
        let mut gf = [0.0; GF_LEN];
        self.element_forces(0..self.list.elements.len(), x, inp, &fx, &mut gf);
        let (q, qd) = x.split_at(NDOF);
        for &(i, k) in &self.preload {
            gf[i] += k * q[i];
        }
        for j in 0..WHEELSETS {
            let w = wheelset_dof(j);
            let terms = [
                q[w],
                q[w + 1],
                qd[w],
                qd[w + 1],
                inp.u[3 * j + 2],
                inp.u[3 * j + 1],
                inp.ud[3 * j + 1],
            ];
            let (fy, mz) = self.wr.forces(&terms);
            gf[w] += fy + self.wr.flange(q[w] - inp.u[3 * j + 2]);
            gf[w + 1] += mz;
        }
        let mut out = [0.0; NSTATE];
        out[..NDOF].copy_from_slice(qd);
        for i in 0..NDOF {
            out[NDOF + i] = gf[i] * self.inv_m[i];
        }
        out
    }

    /// Carbody accelerations (y'', z'', phi'', theta'', psi'') from the carbody-attached
    /// elements only.
    #[inline]
    pub fn carbody_acc(&self, x: &State, inp: &TrackInput, f_ext: &[f64; CORNERS]) -> [f64; 5] {
        self.fast.carbody_acc(x, inp, &self.ext_forces(f_ext))
    }

    /// [`Self::carbody_acc`] element by element (see [`Self::reference_deriv`]).
    pub fn reference_carbody_acc(
        &self,
        x: &State,
        inp: &TrackInput,
        f_ext: &[f64; CORNERS],
    ) -> [f64; 5] {
        let fx = self.ext_forces(f_ext);
        let mut gf = [0.0; GF_LEN];
        self.element_forces(0..self.list.n_carbody, x, inp, &fx, &mut gf);
        for &(i, k) in &self.preload[..2] {
            gf[i] += k * x[i];
        }
        [Y_C, Z_C, PHI_C, THETA_C, PSI_C].map(|i| gf[i] * self.inv_m[i])
    }

    /// Track input at `tau` of the tick: the message's, or level track without one.
    #[inline]
    pub fn input_at(&self, track: Option<&TrackIrregularity>, tau: f64) -> TrackInput {
        track.map_or_else(TrackInput::default, |t| {
            TrackInput::from_track(t, tau, self.params.geometry.a)
        })
    }

    /// Drops the derivative kept from the last step: the next step evaluates all four
    /// stages, as the integrator did before it kept one (the tests' reference).
    #[cfg(test)]
    pub(crate) fn forget_boundary(&mut self) {
        self.boundary.valid = false;
    }

    /// Advances by `dt` [s] in `substeps` RK4 steps (at least 1), the corner forces
    /// `f_ext` [N] held, the rail input for tau in [0, 1] of the tick written in place by
    /// `fill(input, tau)`; returns the input at the end of the tick (tau = 1).
    #[inline(always)]
    pub fn step_with(
        &mut self,
        dt: f64,
        substeps: u32,
        f_ext: &[f64; CORNERS],
        fill: impl Fn(&mut TrackInput, f64),
    ) -> TrackInput {
        let n = substeps.max(1);
        let h = dt / f64::from(n);
        let fx = self.ext_forces(f_ext);
        let mut inputs = [TrackInput::default(); 3];
        for s in 0..n {
            let taus = [
                f64::from(s) / f64::from(n),
                (f64::from(s) + 0.5) / f64::from(n),
                f64::from(s + 1) / f64::from(n),
            ];
            for (inp, tau) in inputs.iter_mut().zip(taus) {
                fill(inp, tau);
            }
            let (fast, z, b) = (&self.fast, &mut self.scratch, &mut self.boundary);
            // The first stage's derivative is written into `b.d`, kept or evaluated.
            if s == 0 && b.at(&self.x, &inputs[0]) {
                fast.shift_forces(&mut b.d, &b.fx, &fx);
            } else {
                fast.deriv_into(&self.x, &inputs[0], &fx, z, &mut b.d);
            }
            b.valid = false;
            rk4_from(&mut self.x, h, &b.d, |y, stage, k| {
                fast.deriv_into(y, &inputs[stage], &fx, z, k)
            });
        }
        let b = &mut self.boundary;
        self.fast
            .deriv_into(&self.x, &inputs[2], &fx, &mut self.scratch, &mut b.d);
        (b.x, b.input, b.fx, b.valid) = (self.x, inputs[2], fx, true);
        inputs[2]
    }

    /// [`Self::step_with`] with the rail from a track message (level track if `None`),
    /// exact at the message's stage samples and Hermite in between
    /// ([`crate::rail_input::rail_at`]); returns the input at the end of the tick.
    #[inline]
    pub fn step(
        &mut self,
        dt: f64,
        substeps: u32,
        f_ext: &[f64; CORNERS],
        track: Option<&TrackIrregularity>,
    ) -> TrackInput {
        let a = self.params.geometry.a;
        match track {
            Some(t) => self.step_with(dt, substeps, f_ext, |inp, tau| {
                inp.fill_from_track(t, tau, a)
            }),
            None => self.step_with(dt, substeps, f_ext, |_, _| {}),
        }
    }

    /// Run guards at time `t` [s] with the track input `inp` at that time: every state
    /// finite, every body displacement within `limits.max_displacement`, every wheelset
    /// within `limits.flange_clearance` of the track centre-line.
    pub fn check(&self, t: f64, inp: &TrackInput) -> Result<(), VehicleError> {
        let lim = &self.params.limits;
        for (k, &v) in self.x.iter().enumerate() {
            if !v.is_finite() || (k < NDOF && v.abs() > lim.max_displacement) {
                return Err(VehicleError::Diverged {
                    dof: state_name(k),
                    t,
                    value: v,
                });
            }
        }
        for j in 0..WHEELSETS {
            let rel = self.x[wheelset_dof(j)] - inp.u[3 * j + 2];
            if rel.abs() > lim.flange_clearance {
                return Err(VehicleError::FlangeClearance {
                    wheelset: j + 1,
                    t,
                    rel,
                    clearance: lim.flange_clearance,
                });
            }
        }
        Ok(())
    }

    /// Outputs at time `t` [s] (see [`PlantState`]): carbody accelerations and
    /// displacements at the CG (x = 0) and above each bogie (x = +-L), lateral ones at floor
    /// level `geometry.h_floor` (dy = y_c + x psi_c + (h_c - h_floor) phi_c from docs/vehicle-model.md §1's
    /// dy = y + x_p psi - z_p phi with z_p = h_floor - h_c); corner strokes and rates, the
    /// carbody's absolute vertical motion above each corner and the bogie's at each corner.
    pub fn outputs(&self, t: f64, inp: &TrackInput, f_ext: &[f64; CORNERS]) -> PlantState {
        let g = &self.params.geometry;
        let b = &self.boundary;
        let acc = if b.at(&self.x, inp) && same_bits(&b.fx, &self.ext_forces(f_ext)) {
            [Y_C, Z_C, PHI_C, THETA_C, PSI_C].map(|i| b.d[NDOF + i])
        } else {
            self.carbody_acc(&self.x, inp, f_ext)
        };
        let (q, qd) = self.x.split_at(NDOF);
        let arm = g.h_c() - g.h_floor;
        let px: [f64; POINTS] = [0.0, g.l, -g.l];
        let mut s = PlantState {
            t,
            ..Default::default()
        };
        for (p, &x) in px.iter().enumerate() {
            s.acc_vertical[p] = acc[1] - x * acc[3];
            s.acc_lateral[p] = acc[0] + x * acc[4] + arm * acc[2];
            s.disp_vertical[p] = q[Z_C] - x * q[THETA_C];
            s.disp_lateral[p] = q[Y_C] + x * q[PSI_C] + arm * q[PHI_C];
        }
        for i in 0..BOGIES {
            let xi = bogie_x(i, g.l);
            let b = bogie_dof(i);
            for side in 0..2 {
                let c = corner(i, side);
                let y = side_sign(side) * g.b_s;
                let row = &self.list.elements[self.list.corner_element[c]].row;
                s.stroke[c] = row.eval(q, &inp.u);
                s.stroke_rate[c] = row.eval(qd, &inp.ud);
                s.body_disp[c] = q[Z_C] - xi * q[THETA_C] + y * q[PHI_C];
                s.body_velocity[c] = qd[Z_C] - xi * qd[THETA_C] + y * qd[PHI_C];
                s.body_acc[c] = acc[1] - xi * acc[3] + y * acc[2];
                s.bogie_velocity[c] = qd[b + 1] + y * qd[b + 2];
            }
        }
        s
    }

    /// Mechanical energy [J]: kinetic, the suspension elements' stored energy, the preload
    /// geometric terms (-k q^2/2) and the gravitational stiffness of the wheel-rail contact
    /// (K_gy y_r^2/2 + K_gpsi psi_w^2/2). Creep forces are not conservative, so only the
    /// vertical-plane motion has a non-increasing energy in free response.
    pub fn energy(&self, inp: &TrackInput) -> f64 {
        let (q, qd) = self.x.split_at(NDOF);
        let mut e: f64 = self.mass.iter().zip(qd).map(|(m, v)| 0.5 * m * v * v).sum();
        for el in &self.list.elements {
            e += el.spring.energy(el.row.eval(q, &inp.u));
        }
        for &(i, k) in &self.preload {
            e -= 0.5 * k * q[i] * q[i];
        }
        let w = self.params.axle_load();
        let lam = self.params.wheel_rail.lambda;
        let a = self.params.geometry.a;
        for j in 0..WHEELSETS {
            let yr = q[wheelset_dof(j)] - inp.u[3 * j + 2];
            let psi = q[wheelset_dof(j) + 1];
            e += 0.5 * (w * lam / a) * yr * yr - 0.5 * (w * a * lam) * psi * psi;
        }
        e
    }
}
