//! Vehicle plants and the plant node.
//!
//! [`two_dof`] is the paper's §3 model (docs/vehicle-model.md §5): carbody and one bogie in bounce,
//! nonlinear springs and primary dampers per element, the secondary vertical damper force
//! from the damper node. [`vehicle`] is the 23-DOF nonlinear vehicle (docs/vehicle-model.md §1-3) with four
//! MR damper corners; [`linear`], [`modes`] and [`critical_speed`] analyse its linearisation.
//! Both plants sit behind the same [`node::PlantNode`] and messages.

pub mod bench;
pub mod critical_speed;
pub mod fastmath;
pub mod kind;
pub mod linear;
pub mod modes;
pub mod node;
pub mod rail_input;
pub mod springs;
pub mod two_dof;
pub mod vehicle;

pub use bench::{bench_step, BenchFigures};
pub use critical_speed::{critical_speed, CriticalSpeed};
pub use kind::PlantKind;
pub use linear::{linearise, LinearModel};
pub use modes::{modes, rk4_step_limit, Mode, ModesReport};
pub use node::{PlantModelConfig, PlantNode};
pub use springs::ExpQuadSpring;
pub use two_dof::{TwoDof, TwoDofParams};
pub use vehicle::{DamperMode, VehicleError, VehicleModel, VehicleParams};

#[cfg(test)]
mod assembled_tests;
#[cfg(test)]
mod tests;
