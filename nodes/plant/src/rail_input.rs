//! Rail input between the three stage samples of a track message: exact at the RK4 stage
//! times t, t + dt/2, t + dt, cubic Hermite (values and rates) in between for sub-steps.

use railcosim_msgs::{RailSample, TrackIrregularity};

/// Cubic Hermite interpolation of (value, rate) pairs over an interval of length `h`.
#[inline]
fn hermite(s: f64, h: f64, y0: f64, d0: f64, y1: f64, d1: f64) -> (f64, f64) {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let y = h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1;
    let dh00 = (6.0 * s2 - 6.0 * s) / h;
    let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
    let dh01 = (-6.0 * s2 + 6.0 * s) / h;
    let dh11 = 3.0 * s2 - 2.0 * s;
    let d = dh00 * y0 + dh10 * d0 + dh01 * y1 + dh11 * d1;
    (y, d)
}

/// Rail sample of wheelset `j` at fraction `tau` in [0, 1] of the message's tick.
pub fn rail_at(track: &TrackIrregularity, j: usize, tau: f64) -> RailSample {
    let st = &track.wheelset[j];
    // Exact at the stage times (the common, un-sub-stepped case).
    if tau <= 0.0 {
        return st[0];
    }
    if tau == 0.5 {
        return st[1];
    }
    if tau >= 1.0 {
        return st[2];
    }
    let h = 0.5 * track.dt;
    let (a, b, s) = if tau < 0.5 {
        (&st[0], &st[1], tau * 2.0)
    } else {
        (&st[1], &st[2], tau * 2.0 - 1.0)
    };
    let (z_left, dz_left) = hermite(s, h, a.z_left, a.dz_left, b.z_left, b.dz_left);
    let (z_right, dz_right) = hermite(s, h, a.z_right, a.dz_right, b.z_right, b.dz_right);
    let (y_align, dy_align) = hermite(s, h, a.y_align, a.dy_align, b.y_align, b.dy_align);
    RailSample {
        z_left,
        z_right,
        y_align,
        dz_left,
        dz_right,
        dy_align,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_cubics() {
        let f = |t: f64| 2.0 * t * t * t - t * t + 0.5 * t + 1.0;
        let df = |t: f64| 6.0 * t * t - 2.0 * t + 0.5;
        let mut m = TrackIrregularity {
            dt: 0.01,
            ..Default::default()
        };
        for s in 0..3 {
            let t = 0.005 * s as f64;
            m.wheelset[0][s].z_left = f(t);
            m.wheelset[0][s].dz_left = df(t);
        }
        for &tau in &[0.1, 0.3, 0.7, 0.9] {
            let r = rail_at(&m, 0, tau);
            assert!((r.z_left - f(0.01 * tau)).abs() < 1e-12);
            assert!((r.dz_left - df(0.01 * tau)).abs() < 1e-9);
        }
    }
}
