//! The one place where the normalised damper command meets volts and amperes: part of
//! the wire contract (docs/damper-and-control.md §1.3, docs/cosim-protocol.md §4).
//!
//! Controllers and messages carry one normalised command `c` in [0, 1] per damper
//! ([`crate::DamperCommand`]). The Spencer model is driven in volts, `v = v_max c`
//! (0-2.25 V, Spencer et al. 1997); currents are reported as `i = i_max c`, which is a
//! linear current driver `i = (i_max / v_max) v` (docs/damper-and-control.md §1.3,
//! option b). A controller resolves its levels (`"0.25A"`, `"1.5V"`) with a map and the
//! damper turns the number back into volts with its own, so the two must be the same map:
//! the launch planner refuses a file where a controller's map and a damper's differ.
//!
//! **Choice of `i_max` = 3 A.** The target paper trains its ANFIS on 0-3 A and quotes its
//! levels in amperes (Sa-L 0.25 A, Sa-H 1 A, Fig. 15 at 0.25 / 0.75 / 1.25 A). Mapping 3 A
//! onto Spencer's 2.25 V makes the paper's whole current range span the model's whole
//! input range, so every current the paper uses is inside [0, 1] and distinct:
//! Sa-L = 0.0833 (0.1875 V), Sa-H = 0.333 (0.75 V), Fig. 15 = 0.0833 / 0.25 / 0.417.
//! (A Lord RD-1005 is rated 1 A continuous / 2 A intermittent, so 3 A is the paper's
//! range rather than a real coil rating; set `i_max = 2.0` to follow the RD-1005 and the
//! RD-3002 driver's 0-2 A instead.)

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// Target paper's passive-low current, Sa-L [A].
pub const SA_L_AMPS: f64 = 0.25;
/// Target paper's passive-high current, Sa-H [A].
pub const SA_H_AMPS: f64 = 1.0;

/// A command map or a command text that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// A map end is zero, negative or not finite.
    #[error("command map needs v_max > 0 and i_max > 0, got v_max = {v_max} V, i_max = {i_max} A")]
    Map {
        /// Voltage at command 1 [V].
        v_max: f64,
        /// Current at command 1 [A].
        i_max: f64,
    },
    /// A command such as `0.25A`, `1.5V` or `0.5` could not be read or is out of range.
    #[error("bad damper command {text:?}: {reason}")]
    Text {
        /// The text given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// Linear map between the normalised command and volts / amperes.
///
/// `Default` is v_max = 2.25 V (Spencer et al. 1997), i_max = 3 A (the target paper's
/// training range; module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommandMap {
    /// Voltage at command 1 [V] (Spencer 1997: 2.25 V).
    pub v_max: f64,
    /// Current at command 1 [A] (3 A: the target paper's training range; see module docs).
    pub i_max: f64,
}

impl Default for CommandMap {
    fn default() -> Self {
        Self {
            v_max: 2.25,
            i_max: 3.0,
        }
    }
}

impl CommandMap {
    /// Checks both ends are finite and positive.
    pub fn validate(&self) -> Result<(), CommandError> {
        if !(self.v_max.is_finite()
            && self.v_max > 0.0
            && self.i_max.is_finite()
            && self.i_max > 0.0)
        {
            return Err(CommandError::Map {
                v_max: self.v_max,
                i_max: self.i_max,
            });
        }
        Ok(())
    }
    /// Volts for a normalised command [-] -> [V].
    #[inline]
    pub fn command_to_volts(&self, c: f64) -> f64 {
        self.v_max * c
    }
    /// Amperes for a normalised command [-] -> [A].
    #[inline]
    pub fn command_to_amps(&self, c: f64) -> f64 {
        self.i_max * c
    }
    /// Normalised command for a current [A] -> [-].
    #[inline]
    pub fn amps_to_command(&self, i: f64) -> f64 {
        i / self.i_max
    }
    /// Normalised command for a voltage [V] -> [-].
    #[inline]
    pub fn volts_to_command(&self, v: f64) -> f64 {
        v / self.v_max
    }
    /// Normalised command of a [`CommandValue`] (not clamped).
    pub fn resolve(&self, c: CommandValue) -> f64 {
        match c {
            CommandValue::Normalised(c) => c,
            CommandValue::Volts(v) => self.volts_to_command(v),
            CommandValue::Amps(i) => self.amps_to_command(i),
        }
    }
    /// Sa-L (0.25 A) as a normalised command.
    pub fn sa_low(&self) -> f64 {
        self.amps_to_command(SA_L_AMPS)
    }
    /// Sa-H (1 A) as a normalised command.
    pub fn sa_high(&self) -> f64 {
        self.amps_to_command(SA_H_AMPS)
    }
}

impl fmt::Display for CommandMap {
    /// `v_max = 2.25 V, i_max = 3 A`: both ends, as errors name them.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "v_max = {} V, i_max = {} A", self.v_max, self.i_max)
    }
}

/// A command given by a user: normalised, in volts or in amperes.
///
/// Text forms: `0.5` (normalised), `1.5V` / `1.5 V` (volts), `0.25A` / `250mA` (amperes).
/// In serde (launch files) a number is normalised and a string is parsed as above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CommandValue {
    /// Normalised command [-].
    Normalised(f64),
    /// Voltage to the current driver [V].
    Volts(f64),
    /// Coil current [A].
    Amps(f64),
}

impl Default for CommandValue {
    /// Sa-L, 0.25 A: the passive-low level, the default fail-safe command.
    fn default() -> Self {
        CommandValue::Amps(SA_L_AMPS)
    }
}

impl fmt::Display for CommandValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandValue::Normalised(c) => write!(f, "{c}"),
            CommandValue::Volts(v) => write!(f, "{v} V"),
            CommandValue::Amps(i) => write!(f, "{i} A"),
        }
    }
}

impl FromStr for CommandValue {
    type Err = CommandError;
    fn from_str(text: &str) -> Result<Self, CommandError> {
        let t = text.trim();
        let bad = |reason: &str| CommandError::Text {
            text: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (num, unit) = if let Some(n) = t.strip_suffix("mA").or_else(|| t.strip_suffix("ma")) {
            (n, "mA")
        } else if let Some(n) = t.strip_suffix(['A', 'a']) {
            (n, "A")
        } else if let Some(n) = t.strip_suffix(['V', 'v']) {
            (n, "V")
        } else {
            (t, "")
        };
        let v: f64 = num.trim().parse().map_err(|_| {
            bad("expected a number, optionally followed by V, A or mA (e.g. 0.5, 1.5V, 0.25A)")
        })?;
        if !v.is_finite() {
            return Err(bad("the value must be finite"));
        }
        if v < 0.0 {
            return Err(bad("the value must not be negative"));
        }
        Ok(match unit {
            "mA" => CommandValue::Amps(v * 1e-3),
            "A" => CommandValue::Amps(v),
            "V" => CommandValue::Volts(v),
            _ => CommandValue::Normalised(v),
        })
    }
}

/// Parses a comma-separated command list such as `0.25A,0.75A,1.25A` or `0V, 0.75V` or
/// `0,0.5,1` (units may be mixed).
pub fn parse_command_list(text: &str) -> Result<Vec<CommandValue>, CommandError> {
    let items: Vec<&str> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if items.is_empty() {
        return Err(CommandError::Text {
            text: text.to_owned(),
            reason: "no command given".to_owned(),
        });
    }
    items.into_iter().map(str::parse).collect()
}

impl Serialize for CommandValue {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            CommandValue::Normalised(c) => s.serialize_f64(*c),
            CommandValue::Volts(v) => s.serialize_str(&format!("{v}V")),
            CommandValue::Amps(i) => s.serialize_str(&format!("{i}A")),
        }
    }
}

impl<'de> Deserialize<'de> for CommandValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = CommandValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a normalised command number or a string such as \"0.25A\" or \"1.5V\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<CommandValue, E> {
                Ok(CommandValue::Normalised(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<CommandValue, E> {
                Ok(CommandValue::Normalised(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<CommandValue, E> {
                Ok(CommandValue::Normalised(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<CommandValue, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_levels() {
        let m = CommandMap::default();
        assert!((m.sa_low() - 0.25 / 3.0).abs() < 1e-15);
        assert!((m.command_to_volts(m.sa_low()) - 0.1875).abs() < 1e-12);
        assert!((m.command_to_volts(m.sa_high()) - 0.75).abs() < 1e-12);
        assert!((m.command_to_amps(m.amps_to_command(1.25)) - 1.25).abs() < 1e-12);
        assert_eq!(m.command_to_volts(1.0), 2.25);
        assert_eq!(m.resolve(CommandValue::Volts(2.25)), 1.0);
    }

    #[test]
    fn validate_names_both_ends_and_display_matches() {
        assert!(CommandMap::default().validate().is_ok());
        for (v_max, i_max) in [
            (0.0, 3.0),
            (2.25, -1.0),
            (f64::NAN, 3.0),
            (2.25, f64::INFINITY),
        ] {
            let e = CommandMap { v_max, i_max }.validate().unwrap_err();
            assert!(matches!(e, CommandError::Map { .. }), "{e}");
        }
        let e = CommandMap {
            v_max: 0.0,
            i_max: 3.0,
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("v_max = 0 V") && e.contains("i_max = 3 A"),
            "{e}"
        );
        assert_eq!(
            CommandMap {
                v_max: 2.25,
                i_max: 2.0
            }
            .to_string(),
            "v_max = 2.25 V, i_max = 2 A"
        );
    }

    #[test]
    fn parses_units() {
        let l = parse_command_list("0.25A, 0.75 A,1.25a").unwrap();
        assert_eq!(
            l,
            vec![
                CommandValue::Amps(0.25),
                CommandValue::Amps(0.75),
                CommandValue::Amps(1.25)
            ]
        );
        assert_eq!(
            parse_command_list("0V,0.75V").unwrap(),
            vec![CommandValue::Volts(0.0), CommandValue::Volts(0.75)]
        );
        assert_eq!(
            parse_command_list("0.5").unwrap(),
            vec![CommandValue::Normalised(0.5)]
        );
        assert_eq!(
            "250mA".parse::<CommandValue>().unwrap(),
            CommandValue::Amps(0.25)
        );
        for bad in ["", "x", "1.5W", "-1", "NaNV", "inf"] {
            assert!(parse_command_list(bad).is_err(), "{bad}");
        }
        let e = parse_command_list("0.2Q").unwrap_err().to_string();
        assert!(e.contains("0.2Q") && e.contains("0.25A"), "{e}");
    }

    #[test]
    fn serde_number_or_string() {
        let v: Vec<CommandValue> = serde_json::from_str(r#"[0.1, "0.25A", "1.5V", 1]"#).unwrap();
        assert_eq!(
            v,
            vec![
                CommandValue::Normalised(0.1),
                CommandValue::Amps(0.25),
                CommandValue::Volts(1.5),
                CommandValue::Normalised(1.0)
            ]
        );
        assert_eq!(
            serde_json::to_string(&v).unwrap(),
            r#"[0.1,"0.25A","1.5V",1.0]"#
        );
        assert!(serde_json::from_str::<CommandValue>(r#""bad""#).is_err());
        let m: CommandMap = serde_json::from_str(r#"{"i_max": 2.0}"#).unwrap();
        assert_eq!(
            m,
            CommandMap {
                v_max: 2.25,
                i_max: 2.0
            }
        );
        assert!(serde_json::from_str::<CommandMap>(r#"{"imax": 2.0}"#).is_err());
    }
}
