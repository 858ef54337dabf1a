//! Track irregularity generators and the track node.
//!
//! A [`Profile`] gives the rail geometry as a function of track position x [m]; the
//! [`TrackNode`] samples it under every wheelset at x_j = x0 + V t - l_j (exact lags at any
//! speed, spec vehicle-model.md §4.1) at the three RK4 stage times of each tick.

pub mod bump;
pub mod eq19;
pub mod node;
pub mod profile;

pub use bump::Bump;
pub use eq19::HarmonicProfile;
pub use node::{TrackConfig, TrackNode, WHEELSET_OFFSETS};
pub use profile::{Profile, ProfileSample};
