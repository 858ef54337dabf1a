//! The controller node and its strategies.
//!
//! Every control law is a small pure type behind the [`Strategy`] trait; the
//! [`ControllerNode`] steps the active strategy on the plant state stamped k-1 and
//! publishes one normalised command per damper corner. The strategy can be swapped live
//! through the `strategy` admin request, effective at a stated tick boundary.

pub mod node;
pub mod passive;
pub mod strategy;

pub use node::ControllerNode;
pub use passive::Passive;
pub use strategy::{Strategy, StrategyConfig, StrategyInput};
