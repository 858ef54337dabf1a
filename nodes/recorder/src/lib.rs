//! The recorder node: keeps every tick, detects gaps from tick numbers, feeds live ride-index
//! monitors, and writes one folder per run:
//!
//! | file | content |
//! |---|---|
//! | `timeseries.csv` | every tick, every recorded channel, units in the header |
//! | `run.mcap` | the same channels (ROS 2 CDR messages with `ros2msg` schemas) plus events and live indices (JSON), in zstd-compressed, indexed chunks (Foxglove opens and plots it) |
//! | `summary.json` | rms values and ride indices (Sperling, ISO 2631, EN 12299) at the CG and above each bogie, gaps, fail-safe intervals, events and their counts, the launch file and the software version |
//! | `acceleration.svg`, `displacement.svg`, `psd.svg` (each with its data as `.csv` beside it) | time histories (cf. the paper's Fig. 16-17) and acceleration spectra with the weighting curves |
//!
//! Memory does not grow with the run: `step` feeds the tick into streaming accumulators
//! (ride indices: [`railcosim_ride::RideStream`]; rms and peaks; plot data thinned on the
//! fly: [`plot_data::PlotData`]) and keeps the row until the next flush;
//! [`railcosim_runtime::Node::flush`], which the shell calls every 1000 ticks, hands the rows
//! to the writer thread ([`writer`]), which writes the CSV rows and the MCAP chunk, each with a
//! single `write`, so a recorder killed mid-run leaves both files readable up to the last
//! flush written. The live window (every flush, over the last `window_s` = 5 s) is handed to
//! the Zenoh shell by [`railcosim_runtime::Node::publications`] (`recorder/indices`).

pub mod cdr;
pub mod channels;
pub mod csv;
pub mod format;
pub mod kind;
pub mod live;
pub mod mcap;
pub mod node;
pub mod options;
pub mod plot_data;
pub mod plots;
pub mod ride;
pub mod summary;
pub mod tick_files;
pub mod topics;
pub mod writer;

pub use kind::RecorderKind;
pub use node::{RecorderConfig, RecorderNode};
pub use options::RecorderOptions;
pub use ride::{Headline, PointRide, POINT_NAMES};
pub use summary::{
    merge_node_reports, read_summary, write_summary, BaselineComparison, ComparedValue, Counts,
    PointStats, RunSummary,
};
