//! `skyhook-continuous`: the skyhook desired force F_d = c_sky z'_c where it is feasible
//! (z'_c · x' > 0), 0 (F_min) elsewhere (Karnopp 1974; docs/damper-and-control.md §2.2), realised by a
//! [`Realiser`] (default: the modified clipped-optimal law).

use crate::corner::Corner;
use crate::realise::Realiser;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// Default skyhook gain per corner [N s/m].
pub const DEFAULT_C_SKY: f64 = 50_000.0;

/// Skyhook desired force of one corner [N]: c_sky z'_c if z'_c x' > 0, else 0.
#[inline]
pub fn skyhook_force(c_sky: f64, c: &Corner) -> f64 {
    if c.zc_dot * c.xd > 0.0 {
        c_sky * c.zc_dot
    } else {
        0.0
    }
}

/// Continuous skyhook.
#[derive(Debug, Clone)]
pub struct SkyhookContinuous {
    c_sky: f64,
    realiser: Realiser,
}

impl SkyhookContinuous {
    /// Law with gain `c_sky` [N s/m] realised by `realiser`.
    pub fn new(c_sky: f64, realiser: Realiser) -> Result<Self, NodeError> {
        check_gain("skyhook-continuous c_sky", c_sky)?;
        Ok(Self { c_sky, realiser })
    }
}

/// Checks a damping gain is finite and non-negative.
pub(crate) fn check_gain(name: &str, g: f64) -> Result<(), NodeError> {
    if g.is_finite() && g >= 0.0 {
        Ok(())
    } else {
        Err(NodeError::Config(format!(
            "{name} must be a finite gain >= 0, got {g}"
        )))
    }
}

impl Strategy for SkyhookContinuous {
    fn name(&self) -> &'static str {
        "skyhook-continuous"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|i| {
            let c = Corner::of(input, i);
            self.realiser.command(skyhook_force(self.c_sky, &c), &c)
        })
    }
}

crate::realise::realised_params! {
    "skyhook-continuous",
    /// Skyhook gain per corner [N s/m] ([`DEFAULT_C_SKY`]).
    c_sky: f64 = DEFAULT_C_SKY,
}

impl Law for SkyhookContinuous {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.c_sky, p.realiser()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::realise::Realisation;

    #[test]
    fn force_is_c_sky_times_body_velocity_where_feasible() {
        let c = |zc_dot: f64, xd: f64| Corner {
            zc_dot,
            xd,
            ..Default::default()
        };
        assert_eq!(skyhook_force(50_000.0, &c(0.04, 0.01)), 2000.0);
        assert_eq!(skyhook_force(50_000.0, &c(-0.04, -0.01)), -2000.0);
        assert_eq!(skyhook_force(50_000.0, &c(0.04, -0.01)), 0.0);
        // Realised by the modified clipped law: level |F_d| / f_max while the measured
        // force is below the demand.
        let r = Realiser::new(Realisation::ModifiedClipped, 8000.0, None).unwrap();
        let mut s = SkyhookContinuous::new(50_000.0, r).unwrap();
        let st = railcosim_msgs::PlantState {
            body_velocity: [0.04; 4],
            stroke_rate: [0.01, 0.01, -0.01, 0.01],
            ..Default::default()
        };
        let f = railcosim_msgs::DamperForce {
            force: [500.0, 2500.0, -500.0, 0.0],
            ..Default::default()
        };
        let cmd = s.command(&StrategyInput {
            dt: 1e-3,
            state: &st,
            force: Some(&f),
        });
        assert_eq!(cmd, [0.25, 0.0, 0.0, 0.0]);
        assert!(SkyhookContinuous::new(f64::NAN, Realiser::Clipped).is_err());
    }
}
