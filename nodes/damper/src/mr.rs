//! One MR damper as the vehicle uses it: the scaled Spencer model, its integrator, the
//! command map and the static-preload policy, configured from a launch file.
//!
//! **Default scale S = 6.** The passive secondary vertical damper it replaces gives
//! 1.50 / 2.97 / 5.73 / 8.11 kN at 0.05 / 0.1 / 0.2 / 0.3 m/s (11.45 kN sine law, 30 kN s/m).
//! The Spencer damper at S = 1 (peak force over a sinusoidal stroke at that peak
//! velocity, 1-5 Hz, preload removed) gives 0.18-0.19 / 0.28-0.29 / 0.48-0.50 / 0.67-0.71 kN
//! at 0 V and 1.13 / 1.26 / 1.52-1.54 / 1.79-1.81 kN at 2.25 V. The MR range brackets the
//! passive force at every one of these velocities only for 4.5 ≤ S ≤ 7.9 (upper bound
//! from 0.05 m/s at 0 V, lower bound from 0.3 m/s at 2.25 V). S = 6 sits in the middle
//! of that interval: at 0 V the damper is softer than the passive one from 0.05 to
//! 0.3 m/s (1.1 vs 1.5 kN at 0.05 m/s) and at 2.25 V it is stiffer (10.7 vs 8.1 kN at
//! 0.3 m/s; 9.7 kN at 0.24 m/s, close to the passive 11.45 kN plateau). The spec's
//! S = 13-15 (20-25 kN at 0.24 m/s) would make the 0 V damper stiffer than the passive one
//! below about 0.1 m/s, where most secondary strokes are, so a semi-active strategy
//! could never be softer than passive there; docs/vehicle-model.md §3.7 suggests S = 5-7.

use crate::error::DamperError;
use crate::integrate::{Integrator, Motion, Scheme, TickPlan};
use crate::spencer::{SpencerParams, SpencerState};
use railcosim_msgs::command_map::CommandMap;
use serde::{Deserialize, Serialize};

/// Default force scale S of the rail-size MR damper (see the module docs).
pub const DEFAULT_SCALE: f64 = 6.0;

/// What to do with the accumulator's static force k1 (0 − x0) (see
/// [`crate::spencer`], "Static preload").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StaticPreload {
    /// Subtract k1 (0 − x0) (+71.5 N × S): zero force at rest, static equilibrium of the
    /// vehicle unchanged (default for the vehicle).
    #[default]
    Remove,
    /// Keep Spencer's force as published (the golden values of docs/damper-and-control.md §1.2).
    Include,
}

/// MR damper model of a launch file (`model = "mr"` in the damper table).
///
/// TOML keys (all optional): `scale`, `scheme` (`"exponential"` | `"rk4"`), `substep_us`,
/// `static_preload` (`"remove"` | `"include"`), a `params` table with any of the
/// [`SpencerParams`] keys (`c0a`, `c0b`, `k0`, `c1a`, `c1b`, `k1`, `x0`, `alpha_a`,
/// `alpha_b`, `gamma`, `beta`, `A`, `n`, `eta`; unscaled, SI) and a `command_map` table
/// (`v_max`, `i_max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MrConfig {
    /// Force scale S applied to Spencer's force coefficients (exact scaling) [-].
    pub scale: f64,
    /// Integration scheme of the Bouc-Wen state.
    pub scheme: Scheme,
    /// Largest integration sub-step [µs]; `None`: 250 (exponential) or 50 (rk4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substep_us: Option<f64>,
    /// Static preload policy.
    pub static_preload: StaticPreload,
    /// Unscaled model parameters (Spencer 1997 by default).
    pub params: SpencerParams,
    /// Command to volts / amperes.
    pub command_map: CommandMap,
}

impl Default for MrConfig {
    fn default() -> Self {
        Self {
            scale: DEFAULT_SCALE,
            scheme: Scheme::default(),
            substep_us: None,
            static_preload: StaticPreload::default(),
            params: SpencerParams::default(),
            command_map: CommandMap::default(),
        }
    }
}

impl MrConfig {
    /// Spencer's laboratory damper as published: S = 1, static preload included.
    pub fn spencer_1997() -> Self {
        Self {
            scale: 1.0,
            static_preload: StaticPreload::Include,
            ..Self::default()
        }
    }

    /// Sub-step actually used [µs].
    pub fn substep_us(&self) -> f64 {
        self.substep_us.unwrap_or(self.scheme.default_substep_us())
    }
}

/// A configured MR damper: maps a normalised command to volts, integrates the state and
/// gives the force.
///
/// ```
/// use railcosim_damper::{Cubic, MrConfig, MrDamper};
/// let damper = MrDamper::new(&MrConfig::spencer_1997()).unwrap();
/// let dt = 1e-3; // 1 ms ticks
/// let plan = damper.plan(dt);
/// let mut state = damper.initial_state(1.0);
/// let w = 2.0 * std::f64::consts::PI * 2.5; // 2.5 Hz, 15 mm
/// let mut fmax = f64::MIN;
/// for k in 0..2000 {
///     let t = k as f64 * dt;
///     let stroke = |tau: f64| (0.015 * (w * (t + tau)).sin(), 0.015 * w * (w * (t + tau)).cos());
///     damper.advance(&plan, &mut state, 1.0, &stroke);
///     let (x, v) = stroke(dt);
///     fmax = fmax.max(damper.force(&state, x, v));
/// }
/// assert!((fmax - 1547.4).abs() < 2.0); // docs/damper-and-control.md §1.2, 2.25 V
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MrDamper {
    integ: Integrator,
    map: CommandMap,
    offset: f64,
}

impl MrDamper {
    /// Builds the damper; checks every value.
    pub fn new(cfg: &MrConfig) -> Result<Self, DamperError> {
        if !(cfg.scale.is_finite() && cfg.scale > 0.0) {
            return Err(DamperError::Config(format!(
                "scale must be positive, got {}",
                cfg.scale
            )));
        }
        cfg.command_map
            .validate()
            .map_err(|e| DamperError::Config(e.to_string()))?;
        let params = cfg.params.scaled(cfg.scale);
        let integ = Integrator::new(params, cfg.scheme, cfg.substep_us())?;
        let offset = match cfg.static_preload {
            StaticPreload::Remove => -params.static_preload(),
            StaticPreload::Include => 0.0,
        };
        Ok(Self {
            integ,
            map: cfg.command_map,
            offset,
        })
    }

    /// Sub-step constants for ticks of `dt` [s].
    pub fn plan(&self, dt: f64) -> TickPlan {
        self.integ.plan(dt)
    }

    /// The rest state under a constant normalised `command` (u = v).
    pub fn initial_state(&self, command: f64) -> SpencerState {
        SpencerState {
            u: self.map.command_to_volts(command),
            ..Default::default()
        }
    }

    /// Advances `s` across one tick with normalised `command` [-] held and relative motion
    /// `m` (τ from the tick start) [m, m/s].
    #[inline]
    pub fn advance<M: Motion>(&self, plan: &TickPlan, s: &mut SpencerState, command: f64, m: &M) {
        self.integ
            .advance(plan, s, self.map.command_to_volts(command), m);
    }

    /// Force at stroke `x` [m] and stroke rate `xd` [m/s], tension positive [N], with the
    /// static preload removed or kept as configured.
    #[inline]
    pub fn force(&self, s: &SpencerState, x: f64, xd: f64) -> f64 {
        self.integ.params.force(s, x, xd) + self.offset
    }

    /// The scaled parameters.
    pub fn params(&self) -> &SpencerParams {
        &self.integ.params
    }

    /// The command map.
    pub fn command_map(&self) -> &CommandMap {
        &self.map
    }

    /// The integrator.
    pub fn integrator(&self) -> &Integrator {
        &self.integ
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_and_checks() {
        let c = MrConfig::default();
        assert_eq!((c.scale, c.substep_us()), (6.0, 250.0));
        let d = MrDamper::new(&c).unwrap();
        let rest = d.initial_state(0.5);
        assert!(
            d.force(&rest, 0.0, 0.0).abs() < 1e-9,
            "preload removed: zero at rest"
        );
        let s1 = MrDamper::new(&MrConfig::spencer_1997()).unwrap();
        assert!((s1.force(&rest, 0.0, 0.0) + 71.5).abs() < 1e-9);
        for bad in [
            MrConfig { scale: 0.0, ..c },
            MrConfig {
                substep_us: Some(250.0),
                scheme: Scheme::Rk4,
                ..c
            },
            MrConfig {
                substep_us: Some(-1.0),
                ..c
            },
            MrConfig {
                params: SpencerParams { n: 1.5, ..c.params },
                ..c
            },
            MrConfig {
                command_map: CommandMap {
                    v_max: 0.0,
                    i_max: 3.0,
                },
                ..c
            },
        ] {
            assert!(MrDamper::new(&bad).is_err(), "{bad:?}");
        }
        // n = 1.5 works with RK4.
        let rk = MrConfig {
            params: SpencerParams { n: 1.5, ..c.params },
            scheme: Scheme::Rk4,
            ..c
        };
        assert!(MrDamper::new(&rk).is_ok());
    }

    #[test]
    fn plan_splits_the_tick() {
        let d = MrDamper::new(&MrConfig::default()).unwrap();
        let p = d.plan(1e-3);
        assert_eq!(p.substeps, 4);
        assert!((p.h - 2.5e-4).abs() < 1e-18);
        assert_eq!(d.plan(1e-4).substeps, 1);
        assert_eq!(d.plan(1.1e-3).substeps, 5);
    }
}
