//! Helpers shared by the workspace's tests (a dev-dependency only, never shipped).
//!
//! - [`alloc`]: the counting global allocator behind the "allocates nothing in `step`" and
//!   "memory does not grow with the ticks" tests (docs/cosim-protocol.md §1);
//! - [`run_dir`]: waiting on a launched run's output folder (its `pids.json`, its flushed
//!   time series) and signalling its node processes, for the integration tests.
#![warn(missing_docs)]

pub mod alloc;
pub mod run_dir;
