//! Data series and their drawing style.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Default colour cycle (the "Tableau 10" palette): the n-th series of a chart takes
/// `PALETTE[n % 10]` unless it sets its own colour.
pub const PALETTE: [Color; 10] = [
    Color(0x1f, 0x77, 0xb4),
    Color(0xff, 0x7f, 0x0e),
    Color(0x2c, 0xa0, 0x2c),
    Color(0xd6, 0x27, 0x28),
    Color(0x94, 0x67, 0xbd),
    Color(0x8c, 0x56, 0x4b),
    Color(0xe3, 0x77, 0xc2),
    Color(0x7f, 0x7f, 0x7f),
    Color(0xbc, 0xbd, 0x22),
    Color(0x17, 0xbe, 0xcf),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Polyline of the given stroke width [px].
    Line {
        /// Stroke width [px].
        width: f64,
    },
    /// Circles of the given radius [px] at each point.
    Markers {
        /// Radius [px].
        radius: f64,
    },
    /// Both a line and markers.
    LineMarkers {
        /// Stroke width [px].
        width: f64,
        /// Marker radius [px].
        radius: f64,
    },
}

/// One named curve of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not listed in the legend).
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`; extra points of the longer vector are ignored).
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: Style,
    /// Colour; `None` takes the palette colour of the series' position.
    pub color: Option<Color>,
    /// Dashed line.
    pub dashed: bool,
}

impl Series {
    /// A line series (1.5 px).
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            style: Style::Line { width: 1.5 },
            color: None,
            dashed: false,
        }
    }

    /// A marker series (radius 2.5 px).
    pub fn markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: Style::Markers { radius: 2.5 },
            ..Self::line(name, x, y)
        }
    }

    /// A line with markers at the points.
    pub fn line_markers(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            style: Style::LineMarkers {
                width: 1.5,
                radius: 2.5,
            },
            ..Self::line(name, x, y)
        }
    }

    /// A series from `(x, y)` pairs.
    pub fn from_points(name: impl Into<String>, points: &[(f64, f64)], style: Style) -> Self {
        Self {
            style,
            ..Self::line(
                name,
                points.iter().map(|p| p.0).collect(),
                points.iter().map(|p| p.1).collect(),
            )
        }
    }

    /// Sets the colour.
    pub fn color(mut self, c: Color) -> Self {
        self.color = Some(c);
        self
    }

    /// Draws the line dashed (for reference or limit curves).
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// Sets the style.
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The point pairs (x, y) up to the shorter length.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().copied().zip(self.y.iter().copied())
    }
}
