//! Helpers shared by the workspace's tests (a dev-dependency only, never shipped).
//!
//! [`alloc`]: the counting global allocator behind the "allocates nothing in `step`" and
//! "memory does not grow with the ticks" tests (docs/cosim-protocol.md §1).
#![warn(missing_docs)]

pub mod alloc;
