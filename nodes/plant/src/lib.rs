//! Vehicle plants and the plant node.
//!
//! [`two_dof`] is the paper's §3 model (vehicle-model.md §5): carbody and one bogie in bounce,
//! nonlinear springs and primary dampers per element, the secondary vertical damper force
//! from the damper node. Both plants sit behind the same [`node::PlantNode`] and messages.

pub mod node;
pub mod rail_input;
pub mod springs;
pub mod two_dof;

pub use node::{PlantModelConfig, PlantNode};
pub use springs::ExpQuadSpring;
pub use two_dof::{TwoDof, TwoDofParams};
