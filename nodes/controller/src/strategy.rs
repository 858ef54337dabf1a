//! The strategy interface and the launch-file selection of a strategy.
//!
//! A controller's `[nodes.<name>.config]` table names the law with `strategy = "..."`; every
//! other key is that law's parameter (all optional, unknown keys rejected):
//!
//! | strategy | parameters (defaults) |
//! |---|---|
//! | `passive` | `command` (0) |
//! | `sa-low` | `level` ("0.25A"), `command_map` |
//! | `sa-high` | `high` ("1A"), `low` ("0.25A"), `threshold` (0.02 m/s), `command_map` |
//! | `sa-c` | `c_sky` (50 000 N s/m), `model` (shipped inverse ANFIS) |
//! | `skyhook-onoff` | `high` (1), `low` (0), `command_map` |
//! | `skyhook-continuous` | `c_sky` (50 000 N s/m), `realise`, `f_max`, `model` |
//! | `groundhook` | `c_gnd` (30 000 N s/m), `realise`, `f_max`, `model` |
//! | `hybrid` | `gain` (50 000 N s/m), `alpha` (0.75), `realise`, `f_max`, `model` |
//! | `clipped-optimal` | `desired` ("skyhook" or "lqr"), `c_sky` (50 000 N s/m), `lqr` (weights table), `lqr_gains` ([k_xs, k_vc, k_vb], default from the design) |
//! | `pi` | `kp` (40 000 N s/m), `ki` (100 000 N/m), `realise`, `f_max`, `model` |
//! | `pid` | `kp`, `ki`, `kd` (1 000 kg), `realise`, `f_max`, `model` |
//! | `fuzzy` | `v_s` (0.05 m/s), `v_r` (0.1 m/s), `gain` (1) |
//!
//! `realise` is `"modified-clipped"` (default), `"clipped"` or `"inverse-anfis"`
//! ([`crate::realise`]); `f_max` (8 000 N) is the modified clipped law's force scale and
//! the PI/PID saturation force; `model` a path to an inverse model file (default: the
//! shipped one). Levels given as strings (`"0.25A"`, `"1.5V"`) are resolved with
//! `command_map` ([`railcosim_msgs::CommandMap`]: `v_max` 2.25 V, `i_max` 3 A by default,
//! the damper's type and default); the launch planner refuses a file in which it differs
//! from a damper's map ([`StrategyConfig::command_map`]).
//!
//! Each law's module holds its `Params` (launch-file keys with their cited defaults) and
//! implements [`Law`]; the `laws!` list below names it once, which gives the
//! `strategy = "..."` tag, [`STRATEGY_NAMES`] (what the tests loop over) and the dispatch.
//! A new law is its module plus one line there.

use railcosim_msgs::{CommandMap, CommandValue, DamperForce, PlantState, CORNERS};
use railcosim_runtime::NodeError;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// What a strategy sees at tick k (all stamped k-1).
#[derive(Debug, Clone, Copy)]
pub struct StrategyInput<'a> {
    /// Tick length [s].
    pub dt: f64,
    /// Plant state at t_{k-1}.
    pub state: &'a PlantState,
    /// Damper forces and applied commands stamped k-1, if wired.
    pub force: Option<&'a DamperForce>,
}

/// A control law: plant state in, one normalised command per corner out.
///
/// `command` does no I/O, reads no clock and allocates nothing.
pub trait Strategy: Send {
    /// Name as written in launch files.
    fn name(&self) -> &'static str;
    /// Command per corner in [0, 1].
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS];
    /// Called when this strategy takes over from `previous_command` (live swap), so that
    /// stateful laws (PI, PID) can start bumplessly.
    fn take_over(&mut self, _previous_command: &[f64; CORNERS]) {}
}

/// A control law as a launch file selects it: its parameters and how it is built from
/// them. Each law's module defines its `Params` (every key optional, `Default` holding the
/// cited values, unknown keys refused) and implements this; the registry below lists it.
pub trait Law: Strategy + Sized + 'static {
    /// The keys of the controller's config besides `strategy`.
    type Params: Clone + Debug + PartialEq + Default + Serialize + DeserializeOwned;
    /// Builds the law (may read a model file; never called inside `step`).
    fn from_params(p: &Self::Params) -> Result<Self, NodeError>;
    /// The map the law resolves its volt / ampere levels with, if it has levels.
    fn command_map(_p: &Self::Params) -> Option<&CommandMap> {
        None
    }
}

/// Generates [`StrategyConfig`] (one variant per law, tagged by `strategy = "<name>"`),
/// [`STRATEGY_NAMES`] and the dispatch of [`Law`] over them from one list.
macro_rules! laws {
    ($($(#[$doc:meta])* $variant:ident($name:literal) => $law:ty,)+) => {
        /// Every strategy name, in the order of the table above.
        pub const STRATEGY_NAMES: [&str; [$($name,)+].len()] = [$($name,)+];

        /// Strategy selection and parameters (`strategy = "..."` in the controller's config).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "strategy")]
        pub enum StrategyConfig {
            $($(#[$doc])* #[serde(rename = $name)] $variant(<$law as Law>::Params),)+
        }

        impl StrategyConfig {
            /// Name as written in launch files.
            pub fn name(&self) -> &'static str {
                match self {
                    $(StrategyConfig::$variant(_) => $name,)+
                }
            }

            /// The map this law resolves its volt / ampere levels with (`sa-low`, `sa-high`,
            /// `skyhook-onoff`); `None` for the laws that compute their command without one.
            pub fn command_map(&self) -> Option<&CommandMap> {
                match self {
                    $(StrategyConfig::$variant(p) => <$law as Law>::command_map(p),)+
                }
            }

            /// Builds the strategy (may read an inverse model file; never called inside `step`).
            pub fn build(&self) -> Result<Box<dyn Strategy>, NodeError> {
                Ok(match self {
                    $(StrategyConfig::$variant(p) => Box::new(<$law as Law>::from_params(p)?),)+
                })
            }
        }
    };
}

laws! {
    /// Constant command on every corner (also the damper's fail-safe law).
    Passive("passive") => crate::passive::Passive,
    /// The paper's Sa-L: a fixed low current.
    SaLow("sa-low") => crate::sa_low::SaLow,
    /// The paper's Sa-H: the high current while |x'| exceeds a threshold.
    SaHigh("sa-high") => crate::sa_high::SaHigh,
    /// The paper's Sa-C: skyhook through the inverse ANFIS.
    SaC("sa-c") => crate::sa_c::SaC,
    /// Two-state skyhook.
    SkyhookOnoff("skyhook-onoff") => crate::skyhook_onoff::SkyhookOnOff,
    /// Continuous skyhook force, realised.
    SkyhookContinuous("skyhook-continuous") => crate::skyhook_continuous::SkyhookContinuous,
    /// Groundhook force, realised.
    Groundhook("groundhook") => crate::groundhook::Groundhook,
    /// Skyhook-groundhook hybrid, realised.
    Hybrid("hybrid") => crate::hybrid::Hybrid,
    /// Dyke's clipped-optimal law.
    ClippedOptimal("clipped-optimal") => crate::clipped_optimal::ClippedOptimal,
    /// PI on the carbody velocity.
    Pi("pi") => crate::pi::Pi,
    /// PID on the carbody velocity.
    Pid("pid") => crate::pid::Pid,
    /// The 7 x 7 skyhook fuzzy controller.
    Fuzzy("fuzzy") => crate::fuzzy::Fuzzy,
}

impl Default for StrategyConfig {
    fn default() -> Self {
        StrategyConfig::Passive(crate::passive::Params::default())
    }
}

impl StrategyConfig {
    /// The defaults of strategy `name` (one of [`STRATEGY_NAMES`]).
    pub fn defaults(name: &str) -> Result<Self, NodeError> {
        serde_json::from_value(serde_json::json!({ "strategy": name })).map_err(|e| {
            NodeError::Config(format!(
                "strategy {name:?}: {e} (known: {})",
                STRATEGY_NAMES.join(", ")
            ))
        })
    }
}

/// The normalised command of level `v` under `map`; refused outside [0, 1].
pub(crate) fn resolve_level(map: &CommandMap, v: CommandValue) -> Result<f64, NodeError> {
    map.validate()
        .map_err(|e| NodeError::Config(e.to_string()))?;
    let c = map.resolve(v);
    if !(0.0..=1.0).contains(&c) {
        return Err(NodeError::Config(format!(
            "{v} is {c:.4} as a normalised command, outside [0, 1] ({map})"
        )));
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_strategy_builds_with_its_defaults_and_names_itself() {
        for name in STRATEGY_NAMES {
            let cfg = StrategyConfig::defaults(name).unwrap();
            assert_eq!(cfg.name(), name);
            let s = cfg.build().unwrap();
            assert_eq!(s.name(), name);
        }
    }

    #[test]
    fn paper_levels_resolve_through_the_command_map() {
        let cfg: StrategyConfig = serde_json::from_str(r#"{"strategy": "sa-low"}"#).unwrap();
        let StrategyConfig::SaLow(crate::sa_low::Params { level, command_map }) = &cfg else {
            unreachable!()
        };
        assert!((resolve_level(command_map, *level).unwrap() - 0.25 / 3.0).abs() < 1e-15);
        let cfg: StrategyConfig = serde_json::from_str(
            r#"{"strategy": "sa-high", "high": "1.5V", "command_map": {"v_max": 3.0}}"#,
        )
        .unwrap();
        let StrategyConfig::SaHigh(crate::sa_high::Params {
            high, command_map, ..
        }) = &cfg
        else {
            unreachable!()
        };
        assert_eq!(resolve_level(command_map, *high).unwrap(), 0.5);
        let bad: StrategyConfig =
            serde_json::from_str(r#"{"strategy": "sa-low", "level": "4A"}"#).unwrap();
        let e = bad.build().err().unwrap().to_string();
        assert!(e.contains("outside [0, 1]"), "{e}");
    }

    #[test]
    fn unknown_strategy_and_unknown_keys_are_clear_errors() {
        let e = StrategyConfig::defaults("magic").unwrap_err().to_string();
        assert!(e.contains("magic") && e.contains("sa-c"), "{e}");
        let e = serde_json::from_str::<StrategyConfig>(r#"{"strategy": "fuzzy", "c_sky": 1.0}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("c_sky"), "{e}");
        let e =
            serde_json::from_str::<StrategyConfig>(r#"{"strategy": "pid", "realise": "magic"}"#)
                .unwrap_err()
                .to_string();
        assert!(e.contains("magic"), "{e}");
        let bad = serde_json::from_str::<StrategyConfig>(r#"{"strategy": "hybrid", "alpha": 1.5}"#)
            .unwrap();
        assert!(bad.build().is_err());
        let bad = serde_json::from_str::<StrategyConfig>(
            r#"{"strategy": "sa-c", "model": "/nonexistent.json"}"#,
        )
        .unwrap();
        let e = bad.build().err().unwrap().to_string();
        assert!(e.contains("/nonexistent.json"), "{e}");
    }

    #[test]
    fn sa_c_params_are_its_keys_with_their_defaults() {
        let cfg: StrategyConfig =
            serde_json::from_str(r#"{"strategy": "sa-c", "c_sky": 80000.0}"#).unwrap();
        assert_eq!(
            cfg,
            StrategyConfig::SaC(crate::sa_c::Params {
                c_sky: 80_000.0,
                model: None
            })
        );
        assert_eq!(
            StrategyConfig::defaults("sa-c").unwrap(),
            StrategyConfig::SaC(crate::sa_c::Params::default())
        );
        let e = serde_json::from_str::<StrategyConfig>(r#"{"strategy": "sa-c", "gain": 1.0}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gain"), "{e}");
        let v = serde_json::to_value(StrategyConfig::defaults("sa-c").unwrap()).unwrap();
        assert_eq!(v["strategy"], "sa-c");
        assert_eq!(v["c_sky"], crate::sa_c::DEFAULT_C_SKY);
    }

    #[test]
    fn lqr_desired_force_uses_the_design_or_given_gains() {
        let cfg: StrategyConfig = serde_json::from_str(
            r#"{"strategy": "clipped-optimal", "desired": "lqr", "lqr_gains": [0.0, -40000.0, 0.0]}"#,
        )
        .unwrap();
        let mut s = cfg.build().unwrap();
        let st = PlantState {
            body_velocity: [0.05; 4],
            stroke_rate: [0.05; 4],
            ..Default::default()
        };
        // f_c = 2 kN, measured 1 kN: full command; measured 3 kN: none.
        let f = DamperForce {
            force: [1000.0, 3000.0, -1000.0, 1000.0],
            ..Default::default()
        };
        let c = s.command(&StrategyInput {
            dt: 1e-3,
            state: &st,
            force: Some(&f),
        });
        assert_eq!(c, [1.0, 0.0, 0.0, 1.0]);
        let designed: StrategyConfig =
            serde_json::from_str(r#"{"strategy": "clipped-optimal", "desired": "lqr"}"#).unwrap();
        assert!(designed.build().is_ok());
    }
}
