//! The data a [`Figure`] draws, as CSV: one row per plotted point, so the numbers behind a
//! picture pasted into a report can be read back or re-plotted in another tool.
//!
//! Long format, `panel,series,x_label,y_label,x,y`: one table whatever the panels and
//! series hold (series of one figure need not share their abscissae). Points are written in
//! Rust's shortest round-trip form (`{}`: no exponent; `NaN`/`inf` for the points the chart
//! skips), so a value read back equals the series value it came from.

use crate::figure::Figure;
use std::fmt::Write;

/// Header of [`Figure::to_csv`].
pub const CSV_HEADER: &str = "panel,series,x_label,y_label,x,y";

/// `s` as one CSV field: quoted (quotes doubled) when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

impl Figure {
    /// Every plotted point as CSV ([`CSV_HEADER`]); a panel is named by its title, or
    /// `panel <n>` (from 1) when it has none.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(64 * 1024);
        out.push_str(CSV_HEADER);
        out.push('\n');
        for (i, c) in self.panels.iter().enumerate() {
            let panel = if c.title.is_empty() {
                format!("panel {}", i + 1)
            } else {
                c.title.clone()
            };
            let prefix = format!(
                "{},{{}},{},{}",
                csv_field(&panel),
                csv_field(&c.x.label),
                csv_field(&c.y.label)
            );
            for s in &c.series {
                let row = prefix.replacen("{}", &csv_field(&s.name), 1);
                for (x, y) in s.points() {
                    let _ = writeln!(out, "{row},{x},{y}");
                }
            }
        }
        out
    }
}

/// One row of [`Figure::to_csv`].
#[derive(Debug, Clone, PartialEq)]
pub struct DataRow {
    /// Panel title.
    pub panel: String,
    /// Series name.
    pub series: String,
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
}

/// Splits one CSV line into fields (quoted fields with doubled quotes, as [`csv_field`]
/// writes them).
fn split_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let cur = fields.last_mut().expect("fields is never empty");
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(String::new()),
            (c, _) => cur.push(c),
        }
    }
    fields
}

/// Reads the rows of a [`Figure::to_csv`] text back; `Err` names the first line that is
/// not one (wrong header, wrong field count, a number that does not parse).
pub fn read_csv(text: &str) -> Result<Vec<DataRow>, String> {
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim_end() == CSV_HEADER => {}
        other => return Err(format!("header {other:?}, expected {CSV_HEADER:?}")),
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f = split_fields(line);
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|e| format!("line {}: {s:?}: {e}", n + 2))
        };
        if f.len() != 6 {
            return Err(format!("line {}: {} fields, expected 6", n + 2, f.len()));
        }
        rows.push(DataRow {
            x: num(&f[4])?,
            y: num(&f[5])?,
            panel: f[0].clone(),
            series: f[1].clone(),
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Chart, Series};

    #[test]
    fn every_point_is_a_row_with_its_panel_and_series() {
        let fig = Figure::new()
            .panel(
                Chart::new("Force, \"measured\"")
                    .x_label("t [s]")
                    .y_label("F [N]")
                    .series(Series::line("a", vec![0.0, 0.001], vec![1.5, -2.25]))
                    .series(Series::line("b,c", vec![0.1], vec![f64::NAN])),
            )
            .panel(Chart::new("").series(Series::line("d", vec![3.0], vec![0.0025])));
        let csv = fig.to_csv();
        let rows: Vec<&str> = csv.lines().collect();
        assert_eq!(
            rows,
            [
                CSV_HEADER,
                "\"Force, \"\"measured\"\"\",a,t [s],F [N],0,1.5",
                "\"Force, \"\"measured\"\"\",a,t [s],F [N],0.001,-2.25",
                "\"Force, \"\"measured\"\"\",\"b,c\",t [s],F [N],0.1,NaN",
                "panel 2,d,,,3,0.0025",
            ]
        );
        // Values and names round-trip exactly.
        let back = read_csv(&csv).unwrap();
        assert_eq!(back.len(), 4);
        assert_eq!(back[1].y, -2.25);
        assert_eq!(back[2].series, "b,c");
        assert_eq!(back[0].panel, "Force, \"measured\"");
        assert!(back[2].y.is_nan());
        assert!(read_csv("x,y\n1,2").is_err());
        assert!(read_csv(&format!("{CSV_HEADER}\np,s,a,b,1,zz")).is_err());
    }
}
