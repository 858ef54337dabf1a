//! `railcosim damper hysteresis`: the MR damper alone under a sinusoidal stroke.

use clap::{Args, Subcommand};
use railcosim_damper::{
    hysteresis, hysteresis_figure, write_hysteresis_csv, HysteresisOptions, HysteresisReport,
};
use railcosim_msgs::parse_command_list;
use std::path::Path;
use std::path::PathBuf;
use std::process::ExitCode;

/// `damper` subcommands.
#[derive(Debug, Subcommand)]
pub enum DamperCmd {
    /// Peak forces and energy per cycle per command; force against time, stroke and rate.
    Hysteresis(HysteresisArgs),
}

/// Arguments of `damper hysteresis` (defaults: the paper's Fig. 15).
#[derive(Debug, Args)]
pub struct HysteresisArgs {
    /// Stroke amplitude [m].
    #[arg(long, default_value_t = 0.00635)]
    pub amplitude: f64,
    /// Frequency [Hz].
    #[arg(long, default_value_t = 10.0)]
    pub frequency: f64,
    /// Commands: `0.25A,0.75A,1.25A`, `0V,2.25V`, or normalised `0,0.5,1`.
    #[arg(long, default_value = "0.25A,0.75A,1.25A")]
    pub command: String,
    /// Force scale factor S (1 = Spencer's laboratory damper).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the figure: a folder gets the paper's Fig. 15 as `fig15-hysteresis.svg`,
    /// `.png` and the data as `fig15-hysteresis.csv`; a path ending in `.svg` or `.png`
    /// gets that one file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the last cycle's series as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// Runs a `damper` subcommand.
pub fn run(cmd: DamperCmd) -> anyhow::Result<ExitCode> {
    let DamperCmd::Hysteresis(a) = cmd;
    let mut opts = HysteresisOptions::paper_fig15();
    opts.amplitude = a.amplitude;
    opts.frequency = a.frequency;
    opts.commands = parse_command_list(&a.command)?;
    opts.mr.scale = a.scale;
    let report = hysteresis(&opts)?;
    if let Some(p) = &a.plot {
        write_plot(&report, p)?;
    }
    if let Some(c) = &a.csv {
        write_hysteresis_csv(&report, c)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Stem of the figure files in a `--plot` folder.
pub const FIG15: &str = "fig15-hysteresis";

/// `--plot`: one `.svg`/`.png` file, or a folder with SVG, PNG and CSV.
fn write_plot(report: &HysteresisReport, p: &Path) -> anyhow::Result<()> {
    let fig = hysteresis_figure(report);
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext.eq_ignore_ascii_case("svg") || ext.eq_ignore_ascii_case("png") {
        fig.save(p)?;
        return Ok(());
    }
    std::fs::create_dir_all(p)?;
    fig.save_both(p, FIG15)?;
    write_hysteresis_csv(report, p.join(format!("{FIG15}.csv")))?;
    Ok(())
}
