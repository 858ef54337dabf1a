//! Errors of the damper library (model configuration, characterisation, output files).

use std::path::PathBuf;

/// Error of the damper library.
#[derive(Debug, thiserror::Error)]
pub enum DamperError {
    /// A model or option value is unusable.
    #[error("bad damper configuration: {0}")]
    Config(String),
    /// A command such as `0.25A`, `1.5V` or `0.5` could not be read or is out of range.
    #[error(transparent)]
    Command(#[from] railcosim_msgs::CommandError),
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File being written.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The plot could not be written (for example a `.pdf` path: only SVG and PNG are written).
    #[error(transparent)]
    Plot(#[from] railcosim_plot::PlotError),
}
