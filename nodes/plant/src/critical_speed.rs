//! Linear critical (hunting) speed: the lowest speed at which an oscillatory eigenvalue of
//! the linearised passive vehicle crosses into the right half-plane (zero damping).
//!
//! Search: a scan upward in steps of [`SCAN_STEP_KMH`] from [`SCAN_FROM_KMH`] (or the
//! model's minimum speed) to [`SCAN_TO_KMH`] for the first speed where max Re(lambda) over
//! the oscillatory modes is positive, then bisection to [`TOLERANCE_KMH`]. The mode that
//! crosses is reported with its frequency; on the spec's vehicle it is the kinematic
//! (bogie hunting) mode (docs/vehicle-model.md §6.4).

use crate::modes::{eigenvalues, modes};
use crate::vehicle::{VehicleError, VehicleParams};
use serde::Serialize;
use std::fmt;

/// Lowest speed of the scan [km/h].
pub const SCAN_FROM_KMH: f64 = 20.0;
/// Highest speed of the scan [km/h].
pub const SCAN_TO_KMH: f64 = 1000.0;
/// Scan step [km/h].
pub const SCAN_STEP_KMH: f64 = 5.0;
/// Bisection tolerance on V_crit [km/h].
pub const TOLERANCE_KMH: f64 = 0.01;

/// The linear critical speed and the mode that goes unstable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriticalSpeed {
    /// Critical speed [km/h].
    pub v_kmh: f64,
    /// Critical speed [m/s].
    pub v_mps: f64,
    /// Damped frequency of the crossing mode at V_crit [Hz].
    pub hunting_freq_hz: f64,
    /// Classifier name of the crossing mode.
    pub mode: String,
    /// Its dominant DOF.
    pub dominant_dof: &'static str,
    /// Equivalent conicity used.
    pub conicity: f64,
    /// Creep factor used.
    pub kappa: f64,
}

impl fmt::Display for CriticalSpeed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "linear critical speed {:.1} km/h ({:.2} m/s) at conicity {}, kappa {}: {} mode at {:.2} Hz (dominant {})",
            self.v_kmh, self.v_mps, self.conicity, self.kappa, self.mode, self.hunting_freq_hz, self.dominant_dof
        )
    }
}

/// Largest real part over the oscillatory eigenvalues at `v_kmh` [1/s].
fn max_re(params: &VehicleParams, v_kmh: f64) -> Result<f64, VehicleError> {
    let (_, ev) = eigenvalues(params, v_kmh / 3.6)?;
    Ok(ev
        .iter()
        .filter(|l| l.im.abs() > 1e-7 * l.norm().max(1.0))
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Linear critical speed of `params` (conicity `params.wheel_rail.lambda`), with the creep
/// factor `kappa` if given (else `params.wheel_rail.kappa`).
///
/// ```
/// use railcosim_plant::critical_speed::critical_speed;
/// use railcosim_plant::VehicleParams;
/// let c = critical_speed(&VehicleParams::default(), None).unwrap();
/// assert!((c.v_kmh - 348.0).abs() < 0.03 * 348.0);
/// ```
pub fn critical_speed(
    params: &VehicleParams,
    kappa: Option<f64>,
) -> Result<CriticalSpeed, VehicleError> {
    let mut p = *params;
    if let Some(k) = kappa {
        p.wheel_rail.kappa = k;
    }
    p.validate().map_err(VehicleError::Invalid)?;
    let lo = SCAN_FROM_KMH.max(p.limits.min_speed * 3.6);
    if max_re(&p, lo)? > 0.0 {
        return Err(VehicleError::Invalid(format!(
            "the vehicle is already unstable at {lo} km/h (conicity {}, kappa {}): no critical speed to search",
            p.wheel_rail.lambda, p.wheel_rail.kappa
        )));
    }
    let mut a = lo;
    let mut b = None;
    while a < SCAN_TO_KMH {
        let next = (a + SCAN_STEP_KMH).min(SCAN_TO_KMH);
        if max_re(&p, next)? > 0.0 {
            b = Some(next);
            break;
        }
        a = next;
    }
    let Some(mut b) = b else {
        return Err(VehicleError::NoCriticalSpeed {
            lo_kmh: lo,
            hi_kmh: SCAN_TO_KMH,
            lambda: p.wheel_rail.lambda,
            kappa: p.wheel_rail.kappa,
        });
    };
    while b - a > TOLERANCE_KMH {
        let m = 0.5 * (a + b);
        if max_re(&p, m)? > 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    let v = 0.5 * (a + b);
    let ms = modes(&p, v / 3.6)?;
    let crossing = ms
        .iter()
        .filter(|m| m.oscillatory())
        .max_by(|x, y| x.re.total_cmp(&y.re))
        .ok_or_else(|| VehicleError::Eigen(format!("no oscillatory mode at {v} km/h")))?;
    Ok(CriticalSpeed {
        v_kmh: v,
        v_mps: v / 3.6,
        hunting_freq_hz: crossing.f_d_hz,
        mode: crossing.name.clone(),
        dominant_dof: crossing.dominant_dof,
        conicity: p.wheel_rail.lambda,
        kappa: p.wheel_rail.kappa,
    })
}
