//! One panel: axes, ticks, grid, series and legend.

use crate::series::{Series, Style, PALETTE};
use crate::svg::{self, escape, px, Text};
use crate::ticks::{log_ticks, nice_step, step_ticks, Tick};
use std::fmt::Write;

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Base-10 logarithmic; non-positive values are skipped.
    Log,
}

/// One axis of a chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Axis {
    /// Label with unit, e.g. `"f [Hz]"`.
    pub label: String,
    /// Scale.
    pub scale: Scale,
    /// Fixed lower end (data units); `None`: automatic.
    pub min: Option<f64>,
    /// Fixed upper end (data units); `None`: automatic.
    pub max: Option<f64>,
}

impl Axis {
    fn usable(&self, v: f64) -> bool {
        v.is_finite() && (self.scale == Scale::Linear || v > 0.0)
    }

    /// Resolved range (lo < hi) from the fixed ends and the data values; automatic linear
    /// ends are rounded out to the tick step for about `target` intervals.
    /// The third value is the linear tick step (0 for log axes).
    fn range(&self, data: impl Iterator<Item = f64>, target: usize) -> (f64, f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in data.filter(|&v| self.usable(v)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        let fixed_lo = self.min.filter(|&v| self.usable(v));
        let fixed_hi = self.max.filter(|&v| self.usable(v));
        if let Some(v) = fixed_lo {
            lo = v;
        }
        if let Some(v) = fixed_hi {
            hi = v;
        }
        match self.scale {
            Scale::Linear => {
                if !(lo.is_finite() && hi.is_finite()) {
                    (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
                        (true, false) => (lo, lo + 1.0),
                        (false, true) => (hi - 1.0, hi),
                        _ => (0.0, 1.0),
                    };
                }
                if hi < lo {
                    std::mem::swap(&mut lo, &mut hi);
                }
                if hi == lo {
                    let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
                    if fixed_lo.is_none() {
                        lo -= pad;
                    }
                    if fixed_hi.is_none() || hi == lo {
                        hi += pad;
                    }
                }
                let step = nice_step(hi - lo, target);
                if fixed_lo.is_none() {
                    lo = (lo / step + 1e-9).floor() * step;
                }
                if fixed_hi.is_none() {
                    hi = (hi / step - 1e-9).ceil() * step;
                }
                let step = if fixed_lo.is_some() || fixed_hi.is_some() {
                    nice_step(hi - lo, target)
                } else {
                    step
                };
                (lo, hi, step)
            }
            Scale::Log => {
                if !(lo.is_finite() && hi.is_finite()) {
                    (lo, hi) = match (lo.is_finite(), hi.is_finite()) {
                        (true, false) => (lo, lo * 10.0),
                        (false, true) => (hi / 10.0, hi),
                        _ => (1.0, 10.0),
                    };
                }
                if hi < lo {
                    std::mem::swap(&mut lo, &mut hi);
                }
                if fixed_lo.is_none() {
                    lo = 10f64.powf((lo.log10() + 1e-9).floor());
                }
                if fixed_hi.is_none() {
                    hi = 10f64.powf((hi.log10() - 1e-9).ceil());
                }
                if hi <= lo {
                    hi = lo * 10.0;
                }
                (lo, hi, 0.0)
            }
        }
    }

    fn ticks(&self, lo: f64, hi: f64, step: f64) -> Vec<Tick> {
        match self.scale {
            Scale::Linear => step_ticks(lo, hi, step),
            Scale::Log => log_ticks(lo, hi),
        }
    }
}

/// Where the legend box goes inside the plot area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Top right corner (default).
    #[default]
    TopRight,
    /// Top left corner.
    TopLeft,
    /// Bottom right corner.
    BottomRight,
    /// Bottom left corner.
    BottomLeft,
    /// No legend.
    Hidden,
}

/// A chart (one panel of a [`crate::Figure`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    /// Title drawn above the plot area.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Curves, drawn in order.
    pub series: Vec<Series>,
    /// Legend placement.
    pub legend: LegendPosition,
}

/// Pixel box of a panel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PanelBox {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

struct Map {
    lo: f64,
    hi: f64,
    log: bool,
    p0: f64,
    p1: f64,
}

impl Map {
    fn new(axis: &Axis, lo: f64, hi: f64, p0: f64, p1: f64) -> Self {
        let log = axis.scale == Scale::Log;
        let (lo, hi) = if log {
            (lo.log10(), hi.log10())
        } else {
            (lo, hi)
        };
        Self {
            lo,
            hi,
            log,
            p0,
            p1,
        }
    }
    fn at(&self, v: f64) -> f64 {
        let v = if self.log { v.log10() } else { v };
        let p = self.p0 + (v - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0);
        p.clamp(-1e6, 1e6)
    }
}

impl Chart {
    /// An empty chart with a title.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Default::default()
        }
    }
    /// Sets the x-axis label (with unit).
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x.label = label.into();
        self
    }
    /// Sets the y-axis label (with unit).
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y.label = label.into();
        self
    }
    /// Logarithmic x axis.
    pub fn x_log(mut self) -> Self {
        self.x.scale = Scale::Log;
        self
    }
    /// Logarithmic y axis.
    pub fn y_log(mut self) -> Self {
        self.y.scale = Scale::Log;
        self
    }
    /// Fixes the x range.
    pub fn x_range(mut self, min: f64, max: f64) -> Self {
        self.x.min = Some(min);
        self.x.max = Some(max);
        self
    }
    /// Fixes the y range.
    pub fn y_range(mut self, min: f64, max: f64) -> Self {
        self.y.min = Some(min);
        self.y.max = Some(max);
        self
    }
    /// Adds a series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
    /// Adds a series in place.
    pub fn push(&mut self, s: Series) {
        self.series.push(s);
    }
    /// Sets the legend position.
    pub fn legend(mut self, pos: LegendPosition) -> Self {
        self.legend = pos;
        self
    }

    /// Room at the top of a linear y axis for a legend in a top corner: the upper end is
    /// set so that the data (finite points) fill the lower `1 - share` of the height, the
    /// legend the top `share` (0 < share < 1; otherwise, or without data, unchanged).
    pub fn headroom(mut self, share: f64) -> Self {
        let (lo, hi) = self
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        if self.y.scale == Scale::Linear && share > 0.0 && share < 1.0 && hi > lo {
            let lo = self.y.min.unwrap_or(lo);
            self.y.max = Some(hi + (hi - lo) * share / (1.0 - share));
        }
        self
    }

    /// Resolved (x range, y range) for about 5 tick intervals on each axis: automatic ends
    /// from the points usable on both axes.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (x, y) = self.ranges_for(5, 5);
        ((x.0, x.1), (y.0, y.1))
    }

    /// Ranges and linear tick steps (lo, hi, step; step 0 on a log axis) for about
    /// `x_target` and `y_target` tick intervals.
    pub fn ranges_for(
        &self,
        x_target: usize,
        y_target: usize,
    ) -> ((f64, f64, f64), (f64, f64, f64)) {
        let usable = |(x, y): &(f64, f64)| self.x.usable(*x) && self.y.usable(*y);
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points().filter(usable).map(|p| p.0));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points().filter(usable).map(|p| p.1));
        (self.x.range(xs, x_target), self.y.range(ys, y_target))
    }

    /// Draws the chart into `b`; `id` makes the clip-path id unique.
    pub(crate) fn render(&self, out: &mut String, b: PanelBox, id: usize) {
        let x_target = ((b.w / 90.0).round() as usize).clamp(2, 8);
        let y_target = ((b.h / 60.0).round() as usize).clamp(2, 8);
        let ((x_lo, x_hi, x_step), (y_lo, y_hi, y_step)) = self.ranges_for(x_target, y_target);
        let y_ticks = self.y.ticks(y_lo, y_hi, y_step);
        let x_ticks = self.x.ticks(x_lo, x_hi, x_step);
        let widest = y_ticks
            .iter()
            .filter_map(|t| t.label.as_ref().map(|l| l.chars().count()))
            .max()
            .unwrap_or(1) as f64;
        let left = (widest * 6.5 + 34.0).max(56.0);
        let (top, right, bottom) = (28.0, 16.0, 46.0);
        let (ax, ay) = (b.x + left, b.y + top);
        let (aw, ah) = (
            (b.w - left - right).max(10.0),
            (b.h - top - bottom).max(10.0),
        );
        let mx = Map::new(&self.x, x_lo, x_hi, ax, ax + aw);
        let my = Map::new(&self.y, y_lo, y_hi, ay + ah, ay);

        let _ = writeln!(out, "<g class=\"panel\">");
        svg::rect(out, ax, ay, aw, ah, "fill=\"white\" stroke=\"none\"");
        // Grid and ticks.
        for t in &x_ticks {
            let p = mx.at(t.value);
            let (color, w) = if t.label.is_some() {
                ("#d0d0d0", 0.8)
            } else {
                ("#ececec", 0.6)
            };
            svg::line(out, p, ay, p, ay + ah, color, w);
            svg::line(out, p, ay + ah, p, ay + ah + 4.0, "#333333", 1.0);
            if let Some(l) = &t.label {
                Text {
                    x: p,
                    y: ay + ah + 16.0,
                    size: 11.0,
                    anchor: "middle",
                    rotate: false,
                    bold: false,
                    body: l,
                }
                .write(out);
            }
        }
        for t in &y_ticks {
            let p = my.at(t.value);
            let (color, w) = if t.label.is_some() {
                ("#d0d0d0", 0.8)
            } else {
                ("#ececec", 0.6)
            };
            svg::line(out, ax, p, ax + aw, p, color, w);
            svg::line(out, ax - 4.0, p, ax, p, "#333333", 1.0);
            if let Some(l) = &t.label {
                Text {
                    x: ax - 6.0,
                    y: p + 4.0,
                    size: 11.0,
                    anchor: "end",
                    rotate: false,
                    bold: false,
                    body: l,
                }
                .write(out);
            }
        }
        // Zero line on linear axes crossing zero.
        if self.y.scale == Scale::Linear && y_lo < 0.0 && y_hi > 0.0 {
            let p = my.at(0.0);
            svg::line(out, ax, p, ax + aw, p, "#999999", 0.8);
        }
        if self.x.scale == Scale::Linear && x_lo < 0.0 && x_hi > 0.0 {
            let p = mx.at(0.0);
            svg::line(out, p, ay, p, ay + ah, "#999999", 0.8);
        }
        // Series, clipped to the plot area.
        let _ = writeln!(out, "<clipPath id=\"clip{id}\">");
        svg::rect(out, ax, ay, aw, ah, "");
        let _ = writeln!(out, "</clipPath>");
        let _ = writeln!(out, "<g clip-path=\"url(#clip{id})\">");
        for (i, s) in self.series.iter().enumerate() {
            self.render_series(out, s, i, &mx, &my);
        }
        let _ = writeln!(out, "</g>");
        svg::rect(
            out,
            ax,
            ay,
            aw,
            ah,
            "fill=\"none\" stroke=\"#333333\" stroke-width=\"1\"",
        );
        // Labels.
        if !self.title.is_empty() {
            Text {
                x: ax + aw / 2.0,
                y: b.y + 18.0,
                size: 13.0,
                anchor: "middle",
                rotate: false,
                bold: true,
                body: &self.title,
            }
            .write(out);
        }
        if !self.x.label.is_empty() {
            Text {
                x: ax + aw / 2.0,
                y: ay + ah + 36.0,
                size: 12.0,
                anchor: "middle",
                rotate: false,
                bold: false,
                body: &self.x.label,
            }
            .write(out);
        }
        if !self.y.label.is_empty() {
            Text {
                x: b.x + 14.0,
                y: ay + ah / 2.0,
                size: 12.0,
                anchor: "middle",
                rotate: true,
                bold: false,
                body: &self.y.label,
            }
            .write(out);
        }
        self.render_legend(out, ax, ay, aw, ah);
        let _ = writeln!(out, "</g>");
    }

    fn color_of(s: &Series, i: usize) -> String {
        s.color.unwrap_or(PALETTE[i % PALETTE.len()]).hex()
    }

    fn render_series(&self, out: &mut String, s: &Series, i: usize, mx: &Map, my: &Map) {
        let color = Self::color_of(s, i);
        let dash = if s.dashed {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let (line_w, radius) = match s.style {
            Style::Line { width } => (Some(width), None),
            Style::Markers { radius } => (None, Some(radius)),
            Style::LineMarkers { width, radius } => (Some(width), Some(radius)),
        };
        let ok = |&(x, y): &(f64, f64)| self.x.usable(x) && self.y.usable(y);
        if let Some(w) = line_w {
            let mut seg = String::new();
            let mut n = 0usize;
            let flush = |seg: &mut String, n: &mut usize, out: &mut String| {
                if *n >= 2 {
                    let _ = writeln!(
                        out,
                        "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"{w}\" stroke-linejoin=\"round\"{dash} points=\"{}\"/>",
                        seg.trim_end()
                    );
                }
                seg.clear();
                *n = 0;
            };
            for p in s.points() {
                if ok(&p) {
                    px(&mut seg, mx.at(p.0));
                    seg.push(',');
                    px(&mut seg, my.at(p.1));
                    seg.push(' ');
                    n += 1;
                } else {
                    flush(&mut seg, &mut n, out);
                }
            }
            flush(&mut seg, &mut n, out);
        }
        if let Some(r) = radius {
            let _ = writeln!(out, "<g fill=\"{color}\" stroke=\"none\">");
            for p in s.points().filter(ok) {
                out.push_str("<circle cx=\"");
                px(out, mx.at(p.0));
                out.push_str("\" cy=\"");
                px(out, my.at(p.1));
                let _ = writeln!(out, "\" r=\"{r}\"/>");
            }
            let _ = writeln!(out, "</g>");
        }
    }

    fn render_legend(&self, out: &mut String, ax: f64, ay: f64, aw: f64, ah: f64) {
        if self.legend == LegendPosition::Hidden {
            return;
        }
        let entries: Vec<(usize, &Series)> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.name.is_empty())
            .collect();
        if entries.is_empty() {
            return;
        }
        let longest = entries
            .iter()
            .map(|(_, s)| s.name.chars().count())
            .max()
            .unwrap_or(0) as f64;
        let (w, h) = (longest * 6.6 + 40.0, entries.len() as f64 * 16.0 + 8.0);
        let (lx, ly) = match self.legend {
            LegendPosition::TopLeft => (ax + 8.0, ay + 8.0),
            LegendPosition::BottomRight => (ax + aw - w - 8.0, ay + ah - h - 8.0),
            LegendPosition::BottomLeft => (ax + 8.0, ay + ah - h - 8.0),
            _ => (ax + aw - w - 8.0, ay + 8.0),
        };
        let _ = writeln!(out, "<g class=\"legend\">");
        svg::rect(
            out,
            lx,
            ly,
            w,
            h,
            "fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999999\" stroke-width=\"0.8\"",
        );
        for (row, (i, s)) in entries.iter().enumerate() {
            let yy = ly + 12.0 + row as f64 * 16.0;
            let color = Self::color_of(s, *i);
            match s.style {
                Style::Markers { radius } => {
                    out.push_str("<circle cx=\"");
                    px(out, lx + 18.0);
                    out.push_str("\" cy=\"");
                    px(out, yy - 4.0);
                    let _ = writeln!(out, "\" r=\"{radius}\" fill=\"{color}\"/>");
                }
                Style::Line { width } | Style::LineMarkers { width, .. } => {
                    let dash = if s.dashed {
                        " stroke-dasharray=\"6 4\""
                    } else {
                        ""
                    };
                    out.push_str("<line x1=\"");
                    px(out, lx + 6.0);
                    out.push_str("\" y1=\"");
                    px(out, yy - 4.0);
                    out.push_str("\" x2=\"");
                    px(out, lx + 30.0);
                    out.push_str("\" y2=\"");
                    px(out, yy - 4.0);
                    let _ = writeln!(
                        out,
                        "\" stroke=\"{color}\" stroke-width=\"{width}\"{dash}/>"
                    );
                }
            }
            let _ = writeln!(
                out,
                "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\">{}</text>",
                lx + 36.0,
                yy,
                escape(&s.name)
            );
        }
        let _ = writeln!(out, "</g>");
    }
}
