//! Small SVG charts for railcosim outputs, rendered to PNG with resvg (feature `png`, on by
//! default: [`Figure::save`] writes `.svg` and `.png`, [`Figure::save_both`] both at once,
//! [`Figure::save_all`] both and the plotted data as CSV, [`Figure::to_csv`]).
//!
//! A [`Figure`] holds one or more panels on a grid; each panel is a [`Chart`] with a title,
//! axis labels (write the unit in the label, e.g. `"t [s]"`), linear or logarithmic
//! [`Axis`] scales with "nice" ticks, and any number of [`Series`] drawn as lines and/or
//! markers with a legend and distinct colours. Ranges are automatic unless fixed.
//! Non-finite points (and non-positive values on a log axis) are skipped: a line is broken
//! there, never drawn through them.
//!
//! ```
//! use railcosim_plot::{Chart, Figure, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
//! let x: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
//! let fig = Figure::new()
//!     .title("Example")
//!     .panel(Chart::new("Displacement").x_label("t [s]").y_label("x [m]")
//!         .series(Series::line("x", t.clone(), x)));
//! let svg = fig.to_svg();
//! assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
//! ```

// Units are written in brackets ([px], [s]) as everywhere in the project; rustdoc would
// read them as links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod chart;
pub mod data;
pub mod error;
pub mod figure;
#[cfg(feature = "png")]
pub mod png;
pub mod series;
mod svg;
pub mod ticks;

pub use chart::{Axis, Chart, LegendPosition, Scale};
pub use data::{csv_field, read_csv, DataRow, CSV_HEADER};
pub use error::PlotError;
pub use figure::Figure;
pub use series::{Color, Series, Style, PALETTE};
pub use ticks::{log_ticks, nice_step, nice_ticks, step_ticks, Tick};
