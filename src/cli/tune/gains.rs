//! Which of a law's parameters `tune` varies, their search bounds, and the map between
//! the optimiser's coordinates and the gains.
//!
//! Every tuned parameter is a named key of the law's `[nodes.controller.config]` table
//! (nodes/controller/src/strategy.rs); its starting value is the law's default, read from
//! [`StrategyConfig::defaults`], never copied here. A gain spanning decades (a damping
//! gain, a weight) is searched on a log scale, a normalised level or share on a linear one.
//! The optimiser works on u in [0, 1] per gain; a u outside [0, 1] is clamped and the
//! excess is added to the objective as a penalty (docs/controller-study.md §3).

use anyhow::{bail, Context};
use railcosim_controller::{StrategyConfig, STRATEGY_NAMES};
use railcosim_msgs::{CommandMap, CommandValue};

/// One tuned parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain {
    /// Key in the controller's config (`lqr.q_stroke` is a key of the `lqr` table).
    pub key: &'static str,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Searched on a log scale.
    pub log: bool,
}

const fn log(key: &'static str, lo: f64, hi: f64) -> Gain {
    Gain {
        key,
        lo,
        hi,
        log: true,
    }
}
const fn lin(key: &'static str, lo: f64, hi: f64) -> Gain {
    Gain {
        key,
        lo,
        hi,
        log: false,
    }
}

/// Damping-gain range per corner [N s/m]: 1 kN s/m to 400 kN s/m (the vehicle's passive
/// secondary vertical damper is of order 10^4 N s/m, docs/vehicle-model.md).
const C_LO: f64 = 1e3;
const C_HI: f64 = 4e5;
/// Force-scale range [N] (the MR damper's peak force is of order 10^4 N).
const F_LO: f64 = 1e3;
const F_HI: f64 = 3e4;

/// Keys fixed while tuning, with their TOML values.
pub type Fixed = Vec<(&'static str, &'static str)>;

/// The tuned parameters of `law`, and the keys fixed while tuning (`desired = "lqr"`).
pub fn gains_of(law: &str) -> anyhow::Result<(Vec<Gain>, Fixed)> {
    let g = match law {
        "passive" => vec![lin("command", 0.0, 1.0)],
        "sa-low" => vec![lin("level", 0.0, 1.0)],
        "sa-high" => vec![
            lin("high", 0.0, 1.0),
            lin("low", 0.0, 1.0),
            log("threshold", 1e-3, 0.3),
        ],
        "sa-c" => vec![log("c_sky", C_LO, C_HI)],
        "skyhook-onoff" => vec![lin("high", 0.0, 1.0), lin("low", 0.0, 1.0)],
        "skyhook-continuous" => vec![log("c_sky", C_LO, C_HI), log("f_max", F_LO, F_HI)],
        "groundhook" => vec![log("c_gnd", C_LO, C_HI), log("f_max", F_LO, F_HI)],
        "hybrid" => vec![log("gain", C_LO, C_HI), lin("alpha", 0.0, 1.0)],
        "clipped-optimal" => {
            let fixed = vec![("desired", "\"lqr\"")];
            return Ok((
                vec![
                    log("lqr.q_body_velocity", 1.0, 1e6),
                    log("lqr.q_body_acc", 1e-3, 1e3),
                    log("lqr.q_stroke", 1.0, 1e7),
                    log("lqr.r_force", 1e-12, 1e-4),
                ],
                fixed,
            ));
        }
        "pi" => vec![log("kp", C_LO, C_HI), log("ki", 1e3, 1e7)],
        "pid" => vec![
            log("kp", C_LO, C_HI),
            log("ki", 1e3, 1e7),
            log("kd", 10.0, 1e5),
        ],
        "fuzzy" => vec![
            log("v_s", 1e-3, 1.0),
            log("v_r", 1e-3, 1.0),
            lin("gain", 0.05, 1.0),
        ],
        other => bail!(
            "unknown law {other:?} (known: {})",
            STRATEGY_NAMES.join(", ")
        ),
    };
    Ok((g, vec![]))
}

/// The default value of `key` in law `law` (levels given in A or V resolved with the
/// default command map to the normalised command).
pub fn default_of(law: &str, key: &str) -> anyhow::Result<f64> {
    let cfg = StrategyConfig::defaults(law)?;
    let mut v = serde_json::to_value(&cfg)?;
    for seg in key.split('.') {
        v = v
            .get(seg)
            .cloned()
            .with_context(|| format!("law {law}: no default for {key:?}"))?;
    }
    if let Some(x) = v.as_f64() {
        return Ok(x);
    }
    let level: CommandValue =
        serde_json::from_value(v).with_context(|| format!("law {law}: {key:?} is not a number"))?;
    Ok(CommandMap::default().resolve(level))
}

impl Gain {
    /// Coordinate u in [0, 1] of `value`.
    pub fn to_u(self, value: f64) -> f64 {
        let v = value.clamp(self.lo, self.hi);
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Value of coordinate `u` (clamped to [0, 1]).
    pub fn value(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// How far `u` lies outside the unit box (the bound penalty).
pub fn outside(u: &[f64]) -> f64 {
    u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum()
}

/// `--set` overrides of the controller for `values` (plus the fixed keys).
pub fn sets(gains: &[Gain], values: &[f64], fixed: &[(&str, &str)]) -> Vec<String> {
    let mut s: Vec<String> = fixed
        .iter()
        .map(|(k, v)| format!("controller.{k}={v}"))
        .collect();
    for (g, v) in gains.iter().zip(values) {
        s.push(format!("controller.{}={v:?}", g.key));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_law_has_gains_with_defaults_inside_their_bounds() {
        for law in STRATEGY_NAMES {
            let (gains, _) = gains_of(law).unwrap();
            for g in gains {
                let d = default_of(law, g.key).unwrap();
                assert!(d >= g.lo && d <= g.hi, "{law}.{}: {d}", g.key);
                assert!((g.value(g.to_u(d)) - d).abs() <= 1e-9 * d.abs().max(1.0));
            }
        }
        assert!(gains_of("magic")
            .unwrap_err()
            .to_string()
            .contains("unknown law"));
        assert_eq!(outside(&[0.5, 1.25, -0.5]), 0.75);
    }
}
