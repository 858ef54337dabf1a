//! `railcosim track <spec> --length <m> --out <file.csv>`: writes a generated profile.

use clap::Args;
use railcosim_track::{profile_from_spec, write_profile_csv};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `track`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    /// Profile: eq19, bump, fra-1 .. fra-6, german-low, german-high, csv:<path>.
    pub spec: String,
    /// Length of track to write [m].
    #[arg(long, default_value_t = 1000.0)]
    pub length: f64,
    /// Sample spacing [m].
    #[arg(long, default_value_t = 0.05)]
    pub dx: f64,
    /// Seed of the random processes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output CSV (x,z_left,z_right,y_align in metres; readable back with `csv:<file>`).
    #[arg(long)]
    pub out: PathBuf,
}

/// Writes the profile.
pub fn run(a: TrackArgs) -> anyhow::Result<ExitCode> {
    anyhow::ensure!(
        a.length > 0.0 && a.length.is_finite(),
        "--length must be > 0 m"
    );
    anyhow::ensure!(a.dx > 0.0 && a.dx.is_finite(), "--dx must be > 0 m");
    let p = profile_from_spec(&a.spec, a.seed, a.length)?;
    write_profile_csv(p.as_ref(), a.length, a.dx, &a.out)?;
    println!(
        "{}: {} ({} m at {} m)",
        a.out.display(),
        p.describe(),
        a.length,
        a.dx
    );
    Ok(ExitCode::SUCCESS)
}
