//! Measured profiles read from CSV, and the CSV writer for any [`Profile`].
//!
//! # File format
//!
//! UTF-8 text, comma-separated, one row per track position, **header row required**:
//!
//! ```text
//! # optional comment lines start with '#'; blank lines are skipped
//! x,z_left,z_right,y_align
//! 0,0,0,0
//! 0.05,1.2e-5,9.8e-6,-3.1e-6
//! ```
//!
//! | column | meaning | unit |
//! |---|---|---|
//! | `x` | track position, strictly increasing | m |
//! | `z_left` | left rail vertical irregularity, up positive | m |
//! | `z_right` | right rail vertical irregularity, up positive | m |
//! | `y_align` | alignment, left positive | m |
//!
//! Read with the `csv` crate (RFC 4180: fields may be quoted). Header names are matched
//! case-insensitively after trimming spaces; fields may be padded with spaces. Spacing need not be uniform. [`write_profile_csv`] writes exactly this
//! format (with the profile's description as a leading `#` line and every number in Rust's
//! shortest round-trip form), so a written profile reads back bit-identical at its nodes.

use crate::eq19::fade;
use crate::error::TrackError;
use crate::profile::{Profile, ProfileSample};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The CSV header columns.
pub const CSV_COLUMNS: [&str; 4] = ["x", "z_left", "z_right", "y_align"];

/// How a measured profile is interpolated between its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Piecewise linear; the slope is the secant of each interval (steps at the rows).
    Linear,
    /// Piecewise cubic Hermite with node slopes from the three-point (parabola) formula on
    /// non-uniform rows, one-sided at the ends: C¹, exact for quadratics; the slope is the
    /// derivative of the interpolant.
    #[default]
    Cubic,
}

impl Interpolation {
    /// The TOML name (`linear`, `cubic`).
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Cubic => "cubic",
        }
    }
}

/// A profile given at measured positions (see the module docs for the file format).
///
/// Outside [x_first, x_last] the end values are held with zero slope.
#[derive(Debug, Clone)]
pub struct MeasuredProfile {
    source: String,
    interpolation: Interpolation,
    fade_in: f64,
    x: Vec<f64>,
    /// z_left, z_right, y_align per row [m].
    v: Vec<[f64; 3]>,
    /// Node slopes d/dx (cubic only; empty for linear) [-].
    m: Vec<[f64; 3]>,
}

impl MeasuredProfile {
    /// Reads `path` (see the module docs). Errors name the file, line and column.
    pub fn from_csv(path: &Path, interpolation: Interpolation) -> Result<Self, TrackError> {
        let file = File::open(path).map_err(|source| TrackError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_reader(BufReader::new(file), path, interpolation)
    }

    /// Reads CSV text from `reader`; `path` is only used in errors and the description.
    pub fn from_reader(
        mut reader: impl BufRead,
        path: &Path,
        interpolation: Interpolation,
    ) -> Result<Self, TrackError> {
        let p = || path.to_path_buf();
        let io = |source: std::io::Error| TrackError::Io { path: p(), source };
        let mut text = String::new();
        reader.read_to_string(&mut text).map_err(io)?;
        // A UTF-8 byte-order mark (spreadsheet exports) is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        // Line numbers from byte offsets: the csv crate's count leaves out blank lines.
        let mut lines = railcosim_ride::csv::LineCounter::new(text.as_bytes());
        let mut rows = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let mut record = csv::StringRecord::new();
        let mut header_seen = false;
        let (mut x, mut v) = (Vec::new(), Vec::new());
        while rows.read_record(&mut record).map_err(|e| io(e.into()))? {
            let lineno = lines.line_of_position(record.position());
            let fields: Vec<&str> = record.iter().collect();
            // Blank lines and `#` comments, skipped here: the csv crate's `comment` option
            // leaves the lines it skips out of its line count.
            if fields.first().is_none_or(|f| f.starts_with('#'))
                || (fields.len() == 1 && fields[0].is_empty())
            {
                continue;
            }
            if !header_seen {
                let ok = fields.len() == CSV_COLUMNS.len()
                    && fields
                        .iter()
                        .zip(CSV_COLUMNS)
                        .all(|(f, c)| f.eq_ignore_ascii_case(c));
                if !ok {
                    return Err(TrackError::MissingHeader {
                        path: p(),
                        line: lineno,
                        found: fields.join(",").chars().take(80).collect(),
                    });
                }
                header_seen = true;
                continue;
            }
            if fields.len() != CSV_COLUMNS.len() {
                return Err(TrackError::ColumnCount {
                    path: p(),
                    line: lineno,
                    expected: CSV_COLUMNS.len(),
                    found: fields.len(),
                });
            }
            let mut row = [0.0; 4];
            for ((r, f), column) in row.iter_mut().zip(&fields).zip(CSV_COLUMNS) {
                *r = f
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| TrackError::NotNumeric {
                        path: p(),
                        line: lineno,
                        column,
                        value: f.to_string(),
                    })?;
            }
            if let Some(&previous) = x.last() {
                if row[0] <= previous {
                    return Err(TrackError::NonIncreasing {
                        path: p(),
                        line: lineno,
                        x: row[0],
                        previous,
                    });
                }
            }
            x.push(row[0]);
            v.push([row[1], row[2], row[3]]);
        }
        if !header_seen {
            return Err(TrackError::Empty { path: p() });
        }
        let source = path.display().to_string();
        Self::from_points(x, v, interpolation, 0.0)
            .map_err(|e| match e {
                TrackError::TooFewRows { rows, .. } => TrackError::TooFewRows { path: p(), rows },
                other => other,
            })
            .map(|mut m| {
                m.source = source;
                m
            })
    }

    /// Profile through rows `x` [m] (strictly increasing) with values (z_left, z_right,
    /// y_align) [m], faded in linearly over `fade_in` [m] from x = 0.
    pub fn from_points(
        x: Vec<f64>,
        v: Vec<[f64; 3]>,
        interpolation: Interpolation,
        fade_in: f64,
    ) -> Result<Self, TrackError> {
        let path = PathBuf::from("<points>");
        if x.len() < 2 || v.len() != x.len() {
            return Err(TrackError::TooFewRows {
                path,
                rows: x.len().min(v.len()),
            });
        }
        if !(fade_in.is_finite() && fade_in >= 0.0) {
            return Err(TrackError::Config(format!(
                "fade_in must be >= 0 m, got {fade_in}"
            )));
        }
        for (i, w) in x.windows(2).enumerate() {
            let increasing = w[1] > w[0] && w[0].is_finite() && w[1].is_finite();
            if !increasing {
                return Err(TrackError::NonIncreasing {
                    path,
                    line: i + 2,
                    x: w[1],
                    previous: w[0],
                });
            }
        }
        if v.iter().flatten().any(|z| !z.is_finite()) {
            return Err(TrackError::Config(
                "measured profile values must be finite".into(),
            ));
        }
        let m = match interpolation {
            Interpolation::Linear => Vec::new(),
            Interpolation::Cubic => node_slopes(&x, &v),
        };
        Ok(Self {
            source: path.display().to_string(),
            interpolation,
            fade_in,
            x,
            v,
            m,
        })
    }

    /// The same profile with a linear fade-in over `fade_in` [m] from x = 0.
    pub fn with_fade_in(mut self, fade_in: f64) -> Result<Self, TrackError> {
        if !(fade_in.is_finite() && fade_in >= 0.0) {
            return Err(TrackError::Config(format!(
                "fade_in must be >= 0 m, got {fade_in}"
            )));
        }
        self.fade_in = fade_in;
        Ok(self)
    }

    /// First and last measured position [m].
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.x.len()
    }

    /// Checks that the rows cover [from, to] [m] (the positions a run samples).
    pub fn check_covers(&self, from: f64, to: f64) -> Result<(), TrackError> {
        let (first, last) = self.range();
        if first <= from && last >= to {
            Ok(())
        } else {
            Err(TrackError::NotCovered {
                path: PathBuf::from(&self.source),
                first,
                last,
                need_from: from,
                need_to: to,
            })
        }
    }

    fn raw(&self, x: f64) -> ProfileSample {
        let n = self.x.len();
        let (first, last) = (self.x[0], self.x[n - 1]);
        let hold = |r: &[f64; 3]| ProfileSample {
            z_left: r[0],
            z_right: r[1],
            y_align: r[2],
            ..ProfileSample::default()
        };
        if x.is_nan() {
            return ProfileSample {
                z_left: f64::NAN,
                z_right: f64::NAN,
                y_align: f64::NAN,
                dz_left: f64::NAN,
                dz_right: f64::NAN,
                dy_align: f64::NAN,
            };
        }
        if x <= first {
            return hold(&self.v[0]);
        }
        if x >= last {
            return hold(&self.v[n - 1]);
        }
        // First row > x, in 1..n.
        let j = self.x.partition_point(|&xi| xi <= x);
        let i = j - 1;
        let h = self.x[j] - self.x[i];
        let t = (x - self.x[i]) / h;
        let (a, b) = (&self.v[i], &self.v[j]);
        let mut out = [[0.0; 3]; 2];
        match self.interpolation {
            Interpolation::Linear => {
                for c in 0..3 {
                    out[0][c] = a[c] + t * (b[c] - a[c]);
                    out[1][c] = (b[c] - a[c]) / h;
                }
            }
            Interpolation::Cubic => {
                let (ma, mb) = (&self.m[i], &self.m[j]);
                let (t2, t3) = (t * t, t * t * t);
                let (h00, h10, h01, h11) = (
                    2.0 * t3 - 3.0 * t2 + 1.0,
                    t3 - 2.0 * t2 + t,
                    3.0 * t2 - 2.0 * t3,
                    t3 - t2,
                );
                let (g0, g10, g11) = (6.0 * (t2 - t), 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t);
                for c in 0..3 {
                    out[0][c] = h00 * a[c] + h01 * b[c] + h * (h10 * ma[c] + h11 * mb[c]);
                    out[1][c] = g0 * (a[c] - b[c]) / h + g10 * ma[c] + g11 * mb[c];
                }
            }
        }
        ProfileSample {
            z_left: out[0][0],
            z_right: out[0][1],
            y_align: out[0][2],
            dz_left: out[1][0],
            dz_right: out[1][1],
            dy_align: out[1][2],
        }
    }
}

/// Node slopes of the parabola through each row and its neighbours (one-sided parabola at
/// the ends; the secant when there are only two rows).
fn node_slopes(x: &[f64], v: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = x.len();
    let mut m = vec![[0.0; 3]; n];
    if n == 2 {
        for c in 0..3 {
            let s = (v[1][c] - v[0][c]) / (x[1] - x[0]);
            m[0][c] = s;
            m[1][c] = s;
        }
        return m;
    }
    // Derivative at x[at] of the parabola through rows i0, i0+1, i0+2.
    let parabola = |i0: usize, at: usize, c: usize| {
        let (x0, x1, x2) = (x[i0], x[i0 + 1], x[i0 + 2]);
        let (y0, y1, y2) = (v[i0][c], v[i0 + 1][c], v[i0 + 2][c]);
        let xa = x[at];
        y0 * (2.0 * xa - x1 - x2) / ((x0 - x1) * (x0 - x2))
            + y1 * (2.0 * xa - x0 - x2) / ((x1 - x0) * (x1 - x2))
            + y2 * (2.0 * xa - x0 - x1) / ((x2 - x0) * (x2 - x1))
    };
    for (i, mi) in m.iter_mut().enumerate() {
        let i0 = i.saturating_sub(1).min(n - 3);
        for (c, mc) in mi.iter_mut().enumerate() {
            *mc = parabola(i0, i, c);
        }
    }
    m
}

impl Profile for MeasuredProfile {
    fn sample(&self, x: f64) -> ProfileSample {
        let (w, dw) = fade(x, self.fade_in);
        self.raw(x).faded(w, dw)
    }

    fn describe(&self) -> String {
        let (a, b) = self.range();
        format!(
            "measured profile {}: {} rows over x = {} .. {} m, {} interpolation, fade-in = {} m",
            self.source,
            self.x.len(),
            a,
            b,
            self.interpolation.name(),
            self.fade_in
        )
    }
}

/// Writes `profile` at x = 0, dx, 2 dx, ... up to `length` [m] (the last row is at
/// `length` exactly) to `w` in the CSV format of the module docs.
pub fn write_profile(
    profile: &dyn Profile,
    length: f64,
    dx: f64,
    w: &mut dyn Write,
) -> std::io::Result<()> {
    writeln!(w, "# {}", profile.describe().replace('\n', " "))?;
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    let steps = (length / dx - 1e-9).ceil().max(0.0) as usize;
    for i in 0..=steps {
        let x = if i == steps { length } else { i as f64 * dx };
        let s = profile.sample(x);
        writeln!(w, "{},{},{},{}", x, s.z_left, s.z_right, s.y_align)?;
    }
    w.flush()
}

/// Writes `profile` from x = 0 to `length` [m] every `dx` [m] to the CSV file `out`
/// (columns x,z_left,z_right,y_align; readable by [`MeasuredProfile::from_csv`]).
/// This is the library side of `railcosim track <spec> --length <m> --out <file.csv>`.
pub fn write_profile_csv(
    profile: &dyn Profile,
    length: f64,
    dx: f64,
    out: &Path,
) -> Result<(), TrackError> {
    if !(length.is_finite() && length > 0.0) {
        return Err(TrackError::Config(format!(
            "output length must be > 0 m, got {length}"
        )));
    }
    if !(dx.is_finite() && dx > 0.0 && length / dx <= 1e8) {
        return Err(TrackError::Config(format!(
            "output step must be > 0 m and give at most 1e8 rows, got {dx} m over {length} m"
        )));
    }
    let io = |source| TrackError::Io {
        path: out.to_path_buf(),
        source,
    };
    let file = File::create(out).map_err(io)?;
    let mut w = BufWriter::new(file);
    write_profile(profile, length, dx, &mut w).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::{RandomTrack, RandomTrackSpec};
    use crate::spectrum::Spectrum;

    fn read(text: &str) -> Result<MeasuredProfile, TrackError> {
        MeasuredProfile::from_reader(text.as_bytes(), Path::new("meas.csv"), Interpolation::Cubic)
    }

    fn err(text: &str) -> String {
        let e = read(text).unwrap_err().to_string();
        assert!(
            e.starts_with("meas.csv"),
            "error does not name the file: {e}"
        );
        e
    }

    #[test]
    fn reader_errors_name_file_line_and_column() {
        assert!(err("").contains("empty"));
        assert!(err("# just a comment\n\n").contains("empty"));
        let e = err("0,0,0,0\n1,0,0,0\n");
        assert!(
            e.contains("line 1") && e.contains("missing or wrong header"),
            "{e}"
        );
        let e = err("# c\nx,z_left,z_right\n0,0,0\n");
        assert!(e.contains("line 2") && e.contains("header"), "{e}");
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n1,0,0\n");
        assert!(
            e.contains("line 3") && e.contains("expected 4 columns, found 3"),
            "{e}"
        );
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n1,0,0,0,5\n");
        assert!(e.contains("line 3") && e.contains("found 5"), "{e}");
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n1,0,abc,0\n");
        assert!(
            e.contains("line 3") && e.contains("column z_right") && e.contains("'abc'"),
            "{e}"
        );
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n1,0,0,NaN\n");
        assert!(e.contains("column y_align") && e.contains("NaN"), "{e}");
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n\n1,,0,0\n");
        assert!(e.contains("line 4") && e.contains("column z_left"), "{e}");
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n1,0,0,0\n1,0,0,0\n");
        assert!(
            e.contains("line 4") && e.contains("does not increase"),
            "{e}"
        );
        let e = err("x,z_left,z_right,y_align\n0,0,0,0\n2,0,0,0\n1,0,0,0\n");
        assert!(e.contains("line 4") && e.contains("previous row: 2"), "{e}");
        assert!(err("x,z_left,z_right,y_align\n").contains("0 data row"));
        assert!(err("x,z_left,z_right,y_align\n0,0,0,0\n").contains("1 data row"));
        let missing = Path::new("/nonexistent/railcosim/none.csv");
        let e = MeasuredProfile::from_csv(missing, Interpolation::Linear).unwrap_err();
        assert!(matches!(e, TrackError::Io { .. }));
        assert!(e.to_string().contains("none.csv"), "{e}");
    }

    #[test]
    fn header_and_spacing_are_lenient() {
        let m = read("\u{feff}# made by hand\r\n X , Z_Left,z_right , y_align\r\n0, 1e-3 ,2e-3,3e-3\r\n0.5,0,0,0\r\n")
            .unwrap();
        assert_eq!(m.rows(), 2);
        assert_eq!(m.sample(0.0).z_right, 2e-3);
        // Quoted fields and an indented comment (the csv crate reads the quotes).
        let m = read("x,\"z_left\",z_right,y_align\n  # note\n0,\"1e-3\",0,0\n1,0,0,0\n").unwrap();
        assert_eq!(m.sample(0.0).z_left, 1e-3);
        assert!(m.describe().contains("meas.csv") && m.describe().contains("cubic"));
    }

    #[test]
    fn interpolants_and_their_slopes() {
        // Non-uniform rows of a quadratic: cubic is exact, linear is the chord.
        let x = vec![0.0, 0.3, 1.0, 1.2, 2.5, 3.0];
        let f = |x: f64| 1e-3 * (0.5 + x - 0.7 * x * x);
        let df = |x: f64| 1e-3 * (1.0 - 1.4 * x);
        let v: Vec<[f64; 3]> = x.iter().map(|&x| [f(x), -f(x), 2.0 * f(x)]).collect();
        let cubic =
            MeasuredProfile::from_points(x.clone(), v.clone(), Interpolation::Cubic, 0.0).unwrap();
        let linear = MeasuredProfile::from_points(x, v, Interpolation::Linear, 0.0).unwrap();
        let h = 1e-6;
        for &p in &[0.1, 0.31, 0.99, 1.7, 2.9] {
            let c = cubic.sample(p);
            assert!((c.z_left - f(p)).abs() < 1e-15, "{p}");
            assert!((c.dz_right + df(p)).abs() < 1e-14, "{p}");
            assert!((c.dy_align - 2.0 * df(p)).abs() < 1e-14, "{p}");
            for m in [&cubic, &linear] {
                let s = m.sample(p);
                let fd = (m.sample(p + h).z_left - m.sample(p - h).z_left) / (2.0 * h);
                assert!(
                    (fd - s.dz_left).abs() < 1e-9,
                    "{p}: fd {fd} vs {}",
                    s.dz_left
                );
            }
        }
        let l = linear.sample(0.65);
        assert!((l.z_left - 0.5 * (f(0.3) + f(1.0))).abs() < 1e-16);
        assert!((l.dz_left - (f(1.0) - f(0.3)) / 0.7).abs() < 1e-15);
        // Held beyond the ends with zero slope.
        assert_eq!(cubic.sample(-5.0).z_left, f(0.0));
        assert_eq!(cubic.sample(9.0).y_align, 2.0 * f(3.0));
        assert_eq!(cubic.sample(9.0).dz_left, 0.0);
        assert!(cubic.check_covers(0.0, 3.0).is_ok());
        let e = cubic.check_covers(0.0, 3.5).unwrap_err().to_string();
        assert!(e.contains("3.5"), "{e}");
    }

    #[test]
    fn write_then_read_roundtrips() {
        let mut spec = RandomTrackSpec::new(Spectrum::GermanHigh, 11, 300.0);
        spec.fade_in = 20.0;
        let track = RandomTrack::new(&spec).unwrap();
        let path =
            std::env::temp_dir().join(format!("railcosim-track-rt-{}.csv", std::process::id()));
        write_profile_csv(&track, 300.0, 0.05, &path).unwrap();
        let back = MeasuredProfile::from_csv(&path, Interpolation::Cubic);
        let text = std::fs::read_to_string(&path);
        std::fs::remove_file(&path).unwrap();
        let back = back.unwrap();
        assert!(text
            .unwrap()
            .starts_with("# random track: spectrum = german-high, seed = 11"));
        assert_eq!(back.rows(), 6001);
        assert_eq!(back.range(), (0.0, 300.0));
        for i in (0..6001).step_by(7) {
            let x = i as f64 * 0.05;
            let (a, b) = (track.sample(x), back.sample(x));
            assert_eq!(a.z_left.to_bits(), b.z_left.to_bits(), "x {x}");
            assert_eq!(a.z_right.to_bits(), b.z_right.to_bits(), "x {x}");
            assert_eq!(a.y_align.to_bits(), b.y_align.to_bits(), "x {x}");
        }
        // Between rows the cubic reproduces the track closely (1 m waves on 0.05 m rows).
        let rms = track.band_rms(crate::Component::Vertical);
        for i in 0..1000 {
            let x = 0.3 * i as f64 + 0.021;
            let (a, b) = (track.sample(x), back.sample(x));
            assert!((a.z_left - b.z_left).abs() < 1e-3 * rms, "x {x}");
            assert!((a.dz_left - b.dz_left).abs() < 0.05 * rms, "x {x}");
        }
    }

    #[test]
    fn writer_rejects_bad_arguments() {
        let p = crate::HarmonicProfile::default();
        let out = Path::new("/nonexistent/railcosim/out.csv");
        assert!(matches!(
            write_profile_csv(&p, 0.0, 0.1, out),
            Err(TrackError::Config(_))
        ));
        assert!(matches!(
            write_profile_csv(&p, 10.0, -0.1, out),
            Err(TrackError::Config(_))
        ));
        let e = write_profile_csv(&p, 10.0, 0.1, out).unwrap_err();
        assert!(
            matches!(e, TrackError::Io { .. }) && e.to_string().contains("out.csv"),
            "{e}"
        );
        let mut buf = Vec::new();
        write_profile(&p, 1.0, 0.3, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let xs: Vec<&str> = text
            .lines()
            .skip(2)
            .map(|l| l.split(',').next().unwrap_or(""))
            .collect();
        assert_eq!(xs, ["0", "0.3", "0.6", "0.8999999999999999", "1"]);
    }
}
