//! The 23-DOF nonlinear passenger vehicle (docs/vehicle-model.md §1-3): carbody and two bogies in
//! lateral, bounce, roll, pitch and yaw, four wheelsets in lateral and yaw (their vertical
//! and roll follow the rails), built element by element.
//!
//! - [`params`]: every parameter with the docs/vehicle-model.md §8 values and sources.
//! - [`geometry`]: DOF layout and body-point kinematics (element Jacobians).
//! - [`elements`]: the suspension element list.
//! - [`wheel_rail`]: linear Kalker creep forces.
//! - [`model`]: state, derivative, RK4 step, outputs and run guards.
//! - [`assembled`]: the derivative rearranged once for the integrator (linear laws as one
//!   sparse matrix).

pub mod assembled;
pub mod elements;
pub mod geometry;
pub mod model;
pub mod params;
mod sliced;
pub mod wheel_rail;

pub use elements::{DamperMode, Element, ElementKind};
pub use geometry::{DOF_NAMES, NDOF, NINPUT, NSTATE};
pub use model::{State, TrackInput, VehicleError, VehicleModel};
pub use params::{
    BodyInertia, Dampers, Geometry, Limits, Linear, PrimarySpring, SecondarySpring, SineLaw,
    TanhLaw, VehicleParams, WheelRail as WheelRailParams,
};
