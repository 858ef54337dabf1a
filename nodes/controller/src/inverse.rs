//! The inverse ANFIS damper model (x, x', F_desired -> command) that Sa-C and the
//! `inverse-anfis` realisation use (docs/anfis.md §2.3).
//!
//! The project ships a model trained by `railcosim anfis identify-damper` on the rail-scale
//! damper (S = `railcosim_damper::DEFAULT_SCALE`, static preload removed, the damper node's
//! default): `data/inverse-mr.json`, compiled in with `include_str!`, so launch files can use
//! Sa-C without training first. A test regenerates it from its seed and compares.

use crate::corner::clip01;
use railcosim_anfis::{Anfis, EvalScratch};
use railcosim_runtime::NodeError;
use std::path::Path;
use std::sync::OnceLock;

/// The shipped inverse model file (railcosim-anfis JSON, version 1).
pub const SHIPPED_INVERSE_JSON: &str = include_str!("../data/inverse-mr.json");

/// Seed the shipped model was trained from (`identify-damper --seed`).
pub const SHIPPED_SEED: u64 = 1;

/// Epochs the shipped model was trained for (`identify-damper --epochs`).
pub const SHIPPED_EPOCHS: usize = 50;

/// The shipped model, parsed once.
fn shipped_model() -> Result<&'static Anfis, NodeError> {
    static MODEL: OnceLock<Result<Anfis, String>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            Anfis::from_json_expecting(SHIPPED_INVERSE_JSON, 3).map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| NodeError::Config(format!("the shipped inverse model is unusable: {e}")))
}

/// An inverse damper model ready to evaluate: inputs clamped to the ranges it was trained
/// on (a Sugeno model extrapolates its linear consequents without bound), output clipped to
/// [0, 1], and Dyke's feasibility switch in front.
#[derive(Debug, Clone)]
pub struct InverseModel {
    model: Anfis,
    scratch: EvalScratch,
    lo: [f64; 3],
    hi: [f64; 3],
}

impl InverseModel {
    /// The model shipped with the project.
    pub fn shipped() -> Result<Self, NodeError> {
        Self::from_anfis(shipped_model()?.clone())
    }

    /// A model from a railcosim-anfis JSON file with inputs (x [m], x' [m/s], F [N]) and the
    /// normalised command [-] as output.
    pub fn from_file(path: &Path) -> Result<Self, NodeError> {
        let m = Anfis::load_expecting(path, 3)
            .map_err(|e| NodeError::Config(format!("inverse damper model: {e}")))?;
        Self::from_anfis(m)
    }

    /// The shipped model, or the file at `path` if given.
    pub fn shipped_or(path: Option<&Path>) -> Result<Self, NodeError> {
        match path {
            Some(p) => Self::from_file(p),
            None => Self::shipped(),
        }
    }

    /// Wraps a trained three-input model.
    pub fn from_anfis(model: Anfis) -> Result<Self, NodeError> {
        if model.n_inputs() != 3 {
            return Err(NodeError::Config(format!(
                "an inverse damper model has 3 inputs (x, x', F), this one has {}",
                model.n_inputs()
            )));
        }
        let r = model.input_ranges();
        let lo = [r[0].min, r[1].min, r[2].min];
        let hi = [r[0].max, r[1].max, r[2].max];
        let scratch = model.scratch();
        Ok(Self {
            model,
            scratch,
            lo,
            hi,
        })
    }

    /// The underlying ANFIS.
    pub fn anfis(&self) -> &Anfis {
        &self.model
    }

    /// Raw model output for stroke `x` [m], stroke rate `xd` [m/s] and force `f` [N], with
    /// the inputs clamped to the training ranges, clipped to [0, 1] (no feasibility switch).
    #[inline]
    pub fn eval(&mut self, x: f64, xd: f64, f: f64) -> f64 {
        let u = [
            x.clamp(self.lo[0], self.hi[0]),
            xd.clamp(self.lo[1], self.hi[1]),
            f.clamp(self.lo[2], self.hi[2]),
        ];
        clip01(self.model.eval(&u, &mut self.scratch))
    }

    /// Command that makes the damper produce the desired force `fd` [N] at stroke `x` [m]
    /// and rate `xd` [m/s]. A semi-active damper can only resist the motion, so when
    /// `fd · xd <= 0` the force is infeasible and the command is 0 (Dyke's switch).
    #[inline]
    pub fn command(&mut self, x: f64, xd: f64, fd: f64) -> f64 {
        if fd * xd > 0.0 {
            self.eval(x, xd, fd)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_model_loads_with_physical_inputs() {
        let m = InverseModel::shipped().unwrap();
        let r = m.anfis().input_ranges();
        assert_eq!(m.anfis().n_rules(), 27);
        // Stroke within the +/-4 cm excitation, force range of a rail-size damper.
        assert!(r[0].min >= -0.0401 && r[0].max <= 0.0401, "{r:?}");
        assert!(r[2].max > 3000.0 && r[2].min < -3000.0, "{r:?}");
    }

    #[test]
    fn infeasible_force_gives_zero_and_output_is_clipped() {
        let mut m = InverseModel::shipped().unwrap();
        assert_eq!(m.command(0.0, 0.1, -2000.0), 0.0);
        assert_eq!(m.command(0.0, -0.1, 2000.0), 0.0);
        assert_eq!(m.command(0.0, 0.0, 2000.0), 0.0);
        for &(x, v, f) in &[(0.0, 0.1, 1e9), (0.5, 5.0, 1e9), (-0.5, -5.0, -1e9)] {
            let c = m.command(x, v, f);
            assert!((0.0..=1.0).contains(&c), "{c}");
        }
    }

    #[test]
    fn more_force_needs_more_command() {
        // At a fixed stroke rate the inverse model must ask for more field for more force.
        let mut m = InverseModel::shipped().unwrap();
        let v = 0.1;
        let weak = m.command(0.0, v, 1500.0);
        let strong = m.command(0.0, v, 5000.0);
        assert!(strong > weak + 0.2, "weak {weak}, strong {strong}");
    }

    #[test]
    fn wrong_input_count_is_an_error() {
        let two = Anfis::from_json_expecting(
            &railcosim_anfis::Anfis::from_parts(
                vec![vec![railcosim_anfis::GBell::new(1.0, 2.0, 0.0)]; 2],
                vec![vec![0.0; 3]],
            )
            .unwrap()
            .to_json()
            .unwrap(),
            2,
        )
        .unwrap();
        let e = InverseModel::from_anfis(two).unwrap_err().to_string();
        assert!(e.contains("3 inputs"), "{e}");
        let e = InverseModel::from_file(Path::new("/nonexistent/inverse.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("inverse damper model"), "{e}");
    }
}
