//! Track irregularity message: what the track generator tells the plant.

use crate::kind::{check_finite, Message, MsgKind};
use crate::WHEELSETS;
use serde::{Deserialize, Serialize};

/// Samples per tick: the RK4 stage times t_k, t_k + dt/2 and t_k + dt ([`stage_time`]).
pub const STAGES: usize = 3;

/// Time of stage `s` of tick `k` [s]: (k + s/2) dt, so a tick's last stage is, to the bit,
/// the next tick's first (the vehicle plant reuses its end-of-tick derivative only then).
///
/// ```
/// use railcosim_msgs::track::stage_time;
/// assert_eq!(stage_time(7, 2, 1e-3), stage_time(8, 0, 1e-3));
/// ```
#[inline]
pub fn stage_time(k: u64, s: usize, dt: f64) -> f64 {
    (k as f64 + s as f64 / (STAGES - 1) as f64) * dt
}

/// Rail geometry under one wheelset at one instant (from the track centre-line design
/// position, left/right as seen facing forward).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RailSample {
    /// Left rail vertical irregularity, up positive [m].
    pub z_left: f64,
    /// Right rail vertical irregularity, up positive [m].
    pub z_right: f64,
    /// Track alignment (lateral), left positive [m].
    pub y_align: f64,
    /// Rate of `z_left` [m/s] (V times the spatial derivative).
    pub dz_left: f64,
    /// Rate of `z_right` [m/s].
    pub dz_right: f64,
    /// Rate of `y_align` [m/s].
    pub dy_align: f64,
}

/// The irregularity under every wheelset over the tick [t_k, t_k + dt].
///
/// The track generator knows the future, so the message stamped k carries the profile over
/// the interval the plant integrates at tick k+1: the track adds no delay. Plants that
/// sub-step interpolate between the three stages (cubic Hermite on values and rates).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackIrregularity {
    /// Time of the first stage, t_k [s].
    pub t: f64,
    /// Tick length dt [s]; stages are at t, t + dt/2, t + dt.
    pub dt: f64,
    /// Vehicle speed V [m/s].
    pub speed: f64,
    /// `wheelset[j][s]`: wheelset j (0 = leading) at stage s.
    pub wheelset: [[RailSample; STAGES]; WHEELSETS],
}

impl Message for TrackIrregularity {
    const KIND: MsgKind = MsgKind::Track;

    fn validate(&self) -> Result<(), String> {
        check_finite("t", &[self.t, self.dt, self.speed])?;
        if self.dt <= 0.0 {
            return Err(format!("dt is {} (must be > 0)", self.dt));
        }
        for (j, stages) in self.wheelset.iter().enumerate() {
            for (s, r) in stages.iter().enumerate() {
                let v = [
                    r.z_left, r.z_right, r.y_align, r.dz_left, r.dz_right, r.dy_align,
                ];
                // The field's name is formatted only for an error (this runs per message).
                if v.iter().any(|x| !x.is_finite()) {
                    check_finite(&format!("wheelset[{j}].stage[{s}]"), &v)?;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_under_a_wheelset_is_named_by_its_wheelset_and_stage() {
        let mut m = TrackIrregularity {
            dt: 0.001,
            ..Default::default()
        };
        assert_eq!(m.validate(), Ok(()));
        m.wheelset[2][1].dy_align = f64::NAN;
        assert_eq!(
            m.validate(),
            Err("wheelset[2].stage[1][5] is NaN (not finite)".to_owned())
        );
    }
}
