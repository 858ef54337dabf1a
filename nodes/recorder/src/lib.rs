//! The recorder node: keeps every tick, detects gaps from tick numbers, computes the
//! carbody's rms acceleration and displacement after a settling time, and writes a CSV
//! time series and a JSON summary per run.
//!
//! `step` only copies the tick's inputs into preallocated storage; the CSV rows are
//! written in [`railcosim_runtime::Node::flush`], which the shell calls between steps, so a
//! recorder killed mid-run leaves a CSV readable up to the last flushed tick.

pub mod channels;
pub mod csv;
pub mod node;
pub mod summary;

pub use node::{RecorderConfig, RecorderNode};
pub use summary::{PointStats, RunSummary};
