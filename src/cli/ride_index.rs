//! `railcosim ride-index <file.csv>`: every ride index of an acceleration CSV (a measured
//! ride, or a recorder's `timeseries.csv`).

use anyhow::Context;
use clap::Args;
use railcosim_recorder::options::{method_by_name, wb_by_name};
use railcosim_ride::{ride_index_csv, ColumnSpec, CsvOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `ride-index`.
#[derive(Debug, Args)]
pub struct RideIndexArgs {
    /// Acceleration CSV: a header row, then one row per sample; accelerations in m/s^2,
    /// displacements in m, time in s.
    pub file: PathBuf,
    /// Sample rate [Hz] (default: from the time column, which must then be uniform; for a
    /// recorder file, 1/dt of its run).
    #[arg(long)]
    pub fs: Option<f64>,
    /// Columns: `vertical=NAME,lateral=NAME[,longitudinal=NAME][,time=NAME]`
    /// `[,vertical_disp=NAME][,lateral_disp=NAME]`, or bare names in the order vertical,
    /// lateral, longitudinal (default: found by name; for a recorder file, the `--point`).
    #[arg(long)]
    pub columns: Option<String>,
    /// For a recorder `timeseries.csv`: the carbody point to evaluate (`cg`, `front`, `rear`).
    #[arg(long, default_value = "cg")]
    pub point: String,
    /// Settling time discarded [s] (default: the run's, from the `summary.json` beside a
    /// recorder file, else 5 s).
    #[arg(long)]
    pub settle: Option<f64>,
    /// Also compute the classic (spectral-sum) Sperling form.
    #[arg(long)]
    pub classic: bool,
    /// Wb parameter set of EN 12299 N_MV: `en12299` (as coded by comfpy/pyridy) or `iso8041`.
    #[arg(long, default_value = "en12299")]
    pub en12299_wb: String,
    /// Wb parameter set of the ISO 2631-4 vertical a_w: `iso8041` or `en12299`.
    #[arg(long, default_value = "iso8041")]
    pub iso_wb: String,
    /// ISO weighting method: `auto` (exact frequency-domain weighting below 500 Hz, where the
    /// bilinear biquads warp, IIR above), `iir` (bilinear biquads) or `fft` (exact). The
    /// report names the method used.
    #[arg(long, default_value = "auto")]
    pub weighting: String,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Column names of a recorder `timeseries.csv` at one point.
fn recorder_columns(point: &str) -> ColumnSpec {
    ColumnSpec {
        time: Some("t[s]".into()),
        vertical: Some(format!("az_{point}[m/s^2]")),
        lateral: Some(format!("ay_{point}[m/s^2]")),
        longitudinal: None,
        vertical_disp: Some(format!("z_{point}[m]")),
        lateral_disp: Some(format!("y_{point}[m]")),
    }
}

/// Whether `path` starts with a recorder header.
fn is_recorder_file(path: &Path) -> bool {
    use std::io::Read;
    let mut head = Vec::new();
    match std::fs::File::open(path) {
        Ok(f) => {
            let _ = f.take(64).read_to_end(&mut head);
        }
        Err(_) => return false,
    }
    head.starts_with(b"tick,t[s],present,az_cg[m/s^2]")
}

/// Settling time [s] and tick [s] of the run that wrote `csv`, from the `summary.json`
/// beside it.
fn recorder_run(csv: &Path) -> (Option<f64>, Option<f64>) {
    let text = csv
        .parent()
        .and_then(|d| std::fs::read_to_string(d.join("summary.json")).ok())
        .unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    (
        v["settle_s"].as_f64(),
        v["dt"].as_f64().filter(|dt| *dt > 0.0),
    )
}

/// Runs `ride-index`.
pub fn run(a: RideIndexArgs) -> anyhow::Result<ExitCode> {
    let recorder = is_recorder_file(&a.file);
    if recorder && !["cg", "front", "rear"].contains(&a.point.as_str()) {
        anyhow::bail!("--point must be cg, front or rear, got {:?}", a.point);
    }
    let columns = match (&a.columns, recorder) {
        (Some(spec), _) => ColumnSpec::parse(spec).context("--columns")?,
        (None, true) => recorder_columns(&a.point),
        (None, false) => ColumnSpec::default(),
    };
    // A recorder file: the run's own settling time and exact tick rate, as the recorder used.
    let (run_settle, run_dt) = if recorder {
        recorder_run(&a.file)
    } else {
        (None, None)
    };
    let settle_s = a.settle.or(run_settle).unwrap_or(5.0);
    let fs = a.fs.or(run_dt.map(|dt| 1.0 / dt));
    let mut config = railcosim_ride::RideConfig::default();
    config.sperling.classic = a.classic;
    config.en12299.wb = wb_by_name(&a.en12299_wb)
        .map_err(anyhow::Error::msg)
        .context("--en12299-wb")?;
    config.iso.wb = wb_by_name(&a.iso_wb)
        .map_err(anyhow::Error::msg)
        .context("--iso-wb")?;
    let auto = a.weighting.trim().eq_ignore_ascii_case("auto");
    if !auto {
        config.iso.method = method_by_name(&a.weighting)
            .map_err(anyhow::Error::msg)
            .context("--weighting (auto, iir or fft)")?;
    }
    let opts = CsvOptions {
        fs,
        columns,
        settle_s,
        config,
        fft_below_hz: auto.then_some(railcosim_ride::csv::AUTO_FFT_BELOW_HZ),
        ..CsvOptions::default()
    };
    let report = ride_index_csv(&a.file, &opts)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}
