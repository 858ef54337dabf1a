//! Eigen-analysis of the linearised passive vehicle (secondary vertical damper d_sz
//! internal, as in docs/vehicle-model.md §6.2).
//!
//! For each eigenvalue lambda of the 46 x 46 state matrix (Schur decomposition; one of
//! each complex-conjugate pair): undamped frequency f_n = |lambda| / 2 pi, damped frequency
//! f_d = |Im lambda| / 2 pi, damping ratio zeta = -Re lambda / |lambda|. The eigenvector,
//! by inverse iteration on (A - lambda I) in complex arithmetic, gives each DOF's
//! participation as its share of the mode's kinetic energy, m_i |v_i|^2 / sum m_k |v_k|^2
//! (unit-independent: metres and radians weigh by their mass or inertia). A classifier
//! names the standard modes.

use crate::linear::linearise;
use crate::vehicle::geometry::{
    bogie_dof, wheelset_dof, DOF_NAMES, NDOF, PHI_C, PSI_C, THETA_C, Y_C, Z_C,
};
use crate::vehicle::{DamperMode, VehicleError, VehicleModel, VehicleParams};
use nalgebra::{Complex, DMatrix, DVector, Schur};
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt;

/// A DOF's share of a mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DofShare {
    /// DOF name (docs/vehicle-model.md §1).
    pub dof: &'static str,
    /// Kinetic-energy share [-] (0..1).
    pub share: f64,
}

/// One eigenmode of the linearised vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Standard name from the classifier (e.g. "carbody bounce", "kinematic (hunting)").
    pub name: String,
    /// Damped frequency |Im lambda| / 2 pi [Hz] (0 for an overdamped mode).
    pub f_d_hz: f64,
    /// Undamped frequency |lambda| / 2 pi [Hz].
    pub f_n_hz: f64,
    /// Damping ratio -Re lambda / |lambda| [-].
    pub zeta: f64,
    /// Re lambda [1/s].
    pub re: f64,
    /// Im lambda [rad/s] (>= 0).
    pub im: f64,
    /// DOF with the largest share.
    pub dominant_dof: &'static str,
    /// Its kinetic-energy share [-].
    pub participation: f64,
    /// Every DOF with a share of at least 2 %, largest first.
    pub shares: Vec<DofShare>,
    /// For carbody sway modes: height above rail of the carbody roll centre [m]
    /// (point of zero lateral motion, h_c + Re(y_c/phi_c)).
    pub roll_centre_m: Option<f64>,
    #[serde(skip)]
    shape: Vec<Complex<f64>>,
}

impl Mode {
    /// Mode shape: complex displacement amplitude of each DOF (normalised so that the
    /// dominant DOF is real and 1).
    pub fn shape(&self) -> &[Complex<f64>] {
        &self.shape
    }
    /// Whether the mode oscillates (complex eigenvalue).
    pub fn oscillatory(&self) -> bool {
        self.f_d_hz > 0.0
    }
}

/// Modes at one speed, with the conditions they were computed for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesReport {
    /// Speed [km/h].
    pub speed_kmh: f64,
    /// Equivalent conicity lambda.
    pub conicity: f64,
    /// Creep factor kappa.
    pub kappa: f64,
    /// Modes sorted by f_n.
    pub modes: Vec<Mode>,
}

impl ModesReport {
    /// Modes of `params` at `speed_mps` [m/s].
    pub fn new(params: &VehicleParams, speed_mps: f64) -> Result<Self, VehicleError> {
        Ok(Self {
            speed_kmh: speed_mps * 3.6,
            conicity: params.wheel_rail.lambda,
            kappa: params.wheel_rail.kappa,
            modes: modes(params, speed_mps)?,
        })
    }

    /// The first (lowest f_n) mode whose name starts with `name`, e.g. "carbody bounce",
    /// "bogie bounce" (either phase) or "kinematic".
    pub fn find(&self, name: &str) -> Option<&Mode> {
        self.modes.iter().find(|m| m.name.starts_with(name))
    }
}

impl fmt::Display for ModesReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Modes of the linearised passive vehicle at {:.1} km/h (conicity {}, kappa {})",
            self.speed_kmh, self.conicity, self.kappa
        )?;
        writeln!(
            f,
            "{:<34} {:>9} {:>9} {:>7}  participation (kinetic energy)",
            "mode", "f_d [Hz]", "f_n [Hz]", "zeta"
        )?;
        for m in &self.modes {
            let shares: Vec<String> = m
                .shares
                .iter()
                .take(3)
                .map(|s| format!("{} {:.0} %", s.dof, 100.0 * s.share))
                .collect();
            let rc = m
                .roll_centre_m
                .map(|h| format!("; roll centre {h:.2} m"))
                .unwrap_or_default();
            writeln!(
                f,
                "{:<34} {:>9.3} {:>9.3} {:>7.3}  {}{rc}",
                m.name,
                m.f_d_hz,
                m.f_n_hz,
                m.zeta,
                shares.join(", ")
            )?;
        }
        Ok(())
    }
}

/// Eigenvalues of the linearised passive vehicle at `speed_mps` [m/s] (all 46).
pub fn eigenvalues(
    params: &VehicleParams,
    speed_mps: f64,
) -> Result<(DMatrix<f64>, Vec<Complex<f64>>), VehicleError> {
    let model = VehicleModel::new(params, speed_mps, DamperMode::Internal)?;
    let a = linearise(&model).state_matrix();
    let schur = Schur::try_new(a.clone(), 1e-14, 100_000).ok_or_else(|| {
        VehicleError::Eigen(format!(
            "Schur decomposition did not converge at {speed_mps} m/s"
        ))
    })?;
    let ev = schur.complex_eigenvalues().iter().copied().collect();
    Ok((a, ev))
}

/// |R(z)| of the classical RK4 stability function R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// Largest RK4 step [s] that is linearly stable for every eigenvalue of the linearised
/// vehicle at `speed_mps` [m/s] (|R(h lambda)| <= 1, by bisection), docs/vehicle-model.md §6.3: about
/// 1.07 ms at 20 km/h (the over-damped creep modes, whose |lambda| grows as 1/V), 3.45 ms at
/// 60 km/h and 9.3 ms at 300 km/h (wheelset and bogie yaw). Eigenvalues with Re >= 0
/// (hunting above the critical speed) are left out: they are the physics, not the step.
pub fn rk4_step_limit(params: &VehicleParams, speed_mps: f64) -> Result<f64, VehicleError> {
    let (_, all) = eigenvalues(params, speed_mps)?;
    // Growing modes (hunting above V_crit) are physics, not a step-size limit.
    let ev: Vec<Complex<f64>> = all.into_iter().filter(|l| l.re < 0.0).collect();
    let stable = |h: f64| ev.iter().all(|&l| rk4_amplification(l * h) <= 1.0 + 1e-12);
    let max_norm = ev.iter().map(|l| l.norm()).fold(0.0, f64::max);
    // 2.83 > 2 sqrt(2) and 2.785 bound the stability region's extent on both axes.
    let (mut lo, mut hi) = (0.0, 3.0 / max_norm.max(1e-9));
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// Modes of the linearised passive vehicle at `speed_mps` [m/s], sorted by f_n.
///
/// ```
/// use railcosim_plant::{modes, VehicleParams};
/// let m = modes(&VehicleParams::default(), 300.0 / 3.6).unwrap();
/// let bounce = m.iter().find(|m| m.name == "carbody bounce").unwrap();
/// assert!((bounce.f_n_hz - 1.066).abs() < 0.01);
/// ```
pub fn modes(params: &VehicleParams, speed_mps: f64) -> Result<Vec<Mode>, VehicleError> {
    let (a, ev) = eigenvalues(params, speed_mps)?;
    let mass = *VehicleModel::new(params, speed_mps, DamperMode::Internal)?.mass();
    let h_c = params.geometry.h_c();
    let mut lams: Vec<Complex<f64>> = ev.into_iter().filter(|l| l.im >= 0.0).collect();
    lams.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
    let mut vecs: Vec<Vec<Complex<f64>>> = Vec::with_capacity(lams.len());
    for (k, &lam) in lams.iter().enumerate() {
        // A repeated eigenvalue (the two bogies' decoupled pitch, say) gets a second,
        // independent eigenvector from another start vector; the pair is then split into
        // the front-only and rear-only shapes.
        let repeated = k > 0 && (lam - lams[k - 1]).norm() <= 1e-7 * lam.norm().max(1.0);
        let v = eigenvector(&a, lam, usize::from(repeated))?;
        vecs.push(v);
        if repeated {
            localise(&mut vecs, k, &mass);
        }
    }
    let mut out: Vec<Mode> = lams
        .iter()
        .zip(&vecs)
        .map(|(&lam, v)| describe(lam, v, &mass, h_c, speed_mps))
        .collect();
    out.sort_by(|x, y| x.f_n_hz.total_cmp(&y.f_n_hz));
    Ok(out)
}

/// Kinetic-energy shares of the displacement part of `v`.
fn energy_shares(v: &[Complex<f64>], mass: &[f64; NDOF]) -> [f64; NDOF] {
    let mut e = [0.0; NDOF];
    for i in 0..NDOF {
        e[i] = mass[i] * v[i].norm_sqr();
    }
    let total: f64 = e.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    e.map(|x| x / total)
}

/// The same DOF on the other bogie (or the same axle of the other bogie).
fn twin(d: usize) -> Option<usize> {
    match d {
        5..=9 => Some(d + 5),
        10..=14 => Some(d - 5),
        15..=18 => Some(d + 4),
        19..=22 => Some(d - 4),
        _ => None,
    }
}

/// Replaces the eigenvectors `k-1` and `k` of a repeated eigenvalue by the two
/// combinations that each vanish on one bogie.
fn localise(vecs: &mut [Vec<Complex<f64>>], k: usize, mass: &[f64; NDOF]) {
    let (v1, v2) = (&vecs[k - 1], &vecs[k]);
    let share = energy_shares(v1, mass);
    let dom = (0..NDOF)
        .max_by(|&i, &j| share[i].total_cmp(&share[j]))
        .unwrap_or(0);
    let Some(t) = twin(dom) else { return };
    let comb = |at: usize| -> Vec<Complex<f64>> {
        v1.iter()
            .zip(v2)
            .map(|(a, b)| a * v2[at] - b * v1[at])
            .collect()
    };
    let (w1, w2) = (comb(t), comb(dom));
    let norm = |w: &[Complex<f64>]| w.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    let (n1, n2) = (norm(&w1), norm(&w2));
    // Parallel start results would give a zero combination: keep the originals then.
    if n1 > 1e-6 && n2 > 1e-6 {
        vecs[k - 1] = w1.iter().map(|x| x / n1).collect();
        vecs[k] = w2.iter().map(|x| x / n2).collect();
    }
}

/// Eigenvector of `a` for eigenvalue `lam` by shifted inverse iteration from start vector
/// number `start`.
fn eigenvector(
    a: &DMatrix<f64>,
    lam: Complex<f64>,
    start: usize,
) -> Result<Vec<Complex<f64>>, VehicleError> {
    let n = a.nrows();
    let scale = lam.norm().max(1.0);
    let shift = lam + Complex::new(1e-9 * scale, 1e-9 * scale);
    let mut m = a.map(|x| Complex::new(x, 0.0));
    for i in 0..n {
        m[(i, i)] -= shift;
    }
    let lu = m.lu();
    let s = start as f64;
    let mut v = DVector::from_fn(n, |i, _| {
        let x = i as f64;
        Complex::new(
            1.0 + 0.1 * x + s * (0.7 * x).sin(),
            0.3 - 0.01 * x + s * (1.3 * x).cos(),
        )
    });
    for _ in 0..3 {
        let w = lu.solve(&v).ok_or_else(|| {
            VehicleError::Eigen(format!("singular shifted matrix at eigenvalue {lam}"))
        })?;
        let norm = w.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(VehicleError::Eigen(format!(
                "inverse iteration failed at eigenvalue {lam}"
            )));
        }
        v = w / Complex::new(norm, 0.0);
    }
    Ok(v.iter().copied().collect())
}

/// Frequencies, participation, shape and name of one mode.
fn describe(
    lam: Complex<f64>,
    v: &[Complex<f64>],
    mass: &[f64; NDOF],
    h_c: f64,
    speed: f64,
) -> Mode {
    let share = energy_shares(v, mass);
    let dom = (0..NDOF)
        .max_by(|&i, &j| share[i].total_cmp(&share[j]))
        .unwrap_or(0);
    let norm = v[dom];
    let shape: Vec<Complex<f64>> = v[..NDOF].iter().map(|x| x / norm).collect();
    let mut shares: Vec<DofShare> = (0..NDOF)
        .filter(|&i| share[i] >= 0.02)
        .map(|i| DofShare {
            dof: DOF_NAMES[i],
            share: share[i],
        })
        .collect();
    shares.sort_by(|x, y| y.share.total_cmp(&x.share));
    let r = lam.norm();
    let oscillatory = lam.im > 1e-7 * r.max(1.0);
    let roll_centre =
        (oscillatory && (dom == Y_C || dom == PHI_C)).then(|| h_c + (shape[Y_C] / shape[PHI_C]).re);
    let name = if oscillatory {
        classify(dom, &share, &shape, roll_centre, h_c, lam, speed)
    } else {
        format!("overdamped ({})", DOF_NAMES[dom])
    };
    Mode {
        name,
        f_d_hz: if oscillatory {
            lam.im / (2.0 * PI)
        } else {
            0.0
        },
        f_n_hz: r / (2.0 * PI),
        zeta: if r > 0.0 { -lam.re / r } else { 0.0 },
        re: lam.re,
        im: if oscillatory { lam.im } else { 0.0 },
        dominant_dof: DOF_NAMES[dom],
        participation: share[dom],
        shares,
        roll_centre_m: roll_centre,
        shape,
    }
}

/// Running-gear share (bogie lateral and yaw, all wheelset DOFs) above which a mode with
/// near-zero creepage is the kinematic one.
const KINEMATIC_MIN_RUNNING: f64 = 0.2;
/// Largest normalised creepage sum|s y_w/V - psi_w|^2 / sum(|s y_w/V|^2 + |psi_w|^2) of a
/// kinematic mode: pure rolling (y_w' = V psi_w) gives 0; the creep-dominated wheelset and
/// bogie modes are at 0.7-1.2, the kinematic modes at 0.06 (300 km/h, lambda = 0.10).
const KINEMATIC_MAX_CREEPAGE: f64 = 0.3;

/// Normalised lateral creepage of a mode shape with eigenvalue `lam` at speed `v`.
fn creepage(shape: &[Complex<f64>], lam: Complex<f64>, v: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..4 {
        let w = wheelset_dof(j);
        let roll = lam * shape[w] / v;
        num += (roll - shape[w + 1]).norm_sqr();
        den += roll.norm_sqr() + shape[w + 1].norm_sqr();
    }
    if den > 0.0 {
        num / den
    } else {
        f64::INFINITY
    }
}

/// " (in-phase)", " (anti-phase)" (both bogies move) or " (front)", " (rear)".
fn phase(d: usize, share: &[f64], shape: &[Complex<f64>]) -> &'static str {
    let Some(t) = twin(d) else { return "" };
    if share[t] > 0.2 * share[d] {
        if (shape[d] * shape[t].conj()).re > 0.0 {
            " (in-phase)"
        } else {
            " (anti-phase)"
        }
    } else if d < bogie_dof(1) || (15..=18).contains(&d) {
        " (front)"
    } else {
        " (rear)"
    }
}

const BOGIE_KIND: [&str; 5] = ["lateral", "bounce", "roll", "pitch", "yaw"];

/// Names an oscillatory mode from its dominant DOF, shares and shape.
fn classify(
    dom: usize,
    share: &[f64],
    shape: &[Complex<f64>],
    roll_centre: Option<f64>,
    h_c: f64,
    lam: Complex<f64>,
    speed: f64,
) -> String {
    let running: f64 = (0..2)
        .map(|i| share[bogie_dof(i)] + share[bogie_dof(i) + 4])
        .sum::<f64>()
        + share[wheelset_dof(0)..NDOF].iter().sum::<f64>();
    if running >= KINEMATIC_MIN_RUNNING && creepage(shape, lam, speed) <= KINEMATIC_MAX_CREEPAGE {
        return "kinematic".into();
    }
    match dom {
        Z_C => "carbody bounce".into(),
        THETA_C => "carbody pitch".into(),
        PSI_C => "carbody yaw".into(),
        Y_C | PHI_C => match roll_centre {
            Some(h) if h < h_c => "carbody lower sway".into(),
            _ => "carbody upper sway".into(),
        },
        d if d >= wheelset_dof(0) => {
            let kind = if (d - wheelset_dof(0)).is_multiple_of(2) {
                "lateral"
            } else {
                "yaw"
            };
            format!("wheelset {kind}{}", phase(d, share, shape))
        }
        d => format!(
            "bogie {}{}",
            BOGIE_KIND[(d - bogie_dof(0)) % 5],
            phase(d, share, shape)
        ),
    }
}
