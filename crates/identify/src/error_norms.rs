//! Spencer et al. (1997) normalised force errors (target paper Eq. 29-31, corrected as in
//! docs/damper-and-control.md §1.2), with the denominators weighted like the numerators:
//!
//! ```text
//! E_t  = sqrt( Σ e²        / Σ (F − μ_F)²        )
//! E_x  = sqrt( Σ e² |x'|   / Σ (F − μ_F)² |x'|   )
//! E_x' = sqrt( Σ e² |x''|  / Σ (F − μ_F)² |x''|  )      e = F − F_pred
//! ```
//!
//! over uniformly sampled data (the dt of the integrals cancels); μ_F is the plain mean of
//! the measured force over the window.

use serde::Serialize;

/// The three normalised errors [-].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorNorms {
    /// Time-domain error E_t.
    pub e_t: f64,
    /// Displacement-domain error E_x (weighted by |x'|).
    pub e_x: f64,
    /// Velocity-domain error E_xdot (weighted by |x''|).
    pub e_xdot: f64,
}

/// Error norms of `predicted` against `measured`, with stroke rate `xd` [m/s] and stroke
/// acceleration `xdd` [m/s^2] at the same samples. Returns `None` for empty or mismatched
/// slices or a constant measured force.
pub fn error_norms(
    measured: &[f64],
    predicted: &[f64],
    xd: &[f64],
    xdd: &[f64],
) -> Option<ErrorNorms> {
    let n = measured.len();
    if n == 0 || predicted.len() != n || xd.len() != n || xdd.len() != n {
        return None;
    }
    let mu = measured.iter().sum::<f64>() / n as f64;
    let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
    for i in 0..n {
        let e2 = (measured[i] - predicted[i]).powi(2);
        let d2 = (measured[i] - mu).powi(2);
        let w = [1.0, xd[i].abs(), xdd[i].abs()];
        for k in 0..3 {
            num[k] += e2 * w[k];
            den[k] += d2 * w[k];
        }
    }
    if den
        .iter()
        .any(|d| d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
    {
        return None;
    }
    Some(ErrorNorms {
        e_t: (num[0] / den[0]).sqrt(),
        e_x: (num[1] / den[1]).sqrt(),
        e_xdot: (num[2] / den[2]).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        let f = [1.0, -1.0, 1.0, -1.0];
        // Perfect prediction.
        let e = error_norms(&f, &f, &[1.0; 4], &[2.0; 4]).unwrap();
        assert_eq!((e.e_t, e.e_x, e.e_xdot), (0.0, 0.0, 0.0));
        // Predicting the mean gives exactly 1 in every norm.
        let e = error_norms(&f, &[0.0; 4], &[1.0, 2.0, 3.0, 4.0], &[4.0, 3.0, 2.0, 1.0]).unwrap();
        assert!(
            (e.e_t - 1.0).abs() < 1e-15
                && (e.e_x - 1.0).abs() < 1e-15
                && (e.e_xdot - 1.0).abs() < 1e-15
        );
        // An error only where |x'| is zero counts in E_t but not in E_x.
        let p = [1.0, -1.0, 1.0, 0.0];
        let e = error_norms(&f, &p, &[1.0, 1.0, 1.0, 0.0], &[1.0; 4]).unwrap();
        assert!(e.e_t > 0.0 && e.e_x == 0.0 && (e.e_t - 0.5).abs() < 1e-15);
        assert!(error_norms(&[1.0; 3], &[1.0; 3], &[1.0; 3], &[1.0; 3]).is_none());
        assert!(error_norms(&f, &f[..3], &[1.0; 4], &[1.0; 4]).is_none());
    }
}
