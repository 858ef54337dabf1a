//! `hybrid`: Ahmadian's skyhook-groundhook blend (docs/damper-and-control.md §2.2),
//! F_d = G [α σ_sky + (1 − α) σ_gnd] with σ_sky = z'_c if z'_c x' > 0 else 0 and
//! σ_gnd = −z'_b if −z'_b x' > 0 else 0; α = 1 is pure skyhook (comfort), α = 0 pure
//! groundhook. Realised by a [`Realiser`].

use crate::corner::Corner;
use crate::realise::Realiser;
use crate::skyhook_continuous::check_gain;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// Default blend gain G per corner [N s/m].
pub const DEFAULT_GAIN: f64 = 50_000.0;
/// Default skyhook share α [-].
pub const DEFAULT_ALPHA: f64 = 0.75;

/// Hybrid desired force of one corner [N].
#[inline]
pub fn hybrid_force(gain: f64, alpha: f64, c: &Corner) -> f64 {
    let sky = if c.zc_dot * c.xd > 0.0 { c.zc_dot } else { 0.0 };
    let gnd = if -c.zb_dot * c.xd > 0.0 {
        -c.zb_dot
    } else {
        0.0
    };
    gain * (alpha * sky + (1.0 - alpha) * gnd)
}

/// Hybrid skyhook-groundhook.
#[derive(Debug, Clone)]
pub struct Hybrid {
    gain: f64,
    alpha: f64,
    realiser: Realiser,
}

impl Hybrid {
    /// Law with blend gain `gain` [N s/m] and skyhook share `alpha` in [0, 1].
    pub fn new(gain: f64, alpha: f64, realiser: Realiser) -> Result<Self, NodeError> {
        check_gain("hybrid gain", gain)?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(NodeError::Config(format!(
                "hybrid alpha must be in [0, 1], got {alpha}"
            )));
        }
        Ok(Self {
            gain,
            alpha,
            realiser,
        })
    }
}

impl Strategy for Hybrid {
    fn name(&self) -> &'static str {
        "hybrid"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|i| {
            let c = Corner::of(input, i);
            self.realiser
                .command(hybrid_force(self.gain, self.alpha, &c), &c)
        })
    }
}

crate::realise::realised_params! {
    "hybrid",
    /// Blend gain G per corner [N s/m] ([`DEFAULT_GAIN`]).
    gain: f64 = DEFAULT_GAIN,
    /// Skyhook share α in [0, 1] ([`DEFAULT_ALPHA`]).
    alpha: f64 = DEFAULT_ALPHA,
}

impl Law for Hybrid {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.gain, p.alpha, p.realiser()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::groundhook::groundhook_force;
    use crate::skyhook_continuous::skyhook_force;

    #[test]
    fn blend_limits_are_skyhook_and_groundhook() {
        for &(zc_dot, zb_dot, xd) in &[
            (0.04, -0.02, 0.01),
            (0.04, 0.02, 0.01),
            (-0.03, 0.01, -0.02),
            (0.02, 0.05, -0.01),
        ] {
            let c = Corner {
                zc_dot,
                zb_dot,
                xd,
                ..Default::default()
            };
            assert_eq!(hybrid_force(40_000.0, 1.0, &c), skyhook_force(40_000.0, &c));
            assert_eq!(
                hybrid_force(40_000.0, 0.0, &c),
                groundhook_force(40_000.0, &c)
            );
            let mid = hybrid_force(40_000.0, 0.5, &c);
            assert!(
                (mid - 0.5 * (skyhook_force(40_000.0, &c) + groundhook_force(40_000.0, &c))).abs()
                    < 1e-9
            );
        }
        assert!(Hybrid::new(1.0, 1.2, Realiser::Clipped).is_err());
    }
}
