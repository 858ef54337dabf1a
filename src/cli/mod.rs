//! Command-line interface (clap derive).

pub mod anfis;
pub mod compare;
pub mod describe;
pub mod launch;
pub mod node;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// railcosim: rail vehicle + MR damper + ANFIS controller co-simulation over Zenoh.
#[derive(Debug, Parser)]
#[command(name = "railcosim", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a launch file: one process per node over Zenoh (embedded router), or in-process.
    Launch(launch::LaunchArgs),
    /// Run one node of a launch file as this process (the launcher starts these).
    Node(node::NodeArgs),
    /// Print the graph of a launch file.
    Describe(describe::DescribeArgs),
    /// ANFIS benchmarks and the MR-damper identification.
    Anfis(anfis::AnfisArgs),
    /// The paper's controller comparison on the 2-DOF model (rise, settling, overshoot, force).
    CompareControllers(compare::CompareArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Launch(a) => launch::run(a),
        Command::Node(a) => node::run(a),
        Command::Describe(a) => describe::run(a),
        Command::Anfis(a) => anfis::run(a),
        Command::CompareControllers(a) => compare::run(a),
    }
}
