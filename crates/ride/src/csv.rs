//! Reading an acceleration CSV and computing its ride indices.
//!
//! # File format
//!
//! - One header row of column names, then one row per sample. Blank lines and lines starting with
//!   `#` are skipped (before and after the header). A leading UTF-8 BOM is ignored.
//! - Delimiter detected from the header: `,` if present, else `;`, else tab, else runs of
//!   whitespace. Fields may be wrapped in double quotes (RFC 4180, read by the `csv` crate),
//!   which may hold the delimiter. A file without a `"` in its data rows is split by this
//!   module itself, by the same rules (line ends `\n`, `\r\n` or a lone `\r`), in one part
//!   per core.
//! - Every data row must have as many fields as the header. Only the selected columns are parsed;
//!   their fields must be finite numbers.
//! - Accelerations in \[m/s²\], displacements in \[m\], time in \[s\].
//!
//! # Sample rate
//!
//! If `fs` is given it is used and the time column is ignored. Otherwise it is derived from the
//! time column as (n − 1)/(t_last − t_first); every step must then be within `time_tolerance`
//! (default 1 %) of that mean step, else [`RideError::NonUniformTime`] names the line.
//!
//! # Column selection (`--columns`)
//!
//! A comma-separated list of items, each `ROLE=NAME` or a bare `NAME`:
//!
//! ```text
//! vertical=az_cg,lateral=ay_cg            keyed
//! az_cg,ay_cg,ax_cg                       bare: vertical, lateral, longitudinal in that order
//! az_cg,ay_cg,time=t_s,vertical_disp=z_cg mixed: bare names fill the free positional roles
//! ```
//!
//! Roles (case-insensitive, with aliases): `vertical`|`z`, `lateral`|`y`, `longitudinal`|`x`,
//! `time`|`t`, `vertical_disp`|`zd`, `lateral_disp`|`yd`. Names match the header exactly, or
//! case-insensitively if that is unique. Column names containing `,` or `=` cannot be selected.
//!
//! Without a selection, columns are found by name (case-insensitive, a unit suffix such as
//! `\[m/s^2\]` or `(s)` ignored): time `t`, `time`, `time_s`, `t_s`, `time_sec`; vertical `az`,
//! `a_z`, `acc_z`, `accz` or a name starting with `az_`, `a_z_`, `acc_z_`, or containing
//! `vert`; lateral and longitudinal likewise with `y`/`lat` and `x`/`long`. Names containing
//! `disp` are never auto-selected. Vertical and lateral are required.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::indices::{RideConfig, RideIndices, SignalSet};
use crate::RideError;

/// Which column plays which role; `None` = not selected (auto-detect for the required ones).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ColumnSpec {
    /// Time column \[s\].
    pub time: Option<String>,
    /// Vertical acceleration \[m/s²\].
    pub vertical: Option<String>,
    /// Lateral acceleration \[m/s²\].
    pub lateral: Option<String>,
    /// Longitudinal acceleration \[m/s²\].
    pub longitudinal: Option<String>,
    /// Vertical displacement \[m\].
    pub vertical_disp: Option<String>,
    /// Lateral displacement \[m\].
    pub lateral_disp: Option<String>,
}

impl ColumnSpec {
    /// Parse the `--columns` syntax described in the module documentation.
    pub fn parse(spec: &str) -> Result<Self, RideError> {
        let err = |reason: String| RideError::ColumnSpec {
            spec: spec.to_string(),
            reason,
        };
        let mut out = ColumnSpec::default();
        let mut bare = Vec::new();
        for item in spec.split(',') {
            let item = item.trim();
            if item.is_empty() {
                return Err(err("empty item".into()));
            }
            match item.split_once('=') {
                Some((role, name)) => {
                    let (role, name) = (role.trim(), name.trim());
                    if name.is_empty() {
                        return Err(err(format!("no column name after '{role}='")));
                    }
                    if name.contains('=') {
                        return Err(err(format!("'{item}' has more than one '='")));
                    }
                    let slot = match role.to_ascii_lowercase().as_str() {
                        "vertical" | "z" => &mut out.vertical,
                        "lateral" | "y" => &mut out.lateral,
                        "longitudinal" | "x" => &mut out.longitudinal,
                        "time" | "t" => &mut out.time,
                        "vertical_disp" | "zd" => &mut out.vertical_disp,
                        "lateral_disp" | "yd" => &mut out.lateral_disp,
                        _ => {
                            return Err(err(format!(
                                "unknown role '{role}' (use vertical, lateral, longitudinal, time, \
                                 vertical_disp, lateral_disp)"
                            )))
                        }
                    };
                    if slot.is_some() {
                        return Err(err(format!("role '{role}' given twice")));
                    }
                    *slot = Some(name.to_string());
                }
                None => bare.push(item.to_string()),
            }
        }
        for name in bare {
            let slot = [&mut out.vertical, &mut out.lateral, &mut out.longitudinal]
                .into_iter()
                .find(|s| s.is_none())
                .ok_or_else(|| {
                    err(format!(
                    "bare name '{name}' but vertical, lateral and longitudinal are all assigned"
                ))
                })?;
            *slot = Some(name);
        }
        Ok(out)
    }
}

impl FromStr for ColumnSpec {
    type Err = RideError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ColumnSpec::parse(s)
    }
}

/// Options of [`ride_index_csv`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CsvOptions {
    /// Sample rate \[Hz\]; `None` = derive from the time column.
    pub fs: Option<f64>,
    /// Column selection.
    pub columns: ColumnSpec,
    /// Settling time discarded \[s\]; default 5 s (docs/ride-indices.md §2.5). Set 0 for records already trimmed.
    pub settle_s: f64,
    /// Allowed relative deviation of each time step from the mean step; default 0.01 (1 %).
    pub time_tolerance: f64,
    /// Index settings.
    pub config: RideConfig,
    /// Below this sample rate \[Hz\] the ISO/EN weightings are applied exactly in the
    /// frequency domain whatever `config.iso.method` says; `None` (default) keeps the
    /// configured method. `railcosim ride-index --weighting auto` (its default) sets
    /// [`AUTO_FFT_BELOW_HZ`]. The report says which method was used.
    #[serde(default)]
    pub fft_below_hz: Option<f64>,
}

/// Sample rate below which `--weighting auto` uses the exact frequency-domain weighting
/// \[Hz\]: the bilinear IIR weightings warp as tan(π f/fs) (−1.6 % at 16 Hz for Wk at
/// 200 Hz, docs/ride-indices.md §2.5). Measured a_w of IIR against exact on forty equal
/// tones 0.5-40 Hz: Wk −1.9 %, Wb −2.0 %, Wd −0.35 % at 200 Hz; −0.30 %, −0.32 %, −0.06 %
/// at 500 Hz; −0.08 %, −0.08 %, −0.01 % at 1 kHz (issue 14 saw −0.57 % at 200 Hz on a
/// carbody record). A CSV record is in memory anyway, so the FFT costs no memory there.
pub const AUTO_FFT_BELOW_HZ: f64 = 500.0;

impl Default for CsvOptions {
    fn default() -> Self {
        CsvOptions {
            fs: None,
            columns: ColumnSpec::default(),
            settle_s: 5.0,
            time_tolerance: 0.01,
            config: RideConfig::default(),
            fft_below_hz: None,
        }
    }
}

/// Where the sample rate came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FsSource {
    /// Given by the caller (`--fs`).
    Given,
    /// Derived from the time column.
    TimeColumn,
}

/// The columns actually used.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResolvedColumns {
    /// Time column, if any was used.
    pub time: Option<String>,
    /// Vertical acceleration.
    pub vertical: String,
    /// Lateral acceleration.
    pub lateral: String,
    /// Longitudinal acceleration.
    pub longitudinal: Option<String>,
    /// Vertical displacement.
    pub vertical_disp: Option<String>,
    /// Lateral displacement.
    pub lateral_disp: Option<String>,
}

/// Signals read from a CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvData {
    /// The columns used.
    pub columns: ResolvedColumns,
    /// Sample rate \[Hz\].
    pub fs_hz: f64,
    /// Its source.
    pub fs_source: FsSource,
    /// Vertical acceleration \[m/s²\].
    pub vertical: Vec<f64>,
    /// Lateral acceleration \[m/s²\].
    pub lateral: Vec<f64>,
    /// Longitudinal acceleration \[m/s²\].
    pub longitudinal: Option<Vec<f64>>,
    /// Vertical displacement \[m\].
    pub vertical_disp: Option<Vec<f64>>,
    /// Lateral displacement \[m\].
    pub lateral_disp: Option<Vec<f64>>,
}

/// Result of [`ride_index_csv`]: `Display` prints a human table, `Serialize` gives the JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CsvReport {
    /// The file read.
    pub file: String,
    /// Data rows read.
    pub data_rows: usize,
    /// Sample rate \[Hz\].
    pub fs_hz: f64,
    /// Source of the sample rate.
    pub fs_source: FsSource,
    /// Columns used.
    pub columns: ResolvedColumns,
    /// The indices.
    pub indices: RideIndices,
}

const TIME_NAMES: [&str; 5] = ["t", "time", "time_s", "t_s", "time_sec"];

fn normalize(name: &str) -> String {
    let mut s = name.trim().to_ascii_lowercase();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(a), true) = (s.find(open), s.ends_with(close)) {
            s.truncate(a);
        }
    }
    s.trim().replace([' ', '-'], "_")
}

fn auto_axis(n: &str, axis: char, word: &str) -> bool {
    if n.contains("disp") {
        return false;
    }
    let forms = [
        format!("a{axis}"),
        format!("a_{axis}"),
        format!("acc_{axis}"),
        format!("acc{axis}"),
    ];
    forms
        .iter()
        .any(|f| n == f || n.starts_with(&format!("{f}_")))
        || n.contains(word)
}

/// The `csv` crate over `text` with delimiter `delim`; `None` (runs of whitespace, which
/// the crate has no delimiter for) reads single spaces and [`row_fields`] drops the empty
/// fields between them, as `split_whitespace` would.
fn csv_reader(text: &str, delim: Option<u8>) -> ::csv::Reader<&[u8]> {
    ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delim.unwrap_or(b' '))
        .from_reader(text.as_bytes())
}

/// Indices into `rec` of the row's fields (empty ones dropped when whitespace-delimited)
/// into `out`; false for a blank line or a `#` comment (skipped here, not by the crate's
/// `comment` option, whose skipped lines its line count leaves out). Fields are trimmed where they are used ([`field`]): the
/// crate's own `Trim::All` rebuilds every record and made a 1.2 M-row file 20 % slower.
fn row_fields(rec: &::csv::ByteRecord, whitespace: bool, out: &mut Vec<usize>) -> bool {
    out.clear();
    if whitespace {
        out.extend((0..rec.len()).filter(|&i| !rec[i].is_empty()));
    } else {
        out.extend(0..rec.len());
    }
    is_row(out.first().map(|&i| &rec[i]), out.len())
}

/// Whether fields of a line, `first` of `count`, are a row: not a blank line nor a `#`
/// comment.
fn is_row(first: Option<&[u8]>, count: usize) -> bool {
    match first.map(<[u8]>::trim_ascii) {
        None => false,
        Some(first) => !(first.starts_with(b"#") || (count == 1 && first.is_empty())),
    }
}

/// The fields of `line` (one line of data without a `"`, its end left out) into `out`:
/// what the `csv` crate and [`row_fields`] give for it, without the crate's state machine
/// (a third of the time of a 720 000-row read). Empty fields are dropped when
/// whitespace-delimited; false for a blank line or a `#` comment.
fn plain_fields<'a>(line: &'a [u8], delim: Option<u8>, out: &mut Vec<&'a [u8]>) -> bool {
    out.clear();
    match delim {
        Some(d) => out.extend(line.split(|&b| b == d)),
        None => out.extend(line.split(|&b| b == b' ').filter(|f| !f.is_empty())),
    }
    is_row(out.first().copied(), out.len())
}

/// Field `i` of `rec`, without surrounding spaces.
fn field(rec: &::csv::ByteRecord, i: usize) -> &[u8] {
    rec[i].trim_ascii()
}

/// 1-based line numbers of records, counted from their byte offsets in the text: the csv
/// crate's own line count leaves out the blank lines it skips. Records must be asked for
/// in order (also used by the track's measured-profile reader).
pub struct LineCounter<'a> {
    text: &'a [u8],
    at: usize,
    line: usize,
}

impl<'a> LineCounter<'a> {
    /// A counter over `text`, at line 1.
    pub fn new(text: &'a [u8]) -> Self {
        Self {
            text,
            at: 0,
            line: 1,
        }
    }

    /// The line of the record that starts at `position` (the crate's record position).
    pub fn line_of_position(&mut self, position: Option<&::csv::Position>) -> usize {
        self.line_of_byte(position.map_or(self.at, |p| p.byte() as usize))
    }

    /// The line of the record that starts at byte `byte` of the text.
    pub fn line_of_byte(&mut self, byte: usize) -> usize {
        let mut byte = byte.min(self.text.len());
        // The crate's offset may point at blank lines it skipped before the record.
        while matches!(self.text.get(byte), Some(b'\n' | b'\r')) {
            byte += 1;
        }
        if byte > self.at {
            self.line += self.text[self.at..byte]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.at = byte;
        }
        self.line
    }
}

struct Header {
    names: Vec<String>,
}

impl Header {
    fn find(&self, wanted: &str) -> Result<usize, RideError> {
        if let Some(i) = self.names.iter().position(|n| n == wanted) {
            return Ok(i);
        }
        let ci: Vec<usize> = (0..self.names.len())
            .filter(|&i| self.names[i].eq_ignore_ascii_case(wanted))
            .collect();
        if ci.len() == 1 {
            return Ok(ci[0]);
        }
        Err(RideError::MissingColumn {
            column: wanted.to_string(),
            available: self.names.clone(),
        })
    }

    fn auto(
        &self,
        role: &'static str,
        pred: impl Fn(&str) -> bool,
        exclude: &[usize],
    ) -> Result<Option<usize>, RideError> {
        let c: Vec<usize> = (0..self.names.len())
            .filter(|i| !exclude.contains(i) && pred(&normalize(&self.names[*i])))
            .collect();
        match c.len() {
            0 => Ok(None),
            1 => Ok(Some(c[0])),
            _ => Err(RideError::AmbiguousColumn {
                role,
                candidates: c.iter().map(|&i| self.names[i].clone()).collect(),
            }),
        }
    }
}

/// Read the signals of an acceleration CSV (see the module documentation).
pub fn read_acceleration_csv(
    path: impl AsRef<Path>,
    columns: &ColumnSpec,
    fs: Option<f64>,
    time_tolerance: f64,
) -> Result<CsvData, RideError> {
    let path = path.as_ref();
    let io_error = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => RideError::FileNotFound {
            path: path.to_path_buf(),
        },
        _ => RideError::Io {
            path: path.to_path_buf(),
            source: e,
        },
    };
    let file = FileText::open(path).map_err(io_error)?;
    // Not UTF-8: the error `std::fs::read_to_string` gives.
    let text = utf8_in_parts(file.bytes(), rayon::current_num_threads()).ok_or_else(|| {
        io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let empty = || RideError::EmptyFile {
        path: PathBuf::from(path),
    };
    let header_line = text
        .lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .ok_or_else(empty)?;
    let delim = [b',', b';', b'\t']
        .into_iter()
        .find(|d| header_line.as_bytes().contains(d));
    let whitespace = delim.is_none();
    let io = |e: ::csv::Error| RideError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    };
    let mut rows = csv_reader(text, delim);
    let (mut rec, mut idx) = (::csv::ByteRecord::new(), Vec::new());
    let mut found = false;
    while !found && rows.read_byte_record(&mut rec).map_err(io)? {
        found = row_fields(&rec, whitespace, &mut idx);
    }
    if !found {
        return Err(empty());
    }
    let header = Header {
        names: idx
            .iter()
            .map(|&i| String::from_utf8_lossy(field(&rec, i)).into_owned())
            .collect(),
    };

    // Explicit selections first, so auto-detection never takes a column claimed for another role.
    let explicit = |spec: &Option<String>| spec.as_deref().map(|n| header.find(n)).transpose();
    let ex_time = if fs.is_some() {
        None
    } else {
        explicit(&columns.time)?
    };
    let ex_v = explicit(&columns.vertical)?;
    let ex_l = explicit(&columns.lateral)?;
    let ex_x = explicit(&columns.longitudinal)?;
    let vertical_disp = explicit(&columns.vertical_disp)?;
    let lateral_disp = explicit(&columns.lateral_disp)?;
    let mut claimed: Vec<usize> = [ex_time, ex_v, ex_l, ex_x, vertical_disp, lateral_disp]
        .into_iter()
        .flatten()
        .collect();
    let mut auto = |found: Option<usize>,
                    role: &'static str,
                    pred: &dyn Fn(&str) -> bool|
     -> Result<Option<usize>, RideError> {
        let r = match found {
            Some(i) => Some(i),
            None => header.auto(role, pred, &claimed)?,
        };
        claimed.extend(r);
        Ok(r)
    };
    let vertical = auto(ex_v, "vertical", &|n| auto_axis(n, 'z', "vert"))?.ok_or_else(|| {
        RideError::UnresolvedColumn {
            role: "vertical",
            available: header.names.clone(),
        }
    })?;
    let lateral = auto(ex_l, "lateral", &|n| auto_axis(n, 'y', "lat"))?.ok_or_else(|| {
        RideError::UnresolvedColumn {
            role: "lateral",
            available: header.names.clone(),
        }
    })?;
    let longitudinal = auto(ex_x, "longitudinal", &|n| auto_axis(n, 'x', "long"))?;
    let time = match fs {
        Some(_) => None,
        None => Some(
            auto(ex_time, "time", &|n| TIME_NAMES.contains(&n))?.ok_or_else(|| {
                RideError::NoTimeColumn {
                    available: header.names.clone(),
                }
            })?,
        ),
    };

    let mut wanted: Vec<usize> = [
        Some(vertical),
        Some(lateral),
        longitudinal,
        vertical_disp,
        lateral_disp,
        time,
    ]
    .into_iter()
    .flatten()
    .collect();
    wanted.sort_unstable();
    wanted.dedup();
    let data_start = rows.position().byte() as usize;
    let format = RowFormat {
        delim,
        fields: header.names.len(),
        quoted: split_rows(
            text.as_bytes(),
            data_start,
            false,
            rayon::current_num_threads(),
        )
        .into_par_iter()
        .any(|r| text.as_bytes()[r].contains(&b'"')),
    };
    let parts = split_rows(
        text.as_bytes(),
        data_start,
        format.quoted,
        rayon::current_num_threads(),
    );
    let mut data =
        read_parts(text, &parts, format, &wanted).map_err(|e| e.into_error(text, &header, path))?;
    if data.rows == 0 {
        return Err(RideError::NoDataRows {
            path: PathBuf::from(path),
        });
    }
    // Only an error needs a sample's line: its row is found again then.
    let data_rows = data_start..text.len();
    let line_of = |sample: usize| {
        let at = nth_row_start(text, data_rows.clone(), format, sample);
        LineCounter::new(text.as_bytes()).line_of_byte(at)
    };

    let (fs_hz, fs_source) = match (fs, time) {
        (Some(f), _) => {
            crate::filter::check_fs(f)?;
            (f, FsSource::Given)
        }
        (None, Some(tc)) => (
            fs_from_time(data.column(&wanted, tc), &line_of, time_tolerance)?,
            FsSource::TimeColumn,
        ),
        (None, None) => {
            return Err(RideError::NoTimeColumn {
                available: header.names.clone(),
            })
        }
    };

    let name = |i: usize| header.names[i].clone();
    let columns = ResolvedColumns {
        time: time.map(name),
        vertical: name(vertical),
        lateral: name(lateral),
        longitudinal: longitudinal.map(name),
        vertical_disp: vertical_disp.map(name),
        lateral_disp: lateral_disp.map(name),
    };
    let mut take = |i: usize| data.take(&wanted, i);
    Ok(CsvData {
        columns,
        fs_hz,
        fs_source,
        vertical: take(vertical),
        lateral: take(lateral),
        longitudinal: longitudinal.map(&mut take),
        vertical_disp: vertical_disp.map(&mut take),
        lateral_disp: lateral_disp.map(&mut take),
    })
}

/// The bytes of a CSV file: mapped when it is a regular file, else read.
enum FileText {
    /// The file's pages mapped read-only (no copy), faulted in by the threads that first
    /// read them ([`utf8_in_parts`]; populating the mapping at once took 3.6-8.8 ms on one
    /// thread for an hour's 27 MB record).
    Mapped(memmap2::Mmap),
    /// Read whole (a pipe or another file that cannot be mapped).
    Read(Vec<u8>),
}

impl FileText {
    /// The contents of the file at `path`.
    ///
    /// Mapped, a file is not copied into fresh pages, each faulted in and zeroed: reading
    /// an hour's 27 MB record took 8 % of the CPU time of `railcosim ride-index` on it,
    /// mapping it 1.4 %.
    fn open(path: &Path) -> std::io::Result<Self> {
        let mut file = std::fs::File::open(path)?;
        if file.metadata()?.is_file() {
            // SAFETY: a read-only mapping of the file the user asked to read, dropped when it
            // is read. Like any mapping it is sound only while no other process writes or
            // truncates the file meanwhile (ripgrep maps the files it searches on the same
            // terms); a truncation ends the process with SIGBUS.
            if let Ok(map) = unsafe { memmap2::MmapOptions::new().map(&file) } {
                return Ok(FileText::Mapped(map));
            }
        }
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut file, &mut bytes)?;
        Ok(FileText::Read(bytes))
    }

    /// The file's bytes.
    fn bytes(&self) -> &[u8] {
        match self {
            FileText::Mapped(map) => map,
            FileText::Read(bytes) => bytes,
        }
    }
}

/// How the data rows are delimited, and how many fields each must have.
#[derive(Clone, Copy)]
struct RowFormat {
    /// The delimiter; `None` = runs of whitespace.
    delim: Option<u8>,
    /// Fields of the header.
    fields: usize,
    /// Whether the data rows hold a `"`: only then are they read by the `csv` crate.
    quoted: bool,
}

/// Parts of `bytes[start..]` that hold whole lines, about equal in size, at most `parts` of
/// them: read one per core. A file with a `"` is one part, since a quoted field may hold a
/// line break; so is a small one (under 1 MiB), where a thread costs more than it saves.
fn split_rows(
    bytes: &[u8],
    start: usize,
    quoted: bool,
    parts: usize,
) -> Vec<std::ops::Range<usize>> {
    const MIN_SPLIT_BYTES: usize = 1 << 20;
    let start = start.min(bytes.len());
    let len = bytes.len() - start;
    let mut cuts = vec![start];
    if len >= MIN_SPLIT_BYTES && !quoted {
        for k in 1..parts {
            let at = start + k * len / parts;
            let after_newline = bytes[at..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(bytes.len(), |i| at + i + 1);
            if after_newline > cuts[cuts.len() - 1] && after_newline < bytes.len() {
                cuts.push(after_newline);
            }
        }
    }
    cuts.push(bytes.len());
    cuts.windows(2).map(|w| w[0]..w[1]).collect()
}

/// `bytes` as text if it is UTF-8, checked in up to `parts` parts at once (rayon,
/// [`split_rows`]). On one thread the check of an hour's 27 MB record took 2.6 ms before
/// anything else could start; in parts, its first pass also faults the mapped pages in on
/// both threads.
fn utf8_in_parts(bytes: &[u8], parts: usize) -> Option<&str> {
    let parts = split_rows(bytes, 0, false, parts);
    if !parts
        .par_iter()
        .all(|r| std::str::from_utf8(&bytes[r.clone()]).is_ok())
    {
        return None;
    }
    // SAFETY: every part is UTF-8, and each but the last ends just after a `\n`, an ASCII
    // byte that no multi-byte character contains, so no character spans two parts and the
    // whole, their concatenation, is UTF-8.
    Some(unsafe { std::str::from_utf8_unchecked(bytes) })
}

/// The selected columns of the data rows.
struct Rows {
    /// One vector per selected column, in the order of `wanted`, each of `rows` samples.
    columns: Vec<Vec<f64>>,
    /// Data rows read.
    rows: usize,
}

impl Rows {
    /// Header column `c` (one of `wanted`).
    fn column(&self, wanted: &[usize], c: usize) -> &[f64] {
        wanted
            .iter()
            .position(|&w| w == c)
            .and_then(|i| self.columns.get(i))
            .map_or(&[], Vec::as_slice)
    }

    /// Header column `c` (one of `wanted`), moved out (a second take of it is empty).
    fn take(&mut self, wanted: &[usize], c: usize) -> Vec<f64> {
        wanted
            .iter()
            .position(|&w| w == c)
            .and_then(|i| self.columns.get_mut(i))
            .map(std::mem::take)
            .unwrap_or_default()
    }
}

/// A bad data row, by byte offset: its line is counted only when it is reported.
enum RowError {
    Csv(::csv::Error),
    Ragged {
        at: usize,
        found: usize,
    },
    NonNumeric {
        at: usize,
        column: usize,
        value: String,
    },
}

impl RowError {
    /// The error of `path` as reported, with the line number counted in `text`.
    fn into_error(self, text: &str, header: &Header, path: &Path) -> RideError {
        let line = |at| LineCounter::new(text.as_bytes()).line_of_byte(at);
        match self {
            RowError::Csv(e) => RideError::Io {
                path: path.to_path_buf(),
                source: e.into(),
            },
            RowError::Ragged { at, found } => RideError::RaggedRow {
                line: line(at),
                expected: header.names.len(),
                found,
            },
            RowError::NonNumeric { at, column, value } => RideError::NonNumeric {
                line: line(at),
                column: header.names[column].clone(),
                value,
            },
        }
    }
}

/// Lines of `bytes`: its `\n`s, and one more for a last line without one. Every record
/// but one that a lone `\r` ends takes at least one of them.
fn count_lines(bytes: &[u8]) -> usize {
    // Counted in bytes per 255-byte chunk: vectorised 16 or 32 bytes a step (a plain
    // `filter().count()` widens every byte to a usize, and took 8 % of a 720 000-row read).
    bytes
        .chunks(255)
        .map(|c| usize::from(c.iter().map(|&b| u8::from(b == b'\n')).sum::<u8>()))
        .sum::<usize>()
        + usize::from(bytes.last().is_some_and(|&b| b != b'\n'))
}

/// The `wanted` columns of the data rows in the `parts` of `text` (whole lines each, in
/// file order), read at once (rayon, one task per part); the first bad row in file order
/// is reported, as a sequential read would.
///
/// Each part writes its rows straight into its own stretch of the columns, one slot per
/// line of it: the columns are allocated once, zeroed by the kernel as their pages are
/// first written ([`crate::huge_zeros`]), so each part's pages are mapped and zeroed by the
/// thread that reads it (an hour's four columns, 23 MB, had taken 8-12 ms on the main
/// thread before the parts started), and the parts are joined without a copy unless some
/// lines held no row (blank, comment), when the later rows move down.
fn read_parts(
    text: &str,
    parts: &[std::ops::Range<usize>],
    format: RowFormat,
    wanted: &[usize],
) -> Result<Rows, RowError> {
    let lines: Vec<usize> = parts
        .par_iter()
        .map(|r| count_lines(&text.as_bytes()[r.clone()]))
        .collect();
    let total = lines.iter().sum();
    let mut columns: Vec<Vec<f64>> = wanted.iter().map(|_| crate::huge_zeros(total)).collect();
    let mut slots: Vec<Vec<&mut [f64]>> = parts.iter().map(|_| Vec::new()).collect();
    for column in &mut columns {
        let mut rest = column.as_mut_slice();
        for (slot, &n) in slots.iter_mut().zip(&lines) {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(n);
            slot.push(head);
            rest = tail;
        }
    }
    let read = parts
        .par_iter()
        .zip(slots)
        .map(|(r, slot)| read_rows(text, r.clone(), format, wanted, slot))
        .collect::<Vec<_>>()
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;

    let rows = read.iter().map(|p| p.filled + p.extra_rows()).sum();
    if read.iter().any(|p| p.extra_rows() > 0) {
        // More records than lines (lone `\r` line ends): joined by copying.
        let mut joined: Vec<Vec<f64>> = wanted.iter().map(|_| Vec::with_capacity(rows)).collect();
        let mut start = 0;
        for (p, &n) in read.iter().zip(&lines) {
            for ((out, column), extra) in joined.iter_mut().zip(&columns).zip(&p.extra) {
                out.extend_from_slice(&column[start..start + p.filled]);
                out.extend_from_slice(extra);
            }
            start += n;
        }
        return Ok(Rows {
            columns: joined,
            rows,
        });
    }
    let (mut start, mut end) = (0, 0);
    for (p, &n) in read.iter().zip(&lines) {
        if start != end {
            for column in &mut columns {
                column.copy_within(start..start + p.filled, end);
            }
        }
        end += p.filled;
        start += n;
    }
    for column in &mut columns {
        column.truncate(rows);
    }
    Ok(Rows { columns, rows })
}

/// What [`read_rows`] read of one part.
struct PartRows {
    /// Rows written into the part's slots.
    filled: usize,
    /// Rows beyond its slots, one vector per column (only where records outnumber lines).
    extra: Vec<Vec<f64>>,
    /// The row being read, one value per wanted column.
    values: Vec<f64>,
}

/// A data field as a finite number (the syntax of Rust's `f64::from_str`, correctly
/// rounded, by `fast-float2`: the same value, about twice as fast on a 720 000-row file).
fn parse_number(field: &[u8]) -> Option<f64> {
    fast_float2::parse::<f64, _>(field)
        .ok()
        .filter(|v| v.is_finite())
}

/// The `wanted` columns of the data rows in `text[range]` (whole lines), into `slots` (one
/// per column, all of one length) and past them into [`PartRows::extra`].
fn read_rows(
    text: &str,
    range: std::ops::Range<usize>,
    format: RowFormat,
    wanted: &[usize],
    mut slots: Vec<&mut [f64]>,
) -> Result<PartRows, RowError> {
    let mut out = PartRows {
        filled: 0,
        extra: wanted.iter().map(|_| Vec::new()).collect(),
        values: vec![0.0; wanted.len()],
    };
    let base = range.start;
    let part = &text[range];
    if !format.quoted {
        // Line ends as the `csv` crate's: `\n`, `\r\n` or a lone `\r` (the empty piece
        // between `\r` and `\n` is a blank line). A row of plain numbers is read in one
        // pass ([`plain_row`]); any other line (comments, blank lines, spaces around a field,
        // a bad field) by [`plain_fields`] and [`PartRows::push_row`], which name its error.
        let bytes = part.as_bytes();
        let mut fields = Vec::new();
        let mut at = 0;
        while let Some(rest) = bytes.get(at..).filter(|r| !r.is_empty()) {
            if matches!(rest[0], b'\n' | b'\r') {
                at += 1;
                continue;
            }
            if let Some(len) = format
                .delim
                .and_then(|d| plain_row(rest, d, format.fields, wanted, &mut out.values))
            {
                out.store_row(&mut slots);
                at += len;
                continue;
            }
            let len = rest
                .iter()
                .position(|&b| b == b'\n' || b == b'\r')
                .unwrap_or(rest.len());
            if plain_fields(&rest[..len], format.delim, &mut fields) {
                out.push_row(&mut slots, wanted, format, base + at, fields.len(), |i| {
                    fields[i].trim_ascii()
                })?;
            }
            at += len + 1;
        }
        return Ok(out);
    }
    let mut reader = csv_reader(part, format.delim);
    let (mut rec, mut idx) = (::csv::ByteRecord::new(), Vec::new());
    while reader.read_byte_record(&mut rec).map_err(RowError::Csv)? {
        if row_fields(&rec, format.delim.is_none(), &mut idx) {
            let at = base + rec.position().map_or(0, |p| p.byte() as usize);
            out.push_row(&mut slots, wanted, format, at, idx.len(), |i| {
                field(&rec, idx[i])
            })?;
        }
    }
    Ok(out)
}

/// Exact powers of ten 10^0..=10^22 (every one is an f64 exactly).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The digits at the start of `s` appended to `m` (wrapping; the caller bounds the count),
/// and how many there were.
fn digits(s: &[u8], mut m: u64) -> (u64, usize) {
    let count = s.iter().take_while(|b| b.is_ascii_digit()).count();
    for &b in &s[..count] {
        m = m.wrapping_mul(10).wrapping_add(u64::from(b - b'0'));
    }
    (m, count)
}

/// The value and length of a plain decimal number at the start of `s` (an optional sign,
/// digits with an optional `.`, at most 19 digits, a value up to 2^53, no exponent);
/// `None` for anything else, which `fast-float2` then parses.
///
/// Such a number is m·10^−k with m and 10^k exact in an f64 (k ≤ 22), so one division
/// gives it correctly rounded: the value `fast-float2` (and Rust's `f64::from_str`) give,
/// bit for bit (Clinger's fast path, which `fast-float2` also takes, after more checks).
/// Twice as fast as its partial parse on the fields of an hour's 200 Hz record.
fn plain_decimal(s: &[u8]) -> Option<(f64, usize)> {
    let sign = usize::from(matches!(s.first(), Some(b'-' | b'+')));
    let (m, int) = digits(&s[sign..], 0);
    let mut at = sign + int;
    let (m, frac) = match s.get(at) {
        Some(b'.') => digits(&s[at + 1..], m),
        _ => (m, 0),
    };
    if s.get(at) == Some(&b'.') {
        at += 1 + frac;
    }
    let count = int + frac;
    if count == 0 || count > 19 || m > 1 << 53 || matches!(s.get(at), Some(b'e' | b'E')) {
        return None;
    }
    let v = m as f64 / *POW10.get(frac)?;
    Some((if s.first() == Some(&b'-') { -v } else { v }, at))
}

/// The `wanted` columns (ascending) of the line at the start of `rest`, a row of `fields`
/// fields split by `d`, into `values`, and the bytes of the line with its end (`\n` or
/// `\r`, none at the end of the text); `None` unless every wanted field is a finite number
/// with nothing around it and the line is not a comment.
///
/// Splitting and parsing in one pass (each number's length from its parse, by
/// [`plain_decimal`] or else `fast-float2`'s partial parse) took 40 % off the time of
/// reading an hour's 200 Hz record, which split each line first: a row it takes gives the
/// values [`plain_fields`] and [`PartRows::push_row`] give, and a line it refuses goes to
/// them.
fn plain_row(
    rest: &[u8],
    d: u8,
    fields: usize,
    wanted: &[usize],
    values: &mut [f64],
) -> Option<usize> {
    // A comment, a blank line or a field with spaces around it: the general path.
    if rest
        .first()
        .is_none_or(|&b| b == b'#' || b.is_ascii_whitespace())
    {
        return None;
    }
    let mut next = wanted.iter().zip(values.iter_mut()).peekable();
    let mut pos = 0;
    for i in 0..fields {
        if let Some((_, v)) = next.next_if(|(&c, _)| c == i) {
            let field = &rest[pos..];
            // A plain decimal is finite: no test waits on its division.
            let (x, len) = plain_decimal(field).or_else(|| {
                fast_float2::parse_partial::<f64, _>(field)
                    .ok()
                    .filter(|(x, _)| x.is_finite())
            })?;
            *v = x;
            pos += len;
        } else {
            pos += rest[pos..]
                .iter()
                .position(|&b| b == d || b == b'\n' || b == b'\r')
                .unwrap_or(rest.len() - pos);
        }
        let last = i + 1 == fields;
        match rest.get(pos) {
            Some(&b) if b == d && !last => pos += 1,
            Some(b'\n' | b'\r') if last => return Some(pos + 1),
            None if last => return Some(pos),
            _ => return None,
        }
    }
    None
}

impl PartRows {
    /// Rows beyond the slots.
    fn extra_rows(&self) -> usize {
        self.extra.first().map_or(0, Vec::len)
    }

    /// The row in [`Self::values`] into `slots` while they have room, else into `extra`.
    fn store_row(&mut self, slots: &mut [&mut [f64]]) {
        let in_slot = self.filled < slots.first().map_or(0, |s| s.len());
        for (j, &v) in self.values.iter().enumerate() {
            match (in_slot, slots.get_mut(j), self.extra.get_mut(j)) {
                (true, Some(slot), _) => slot[self.filled] = v,
                (_, _, Some(extra)) => extra.push(v),
                _ => {}
            }
        }
        self.filled += usize::from(in_slot);
    }

    /// One data row that starts at byte `at` and has `count` fields, field `i` given by
    /// `field`: its `wanted` columns parsed into [`Self::values`], then stored by
    /// [`Self::store_row`].
    fn push_row<'f>(
        &mut self,
        slots: &mut [&mut [f64]],
        wanted: &[usize],
        format: RowFormat,
        at: usize,
        count: usize,
        field: impl Fn(usize) -> &'f [u8],
    ) -> Result<(), RowError> {
        if count != format.fields {
            return Err(RowError::Ragged { at, found: count });
        }
        for (v, &c) in self.values.iter_mut().zip(wanted) {
            let field = field(c);
            *v = parse_number(field).ok_or_else(|| RowError::NonNumeric {
                at,
                column: c,
                value: String::from_utf8_lossy(field).into_owned(),
            })?;
        }
        self.store_row(slots);
        Ok(())
    }
}

/// Byte offset of data row `n` (0-based) of `text[range]` (whole lines), read again for an
/// error's line; the end of the range if it has fewer rows.
fn nth_row_start(text: &str, range: std::ops::Range<usize>, format: RowFormat, n: usize) -> usize {
    let base = range.start;
    let end = range.end;
    let mut reader = csv_reader(&text[range], format.delim);
    let (mut rec, mut idx) = (::csv::ByteRecord::new(), Vec::new());
    let mut row = 0;
    while let Ok(true) = reader.read_byte_record(&mut rec) {
        if !row_fields(&rec, format.delim.is_none(), &mut idx) {
            continue;
        }
        if row == n {
            return base + rec.position().map_or(0, |p| p.byte() as usize);
        }
        row += 1;
    }
    end
}

/// The sample rate \[Hz\] of the time column `t` \[s\]; `line_of` gives the line of a sample.
fn fs_from_time(t: &[f64], line_of: &dyn Fn(usize) -> usize, tol: f64) -> Result<f64, RideError> {
    if !(tol.is_finite() && tol > 0.0) {
        return Err(RideError::InvalidParameter {
            name: "time tolerance",
            value: tol,
            reason: "must be finite and > 0",
        });
    }
    let n = t.len();
    if n < 2 {
        return Err(RideError::TooFewSamples {
            got: n,
            need: 2,
            reason: "deriving the sample rate from the time column".into(),
        });
    }
    let nominal = (t[n - 1] - t[0]) / (n - 1) as f64;
    // Non-increasing steps first: they are the most likely mistake (unsorted or repeated rows).
    let first_bad = (1..n).find(|&i| t[i] - t[i - 1] <= 0.0);
    let steps = first_bad.into_iter().chain(1..n);
    for i in steps {
        let dt = t[i] - t[i - 1];
        if nominal <= 0.0 || (dt - nominal).abs() > tol * nominal {
            return Err(RideError::NonUniformTime {
                line: line_of(i),
                dt_s: dt,
                nominal_s: nominal,
                tolerance_pct: 100.0 * tol,
            });
        }
    }
    Ok(1.0 / nominal)
}

/// Read an acceleration CSV and compute every ride index (see the module documentation).
///
/// The CLI maps `railcosim ride-index <file.csv> \[--fs <Hz>\] \[--columns <SPEC>\] \[--json\]` onto
/// this: `--columns` through [`ColumnSpec::parse`], `--json` by serialising the [`CsvReport`],
/// otherwise by printing it.
pub fn ride_index_csv(path: impl AsRef<Path>, opts: &CsvOptions) -> Result<CsvReport, RideError> {
    let path = path.as_ref();
    let d = read_acceleration_csv(path, &opts.columns, opts.fs, opts.time_tolerance)?;
    let mut set = SignalSet::new(&d.vertical, &d.lateral, d.fs_hz, opts.settle_s)
        .with_displacements(d.vertical_disp.as_deref(), d.lateral_disp.as_deref());
    if let Some(x) = &d.longitudinal {
        set = set.with_longitudinal(x);
    }
    let mut config = opts.config.clone();
    if opts.fft_below_hz.is_some_and(|f| d.fs_hz < f) {
        config.iso.method = crate::WeightingMethod::Fft;
    }
    let indices = RideIndices::compute(&set, &config)?;
    Ok(CsvReport {
        file: path.display().to_string(),
        data_rows: d.vertical.len(),
        fs_hz: d.fs_hz,
        fs_source: d.fs_source,
        columns: d.columns,
        indices,
    })
}

impl fmt::Display for FsSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FsSource::Given => "given",
            FsSource::TimeColumn => "from the time column",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_decimals_are_fast_float2s_values_and_lengths() {
        // Where it gives a number, fast-float2's value (bit for bit) and length.
        let same = |f: &str| {
            let fast = fast_float2::parse_partial::<f64, _>(f.as_bytes()).ok();
            let plain = plain_decimal(f.as_bytes());
            if let Some((v, len)) = plain {
                let (w, wlen) = fast.unwrap_or_else(|| panic!("{f:?}: fast-float2 refuses"));
                assert_eq!((v.to_bits(), len), (w.to_bits(), wlen), "{f:?}");
            }
            plain.is_some()
        };
        for f in [
            "0",
            "-0",
            "+0",
            "5.",
            ".5",
            "-.5",
            "+1.5",
            "007",
            "0.063332",
            "3599.995",
            "1.2.3",
            "1,2",
            "9007199254740992",
            "-12345678.1234567",
        ] {
            assert!(same(f), "{f:?}: not taken");
        }
        // Left to fast-float2: exponents, too many digits, not numbers.
        for f in [
            "1e3",
            "1.5e",
            "1.5E-2",
            "-",
            "+",
            ".",
            "",
            "inf",
            "nan",
            "-infinity",
            "-1e",
            "12345678901234567890",
            "9007199254740993",
            "123456789.123456789",
            "0.00000000000000000001",
            "0.1000000000000000055511151231257827",
        ] {
            assert!(!same(f), "{f:?}: taken");
        }
        // Numbers as a recorder or a spreadsheet writes them, 0 to 19 decimals: taken
        // when their digits fit in 15.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for i in 0..20_000 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let v = (x >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((i % 9) as i32 - 3);
            let f = format!("{}{:.*}", ["", "-"][i % 2], i % 20, v);
            let digits = f.bytes().filter(u8::is_ascii_digit).count();
            assert!(same(&f) || digits > 15, "{f:?}: not taken");
        }
    }

    #[test]
    fn utf8_in_parts_is_utf8_of_the_whole() {
        // Over 1 MiB, so it is split; lines of multi-byte characters of 2, 3 and 4 bytes.
        let line = "t,é,€,𝄞,x\n";
        let text = line.repeat((1 << 21) / line.len());
        let bytes = text.as_bytes();
        for parts in [1, 2, 3, 7] {
            assert_eq!(
                utf8_in_parts(bytes, parts),
                Some(text.as_str()),
                "{parts} parts"
            );
            assert!(split_rows(bytes, 0, false, parts).len() == parts);
        }
        // Broken at the start, in the middle, at the end; a lone continuation byte just
        // after a line end (where a part starts), a sequence cut by the end.
        let broken = |at: usize, with: &[u8]| {
            let mut b = bytes.to_vec();
            b.splice(at..at, with.iter().copied());
            b
        };
        let middle = bytes.len() / 2;
        let after_newline = middle
            + bytes[middle..]
                .iter()
                .position(|&b| b == b'\n')
                .unwrap_or(0)
            + 1;
        for b in [
            broken(0, &[0xff]),
            broken(middle - middle % line.len() + 3, &[0xe2, 0x82]),
            broken(after_newline, &[0x80]),
            broken(bytes.len(), &[0xf0, 0x9d]),
        ] {
            assert!(std::str::from_utf8(&b).is_err());
            for parts in [1, 2, 3, 7] {
                assert_eq!(utf8_in_parts(&b, parts), None, "{parts} parts");
            }
        }
    }

    /// The rows of `text` (4 fields, columns 0, 1 and 3 wanted) or its first bad row with
    /// its line, read by this module's splitter in parts and by the `csv` crate in one.
    fn read_both(text: &str) -> [Result<Vec<Vec<u64>>, String>; 2] {
        let line = |at| LineCounter::new(text.as_bytes()).line_of_byte(at);
        [false, true].map(|quoted| {
            let format = RowFormat {
                delim: Some(b','),
                fields: 4,
                quoted,
            };
            let parts = split_rows(text.as_bytes(), 0, quoted, 3);
            assert_eq!(parts.len(), if quoted { 1 } else { 3 });
            match read_parts(text, &parts, format, &[0, 1, 3]) {
                Ok(rows) => Ok(rows
                    .columns
                    .iter()
                    .map(|c| c.iter().map(|v| v.to_bits()).collect())
                    .collect()),
                Err(RowError::Ragged { at, found }) => {
                    Err(format!("line {}: {found} fields", line(at)))
                }
                Err(RowError::NonNumeric { at, column, value }) => {
                    Err(format!("line {}: column {column} {value:?}", line(at)))
                }
                Err(RowError::Csv(e)) => Err(e.to_string()),
            }
        })
    }

    #[test]
    fn one_pass_rows_are_the_csv_crates_in_parts_and_errors() {
        // Over 1 MiB (read in parts): plain rows among CRLF and lone-CR line ends, blank
        // lines, comments, spaces around fields, exponents and long mantissas; no line end
        // after the last row.
        let mut text = String::new();
        for k in 0..40_000 {
            let t = format!("{:.3}", k as f64 * 0.005);
            let line = match k % 13 {
                1 => format!("{t},-0.25,x,1.5\r\n"),
                2 => format!("{t}, 0.125 ,y, +2.5e-1\n"),
                3 => format!("# note {k}\n\n  \n{t},.5,z,5.\n"),
                4 => format!("{t},0.1000000000000000055511151231257827,,7\r"),
                5 => format!("  # indented\r\n{t},1E2,w,-0\n"),
                _ => format!("{t},{},v,{}\n", k % 97, -(k as f64) / 7.0),
            };
            text.push_str(&line);
        }
        text.push_str("200.000,1,2,3");
        let [one_pass, csv] = read_both(&text);
        assert_eq!(one_pass.as_ref().map(|c| c[0].len()), Ok(40_001));
        assert_eq!(one_pass, csv);

        // A bad row late in the file: the same error at the same byte; with a second one
        // in an earlier part, that one.
        let line_after = |at: usize| at + text[at..].find('\n').map_or(0, |i| i + 1);
        let (early, late) = (line_after(text.len() / 3), line_after(text.len() * 2 / 3));
        let line = |text: &str, at: usize| LineCounter::new(text.as_bytes()).line_of_byte(at);
        for bad in [
            "1.2.3,0,0,0\n",
            "inf,0,0,0\n",
            "1,2,3\n",
            "1,2,3,4,5\n",
            "1,2,3,4 5\n",
        ] {
            let mut broken = text.clone();
            broken.insert_str(late, bad);
            let [one_pass, csv] = read_both(&broken);
            let want = format!("line {}:", line(&broken, late));
            assert!(
                one_pass.as_ref().is_err_and(|e| e.starts_with(&want)),
                "{one_pass:?}"
            );
            assert_eq!(one_pass, csv, "{bad:?}");
            broken.insert_str(early, "1,2,3,abc\n");
            let [one_pass, csv] = read_both(&broken);
            let want = format!("line {}: column 3 \"abc\"", line(&broken, early));
            assert_eq!(one_pass, Err(want));
            assert_eq!(one_pass, csv, "{bad:?}");
        }
    }
}
