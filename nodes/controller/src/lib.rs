//! The controller node and every control law.
//!
//! Every control law is a small pure type behind the [`Strategy`] trait (one file each:
//! [`passive`], [`sa_low`], [`sa_high`], [`sa_c`], [`skyhook_onoff`],
//! [`skyhook_continuous`], [`groundhook`], [`hybrid`], [`clipped_optimal`] with [`lqr`],
//! [`pi`], [`pid`], [`fuzzy`]), selected in a launch file by [`StrategyConfig`]. Laws that
//! compute a desired force hand it to a [`realise::Realiser`] (Dyke's clipped law, its
//! modified form, or the inverse ANFIS of [`inverse`]). The [`ControllerNode`] steps the
//! active strategy on the plant state stamped k-1 and publishes one normalised command per
//! damper corner; the strategy can be swapped live through the `strategy` admin request,
//! effective at a stated tick boundary.
//!
//! The offline identification that trains the inverse model (GWN data, forward and inverse
//! 27-rule ANFIS) is the `railcosim-identify` crate; [`transient`] holds the bump-response
//! metrics of the controller comparison; [`bench`] the evaluation-cost probes.

// Units are written in brackets ([N], [m/s]) as everywhere in the project; rustdoc would
// read them as links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod bench;
pub mod clipped_optimal;
pub mod corner;
pub mod fuzzy;
pub mod groundhook;
pub mod hybrid;
pub mod inverse;
pub mod kind;
pub mod lqr;
pub mod node;
pub mod passive;
pub mod pi;
pub mod pid;
pub mod realise;
pub mod sa_c;
pub mod sa_high;
pub mod sa_low;
pub mod skyhook_continuous;
pub mod skyhook_onoff;
pub mod strategy;
pub mod transient;

pub use inverse::InverseModel;
pub use kind::ControllerKind;
pub use node::ControllerNode;
pub use passive::Passive;
pub use strategy::{Strategy, StrategyConfig, StrategyInput, STRATEGY_NAMES};
