//! Wheel-rail forces on one wheelset: conical wheels, linear Kalker creep, tangent track
//! (docs/vehicle-model.md §3.5), in the descriptive creep names f_lat, f_long, f_ls, f_spin.
//!
//! ```text
//! y_r   = y_w - y_t
//! xi_y  = (y_w' + r0 phi_w')/V - psi_w                 lateral creepage (alignment cancels)
//! F_y   = -2 f_lat xi_y - 2 f_ls psi_w'/V - K_gy y_r - W phi_t
//! M_z   = -2 a f_long (lam y_r/r0 + a psi_w'/V) + 2 f_ls xi_y - 2 f_spin psi_w'/V - K_gpsi psi_w
//!         [- I_wy (V/r0) phi_w'  gyroscopic, optional]
//! K_gy  = W lam / a,  K_gpsi = -W a lam,  every creep coefficient times kappa
//! ```
//!
//! The forces are linear in the wheelset's (y, psi, y', psi') and the inputs
//! (y_t, phi_t, phi_t'), so they are stored as two coefficient rows computed once for the
//! run's speed; the time-domain model and the linearisation use the same rows.

use super::params::VehicleParams;

/// Order of the terms in [`WheelRail::fy`] and [`WheelRail::mz`]:
/// y_w [m], psi_w [rad], y_w' [m/s], psi_w' [rad/s], y_t [m], phi_t [rad], phi_t' [rad/s].
pub const TERMS: [&str; 7] = ["y_w", "psi_w", "y_w'", "psi_w'", "y_t", "phi_t", "phi_t'"];

/// Coefficients of the lateral force [N per unit] and yaw moment [N m per unit] on a
/// wheelset at speed V.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelRail {
    /// F_y coefficients, in [`TERMS`] order.
    pub fy: [f64; 7],
    /// M_z coefficients, in [`TERMS`] order.
    pub mz: [f64; 7],
    /// Flange gap [m].
    pub flange_gap: f64,
    /// Flange contact stiffness [N/m].
    pub flange_k: f64,
}

impl WheelRail {
    /// Coefficients for parameters `p` at speed `v` [m/s] (> 0, checked by the caller).
    pub fn new(p: &VehicleParams, v: f64) -> Self {
        let wr = &p.wheel_rail;
        let (a, r0, lam, k) = (p.geometry.a, p.geometry.r0, wr.lambda, wr.kappa);
        let (f_lat, f_long, f_ls, f_spin) =
            (k * wr.f_lat, k * wr.f_long, k * wr.f_ls, k * wr.f_spin);
        let w = p.axle_load();
        let k_gy = w * lam / a;
        let k_gpsi = -w * a * lam;
        let gyro = if wr.gyroscopic {
            p.wheelset.iy * v / r0
        } else {
            0.0
        };
        // xi_y = (y' + r0 phi_t')/V - psi  ->  d xi_y / d(y', psi, phi_t') = (1/V, -1, r0/V).
        let fy = [
            -k_gy,
            2.0 * f_lat,
            -2.0 * f_lat / v,
            -2.0 * f_ls / v,
            k_gy,
            -w,
            -2.0 * f_lat * r0 / v,
        ];
        let mz = [
            -2.0 * a * f_long * lam / r0,
            -2.0 * f_ls - k_gpsi,
            2.0 * f_ls / v,
            -2.0 * a * a * f_long / v - 2.0 * f_spin / v,
            2.0 * a * f_long * lam / r0,
            0.0,
            2.0 * f_ls * r0 / v - gyro,
        ];
        Self {
            fy,
            mz,
            flange_gap: wr.flange_gap,
            flange_k: wr.flange_stiffness,
        }
    }

    /// Flange contact force [N] on a wheelset at lateral position `y_r` = y_w - y_t [m]
    /// relative to the track: a one-sided linear spring beyond the gap on either side.
    #[inline(always)]
    pub fn flange(&self, y_r: f64) -> f64 {
        let over = y_r.abs() - self.flange_gap;
        if over > 0.0 {
            -self.flange_k * over * y_r.signum()
        } else {
            0.0
        }
    }

    /// (F_y [N], M_z [N m]) for the wheelset state and track inputs, with `x` in
    /// [`TERMS`] order.
    #[inline(always)]
    pub fn forces(&self, x: &[f64; 7]) -> (f64, f64) {
        let mut fy = 0.0;
        let mut mz = 0.0;
        for ((a, b), v) in self.fy.iter().zip(&self.mz).zip(x) {
            fy += a * v;
            mz += b * v;
        }
        (fy, mz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravitational_stiffness_matches_spec() {
        let p = VehicleParams::default();
        let w = WheelRail::new(&p, 83.33);
        // K_gy = W lam / a = 18.3 kN/m; K_gpsi = -W a lam = -12.9 kN m/rad.
        assert!((-w.fy[0] - 18.3e3).abs() < 50.0);
        assert!((w.mz[1] + 2.0 * p.wheel_rail.f_ls - 12.9e3).abs() < 50.0);
        // A pure kinematic motion (y' = V psi) has no lateral creep force.
        let v = 83.33;
        let (fy, _) = w.forces(&[0.0, 0.001, v * 0.001, 0.0, 0.0, 0.0, 0.0]);
        assert!(fy.abs() < 1e-6);
    }
}
