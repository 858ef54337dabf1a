//! `railcosim describe <file>`.

use clap::Args;
use railcosim_launch::LaunchPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `describe`.
#[derive(Debug, Args)]
pub struct DescribeArgs {
    /// Launch file.
    pub file: PathBuf,
    /// Override a launch-file value (`speed_kmh=120`, `track.amplitude=0.005`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Prints the graph.
pub fn run(a: DescribeArgs) -> anyhow::Result<ExitCode> {
    let plan = LaunchPlan::load(&a.file, &a.set)?;
    print!("{}", railcosim_launch::describe(&plan));
    Ok(ExitCode::SUCCESS)
}
