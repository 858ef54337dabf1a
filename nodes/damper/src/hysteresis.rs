//! Characterisation of one MR damper under a sinusoidal stroke (the CLI's
//! `railcosim damper hysteresis`): peak forces and energy per cycle per command, the last
//! cycle's time series, a CSV and an SVG with the force against time, displacement and
//! velocity (Spencer 1997's validation plots; the target paper's Fig. 15 at 6.35 mm, 10 Hz,
//! 0.25 / 0.75 / 1.25 A).
//!
//! The stroke x(t) = X sin(2π f t) starts at rest with u(0) = v (docs/damper-and-control.md §1.1); each sample
//! interval is integrated with the configured scheme (sub-steps no longer than the sample
//! interval) under the analytic stroke, and the last of `cycles` cycles is reported.

use crate::error::DamperError;
use crate::mr::{MrConfig, MrDamper, StaticPreload};
use railcosim_msgs::command_map::CommandValue;
use railcosim_plot::{Chart, Figure, LegendPosition, Series};
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt;
use std::io::Write;
use std::path::Path;

/// Options of [`hysteresis`].
#[derive(Debug, Clone, PartialEq)]
pub struct HysteresisOptions {
    /// Stroke amplitude X [m].
    pub amplitude: f64,
    /// Frequency f [Hz].
    pub frequency: f64,
    /// Commands, one curve each (normalised, volts or amperes).
    pub commands: Vec<CommandValue>,
    /// Damper model; the CLI's `--scale` sets `mr.scale`.
    pub mr: MrConfig,
    /// Cycles simulated; the last is reported (at least 2).
    pub cycles: u32,
    /// Sample interval of the series [s] (rounded so that a cycle is an even number of
    /// samples).
    pub sample_dt: f64,
}

impl Default for HysteresisOptions {
    /// Spencer 1997's test: 15 mm, 2.5 Hz, 0 / 0.75 / 1.5 / 2.25 V, the laboratory damper
    /// (S = 1, static preload included), 5 cycles (2 s), 0.1 ms samples: the golden values
    /// of docs/damper-and-control.md §1.2.
    fn default() -> Self {
        Self {
            amplitude: 0.015,
            frequency: 2.5,
            commands: vec![
                CommandValue::Volts(0.0),
                CommandValue::Volts(0.75),
                CommandValue::Volts(1.5),
                CommandValue::Volts(2.25),
            ],
            mr: MrConfig::spencer_1997(),
            cycles: 5,
            sample_dt: 1e-4,
        }
    }
}

impl HysteresisOptions {
    /// The target paper's Fig. 15: 6.35 mm, 10 Hz, 0.25 / 0.75 / 1.25 A, S = 1.
    pub fn paper_fig15() -> Self {
        Self {
            amplitude: 0.00635,
            frequency: 10.0,
            commands: vec![
                CommandValue::Amps(0.25),
                CommandValue::Amps(0.75),
                CommandValue::Amps(1.25),
            ],
            ..Self::default()
        }
    }
}

/// One command's loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HysteresisCurve {
    /// The command as given (e.g. `0.25 A`).
    pub label: String,
    /// Normalised command [-].
    pub command: f64,
    /// Voltage [V].
    pub volts: f64,
    /// Current [A].
    pub amps: f64,
    /// Largest force of the last cycle [N].
    pub f_max: f64,
    /// Smallest force of the last cycle [N].
    pub f_min: f64,
    /// Force at the largest extension velocity (x = 0 going up) [N].
    pub f_at_v_max: f64,
    /// Force at the largest compression velocity [N].
    pub f_at_v_min: f64,
    /// Energy dissipated in the last cycle, ∮ F dx [J].
    pub energy: f64,
    /// Time from the start of the last cycle [s].
    pub t: Vec<f64>,
    /// Stroke [m].
    pub x: Vec<f64>,
    /// Stroke rate [m/s].
    pub v: Vec<f64>,
    /// Force [N].
    pub force: Vec<f64>,
}

/// Result of [`hysteresis`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HysteresisReport {
    /// Stroke amplitude [m].
    pub amplitude: f64,
    /// Frequency [Hz].
    pub frequency: f64,
    /// Peak stroke rate 2π f X [m/s].
    pub peak_velocity: f64,
    /// Force scale S.
    pub scale: f64,
    /// Whether k1 (0 − x0) is included in the forces.
    pub static_preload_included: bool,
    /// Integration scheme (`exponential` or `rk4`).
    pub scheme: String,
    /// Integration sub-step actually used [µs].
    pub substep_us: f64,
    /// Sample interval [s].
    pub sample_dt: f64,
    /// Voltage at command 1 [V].
    pub v_max: f64,
    /// Current at command 1 [A].
    pub i_max: f64,
    /// One loop per command.
    pub curves: Vec<HysteresisCurve>,
}

/// Runs the characterisation.
pub fn hysteresis(opts: &HysteresisOptions) -> Result<HysteresisReport, DamperError> {
    let bad = |m: String| Err(DamperError::Config(m));
    if !(opts.amplitude.is_finite() && opts.amplitude > 0.0) {
        return bad(format!(
            "amplitude must be positive [m], got {}",
            opts.amplitude
        ));
    }
    if !(opts.frequency.is_finite() && opts.frequency > 0.0) {
        return bad(format!(
            "frequency must be positive [Hz], got {}",
            opts.frequency
        ));
    }
    if !(2..=10_000).contains(&opts.cycles) {
        return bad(format!("cycles must be 2 to 10000, got {}", opts.cycles));
    }
    if opts.commands.is_empty() {
        return bad("no command given".into());
    }
    let period = 1.0 / opts.frequency;
    if !(opts.sample_dt.is_finite() && opts.sample_dt > 0.0) {
        return bad(format!(
            "sample_dt must be positive [s], got {}",
            opts.sample_dt
        ));
    }
    let per_cycle = ((period / opts.sample_dt / 2.0).round() as u64 * 2).max(16);
    if per_cycle > 2_000_000 || per_cycle as u128 * opts.cycles as u128 > 200_000_000 {
        return bad(format!(
            "{per_cycle} samples per cycle x {} cycles is too many; raise sample_dt",
            opts.cycles
        ));
    }
    let damper = MrDamper::new(&opts.mr)?;
    let map = *damper.command_map();
    let dt = period / per_cycle as f64;
    let plan = damper.plan(dt);
    let (amp, w) = (opts.amplitude, 2.0 * PI * opts.frequency);
    let stroke = |t: f64| (amp * (w * t).sin(), amp * w * (w * t).cos());
    let n = per_cycle as usize;
    let first = (opts.cycles as u64 - 1) * per_cycle;
    let mut curves = Vec::with_capacity(opts.commands.len());
    for &cv in &opts.commands {
        let command = map.resolve(cv);
        if !(0.0..=1.0 + 1e-12).contains(&command) {
            return Err(railcosim_msgs::CommandError::Text {
                text: cv.to_string(),
                reason: format!("is {command:.4} as a normalised command, outside [0, 1] ({map})"),
            }
            .into());
        }
        let command = command.min(1.0);
        let mut s = damper.initial_state(command);
        let (mut t, mut x, mut v, mut force) = (
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
            Vec::with_capacity(n + 1),
        );
        let record = |j: u64,
                      s: &crate::spencer::SpencerState,
                      t: &mut Vec<f64>,
                      x: &mut Vec<f64>,
                      v: &mut Vec<f64>,
                      f: &mut Vec<f64>| {
            let tj = j as f64 * dt;
            let (xj, vj) = stroke(tj);
            t.push((j - first) as f64 * dt);
            x.push(xj);
            v.push(vj);
            f.push(damper.force(s, xj, vj));
        };
        for j in 0..first + per_cycle {
            let t0 = j as f64 * dt;
            damper.advance(&plan, &mut s, command, &|tau: f64| stroke(t0 + tau));
            if j + 1 >= first {
                record(j + 1, &s, &mut t, &mut x, &mut v, &mut force);
            }
        }
        let f_max = force.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let f_min = force.iter().copied().fold(f64::INFINITY, f64::min);
        let energy: f64 = (0..n)
            .map(|i| 0.5 * (force[i] + force[i + 1]) * (x[i + 1] - x[i]))
            .sum();
        if !(f_max.is_finite() && f_min.is_finite() && energy.is_finite()) {
            return Err(DamperError::Config(format!(
                "the damper state diverged at command {cv}"
            )));
        }
        curves.push(HysteresisCurve {
            label: cv.to_string(),
            command,
            volts: map.command_to_volts(command),
            amps: map.command_to_amps(command),
            f_max,
            f_min,
            f_at_v_max: force[0],
            f_at_v_min: force[n / 2],
            energy,
            t,
            x,
            v,
            force,
        });
    }
    Ok(HysteresisReport {
        amplitude: amp,
        frequency: opts.frequency,
        peak_velocity: amp * w,
        scale: opts.mr.scale,
        static_preload_included: opts.mr.static_preload == StaticPreload::Include,
        scheme: match damper.integrator().scheme {
            crate::integrate::Scheme::Exponential => "exponential".into(),
            crate::integrate::Scheme::Rk4 => "rk4".into(),
        },
        substep_us: plan.h * 1e6,
        sample_dt: dt,
        v_max: map.v_max,
        i_max: map.i_max,
        curves,
    })
}

impl fmt::Display for HysteresisReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "MR damper hysteresis: x = {:.2} mm sin(2π {} Hz t), peak rate {:.3} m/s, S = {}, static preload {}, {} scheme, {:.1} µs sub-steps",
            self.amplitude * 1e3,
            self.frequency,
            self.peak_velocity,
            self.scale,
            if self.static_preload_included { "included" } else { "removed" },
            self.scheme,
            self.substep_us
        )?;
        writeln!(
            f,
            "{:<10} {:>7} {:>7} {:>7} {:>11} {:>11} {:>13} {:>13} {:>12}",
            "command",
            "c [-]",
            "u [V]",
            "i [A]",
            "F_max [N]",
            "F_min [N]",
            "F(v_max) [N]",
            "F(v_min) [N]",
            "E/cycle [J]"
        )?;
        for c in &self.curves {
            writeln!(
                f,
                "{:<10} {:>7.4} {:>7.4} {:>7.4} {:>11.1} {:>11.1} {:>13.1} {:>13.1} {:>12.3}",
                c.label,
                c.command,
                c.volts,
                c.amps,
                c.f_max,
                c.f_min,
                c.f_at_v_max,
                c.f_at_v_min,
                c.energy
            )?;
        }
        Ok(())
    }
}

/// Writes the last-cycle series of every command as one CSV (long format):
/// `command,c,volts,amps,t_s,x_m,v_m_per_s,force_n`.
pub fn write_hysteresis_csv(
    report: &HysteresisReport,
    path: impl AsRef<Path>,
) -> Result<(), DamperError> {
    let path = path.as_ref();
    let io = |source| DamperError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "command,c,volts,amps,t_s,x_m,v_m_per_s,force_n").map_err(io)?;
    for c in &report.curves {
        let label = c.label.replace(',', " ");
        for i in 0..c.t.len() {
            writeln!(
                w,
                "{label},{},{},{},{:.9},{:.9e},{:.9e},{:.6}",
                c.command, c.volts, c.amps, c.t[i], c.x[i], c.v[i], c.force[i]
            )
            .map_err(io)?;
        }
    }
    w.flush().map_err(io)
}

/// The figure of [`plot_hysteresis_svg`]: three panels (F-t, F-x, F-v), one curve per
/// command (legend in the F-v panel). Forces are in kN when they exceed 5 kN.
pub fn hysteresis_figure(report: &HysteresisReport) -> Figure {
    let peak = report
        .curves
        .iter()
        .flat_map(|c| c.force.iter().map(|f| f.abs()))
        .fold(0.0, f64::max);
    let (fs, funit) = if peak > 5000.0 {
        (1e-3, "kN")
    } else {
        (1.0, "N")
    };
    let f_label = format!("F [{funit}]");
    let mut ft = Chart::new("Force vs time")
        .x_label("t [s]")
        .y_label(f_label.clone())
        .legend(LegendPosition::Hidden);
    let mut fx = Chart::new("Force vs displacement")
        .x_label("x [mm]")
        .y_label(f_label.clone())
        .legend(LegendPosition::Hidden);
    let mut fv = Chart::new("Force vs velocity")
        .x_label("ẋ [m/s]")
        .y_label(f_label)
        .legend(LegendPosition::TopLeft);
    for c in &report.curves {
        let name = if c.label.ends_with(" A") {
            format!("{} ({:.3} V)", c.label, c.volts)
        } else if c.label.ends_with(" V") {
            format!("{} ({:.3} A)", c.label, c.amps)
        } else {
            format!("{} ({:.3} V, {:.3} A)", c.label, c.volts, c.amps)
        };
        let f: Vec<f64> = c.force.iter().map(|f| f * fs).collect();
        ft.push(Series::line(name.clone(), c.t.clone(), f.clone()));
        fx.push(Series::line(
            name.clone(),
            c.x.iter().map(|x| x * 1e3).collect(),
            f.clone(),
        ));
        fv.push(Series::line(name, c.v.clone(), f));
    }
    Figure::new()
        .title(format!(
            "MR damper, {:.2} mm at {} Hz, S = {}{}",
            report.amplitude * 1e3,
            report.frequency,
            report.scale,
            if report.static_preload_included {
                ", static preload included"
            } else {
                ""
            }
        ))
        .columns(3)
        .panel_size(460.0, 340.0)
        .panel(ft)
        .panel(fx)
        .panel(fv)
}

/// Writes [`hysteresis_figure`] to a `.svg` or `.png` path; another extension is
/// refused with a [`DamperError::Plot`] saying so.
pub fn plot_hysteresis_svg(
    report: &HysteresisReport,
    path: impl AsRef<Path>,
) -> Result<(), DamperError> {
    Ok(hysteresis_figure(report).save(path)?)
}
