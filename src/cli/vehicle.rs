//! `railcosim modes` and `railcosim critical-speed`: the linearised 23-DOF vehicle.

use clap::Args;
use railcosim_plant::{critical_speed, ModesReport, VehicleParams};
use std::process::ExitCode;

/// Arguments of `modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// Vehicle speed [km/h].
    #[arg(long, default_value_t = 300.0)]
    pub speed: f64,
    /// Equivalent conicity lambda [-] (default 0.10).
    #[arg(long)]
    pub conicity: Option<f64>,
    /// Creep reduction factor kappa [-] (default 1.0).
    #[arg(long)]
    pub kappa: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `critical-speed`.
#[derive(Debug, Args)]
pub struct CriticalArgs {
    /// Equivalent conicity lambda [-] (default 0.10).
    #[arg(long)]
    pub conicity: Option<f64>,
    /// Creep reduction factor kappa [-] (default 1.0).
    #[arg(long)]
    pub kappa: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

fn params(conicity: Option<f64>) -> anyhow::Result<VehicleParams> {
    let mut p = VehicleParams::default();
    if let Some(l) = conicity {
        anyhow::ensure!(l.is_finite() && l > 0.0, "--conicity must be > 0, got {l}");
        p.wheel_rail.lambda = l;
    }
    Ok(p)
}

/// Prints the modes at a speed.
pub fn modes(a: ModesArgs) -> anyhow::Result<ExitCode> {
    let mut p = params(a.conicity)?;
    if let Some(k) = a.kappa {
        p.wheel_rail.kappa = k;
    }
    anyhow::ensure!(a.speed > 0.0, "--speed must be > 0 km/h, got {}", a.speed);
    let report = ModesReport::new(&p, a.speed / 3.6)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints the linear critical (hunting) speed.
pub fn critical(a: CriticalArgs) -> anyhow::Result<ExitCode> {
    let p = params(a.conicity)?;
    let c = critical_speed(&p, a.kappa)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!("{c}");
    }
    Ok(ExitCode::SUCCESS)
}
