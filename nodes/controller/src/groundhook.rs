//! `groundhook`: the groundhook desired force F_d = −c_gnd z'_b where it is feasible
//! (−z'_b · x' > 0), 0 elsewhere (docs/damper-and-control.md §2.2): damps the bogie (wheel-load variation)
//! rather than the carbody; realised by a [`Realiser`].

use crate::corner::Corner;
use crate::realise::Realiser;
use crate::skyhook_continuous::check_gain;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// Default groundhook gain per corner [N s/m].
pub const DEFAULT_C_GND: f64 = 30_000.0;

/// Groundhook desired force of one corner [N].
#[inline]
pub fn groundhook_force(c_gnd: f64, c: &Corner) -> f64 {
    if -c.zb_dot * c.xd > 0.0 {
        -c_gnd * c.zb_dot
    } else {
        0.0
    }
}

/// Groundhook.
#[derive(Debug, Clone)]
pub struct Groundhook {
    c_gnd: f64,
    realiser: Realiser,
}

impl Groundhook {
    /// Law with gain `c_gnd` [N s/m] realised by `realiser`.
    pub fn new(c_gnd: f64, realiser: Realiser) -> Result<Self, NodeError> {
        check_gain("groundhook c_gnd", c_gnd)?;
        Ok(Self { c_gnd, realiser })
    }
}

impl Strategy for Groundhook {
    fn name(&self) -> &'static str {
        "groundhook"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|i| {
            let c = Corner::of(input, i);
            self.realiser.command(groundhook_force(self.c_gnd, &c), &c)
        })
    }
}

crate::realise::realised_params! {
    "groundhook",
    /// Groundhook gain per corner [N s/m] ([`DEFAULT_C_GND`]).
    c_gnd: f64 = DEFAULT_C_GND,
}

impl Law for Groundhook {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.c_gnd, p.realiser()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_opposes_the_bogie_where_feasible() {
        let c = |zb_dot: f64, xd: f64| Corner {
            zb_dot,
            xd,
            ..Default::default()
        };
        // Bogie moving down while the stroke extends: a tension force pulls the bogie up.
        assert_eq!(groundhook_force(30_000.0, &c(-0.02, 0.01)), 600.0);
        assert_eq!(groundhook_force(30_000.0, &c(0.02, -0.01)), -600.0);
        // Bogie moving down while the stroke closes: the force would push it further down.
        assert_eq!(groundhook_force(30_000.0, &c(-0.02, -0.01)), 0.0);
    }
}
