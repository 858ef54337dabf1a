//! `railcosim anfis benchmark <name>` and `railcosim anfis identify-damper`.

mod figures;

use anyhow::Context;
use clap::{Args, Subcommand};
use railcosim_anfis::benchmarks::{eval_ns_per_call, reference_model_27};
use railcosim_anfis::{run_benchmark_with, BenchmarkName, LseMethod, TrainOptions};
use railcosim_controller::bench::{bench_inverse_command, Timing};
use railcosim_damper::{MrConfig, DEFAULT_SCALE};
use railcosim_identify::{identify, IdentifyOptions, IdentifyReport};
use railcosim_runtime::cpu;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `anfis`.
#[derive(Debug, Args)]
pub struct AnfisArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: AnfisCommand,
}

/// `anfis` subcommands.
#[derive(Debug, Subcommand)]
pub enum AnfisCommand {
    /// Jang's benchmarks (mackey-glass, three-input, sinc): figures, training time, and the
    /// evaluation cost of the 27-rule damper-size model.
    Benchmark(BenchmarkArgs),
    /// Identify the MR damper: GWN data from the damper model, forward and inverse 27-rule
    /// ANFIS, normalised errors E_t / E_x / E_xdot (paper §2.4).
    IdentifyDamper(IdentifyArgs),
}

/// Arguments of `anfis benchmark`.
#[derive(Debug, Args)]
pub struct BenchmarkArgs {
    /// mackey-glass, three-input or sinc.
    pub name: String,
    /// Plain least squares for the consequents (the golden Mackey-Glass values) instead of
    /// MATLAB's recursive LSE with S0 = 1e6 I.
    #[arg(long)]
    pub exact_lse: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `anfis identify-damper`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// Excitation seed.
    #[arg(long, default_value_t = railcosim_controller::inverse::SHIPPED_SEED)]
    pub seed: u64,
    /// Training epochs per model.
    #[arg(long, default_value_t = railcosim_controller::inverse::SHIPPED_EPOCHS)]
    pub epochs: usize,
    /// Save the rail-scale inverse model (x, x', F -> command) here (the file Sa-C uses).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Save the rail-scale forward model (x, x', command -> F) here.
    #[arg(long)]
    pub forward_out: Option<PathBuf>,
    /// Only the rail scale (skip the S = 1 laboratory damper).
    #[arg(long)]
    pub rail_only: bool,
    /// Write the paper's Figs. 7-9 for the rail-scale damper into this folder: SVG, PNG and
    /// the plotted data as CSV ([`figures`]).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `anfis`.
pub fn run(a: AnfisArgs) -> anyhow::Result<ExitCode> {
    match a.command {
        AnfisCommand::Benchmark(b) => benchmark(b),
        AnfisCommand::IdentifyDamper(i) => identify_damper(i),
    }
}

fn timing_line(label: &str, t: &Timing) -> String {
    format!(
        "{label:<52} median {:8.1} ns (min {:.1}, max {:.1}; {} x {} calls)",
        t.median_ns, t.min_ns, t.max_ns, t.repeats, t.calls
    )
}

fn benchmark(b: BenchmarkArgs) -> anyhow::Result<ExitCode> {
    let name: BenchmarkName = b.name.parse()?;
    let d = TrainOptions::default();
    let (lse, gamma) = if b.exact_lse {
        (LseMethod::SemiNormal, f64::INFINITY)
    } else {
        (d.lse, d.gamma)
    };
    // CPU time of this thread, which does all of it: unlike the wall time it does not
    // grow when other work shares the cores.
    let cpu0 = cpu::thread_cpu_ns();
    let report = run_benchmark_with(name, lse, gamma)?;
    let cpu_seconds = (cpu::thread_cpu_ns() - cpu0) as f64 * 1e-9;
    let reference = reference_model_27();
    let mut eval: Vec<f64> = (0..9)
        .map(|_| eval_ns_per_call(&reference, 200_000))
        .collect();
    eval.sort_by(f64::total_cmp);
    let sa_c = bench_inverse_command(9, 200_000)?;
    if b.json {
        let doc = serde_json::json!({
            "benchmark": report,
            "cpu_seconds_data_and_training": cpu_seconds,
            "eval_ns_27_rules_median": eval[eval.len() / 2],
            "sa_c_inverse_command_ns": sa_c,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{report}");
        println!("CPU time of data, training and figures: {cpu_seconds:.3} s (this thread)");
        println!();
        println!("evaluation cost (medians of 9 repeats)");
        println!(
            "  {:<52} median {:8.1} ns",
            "27-rule reference model, Anfis::eval",
            eval[eval.len() / 2]
        );
        println!(
            "  {}",
            timing_line("shipped inverse damper model, Sa-C path", &sa_c)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn print_identification(r: &IdentifyReport) {
    let n = &r.forward_norms;
    println!(
        "damper scale S = {}: {} samples (seed {}), {}: {} training / {} checking, {} rules",
        r.scale, r.samples, r.seed, r.split, r.trn_samples, r.chk_samples, r.rules
    );
    println!(
        "  force range [{:.1}, {:.1}] N, sigma_F {:.1} N, peak stroke rate {:.3} m/s",
        r.force_range[0], r.force_range[1], r.force_std, r.stroke_rate_peak
    );
    println!(
        "  forward (x, x', c -> F): RMSE trn {:.2} N, chk {:.2} N (epoch {} of {}, {:.1} s)",
        r.forward.rmse_trn,
        r.forward.rmse_chk,
        r.forward.best_epoch,
        r.forward.epochs,
        r.forward.train_seconds
    );
    println!(
        "    E_t {:.4}  E_x {:.4}  E_xdot {:.4}   over the {} checking samples of the first {} s   (paper Table 2: {} / {} / {})",
        n.e_t, n.e_x, n.e_xdot, r.window_samples, r.window_s, r.paper_table2[0], r.paper_table2[1], r.paper_table2[2]
    );
    println!(
        "  inverse (x, x', F -> c): RMSE trn {:.4}, chk {:.4} of full command = {:.4} V / {:.4} A (epoch {} of {}, {:.1} s)",
        r.inverse.rmse_trn,
        r.inverse.rmse_chk,
        r.inverse_rmse_chk_volts,
        r.inverse_rmse_chk_amps,
        r.inverse.best_epoch,
        r.inverse.epochs,
        r.inverse.train_seconds
    );
}

fn identify_damper(a: IdentifyArgs) -> anyhow::Result<ExitCode> {
    let mut rail = IdentifyOptions {
        epochs: a.epochs,
        ..IdentifyOptions::default()
    };
    rail.excitation.seed = a.seed;
    rail.damper.scale = DEFAULT_SCALE;
    let lab = IdentifyOptions {
        damper: MrConfig::spencer_1997(),
        ..rail
    };
    let (started, cpu0) = (Instant::now(), cpu::process_cpu_ns());
    // The two scales are independent (and each trains its two models side by side): all
    // four trainings share the cores, so none waits for a slower one of another scale.
    let (found, lab_found) = rayon::join(
        || identify(&rail),
        || (!a.rail_only).then(|| identify(&lab)),
    );
    let (found, lab_found) = (found?, lab_found.transpose()?);
    let (wall, cpu_seconds) = (
        started.elapsed().as_secs_f64(),
        (cpu::process_cpu_ns() - cpu0) as f64 * 1e-9,
    );
    let mut reports = Vec::new();
    if let Some(p) = &a.out {
        found
            .inverse
            .save(p)
            .with_context(|| format!("saving the inverse model to {}", p.display()))?;
    }
    if let Some(p) = &a.forward_out {
        found
            .forward
            .save(p)
            .with_context(|| format!("saving the forward model to {}", p.display()))?;
    }
    let plotted = match &a.plot {
        Some(dir) => figures::write(dir, &rail, &found.forward, &found.inverse)
            .with_context(|| format!("writing the figures into {}", dir.display()))?,
        None => Vec::new(),
    };
    reports.push(found.report);
    reports.extend(lab_found.map(|l| l.report));
    if a.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        for r in &reports {
            print_identification(r);
        }
        println!(
            "identification: {wall:.1} s wall, {cpu_seconds:.1} s CPU (all threads; the per-model times above are wall times of trainings that shared the cores)"
        );
        if let Some(p) = &a.out {
            println!(
                "inverse model (S = {DEFAULT_SCALE}) saved to {}",
                p.display()
            );
        }
        if let Some(dir) = &a.plot {
            println!("Figs. 7-9: {} files in {}", plotted.len(), dir.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
