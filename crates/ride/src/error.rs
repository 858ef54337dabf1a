//! Typed errors of the ride-index library.

use std::path::PathBuf;

/// Every failure the ride-index library reports.
///
/// Line numbers in CSV errors are 1-based line numbers of the file, so the header is line 1 (after
/// any leading comment or blank lines, which are counted too).
#[derive(Debug, thiserror::Error)]
pub enum RideError {
    /// The input file does not exist.
    #[error("file not found: {}", path.display())]
    FileNotFound {
        /// Path as given.
        path: PathBuf,
    },
    /// The input file exists but could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// Path as given.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The CSV file holds no header row.
    #[error("{}: no header row (the file is empty or holds only comments)", path.display())]
    EmptyFile {
        /// Path as given.
        path: PathBuf,
    },
    /// The CSV file holds a header but no data row.
    #[error("{}: no data rows (the file holds only the header)", path.display())]
    NoDataRows {
        /// Path as given.
        path: PathBuf,
    },
    /// A requested column is not in the header.
    #[error("column '{column}' not found; available columns: {}", available.join(", "))]
    MissingColumn {
        /// The requested column name.
        column: String,
        /// Every column of the header.
        available: Vec<String>,
    },
    /// No column could be chosen automatically for a role.
    #[error(
        "no column found for the {role} acceleration; pass e.g. --columns vertical=NAME,lateral=NAME \
         (available columns: {})",
        available.join(", ")
    )]
    UnresolvedColumn {
        /// The role (`vertical`, `lateral`).
        role: &'static str,
        /// Every column of the header.
        available: Vec<String>,
    },
    /// Several columns match a role automatically.
    #[error(
        "several columns could be the {role} acceleration ({}); choose one with --columns {role}=NAME",
        candidates.join(", ")
    )]
    AmbiguousColumn {
        /// The role (`vertical`, `lateral`, `longitudinal`).
        role: &'static str,
        /// The matching column names.
        candidates: Vec<String>,
    },
    /// The `--columns` specification is malformed.
    #[error("invalid column specification '{spec}': {reason}")]
    ColumnSpec {
        /// The specification as given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A field is not a finite number.
    #[error("line {line}, column '{column}': '{value}' is not a finite number")]
    NonNumeric {
        /// 1-based line number in the file.
        line: usize,
        /// Column name.
        column: String,
        /// The offending text.
        value: String,
    },
    /// A data row has a different number of fields than the header.
    #[error("line {line}: {found} fields, but the header has {expected}")]
    RaggedRow {
        /// 1-based line number in the file.
        line: usize,
        /// Number of header fields.
        expected: usize,
        /// Number of fields found.
        found: usize,
    },
    /// The sample rate is not given and there is no time column to derive it from.
    #[error(
        "no time column (t, time, time_s, t_s) and no sample rate given; pass --fs <Hz> or \
         --columns time=NAME (available columns: {})",
        available.join(", ")
    )]
    NoTimeColumn {
        /// Every column of the header.
        available: Vec<String>,
    },
    /// The time column is not uniformly sampled.
    #[error(
        "line {line}: time step {dt_s} s differs from the mean step {nominal_s} s by more than \
         {tolerance_pct} % (non-uniform sampling; resample or pass --fs)"
    )]
    NonUniformTime {
        /// 1-based line number in the file of the sample ending the bad step.
        line: usize,
        /// The step found \[s\].
        dt_s: f64,
        /// The mean step over the file \[s\].
        nominal_s: f64,
        /// The tolerance \[%\].
        tolerance_pct: f64,
    },
    /// Too few samples for the requested analysis.
    #[error("too few samples: {got}, need at least {need} ({reason})")]
    TooFewSamples {
        /// Samples available.
        got: usize,
        /// Samples needed.
        need: usize,
        /// Why that many are needed.
        reason: String,
    },
    /// Signals of one set have different lengths.
    #[error(
        "signal '{signal}' has {len} samples, expected {expected} (same as the vertical signal)"
    )]
    LengthMismatch {
        /// Signal name.
        signal: &'static str,
        /// Its length.
        len: usize,
        /// Length of the vertical signal.
        expected: usize,
    },
    /// A sample is NaN or infinite.
    #[error("signal '{signal}': sample {index} is not finite")]
    NonFiniteSample {
        /// Signal name.
        signal: &'static str,
        /// 0-based sample index.
        index: usize,
    },
    /// A numeric parameter is out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The constraint it violates.
        reason: &'static str,
    },
    /// A real FFT refused its buffers (the library sizes them from the plan, so this is a bug).
    #[error("FFT failed: {reason}")]
    Fft {
        /// realfft's message.
        reason: String,
    },
}
