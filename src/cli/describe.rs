//! `railcosim describe <file>` and `railcosim describe --kinds`.

use clap::Args;
use railcosim_launch::LaunchPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `describe`.
#[derive(Debug, Args)]
pub struct DescribeArgs {
    /// Launch file.
    #[arg(required_unless_present = "kinds")]
    pub file: Option<PathBuf>,
    /// List the registered node kinds (ports, required inputs marked `*`, capabilities)
    /// instead of a launch file's graph.
    #[arg(long, conflicts_with = "file")]
    pub kinds: bool,
    /// Override a launch-file value (`speed_kmh=120`, `track.amplitude=0.005`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Prints the graph.
pub fn run(a: DescribeArgs) -> anyhow::Result<ExitCode> {
    let Some(file) = a.file else {
        print!("{}", railcosim_launch::describe_kinds());
        return Ok(ExitCode::SUCCESS);
    };
    let plan = LaunchPlan::load(&file, &a.set)?;
    print!("{}", railcosim_launch::describe(&plan));
    Ok(ExitCode::SUCCESS)
}
