//! `sa-c`: the target paper's ANFIS strategy. Per corner, the skyhook desired force from
//! the absolute carbody velocity above the damper, F_d = c_sky z'_c, realised through the
//! inverse ANFIS damper model (x, x', F_d -> command) behind Dyke's feasibility switch
//! (F_d x' ≤ 0 cannot be produced by a semi-active damper: command 0), clipped to [0, 1]
//! (docs/damper-and-control.md §2.2-2.3).

use crate::corner::Corner;
use crate::inverse::InverseModel;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Default Sa-C skyhook gain per corner [N s/m] (docs/damper-and-control.md §2.2:
/// 50 kN s/m; `railcosim tune sa-c` finds about twice that best over both tracks,
/// docs/controller-study.md §3).
pub const DEFAULT_C_SKY: f64 = 50_000.0;

/// Sa-C's parameters: the keys of the controller's config with `strategy = "sa-c"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Skyhook gain per corner c_sky [N s/m].
    pub c_sky: f64,
    /// Inverse model file (default: the shipped model).
    pub model: Option<PathBuf>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            c_sky: DEFAULT_C_SKY,
            model: None,
        }
    }
}

/// Skyhook through the inverse ANFIS.
#[derive(Debug, Clone)]
pub struct SaC {
    c_sky: f64,
    model: InverseModel,
}

impl SaC {
    /// Law with gain `c_sky` [N s/m] and inverse `model`.
    pub fn new(c_sky: f64, model: InverseModel) -> Result<Self, NodeError> {
        if !(c_sky.is_finite() && c_sky >= 0.0) {
            return Err(NodeError::Config(format!(
                "sa-c c_sky must be a finite gain >= 0, got {c_sky}"
            )));
        }
        Ok(Self { c_sky, model })
    }

    /// Command for one corner.
    #[inline]
    pub fn corner(&mut self, c: &Corner) -> f64 {
        self.model.command(c.x, c.xd, self.c_sky * c.zc_dot)
    }
}

impl Strategy for SaC {
    fn name(&self) -> &'static str {
        "sa-c"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|i| self.corner(&Corner::of(input, i)))
    }
}

impl Law for SaC {
    type Params = Params;

    /// Reads the inverse model file (never called inside `step`).
    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.c_sky, InverseModel::shipped_or(p.model.as_deref())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skyhook_logic_through_the_inverse_model() {
        let mut s = SaC::new(50_000.0, InverseModel::shipped().unwrap()).unwrap();
        let c = |zc_dot: f64, xd: f64| Corner {
            zc_dot,
            xd,
            ..Default::default()
        };
        // Carbody rising while the stroke extends: feasible, a field is commanded.
        let on = s.corner(&c(0.1, 0.1));
        assert!(on > 0.3, "{on}");
        // The same carbody velocity against a closing stroke: infeasible, no field.
        assert_eq!(s.corner(&c(0.1, -0.1)), 0.0);
        // A larger carbody velocity asks for at least as much field.
        assert!(s.corner(&c(0.15, 0.1)) >= on);
        assert!(SaC::new(-1.0, InverseModel::shipped().unwrap()).is_err());
    }
}
