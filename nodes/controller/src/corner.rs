//! What a control law sees of one damper corner, and the clipping every law ends with.

use crate::strategy::StrategyInput;

/// Measurements at one corner, all at t_{k-1} (sign conventions of `PlantState`:
/// extension positive, up positive, damper force tension positive).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Corner {
    /// Damper stroke x = z_c - z_b [m].
    pub x: f64,
    /// Stroke rate x' [m/s].
    pub xd: f64,
    /// Absolute carbody displacement above the damper z_c [m].
    pub zc: f64,
    /// Absolute carbody velocity above the damper z'_c [m/s].
    pub zc_dot: f64,
    /// Absolute carbody acceleration above the damper z''_c [m/s^2].
    pub zc_ddot: f64,
    /// Absolute bogie velocity at the damper z'_b [m/s].
    pub zb_dot: f64,
    /// Measured damper force, tension (extension-resisting) positive [N]; 0 when the
    /// controller has no `force` input.
    pub force: f64,
    /// Command the damper applied at t_{k-1} [-]; `None` without a `force` input.
    pub applied: Option<f64>,
}

impl Corner {
    /// Corner `c` of `input`.
    #[inline]
    pub fn of(input: &StrategyInput<'_>, c: usize) -> Self {
        let s = input.state;
        Self {
            x: s.stroke[c],
            xd: s.stroke_rate[c],
            zc: s.body_disp[c],
            zc_dot: s.body_velocity[c],
            zc_ddot: s.body_acc[c],
            zb_dot: s.bogie_velocity[c],
            force: input.force.map_or(0.0, |f| f.force[c]),
            applied: input.force.map(|f| f.command[c]),
        }
    }
}

/// `v` clipped to [0, 1]; NaN gives 0 (the softest, always safe command).
#[inline]
pub fn clip01(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_handles_nan_and_range() {
        assert_eq!(clip01(f64::NAN), 0.0);
        assert_eq!(clip01(-0.3), 0.0);
        assert_eq!(clip01(1.7), 1.0);
        assert_eq!(clip01(0.25), 0.25);
        assert_eq!(clip01(f64::INFINITY), 1.0);
    }
}
