//! Save and load a model as human-readable JSON.
//!
//! Format version 1 (all numbers in the inputs' and output's own units):
//!
//! ```json
//! {
//!   "format": "railcosim-anfis",
//!   "version": 1,
//!   "model": "sugeno1-gbell-grid-prod",
//!   "rule_order": "last-input-fastest",
//!   "inputs": [
//!     { "name": "x1", "min": 0.0, "max": 1.0,
//!       "mfs": [ { "a": 0.5, "b": 2.0, "c": 0.0 }, { "a": 0.5, "b": 2.0, "c": 1.0 } ] }
//!   ],
//!   "output": { "name": "y", "consequents": [ [0.0, 0.0], [0.0, 0.0] ] }
//! }
//! ```
//!
//! `mfs` are generalized bells `μ = 1/(1 + |(x − c)/a|^(2b))`; `consequents[i]` is
//! `[p_i1, …, p_in, r_i]` for rule `i` (last input varying fastest); `min`/`max` are the
//! input ranges seen at initialisation and in training. Numbers are written in shortest
//! round-trip form and read back exactly, so a save/load round trip evaluates
//! bit-identically.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{AnfisError, Result};
use crate::membership::GBell;
use crate::model::{check_ranges, Anfis, InputRange};

/// Value of the `format` field.
pub const FORMAT_NAME: &str = "railcosim-anfis";
/// Version written by this build, and the only one it reads.
pub const FORMAT_VERSION: u32 = 1;
const MODEL_KIND: &str = "sugeno1-gbell-grid-prod";
const RULE_ORDER: &str = "last-input-fastest";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    model: String,
    rule_order: String,
    inputs: Vec<InputEntry>,
    output: OutputEntry,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InputEntry {
    name: String,
    min: f64,
    max: f64,
    mfs: Vec<GBell>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputEntry {
    name: String,
    consequents: Vec<Vec<f64>>,
}

/// Only the identification fields, read first so a foreign or newer file gets a clear
/// error instead of a field-by-field complaint.
#[derive(Deserialize)]
struct Header {
    format: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

impl Anfis {
    /// The model as pretty-printed JSON (format above).
    ///
    /// # Errors
    /// [`AnfisError::Json`] only if serialisation fails, which a validated model cannot
    /// cause.
    pub fn to_json(&self) -> Result<String> {
        let file = ModelFile {
            format: FORMAT_NAME.to_owned(),
            version: FORMAT_VERSION,
            model: MODEL_KIND.to_owned(),
            rule_order: RULE_ORDER.to_owned(),
            inputs: (0..self.n_inputs)
                .map(|j| InputEntry {
                    name: self.input_names[j].clone(),
                    min: self.ranges[j].min,
                    max: self.ranges[j].max,
                    mfs: self
                        .memberships(j)
                        .map(<[GBell]>::to_vec)
                        .unwrap_or_default(),
                })
                .collect(),
            output: OutputEntry {
                name: self.output_name.clone(),
                consequents: self
                    .consequents
                    .chunks_exact(self.n_inputs + 1)
                    .map(<[f64]>::to_vec)
                    .collect(),
            },
        };
        Ok(serde_json::to_string_pretty(&file)?)
    }

    /// Parses and validates a model from JSON text.
    ///
    /// # Errors
    /// [`AnfisError::Json`] (with line and column) for malformed JSON, missing or unknown
    /// fields and wrong types; [`AnfisError::WrongFormat`], [`AnfisError::UnsupportedVersion`];
    /// dimension errors ([`AnfisError::ConsequentCount`], [`AnfisError::ConsequentLength`],
    /// [`AnfisError::NoMembershipFunctions`], …) and [`AnfisError::InvalidParameter`] with
    /// the JSON path of the bad value.
    pub fn from_json(text: &str) -> Result<Self> {
        let header: Header = serde_json::from_str(text)?;
        match header.format.as_ref().and_then(|v| v.as_str()) {
            Some(FORMAT_NAME) => {}
            _ => {
                return Err(AnfisError::WrongFormat {
                    found: header
                        .format
                        .map_or_else(|| "<missing>".to_owned(), |v| v.to_string()),
                    expected: FORMAT_NAME,
                })
            }
        }
        match header.version.as_ref().and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(FORMAT_VERSION) => {}
            _ => {
                return Err(AnfisError::UnsupportedVersion {
                    found: header
                        .version
                        .map_or_else(|| "<missing>".to_owned(), |v| v.to_string()),
                    supported: FORMAT_VERSION,
                })
            }
        }
        let file: ModelFile = serde_json::from_str(text)?;
        if file.model != MODEL_KIND {
            return Err(AnfisError::InvalidParameter {
                path: "model".to_owned(),
                reason: format!("{:?} is not supported, expected {MODEL_KIND:?}", file.model),
            });
        }
        if file.rule_order != RULE_ORDER {
            return Err(AnfisError::InvalidParameter {
                path: "rule_order".to_owned(),
                reason: format!(
                    "{:?} is not supported, expected {RULE_ORDER:?}",
                    file.rule_order
                ),
            });
        }
        let ranges: Vec<InputRange> = file
            .inputs
            .iter()
            .map(|i| InputRange {
                min: i.min,
                max: i.max,
            })
            .collect();
        check_ranges(&ranges)?;
        let names: Vec<String> = file.inputs.iter().map(|i| i.name.clone()).collect();
        let mfs = file.inputs.into_iter().map(|i| i.mfs).collect();
        let mut model = Anfis::from_parts(mfs, file.output.consequents)?;
        model.set_input_names(&names)?;
        model.set_output_name(&file.output.name)?;
        model.ranges = ranges;
        Ok(model)
    }

    /// [`Anfis::from_json`], also checking that the model has `n_inputs` inputs.
    ///
    /// # Errors
    /// As [`Anfis::from_json`], plus [`AnfisError::InputCountMismatch`].
    pub fn from_json_expecting(text: &str, n_inputs: usize) -> Result<Self> {
        let model = Self::from_json(text)?;
        if model.n_inputs != n_inputs {
            return Err(AnfisError::InputCountMismatch {
                context: "model file",
                expected: n_inputs,
                found: model.n_inputs,
            });
        }
        Ok(model)
    }

    /// Writes [`Anfis::to_json`] to `path`.
    ///
    /// # Errors
    /// [`AnfisError::Io`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let mut text = self.to_json()?;
        text.push('\n');
        std::fs::write(path, text).map_err(|source| AnfisError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a model file.
    ///
    /// # Errors
    /// [`AnfisError::Io`], or [`AnfisError::InFile`] wrapping a [`Anfis::from_json`] error.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::load_impl(path.as_ref(), None)
    }

    /// Reads a model file and checks that it has `n_inputs` inputs.
    ///
    /// # Errors
    /// As [`Anfis::load`]; an input count mismatch is wrapped in [`AnfisError::InFile`].
    pub fn load_expecting(path: impl AsRef<Path>, n_inputs: usize) -> Result<Self> {
        Self::load_impl(path.as_ref(), Some(n_inputs))
    }

    fn load_impl(path: &Path, n_inputs: Option<usize>) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| AnfisError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let parsed = match n_inputs {
            Some(n) => Self::from_json_expecting(&text, n),
            None => Self::from_json(&text),
        };
        parsed.map_err(|e| AnfisError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }
}
