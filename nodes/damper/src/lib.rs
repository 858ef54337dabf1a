//! Secondary vertical dampers and the damper actuator node.
//!
//! * [`passive`]: the paper's fitted nonlinear damper laws (docs/vehicle-model.md §2.4).
//! * [`spencer`]: Spencer et al. (1997) modified Bouc-Wen MR damper (target paper Eq. 21-25),
//!   parameters in SI, exact force scaling, static preload; [`hysteretic`]: the exact
//!   z(ξ) map; [`integrate`]: the stiff-state integration across a tick; [`mr`]: one
//!   configured rail-size damper (scale S, scheme, command map).
//! * The command map (normalised command ↔ volts ↔ amperes, command parsing) is part of the
//!   wire contract and lives in [`railcosim_msgs::command_map`].
//! * [`failsafe`], [`node`]: the damper node ([`DamperNode`]) with fail-safe, clamping and
//!   live controller swap.
//! * [`mod@hysteresis`]: characterisation under a sinusoidal stroke, CSV and SVG output.
//! * [`mod@bench`]: cost of the four-damper step.

// Units are written in brackets ([N], [m/s]) as everywhere in the project; rustdoc would
// read them as links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod bench;
pub mod error;
pub mod failsafe;
pub mod hysteresis;
pub mod hysteretic;
pub mod integrate;
pub mod kind;
pub mod mr;
pub mod node;
pub mod passive;
pub mod spencer;

#[cfg(test)]
mod accuracy_tests;
#[cfg(test)]
mod node_tests;

pub use bench::bench_four_dampers;
pub use error::DamperError;
pub use hysteresis::{
    hysteresis, hysteresis_figure, plot_hysteresis_svg, write_hysteresis_csv, HysteresisCurve,
    HysteresisOptions, HysteresisReport,
};
pub use integrate::{Cubic, Integrator, Motion, Scheme, TickPlan};
pub use kind::{DamperKind, DamperOptions, DamperOptionsFile};
pub use mr::{MrConfig, MrDamper, StaticPreload, DEFAULT_SCALE};
pub use node::{DamperConfig, DamperModelConfig, DamperNode, DEFAULT_FAILSAFE_AFTER_TICKS};
pub use passive::{SineDamper, TanhDamper};
pub use spencer::{SpencerParams, SpencerState};
