//! Track irregularity generators and the track node.
//!
//! A [`Profile`] gives the rail geometry as a function of track position x [m]; the
//! [`TrackNode`] samples it under every wheelset at x_j = x0 + V t - l_j (exact lags at any
//! speed, docs/vehicle-model.md §4.1) at the three RK4 stage times of each tick.
//!
//! Generators:
//! * [`HarmonicProfile`]: the paper's Eq. 19-20 cusp (docs/vehicle-model.md §4.1);
//! * [`Bump`]: the paper's Eq. 34 event (docs/vehicle-model.md §5);
//! * [`RandomTrack`]: vertical profile, cross-level and alignment from the FRA class 1-6 or
//!   German low/high interference spectra ([`Spectrum`], docs/vehicle-model.md §4.2), synthesised in space by
//!   the spectral method (docs/vehicle-model.md §4.3);
//! * [`MeasuredProfile`]: a measured profile read from CSV (`x,z_left,z_right,y_align`).
//!
//! [`write_profile_csv`] and [`profile_from_spec`] serve `railcosim track <spec> --length <m>
//! --out <file.csv>`.

pub mod bump;
pub mod eq19;
pub mod error;
pub mod kind;
pub mod measured;
pub mod node;
pub mod profile;
pub mod random;
pub mod spectrum;

pub use bump::Bump;
pub use eq19::HarmonicProfile;
pub use error::TrackError;
pub use kind::TrackKind;
pub use measured::{write_profile, write_profile_csv, Interpolation, MeasuredProfile, CSV_COLUMNS};
pub use node::{
    profile_from_spec, ProfileConfig, TrackConfig, TrackNode, DEFAULT_TRACK_LENGTH, LENGTH_MARGIN,
    WHEELSET_OFFSETS,
};
pub use profile::{Profile, ProfileSample};
pub use random::{Components, RandomTrack, RandomTrackSpec};
pub use spectrum::{Component, Spectrum};
