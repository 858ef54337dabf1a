//! `clipped-optimal`: Dyke et al. (1996) clipped-optimal control (target paper Eq. 26-27,
//! docs/damper-and-control.md §2.1): full command while the measured damper force has the sign of the desired
//! force f_c and is smaller, zero otherwise: `c = H((f_c − f) f)`.
//!
//! The desired force comes from the skyhook law (`desired = "skyhook"`, f_c = c_sky z'_c;
//! infeasible demands are rejected by the switch itself) or from the quarter-car LQR of
//! [`crate::lqr`] (`desired = "lqr"`, f_c = −(k_xs x_s + k_vc z'_c + k_vb z'_b)).

use crate::corner::Corner;
use crate::lqr::{design, LqrWeights, QuarterCar};
use crate::realise::dyke;
use crate::skyhook_continuous::DEFAULT_C_SKY;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// Which nominal controller gives the desired force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesiredForce {
    /// f_c = c_sky z'_c.
    #[default]
    Skyhook,
    /// f_c = −K s from the LQR.
    Lqr,
}

/// The nominal law, built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Nominal {
    /// Skyhook with c_sky [N s/m].
    Skyhook(f64),
    /// LQR gains on [x_s, z'_c, z'_b].
    Lqr([f64; 3]),
}

impl Nominal {
    /// Desired damper force at one corner [N].
    #[inline]
    pub fn force(&self, c: &Corner) -> f64 {
        match *self {
            Nominal::Skyhook(c_sky) => c_sky * c.zc_dot,
            Nominal::Lqr(k) => -(k[0] * c.x + k[1] * c.zc_dot + k[2] * c.zb_dot),
        }
    }
}

/// Dyke's clipped-optimal law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClippedOptimal {
    nominal: Nominal,
}

impl ClippedOptimal {
    /// Law with the given nominal controller.
    pub fn new(nominal: Nominal) -> Result<Self, NodeError> {
        let ok = match nominal {
            Nominal::Skyhook(c) => c.is_finite() && c >= 0.0,
            Nominal::Lqr(k) => k.iter().all(|g| g.is_finite()),
        };
        if !ok {
            return Err(NodeError::Config(format!(
                "clipped-optimal gains must be finite (and c_sky >= 0): {nominal:?}"
            )));
        }
        Ok(Self { nominal })
    }

    /// The nominal controller.
    pub fn nominal(&self) -> Nominal {
        self.nominal
    }
}

impl Strategy for ClippedOptimal {
    fn name(&self) -> &'static str {
        "clipped-optimal"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|i| {
            let c = Corner::of(input, i);
            dyke(self.nominal.force(&c), c.force)
        })
    }
}

/// `clipped-optimal`'s parameters: the keys of the controller's config with
/// `strategy = "clipped-optimal"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Nominal controller (`"skyhook"` or `"lqr"`).
    pub desired: DesiredForce,
    /// Skyhook gain for `desired = "skyhook"` [N s/m] ([`DEFAULT_C_SKY`]).
    pub c_sky: f64,
    /// LQR design weights for `desired = "lqr"`.
    pub lqr: LqrWeights,
    /// LQR gains [k_xs N/m, k_vc N s/m, k_vb N s/m], overriding the design.
    pub lqr_gains: Option<[f64; 3]>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            desired: DesiredForce::default(),
            c_sky: DEFAULT_C_SKY,
            lqr: LqrWeights::default(),
            lqr_gains: None,
        }
    }
}

impl Law for ClippedOptimal {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        {
            let nominal = match p.desired {
                DesiredForce::Skyhook => Nominal::Skyhook(p.c_sky),
                DesiredForce::Lqr => Nominal::Lqr(match p.lqr_gains {
                    Some(k) => k,
                    None => design(&QuarterCar::default(), &p.lqr)?.gains,
                }),
            };
            Self::new(nominal)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dyke_switch_on_the_nominal_force() {
        let mut s = ClippedOptimal::new(Nominal::Skyhook(50_000.0)).unwrap();
        let st = railcosim_msgs::PlantState {
            body_velocity: [0.04, 0.04, -0.04, 0.04],
            ..Default::default()
        };
        // f_c = 2 kN (or -2 kN at corner 2).
        let f = railcosim_msgs::DamperForce {
            force: [1000.0, 2500.0, -1000.0, -300.0],
            ..Default::default()
        };
        let c = s.command(&StrategyInput {
            dt: 1e-3,
            state: &st,
            force: Some(&f),
        });
        assert_eq!(c, [1.0, 0.0, 1.0, 0.0]);
        let lqr = Nominal::Lqr([1e5, -4e4, 1e4]);
        let corner = Corner {
            x: 0.01,
            zc_dot: 0.05,
            zb_dot: -0.02,
            ..Default::default()
        };
        assert_eq!(lqr.force(&corner), -(1e5 * 0.01 - 4e4 * 0.05 - 1e4 * 0.02));
        assert!(ClippedOptimal::new(Nominal::Lqr([f64::NAN, 0.0, 0.0])).is_err());
    }
}
