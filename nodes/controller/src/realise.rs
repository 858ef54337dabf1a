//! How a desired damper force becomes a command: the laws that compute a force
//! (skyhook-continuous, groundhook, hybrid, PI, PID) hand it to a [`Realiser`].
//!
//! * `clipped`: Dyke, Spencer, Sain & Carlson (1996), `c = H((F_d − f) f)` with the
//!   measured force f (target paper Eq. 26-27): full command while f has F_d's sign and
//!   is smaller, else 0; at f = 0 the command is 0 (docs/damper-and-control.md §2.1).
//! * `modified-clipped` (default): Yoshida & Dyke (2004), `c = clip(|F_d|/f_max) · H((F_d − f) f)`:
//!   the same switch with a level proportional to the demand, no bang-bang chattering.
//! * `inverse-anfis`: `c = clip(ANFIS_inv(x, x', F_d))` when `F_d x' > 0`, else 0
//!   ([`InverseModel`]); needs no force measurement.
//!
//! All three need the sign convention of `DamperForce`: F_d is the force resisting
//! extension (tension positive), so a semi-active damper can deliver it only when
//! F_d · x' > 0.

use crate::corner::{clip01, Corner};
use crate::inverse::InverseModel;
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Default force scale of `modified-clipped`: about the rail-size MR damper's force at full
/// command and 0.1-0.2 m/s (S = 6) [N].
pub const DEFAULT_F_MAX: f64 = 8000.0;

/// Which realisation a force law uses (`realise = "..."` in the controller config).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Realisation {
    /// Dyke's clipped-optimal switch (on/off).
    Clipped,
    /// Yoshida & Dyke's modified clipped-optimal law (continuous level).
    #[default]
    ModifiedClipped,
    /// The inverse ANFIS damper model.
    InverseAnfis,
}

/// Defines a force law's `Params`: its own gains (name, type, default, doc) followed by
/// the keys every realised law has, `realise`, `f_max` [N] and `model`, each optional,
/// unknown keys refused; and `Params::realiser`, which builds the realisation. One macro, so
/// the five realised laws (skyhook-continuous, groundhook, hybrid, PI, PID) share these keys
/// and their defaults instead of repeating them.
macro_rules! realised_params {
    ($law:literal, $($(#[$doc:meta])* $gain:ident: $ty:ty = $default:expr,)+) => {
        #[doc = concat!("`", $law, "`'s parameters: the keys of the controller's config with `strategy = \"", $law, "\"`, each optional (the defaults below), unknown keys refused.")]
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Params {
            $($(#[$doc])* pub $gain: $ty,)+
            /// Realisation of the desired force as a command ([`crate::realise`]).
            pub realise: $crate::realise::Realisation,
            /// Modified clipped force scale, and the PI/PID saturation force [N]
            /// ([`crate::realise::DEFAULT_F_MAX`]).
            pub f_max: f64,
            /// Inverse model file for `realise = "inverse-anfis"` (default: the shipped model).
            pub model: Option<std::path::PathBuf>,
        }

        impl Default for Params {
            fn default() -> Self {
                Self {
                    $($gain: $default,)+
                    realise: $crate::realise::Realisation::default(),
                    f_max: $crate::realise::DEFAULT_F_MAX,
                    model: None,
                }
            }
        }

        impl Params {
            /// The realisation these parameters select (reads the inverse model file for
            /// `inverse-anfis`).
            pub fn realiser(&self) -> Result<$crate::realise::Realiser, railcosim_runtime::NodeError> {
                $crate::realise::Realiser::new(self.realise, self.f_max, self.model.as_deref())
            }
        }
    };
}
pub(crate) use realised_params;

/// A built realisation.
#[derive(Debug, Clone)]
pub enum Realiser {
    /// Dyke's switch.
    Clipped,
    /// Yoshida & Dyke with 1/f_max [1/N].
    ModifiedClipped {
        /// 1 / f_max [1/N].
        inv_f_max: f64,
    },
    /// Inverse model.
    Inverse(Box<InverseModel>),
}

impl Realiser {
    /// Builds `kind` with force scale `f_max` [N] (modified clipped) and the inverse model at
    /// `model` (default: the shipped one; only read for `inverse-anfis`).
    pub fn new(kind: Realisation, f_max: f64, model: Option<&Path>) -> Result<Self, NodeError> {
        Ok(match kind {
            Realisation::Clipped => Realiser::Clipped,
            Realisation::ModifiedClipped => {
                if !(f_max.is_finite() && f_max > 0.0) {
                    return Err(NodeError::Config(format!(
                        "f_max must be > 0 N, got {f_max}"
                    )));
                }
                Realiser::ModifiedClipped {
                    inv_f_max: 1.0 / f_max,
                }
            }
            Realisation::InverseAnfis => {
                Realiser::Inverse(Box::new(InverseModel::shipped_or(model)?))
            }
        })
    }

    /// Command [-] for the desired force `fd` [N] at corner `c`.
    #[inline]
    pub fn command(&mut self, fd: f64, c: &Corner) -> f64 {
        match self {
            Realiser::Clipped => dyke(fd, c.force),
            Realiser::ModifiedClipped { inv_f_max } => {
                clip01(fd.abs() * *inv_f_max) * dyke(fd, c.force)
            }
            Realiser::Inverse(m) => m.command(c.x, c.xd, fd),
        }
    }
}

/// Dyke's switch `H((fd − f) f)` [-]: 1 when the measured force `f` has the sign of `fd`
/// and a smaller magnitude, else 0.
#[inline]
pub fn dyke(fd: f64, f: f64) -> f64 {
    if (fd - f) * f > 0.0 {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(x: f64, xd: f64, force: f64) -> Corner {
        Corner {
            x,
            xd,
            force,
            ..Default::default()
        }
    }

    #[test]
    fn dyke_cases_of_eq_27() {
        // Same sign and |f| < |fd|: full command.
        assert_eq!(dyke(1000.0, 400.0), 1.0);
        assert_eq!(dyke(-1000.0, -400.0), 1.0);
        // Already above the demand, or the wrong sign, or no force yet: zero.
        assert_eq!(dyke(1000.0, 1400.0), 0.0);
        assert_eq!(dyke(-1000.0, 300.0), 0.0);
        assert_eq!(dyke(1000.0, 0.0), 0.0);
    }

    #[test]
    fn modified_clipped_scales_with_the_demand() {
        let mut r = Realiser::new(Realisation::ModifiedClipped, 8000.0, None).unwrap();
        let c = corner(0.0, 0.1, 500.0);
        assert!((r.command(2000.0, &c) - 0.25).abs() < 1e-15);
        assert_eq!(r.command(16_000.0, &c), 1.0);
        assert_eq!(r.command(300.0, &c), 0.0, "demand below the measured force");
        assert!(Realiser::new(Realisation::ModifiedClipped, 0.0, None).is_err());
    }

    #[test]
    fn inverse_realisation_uses_the_feasibility_switch() {
        let mut r = Realiser::new(Realisation::InverseAnfis, DEFAULT_F_MAX, None).unwrap();
        assert_eq!(r.command(-3000.0, &corner(0.0, 0.1, 0.0)), 0.0);
        assert!(r.command(5000.0, &corner(0.0, 0.1, 0.0)) > 0.0);
    }

    #[test]
    fn names_in_launch_files() {
        let r: Realisation = serde_json::from_str("\"inverse-anfis\"").unwrap();
        assert_eq!(r, Realisation::InverseAnfis);
        assert!(serde_json::from_str::<Realisation>("\"inverse\"").is_err());
    }
}
