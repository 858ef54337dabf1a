//! Errors of the track generators, the CSV reader/writer and the spec-string parser.

use std::path::PathBuf;

/// Everything that can go wrong building a profile, reading a measured profile or writing
/// one. CSV errors name the file, the 1-based line number in the file (header and comment
/// lines count) and, where it applies, the column.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// A generator parameter is unusable (negative amplitude, empty band, ...).
    #[error("bad track parameter: {0}")]
    Config(String),

    /// The random-track grid for the requested length would be too large.
    #[error(
        "random track of {length} m needs a {period} m period at dx = {dx} m, \
         {points} grid points, more than the limit of {limit}"
    )]
    TooLong {
        /// Requested track length [m].
        length: f64,
        /// Period the synthesis would use [m].
        period: f64,
        /// Grid step [m].
        dx: f64,
        /// Grid points needed.
        points: usize,
        /// Largest grid allowed.
        limit: usize,
    },

    /// A spec string (`railcosim track <spec>`) names no known profile.
    #[error(
        "unknown track spec '{0}': expected eq19, bump, fra-1 .. fra-6, german-low, \
         german-high or csv:<path>"
    )]
    UnknownSpec(String),

    /// Opening, reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// The CSV file has no header and no data (only blank or `#` comment lines).
    #[error("{}: empty profile file (expected the header x,z_left,z_right,y_align)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },

    /// The first non-comment line is not the header `x,z_left,z_right,y_align`.
    #[error(
        "{}: line {line}: missing or wrong header: expected x,z_left,z_right,y_align, found '{found}'",
        path.display()
    )]
    MissingHeader {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The line found instead.
        found: String,
    },

    /// A data row has the wrong number of comma-separated fields.
    #[error("{}: line {line}: expected {expected} columns, found {found}", path.display())]
    ColumnCount {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Columns expected (4).
        expected: usize,
        /// Columns found.
        found: usize,
    },

    /// A field is not a finite number.
    #[error(
        "{}: line {line}, column {column}: '{value}' is not a finite number",
        path.display()
    )]
    NotNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Column name (`x`, `z_left`, `z_right` or `y_align`).
        column: &'static str,
        /// The offending text.
        value: String,
    },

    /// Positions must increase strictly from row to row.
    #[error(
        "{}: line {line}, column x: position {x} m does not increase (previous row: {previous} m)",
        path.display()
    )]
    NonIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Position on this row [m].
        x: f64,
        /// Position on the previous data row [m].
        previous: f64,
    },

    /// Fewer than two data rows: nothing to interpolate.
    #[error("{}: {rows} data row(s); a profile needs at least 2", path.display())]
    TooFewRows {
        /// The file.
        path: PathBuf,
        /// Data rows found.
        rows: usize,
    },

    /// The measured profile does not cover the positions the run reaches.
    #[error(
        "{}: the profile covers x = {first} .. {last} m but the run needs {need_from} .. {need_to} m",
        path.display()
    )]
    NotCovered {
        /// The file.
        path: PathBuf,
        /// First position in the file [m].
        first: f64,
        /// Last position in the file [m].
        last: f64,
        /// First position the run samples [m].
        need_from: f64,
        /// Last position the run samples [m].
        need_to: f64,
    },
}
