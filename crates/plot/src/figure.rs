//! A figure: panels on a grid, written as one SVG document.

use crate::chart::{Chart, PanelBox};
use crate::error::PlotError;
use crate::svg::{escape, Text};
use std::fmt::Write;
use std::path::Path;

/// One or more [`Chart`] panels laid out row by row on a grid of `columns`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Figure title (empty: none).
    pub title: String,
    /// Panels, filled row by row.
    pub panels: Vec<Chart>,
    /// Number of grid columns (at least 1).
    pub columns: usize,
    /// Panel width [px].
    pub panel_width: f64,
    /// Panel height [px].
    pub panel_height: f64,
}

impl Default for Figure {
    fn default() -> Self {
        Self {
            title: String::new(),
            panels: Vec::new(),
            columns: 1,
            panel_width: 520.0,
            panel_height: 340.0,
        }
    }
}

impl Figure {
    /// An empty single-column figure with 520 x 340 px panels.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the title.
    pub fn title(mut self, t: impl Into<String>) -> Self {
        self.title = t.into();
        self
    }
    /// Adds a panel.
    pub fn panel(mut self, c: Chart) -> Self {
        self.panels.push(c);
        self
    }
    /// Adds a panel in place.
    pub fn push(&mut self, c: Chart) {
        self.panels.push(c);
    }
    /// Sets the number of grid columns.
    pub fn columns(mut self, n: usize) -> Self {
        self.columns = n.max(1);
        self
    }
    /// Sets the panel size [px].
    pub fn panel_size(mut self, width: f64, height: f64) -> Self {
        self.panel_width = width;
        self.panel_height = height;
        self
    }

    /// Grid (rows, columns) actually used.
    pub fn grid(&self) -> (usize, usize) {
        let cols = self.columns.max(1).min(self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        (rows, cols)
    }

    /// The SVG document.
    pub fn to_svg(&self) -> String {
        let (rows, cols) = self.grid();
        let pw = if self.panel_width.is_finite() {
            self.panel_width.max(120.0)
        } else {
            520.0
        };
        let ph = if self.panel_height.is_finite() {
            self.panel_height.max(100.0)
        } else {
            340.0
        };
        let title_h = if self.title.is_empty() { 0.0 } else { 30.0 };
        let (w, h) = (cols as f64 * pw, rows as f64 * ph + title_h);
        let mut out = String::with_capacity(4096);
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"Helvetica, Arial, sans-serif\">"
        );
        let _ = writeln!(out, "<title>{}</title>", escape(&self.title));
        let _ = writeln!(
            out,
            "<rect x=\"0\" y=\"0\" width=\"{w:.0}\" height=\"{h:.0}\" fill=\"#fafafa\"/>"
        );
        if !self.title.is_empty() {
            Text {
                x: w / 2.0,
                y: 21.0,
                size: 15.0,
                anchor: "middle",
                rotate: false,
                bold: true,
                body: &self.title,
            }
            .write(&mut out);
        }
        for (i, c) in self.panels.iter().enumerate() {
            let (r, col) = (i / cols, i % cols);
            let b = PanelBox {
                x: col as f64 * pw,
                y: title_h + r as f64 * ph,
                w: pw,
                h: ph,
            };
            c.render(&mut out, b, i);
        }
        out.push_str("</svg>\n");
        out
    }

    /// Writes the figure to `path`: `.svg`, or `.png` (feature `png`, [`crate::png`]); any
    /// other extension is refused with [`PlotError::UnsupportedFormat`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let bytes = match ext.as_str() {
            "svg" => self.to_svg().into_bytes(),
            #[cfg(feature = "png")]
            "png" => crate::png::svg_to_png(&self.to_svg())?,
            _ => {
                return Err(PlotError::UnsupportedFormat {
                    path: path.to_path_buf(),
                    extension: ext,
                })
            }
        };
        std::fs::write(path, bytes).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Writes `<stem>.svg` and `<stem>.png` (feature `png`) into `dir`; returns the paths.
    pub fn save_both(&self, dir: &Path, stem: &str) -> Result<Vec<std::path::PathBuf>, PlotError> {
        let mut out = Vec::new();
        for ext in ["svg", "png"] {
            if ext == "png" && !cfg!(feature = "png") {
                continue;
            }
            let p = dir.join(format!("{stem}.{ext}"));
            self.save(&p)?;
            out.push(p);
        }
        Ok(out)
    }

    /// Writes `<stem>.svg`, `<stem>.png` (feature `png`) and `<stem>.csv` (the plotted
    /// points, [`Figure::to_csv`]) into `dir`, creating it; returns the paths.
    pub fn save_all(&self, dir: &Path, stem: &str) -> Result<Vec<std::path::PathBuf>, PlotError> {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut out = self.save_both(dir, stem)?;
        let p = dir.join(format!("{stem}.csv"));
        std::fs::write(&p, self.to_csv()).map_err(|source| PlotError::Io {
            path: p.clone(),
            source,
        })?;
        out.push(p);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Series, Style};

    /// A tiny XML well-formedness check: balanced, properly nested tags with quoted
    /// attributes, no stray `<` or `&` in text.
    fn check_xml(s: &str) -> Result<usize, String> {
        let mut stack: Vec<String> = Vec::new();
        let mut rest = s;
        let mut elements = 0;
        while let Some(lt) = rest.find('<') {
            check_text(&rest[..lt])?;
            let after = &rest[lt + 1..];
            let gt = after.find('>').ok_or("unterminated tag")?;
            let tag = &after[..gt];
            rest = &after[gt + 1..];
            if let Some(name) = tag.strip_prefix('/') {
                let open = stack.pop().ok_or(format!("close {name} without open"))?;
                if open != name.trim() {
                    return Err(format!("close {name} does not match open {open}"));
                }
                continue;
            }
            let self_closing = tag.ends_with('/');
            let body = tag.trim_end_matches('/');
            let name: String = body.chars().take_while(|c| !c.is_whitespace()).collect();
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ':')
            {
                return Err(format!("bad tag name {name:?}"));
            }
            check_attrs(&body[name.len()..])?;
            elements += 1;
            if !self_closing {
                stack.push(name);
            }
        }
        check_text(rest)?;
        if stack.is_empty() {
            Ok(elements)
        } else {
            Err(format!("unclosed {stack:?}"))
        }
    }

    fn check_text(t: &str) -> Result<(), String> {
        let mut r = t;
        while let Some(a) = r.find('&') {
            let semi = r[a..].find(';').ok_or("bare &")?;
            let ent = &r[a + 1..a + semi];
            if !["amp", "lt", "gt", "quot", "apos"].contains(&ent) {
                return Err(format!("unknown entity {ent}"));
            }
            r = &r[a + semi + 1..];
        }
        if t.contains('>') {
            return Err("bare > in text".into());
        }
        Ok(())
    }

    fn check_attrs(a: &str) -> Result<(), String> {
        let mut r = a.trim();
        while !r.is_empty() {
            let eq = r
                .find('=')
                .ok_or(format!("attribute without value in {a:?}"))?;
            let name = r[..eq].trim();
            if name.is_empty() || name.contains(char::is_whitespace) {
                return Err(format!("bad attribute name {name:?}"));
            }
            let v = r[eq + 1..].trim_start();
            let v = v
                .strip_prefix('"')
                .ok_or(format!("unquoted attribute {name}"))?;
            let end = v.find('"').ok_or("unterminated attribute")?;
            check_text(&v[..end])?;
            if v[..end].contains('<') {
                return Err("< in attribute".into());
            }
            r = v[end + 1..].trim_start();
        }
        Ok(())
    }

    fn sample_figure() -> Figure {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.005).collect();
        let mut y: Vec<f64> = t.iter().map(|t| (12.0 * t).sin() * 1500.0).collect();
        y[50] = f64::NAN;
        y[51] = f64::INFINITY;
        let f: Vec<f64> = (1..200).map(|i| i as f64 * 0.5).collect();
        let psd: Vec<f64> = f.iter().map(|f| 1e-3 / (1.0 + f * f)).collect();
        Figure::new()
            .title("Damper <test> & \"PSD\"")
            .columns(2)
            .panel(
                Chart::new("F-t")
                    .x_label("t [s]")
                    .y_label("F [N]")
                    .series(Series::line("0.25 A", t.clone(), y.clone()))
                    .series(Series::markers(
                        "1.25 A",
                        t.clone(),
                        y.iter().map(|v| v * 0.5).collect(),
                    )),
            )
            .panel(
                Chart::new("PSD")
                    .x_label("f [Hz]")
                    .y_label("S [(m/s²)²/Hz]")
                    .x_log()
                    .y_log()
                    .series(Series::line("body", f.clone(), psd))
                    .series(Series::line("W_b", f, vec![0.0; 199]).dashed().style(
                        Style::LineMarkers {
                            width: 1.0,
                            radius: 1.0,
                        },
                    )),
            )
            .panel(Chart::new("empty"))
    }

    #[test]
    fn svg_is_well_formed() {
        let svg = sample_figure().to_svg();
        let n = check_xml(&svg).unwrap_or_else(|e| panic!("{e}\n{svg}"));
        assert!(n > 50);
        assert!(svg.contains("&lt;test&gt; &amp; &quot;PSD&quot;"));
        assert!(svg.contains("F [N]") && svg.contains("t [s]"));
        // Checker sanity.
        assert!(check_xml("<a><b></a></b>").is_err());
        assert!(check_xml("<a x=1/>").is_err());
        assert!(check_xml("<a>&</a>").is_err());
        assert!(check_xml("<a x=\"1\"><b/>t &amp; u</a>").is_ok());
    }

    #[test]
    fn nan_points_are_skipped_not_drawn() {
        let svg = sample_figure().to_svg();
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        // The first panel's line is broken at the two bad points: two polylines for it.
        let first_panel = svg.split("<g class=\"panel\">").nth(1).unwrap_or_default();
        assert_eq!(first_panel.matches("<polyline").count(), 2);
        // 198 finite markers, 2 skipped.
        assert_eq!(first_panel.matches("<circle").count(), 198 + 1); // + legend marker
                                                                     // The log panel drops the all-zero weighting curve entirely.
        let log_panel = svg.split("<g class=\"panel\">").nth(2).unwrap_or_default();
        assert_eq!(log_panel.matches("<polyline").count(), 1);
    }

    #[test]
    fn log_axis_spans_whole_decades() {
        let (x, y) = sample_figure().panels[1].ranges();
        assert!(
            (x.0 - 0.1).abs() < 1e-12 && (x.1 - 100.0).abs() < 1e-9,
            "{x:?}"
        );
        assert!(y.0 > 0.0 && (y.1 - 1e-3).abs() < 1e-15, "{y:?}");
        let (x, y) = sample_figure().panels[0].ranges();
        assert_eq!(x, (0.0, 1.0));
        assert_eq!(y, (-1500.0, 1500.0));
    }

    #[test]
    fn grid_and_save() {
        let fig = sample_figure();
        assert_eq!(fig.grid(), (2, 2));
        let dir = std::env::temp_dir().join(format!("railcosim-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("fig.svg");
        fig.save(&p).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().starts_with("<svg"));
        fig.save(dir.join("fig.png")).unwrap();
        assert!(std::fs::read(dir.join("fig.png"))
            .unwrap()
            .starts_with(b"\x89PNG"));
        match fig.save(dir.join("fig.pdf")) {
            Err(PlotError::UnsupportedFormat { extension, .. }) => assert_eq!(extension, "pdf"),
            other => panic!("{other:?}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
