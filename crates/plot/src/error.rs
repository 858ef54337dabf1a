//! Plot errors.

use std::path::PathBuf;

/// Error writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output file could not be written.
    #[error("cannot write plot {path}: {source}")]
    Io {
        /// File being written.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file extension names a format this crate does not write.
    #[error(
        "cannot write plot {path}: only .svg and .png output are supported (got {extension:?})"
    )]
    UnsupportedFormat {
        /// File being written.
        path: PathBuf,
        /// Its extension (empty if none).
        extension: String,
    },
    /// The SVG could not be rendered to PNG.
    #[error("cannot render the plot to PNG: {0}")]
    Render(String),
}
