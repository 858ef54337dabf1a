//! The crate's one error type.
//!
//! Every fallible public function returns [`Result`]. Messages say what is wrong and
//! where (row, column, input index, JSON path or file), so a CLI can print them as they are.

use std::path::PathBuf;

/// Shorthand for `std::result::Result<T, AnfisError>`.
pub type Result<T> = std::result::Result<T, AnfisError>;

/// Everything that can go wrong when building, training, evaluating, saving or loading
/// an ANFIS, or when generating benchmark data.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnfisError {
    /// A model or dataset was asked to have zero inputs.
    #[error("an ANFIS needs at least one input")]
    NoInputs,

    /// A dataset has no samples.
    #[error("the dataset is empty")]
    EmptyDataset,

    /// The flat input buffer of a dataset does not hold `targets` rows of `n_inputs` values.
    #[error(
        "dataset shape mismatch: {inputs_len} input values cannot form {targets_len} rows of \
         {n_inputs} inputs (expected {} values)",
        n_inputs * targets_len
    )]
    DatasetShape {
        /// Inputs per row.
        n_inputs: usize,
        /// Length of the flat, row-major input buffer.
        inputs_len: usize,
        /// Number of targets (rows).
        targets_len: usize,
    },

    /// A dataset value is NaN or infinite. `column == n_inputs` means the target.
    #[error("dataset value at row {row}, column {column} is not finite ({value})")]
    NonFiniteData {
        /// Zero-based row.
        row: usize,
        /// Zero-based column; the target is the column after the last input.
        column: usize,
        /// The offending value.
        value: f64,
    },

    /// A caller and a model (or two datasets, or a file) disagree on the number of inputs.
    #[error("input count mismatch in {context}: expected {expected} inputs, found {found}")]
    InputCountMismatch {
        /// What was being checked, e.g. "training data" or "model file".
        context: &'static str,
        /// What the caller or model expects.
        expected: usize,
        /// What was supplied.
        found: usize,
    },

    /// An input was given zero membership functions.
    #[error("input {input} has 0 membership functions; each input needs at least 1")]
    NoMembershipFunctions {
        /// Zero-based input index.
        input: usize,
    },

    /// The product of the MF counts (the rule count of the grid partition) is too large.
    #[error("the grid partition has too many rules (more than {limit})")]
    TooManyRules {
        /// Largest supported rule count.
        limit: usize,
    },

    /// Genparam initialisation needs a non-degenerate range in every input column.
    #[error(
        "input {input} is constant in the data (min = max = {value}); genparam cannot place \
         membership functions on a zero-width range"
    )]
    DegenerateRange {
        /// Zero-based input index.
        input: usize,
        /// The constant value.
        value: f64,
    },

    /// A list of names has the wrong length or holds an empty name.
    #[error("invalid names: {reason}")]
    InvalidNames {
        /// What is wrong.
        reason: String,
    },

    /// A model parameter (in memory or in a file) is unusable.
    #[error("invalid parameter at {path}: {reason}")]
    InvalidParameter {
        /// Location, e.g. `inputs[1].mfs[0].a` or `output.consequents[3][2]`.
        path: String,
        /// What is wrong with it.
        reason: String,
    },

    /// The number of consequent rows does not equal the rule count.
    #[error(
        "consequent count mismatch: the MF grid has {expected} rules but {found} consequent \
         rows were given"
    )]
    ConsequentCount {
        /// Rule count of the grid (product of MF counts).
        expected: usize,
        /// Number of consequent rows found.
        found: usize,
    },

    /// A consequent row does not have `n_inputs + 1` coefficients.
    #[error(
        "consequent row {rule} has {found} coefficients, expected {expected} \
         (one per input plus the constant term)"
    )]
    ConsequentLength {
        /// Zero-based rule index.
        rule: usize,
        /// `n_inputs + 1`.
        expected: usize,
        /// Length found.
        found: usize,
    },

    /// A training or generator option is out of range.
    #[error("invalid option `{name}` = {value}: {reason}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range.
        reason: &'static str,
    },

    /// Training produced a non-finite RMSE or parameter (only with absurd step sizes);
    /// the model was restored to the best parameters seen before that epoch, or to its
    /// initial parameters.
    #[error("training diverged at epoch {epoch}: {detail}")]
    Diverged {
        /// One-based epoch.
        epoch: usize,
        /// What became non-finite.
        detail: String,
    },

    /// The normal-equation matrix of the batch least squares was not positive definite.
    #[error("least-squares normal matrix is not positive definite (pivot {pivot})")]
    SingularNormalMatrix {
        /// Zero-based pivot at which the Cholesky factorisation failed.
        pivot: usize,
    },

    /// The text is not valid JSON for the model file format. The message of the JSON
    /// parser includes line and column.
    #[error("malformed model JSON: {0}")]
    Json(#[from] serde_json::Error),

    /// The file is JSON but not a railcosim ANFIS model file.
    #[error(
        "not a railcosim ANFIS model file: field `format` is {found:?}, expected {expected:?}"
    )]
    WrongFormat {
        /// Value found (or `<missing>`).
        found: String,
        /// Expected value.
        expected: &'static str,
    },

    /// The model file has a format version this build cannot read.
    #[error("unsupported model file version {found}; this build reads version {supported}")]
    UnsupportedVersion {
        /// Version in the file, as written there (or `<missing>`).
        found: String,
        /// Version this build reads and writes.
        supported: u32,
    },

    /// A CSV text could not be parsed.
    #[error("CSV line {line}: {reason}")]
    Csv {
        /// One-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },

    /// Reading or writing a file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },

    /// An error while loading a specific file (wraps the parse or validation error).
    #[error("{}: {source}", path.display())]
    InFile {
        /// File concerned.
        path: PathBuf,
        /// What went wrong in it.
        source: Box<AnfisError>,
    },

    /// A benchmark name that [`crate::benchmarks::BenchmarkName`] does not know.
    #[error("unknown benchmark `{name}`; expected one of: mackey-glass, three-input, sinc")]
    UnknownBenchmark {
        /// The name given.
        name: String,
    },
}
