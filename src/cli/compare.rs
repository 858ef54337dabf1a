//! `railcosim compare-controllers`: the paper's §3 comparison table.

use crate::compare::{compare, CASES};
use clap::Args;
use railcosim_controller::transient::DEFINITIONS;
use std::process::ExitCode;

/// Arguments of `compare-controllers`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Also run every other law (Sa-L, Sa-H, skyhook, groundhook, hybrid, clipped-optimal).
    #[arg(long)]
    pub all: bool,
    /// Write the paper's Fig. 12 (carbody velocity of every controller, Table 3 figures in
    /// the legend) into this folder as SVG, PNG and CSV.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the comparison and prints the table with the metric definitions.
pub fn run(a: CompareArgs) -> anyhow::Result<ExitCode> {
    let rows = compare(a.all)?;
    if let Some(dir) = &a.plot {
        crate::compare::figure::write(dir, &rows)?;
    }
    if a.json {
        let doc = serde_json::json!({
            "launch_file": "launch/quarter-bump-mr.toml",
            "signal": "carbody velocity above the front damper (2-DOF: the carbody velocity)",
            "definitions": DEFINITIONS,
            "rows": rows,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("2-DOF half vehicle with the rail-size MR damper (launch/quarter-bump-mr.toml), Eq. 34 event at t0 = 5 s");
    for (case, _) in CASES {
        println!();
        println!("{case} case");
        println!(
            "  {:<24} {:>11} {:>12} {:>11} {:>12} {:>14} {:>15}",
            "controller",
            "rise [ms]",
            "settling [s]",
            "overshoot",
            "p1 [m/s]",
            "max force [N]",
            "rms acc [m/s^2]"
        );
        for r in rows.iter().filter(|r| r.case == case) {
            let m = &r.metrics;
            println!(
                "  {:<24} {:>11.2} {:>12.3} {:>10.1}% {:>12.5} {:>14.0} {:>15.5}",
                r.controller,
                1e3 * m.rise_s,
                m.settling_s,
                m.overshoot_pct,
                m.p1,
                r.max_force_n,
                r.rms_acc
            );
        }
    }
    println!();
    println!("{DEFINITIONS}");
    println!("  passive    the paper's passive secondary damper (PSS); the others drive the MR damper (S = 6)");
    Ok(ExitCode::SUCCESS)
}
