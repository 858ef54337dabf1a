//! Command-line interface (clap derive).

pub mod acl;
pub mod anfis;
pub mod bench;
pub mod compare;
pub mod damper;
pub mod describe;
pub mod flood;
pub mod foxglove;
pub mod launch;
pub mod node;
pub mod ride_index;
pub mod router;
pub mod study;
pub mod track;
pub mod tune;
pub mod vehicle;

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
    /// Modes of the linearised 23-DOF vehicle at a speed (frequency, damping, dominant DOF).
    Modes(vehicle::ModesArgs),
    /// Linear critical (hunting) speed of the 23-DOF vehicle.
    CriticalSpeed(vehicle::CriticalArgs),
    /// Write a generated track profile to CSV for inspection.
    Track(track::TrackArgs),
    /// MR damper characterisation.
    #[command(subcommand)]
    Damper(damper::DamperCmd),
    /// Benchmarks: in-process and five-process tick rates, Zenoh round trip, realtime jitter,
    /// model step costs.
    Bench(bench::BenchArgs),
    /// One end of a transport measurement of `bench` (started by `bench` itself).
    #[command(hide = true)]
    BenchPeer(bench::transport::PeerArgs),
    /// Every ride index (Sperling, ISO 2631, EN 12299) of an acceleration CSV.
    RideIndex(ride_index::RideIndexArgs),
    /// Run a study: `paper` = PSS, Sa-L, Sa-H, Sa-C at 60-300 km/h, the paper's tables;
    /// `controllers` = every control law against passive, ranked.
    Study(study::StudyArgs),
    /// Tune a control law's gains for a ride objective (held-out seed evaluation).
    Tune(tune::TuneArgs),
    /// A misbehaving session beside a run, for measuring and testing its flood defence.
    #[command(hide = true)]
    Flood(flood::FloodArgs),
    /// Run a Zenoh router (what zenohd does): one per host of a multi-host run.
    Router(router::RouterArgs),
    /// Write the router configs and users file of a multi-host run, with the access
    /// control derived from the launch file's graph.
    Acl(acl::AclArgs),
    /// ANFIS benchmarks and the MR-damper identification.
    Anfis(anfis::AnfisArgs),
    /// The paper's controller comparison on the 2-DOF model (rise, settling, overshoot, force).
    CompareControllers(compare::CompareArgs),
    /// Live view of a running run in Foxglove: a Foxglove WebSocket server on a local port
    /// with the carbody accelerations, damper forces, active controller and ride indices.
    Foxglove(foxglove::FoxgloveArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Launch(a) => launch::run(a),
        Command::Node(a) => node::run(a),
        Command::Describe(a) => describe::run(a),
        Command::Modes(a) => vehicle::modes(a),
        Command::CriticalSpeed(a) => vehicle::critical(a),
        Command::Track(a) => track::run(a),
        Command::Damper(c) => damper::run(c),
        Command::Bench(a) => bench::run(a),
        Command::BenchPeer(a) => bench::transport::peer(a),
        Command::RideIndex(a) => ride_index::run(a),
        Command::Study(a) => study::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Flood(a) => flood::run(a),
        Command::Router(a) => router::run(a),
        Command::Acl(a) => acl::run(a),
        Command::Anfis(a) => anfis::run(a),
        Command::CompareControllers(a) => compare::run(a),
        Command::Foxglove(a) => foxglove::run(a),
    }
}
