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

use crate::clipped_optimal::{ClippedOptimal, DesiredForce, Nominal};
use crate::fuzzy::{Fuzzy, DEFAULT_V_R, DEFAULT_V_S};
use crate::groundhook::{Groundhook, DEFAULT_C_GND};
use crate::hybrid::{Hybrid, DEFAULT_ALPHA, DEFAULT_GAIN};
use crate::lqr::{design, LqrWeights, QuarterCar};
use crate::passive::Passive;
use crate::pi::Pi;
use crate::pid::{Pid, DEFAULT_KD, DEFAULT_KI, DEFAULT_KP};
use crate::realise::{Realisation, Realiser, DEFAULT_F_MAX};
use crate::sa_c::SaC;
use crate::sa_high::{SaHigh, DEFAULT_THRESHOLD};
use crate::sa_low::SaLow;
use crate::skyhook_continuous::{SkyhookContinuous, DEFAULT_C_SKY};
use crate::skyhook_onoff::SkyhookOnOff;
use railcosim_msgs::{
    CommandMap, CommandValue, DamperForce, PlantState, CORNERS, SA_H_AMPS, SA_L_AMPS,
};
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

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

/// Every strategy name, in the order of the table above.
pub const STRATEGY_NAMES: [&str; 12] = [
    "passive",
    "sa-low",
    "sa-high",
    "sa-c",
    "skyhook-onoff",
    "skyhook-continuous",
    "groundhook",
    "hybrid",
    "clipped-optimal",
    "pi",
    "pid",
    "fuzzy",
];

fn amps(a: f64) -> CommandValue {
    CommandValue::Amps(a)
}
fn sa_low_level() -> CommandValue {
    amps(SA_L_AMPS)
}
fn sa_high_level() -> CommandValue {
    amps(SA_H_AMPS)
}
fn full() -> CommandValue {
    CommandValue::Normalised(1.0)
}
fn zero() -> CommandValue {
    CommandValue::Normalised(0.0)
}
fn threshold() -> f64 {
    DEFAULT_THRESHOLD
}
fn c_sky() -> f64 {
    DEFAULT_C_SKY
}
fn c_gnd() -> f64 {
    DEFAULT_C_GND
}
fn hybrid_gain() -> f64 {
    DEFAULT_GAIN
}
fn alpha() -> f64 {
    DEFAULT_ALPHA
}
fn f_max() -> f64 {
    DEFAULT_F_MAX
}
fn kp() -> f64 {
    DEFAULT_KP
}
fn ki() -> f64 {
    DEFAULT_KI
}
fn kd() -> f64 {
    DEFAULT_KD
}
fn v_s() -> f64 {
    DEFAULT_V_S
}
fn v_r() -> f64 {
    DEFAULT_V_R
}
fn one() -> f64 {
    1.0
}

/// Strategy selection and parameters (`strategy = "..."` in the controller's config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "strategy", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StrategyConfig {
    /// Constant command on every corner (also the damper's fail-safe law).
    Passive {
        /// Normalised command [-].
        #[serde(default)]
        command: f64,
    },
    /// The paper's Sa-L: a fixed low current.
    SaLow {
        /// Level (default 0.25 A).
        #[serde(default = "sa_low_level")]
        level: CommandValue,
        /// Map used to resolve volts/amperes.
        #[serde(default)]
        command_map: CommandMap,
    },
    /// The paper's Sa-H: the high current while |x'| exceeds a threshold.
    SaHigh {
        /// High level (default 1 A).
        #[serde(default = "sa_high_level")]
        high: CommandValue,
        /// Low level (default 0.25 A).
        #[serde(default = "sa_low_level")]
        low: CommandValue,
        /// Stroke-rate threshold [m/s].
        #[serde(default = "threshold")]
        threshold: f64,
        /// Map used to resolve volts/amperes.
        #[serde(default)]
        command_map: CommandMap,
    },
    /// The paper's Sa-C: skyhook through the inverse ANFIS.
    SaC(crate::sa_c::Params),
    /// Two-state skyhook.
    SkyhookOnoff {
        /// Command while z'_c x' > 0.
        #[serde(default = "full")]
        high: CommandValue,
        /// Command otherwise.
        #[serde(default = "zero")]
        low: CommandValue,
        /// Map used to resolve volts/amperes.
        #[serde(default)]
        command_map: CommandMap,
    },
    /// Continuous skyhook force, realised.
    SkyhookContinuous {
        /// Skyhook gain per corner [N s/m].
        #[serde(default = "c_sky")]
        c_sky: f64,
        /// Realisation.
        #[serde(default)]
        realise: Realisation,
        /// Modified clipped force scale [N].
        #[serde(default = "f_max")]
        f_max: f64,
        /// Inverse model file for `inverse-anfis`.
        #[serde(default)]
        model: Option<PathBuf>,
    },
    /// Groundhook force, realised.
    Groundhook {
        /// Groundhook gain per corner [N s/m].
        #[serde(default = "c_gnd")]
        c_gnd: f64,
        /// Realisation.
        #[serde(default)]
        realise: Realisation,
        /// Modified clipped force scale [N].
        #[serde(default = "f_max")]
        f_max: f64,
        /// Inverse model file for `inverse-anfis`.
        #[serde(default)]
        model: Option<PathBuf>,
    },
    /// Skyhook-groundhook hybrid, realised.
    Hybrid {
        /// Blend gain G per corner [N s/m].
        #[serde(default = "hybrid_gain")]
        gain: f64,
        /// Skyhook share α in [0, 1].
        #[serde(default = "alpha")]
        alpha: f64,
        /// Realisation.
        #[serde(default)]
        realise: Realisation,
        /// Modified clipped force scale [N].
        #[serde(default = "f_max")]
        f_max: f64,
        /// Inverse model file for `inverse-anfis`.
        #[serde(default)]
        model: Option<PathBuf>,
    },
    /// Dyke's clipped-optimal law.
    ClippedOptimal {
        /// Nominal controller.
        #[serde(default)]
        desired: DesiredForce,
        /// Skyhook gain for `desired = "skyhook"` [N s/m].
        #[serde(default = "c_sky")]
        c_sky: f64,
        /// LQR design weights for `desired = "lqr"`.
        #[serde(default)]
        lqr: LqrWeights,
        /// LQR gains [k_xs N/m, k_vc N s/m, k_vb N s/m], overriding the design.
        #[serde(default)]
        lqr_gains: Option<[f64; 3]>,
    },
    /// PI on the carbody velocity.
    Pi {
        /// Proportional gain [N s/m].
        #[serde(default = "kp")]
        kp: f64,
        /// Integral gain [N/m].
        #[serde(default = "ki")]
        ki: f64,
        /// Realisation.
        #[serde(default)]
        realise: Realisation,
        /// Saturation / modified clipped force scale [N].
        #[serde(default = "f_max")]
        f_max: f64,
        /// Inverse model file for `inverse-anfis`.
        #[serde(default)]
        model: Option<PathBuf>,
    },
    /// PID on the carbody velocity.
    Pid {
        /// Proportional gain [N s/m].
        #[serde(default = "kp")]
        kp: f64,
        /// Integral gain [N/m].
        #[serde(default = "ki")]
        ki: f64,
        /// Derivative gain [kg].
        #[serde(default = "kd")]
        kd: f64,
        /// Realisation.
        #[serde(default)]
        realise: Realisation,
        /// Saturation / modified clipped force scale [N].
        #[serde(default = "f_max")]
        f_max: f64,
        /// Inverse model file for `inverse-anfis`.
        #[serde(default)]
        model: Option<PathBuf>,
    },
    /// The 7 x 7 skyhook fuzzy controller.
    Fuzzy {
        /// Carbody velocity scale V_s [m/s].
        #[serde(default = "v_s")]
        v_s: f64,
        /// Stroke-rate scale V_r [m/s].
        #[serde(default = "v_r")]
        v_r: f64,
        /// Output gain in (0, 1].
        #[serde(default = "one")]
        gain: f64,
    },
}

impl Default for StrategyConfig {
    fn default() -> Self {
        StrategyConfig::Passive { command: 0.0 }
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

    /// Name as written in launch files.
    pub fn name(&self) -> &'static str {
        match self {
            StrategyConfig::Passive { .. } => "passive",
            StrategyConfig::SaLow { .. } => "sa-low",
            StrategyConfig::SaHigh { .. } => "sa-high",
            StrategyConfig::SaC(_) => "sa-c",
            StrategyConfig::SkyhookOnoff { .. } => "skyhook-onoff",
            StrategyConfig::SkyhookContinuous { .. } => "skyhook-continuous",
            StrategyConfig::Groundhook { .. } => "groundhook",
            StrategyConfig::Hybrid { .. } => "hybrid",
            StrategyConfig::ClippedOptimal { .. } => "clipped-optimal",
            StrategyConfig::Pi { .. } => "pi",
            StrategyConfig::Pid { .. } => "pid",
            StrategyConfig::Fuzzy { .. } => "fuzzy",
        }
    }

    /// The map this law resolves its volt / ampere levels with (`sa-low`, `sa-high`,
    /// `skyhook-onoff`); `None` for the laws that compute their command without one.
    pub fn command_map(&self) -> Option<&CommandMap> {
        match self {
            StrategyConfig::SaLow { command_map, .. }
            | StrategyConfig::SaHigh { command_map, .. }
            | StrategyConfig::SkyhookOnoff { command_map, .. } => Some(command_map),
            _ => None,
        }
    }

    /// Builds the strategy (may read an inverse model file; never called inside `step`).
    pub fn build(&self) -> Result<Box<dyn Strategy>, NodeError> {
        let realiser = |kind: &Realisation, f_max: f64, model: &Option<PathBuf>| {
            Realiser::new(*kind, f_max, model.as_deref())
        };
        Ok(match self {
            StrategyConfig::Passive { command } => Box::new(Passive::new(*command)?),
            StrategyConfig::SaLow { level, command_map } => {
                Box::new(SaLow::new(resolve(command_map, *level)?)?)
            }
            StrategyConfig::SaHigh {
                high,
                low,
                threshold,
                command_map,
            } => Box::new(SaHigh::new(
                resolve(command_map, *high)?,
                resolve(command_map, *low)?,
                *threshold,
            )?),
            StrategyConfig::SaC(p) => Box::new(SaC::from_params(p)?),
            StrategyConfig::SkyhookOnoff {
                high,
                low,
                command_map,
            } => Box::new(SkyhookOnOff::new(
                resolve(command_map, *high)?,
                resolve(command_map, *low)?,
            )?),
            StrategyConfig::SkyhookContinuous {
                c_sky,
                realise,
                f_max,
                model,
            } => Box::new(SkyhookContinuous::new(
                *c_sky,
                realiser(realise, *f_max, model)?,
            )?),
            StrategyConfig::Groundhook {
                c_gnd,
                realise,
                f_max,
                model,
            } => Box::new(Groundhook::new(*c_gnd, realiser(realise, *f_max, model)?)?),
            StrategyConfig::Hybrid {
                gain,
                alpha,
                realise,
                f_max,
                model,
            } => Box::new(Hybrid::new(
                *gain,
                *alpha,
                realiser(realise, *f_max, model)?,
            )?),
            StrategyConfig::ClippedOptimal {
                desired,
                c_sky,
                lqr,
                lqr_gains,
            } => {
                let nominal = match desired {
                    DesiredForce::Skyhook => Nominal::Skyhook(*c_sky),
                    DesiredForce::Lqr => Nominal::Lqr(match lqr_gains {
                        Some(k) => *k,
                        None => design(&QuarterCar::default(), lqr)?.gains,
                    }),
                };
                Box::new(ClippedOptimal::new(nominal)?)
            }
            StrategyConfig::Pi {
                kp,
                ki,
                realise,
                f_max,
                model,
            } => Box::new(Pi::new(
                *kp,
                *ki,
                *f_max,
                realiser(realise, *f_max, model)?,
            )?),
            StrategyConfig::Pid {
                kp,
                ki,
                kd,
                realise,
                f_max,
                model,
            } => Box::new(Pid::new(
                *kp,
                *ki,
                *kd,
                *f_max,
                realiser(realise, *f_max, model)?,
            )?),
            StrategyConfig::Fuzzy { v_s, v_r, gain } => Box::new(Fuzzy::new(*v_s, *v_r, *gain)?),
        })
    }
}

fn resolve(map: &CommandMap, v: CommandValue) -> Result<f64, NodeError> {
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
        let StrategyConfig::SaLow { level, command_map } = &cfg else {
            unreachable!()
        };
        assert!((resolve(command_map, *level).unwrap() - 0.25 / 3.0).abs() < 1e-15);
        let cfg: StrategyConfig = serde_json::from_str(
            r#"{"strategy": "sa-high", "high": "1.5V", "command_map": {"v_max": 3.0}}"#,
        )
        .unwrap();
        let StrategyConfig::SaHigh {
            high, command_map, ..
        } = &cfg
        else {
            unreachable!()
        };
        assert_eq!(resolve(command_map, *high).unwrap(), 0.5);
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
