//! Secondary vertical dampers and the damper actuator node.
//!
//! [`passive`] holds the paper's fitted nonlinear damper laws (vehicle-model.md §2.4): sine
//! laws with the clamp at the knee and offset removal, and the tanh yaw-damper law. The
//! [`node::DamperNode`] turns the plant's corner strokes and the active controller's
//! commands into one force per corner.

pub mod node;
pub mod passive;

pub use node::{DamperConfig, DamperModelConfig, DamperNode};
pub use passive::{SineDamper, TanhDamper};
