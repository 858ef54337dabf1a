//! SVG plots of a run (written at the end by the recorder):
//!
//! - `acceleration.svg`: carbody vertical (and, when excited, lateral) acceleration time
//!   histories at the CG and above each bogie, like the paper's Fig. 16;
//! - `displacement.svg`: carbody vertical (and lateral) displacement, like Fig. 17;
//! - `psd.svg`: Welch PSD of the accelerations after settling, and the weighting curves
//!   (ISO 8041 Wk, Wb in both sets, Wd; Sperling B_RC vertical/lateral and B_RQ) on the
//!   same frequency axis.
//!
//! Long records are thinned for drawing by keeping each bucket's first, smallest and
//! largest sample, so peaks stay visible.

use crate::plot_data::PlotData;
use crate::ride::POINT_NAMES;
use railcosim_plot::{Chart, Figure, LegendPosition, PlotError, Series};
use railcosim_ride::psd::Psd;
use railcosim_ride::sperling::{b_weight, Direction, SperlingIndex};
use railcosim_ride::{WbVariant, Weighting};
use std::path::{Path, PathBuf};

/// Samples kept per drawn series (about).
pub const MAX_DRAWN: usize = 3000;

/// Thins `(t, y)` to about [`MAX_DRAWN`] points: per bucket the first, min and max samples
/// in time order.
pub fn thin(t: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(y.len());
    let buckets = MAX_DRAWN / 3;
    if n <= MAX_DRAWN {
        return (t[..n].to_vec(), y[..n].to_vec());
    }
    let per = n.div_ceil(buckets);
    let (mut xt, mut xy) = (
        Vec::with_capacity(MAX_DRAWN + 3),
        Vec::with_capacity(MAX_DRAWN + 3),
    );
    let mut start = 0;
    while start < n {
        let end = (start + per).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let mut idx = [start, lo, hi];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                xt.push(t[i]);
                xy.push(y[i]);
                last = i;
            }
        }
        start = end;
    }
    (xt, xy)
}

/// What the plots draw: the run's thinned histories and PSDs ([`PlotData`]) and a label.
#[derive(Debug, Clone, Copy)]
pub struct PlotInput<'a> {
    /// Thinned histories and acceleration PSDs.
    pub data: &'a PlotData,
    /// Run label for titles (e.g. `vehicle-eq19, 120 km/h`).
    pub label: &'a str,
}

/// Quantities of [`PlotData::traces`].
const ACC_V: usize = 0;
const ACC_L: usize = 1;
const DISP_V: usize = 2;
const DISP_L: usize = 3;

fn excited(i: &PlotInput<'_>, q: usize) -> bool {
    i.data.traces[q].iter().any(|t| t.excited)
}

fn history(title: &str, y_label: &str, i: &PlotInput<'_>, q: usize, scale: f64) -> Chart {
    let mut c = Chart::new(title).x_label("t [s]").y_label(y_label);
    for (p, name) in POINT_NAMES.iter().enumerate() {
        let (xt, xy) = i.data.traces[q][p].points(i.data.dt);
        c.push(Series::line(
            *name,
            xt,
            xy.into_iter().map(|v| v * scale).collect(),
        ));
    }
    c
}

/// Time histories of the carbody accelerations (cf. the paper's Fig. 16).
pub fn acceleration_figure(i: &PlotInput<'_>) -> Figure {
    let mut f = Figure::new()
        .title(format!("Carbody acceleration, {}", i.label))
        .panel_size(900.0, 300.0)
        .panel(history(
            "Vertical acceleration",
            "a_z [m/s^2]",
            i,
            ACC_V,
            1.0,
        ));
    if excited(i, ACC_L) {
        f.push(history(
            "Lateral acceleration",
            "a_y [m/s^2]",
            i,
            ACC_L,
            1.0,
        ));
    }
    f
}

/// Time histories of the carbody displacements (cf. the paper's Fig. 17).
pub fn displacement_figure(i: &PlotInput<'_>) -> Figure {
    let mut f = Figure::new()
        .title(format!("Carbody displacement, {}", i.label))
        .panel_size(900.0, 300.0)
        .panel(history("Vertical displacement", "z [mm]", i, DISP_V, 1e3));
    if excited(i, DISP_L) {
        f.push(history("Lateral displacement", "y [mm]", i, DISP_L, 1e3));
    }
    f
}

/// Frequencies of the weighting curves [Hz]: 0.1 to 100 Hz, log-spaced.
fn log_freqs() -> Vec<f64> {
    (0..=300)
        .map(|k| 10f64.powf(-1.0 + 3.0 * k as f64 / 300.0))
        .collect()
}

fn psd_chart(title: &str, psds: &[Option<Psd>]) -> Option<Chart> {
    let mut c = Chart::new(title)
        .x_label("f [Hz]")
        .y_label("PSD [(m/s^2)^2/Hz]")
        .x_log()
        .y_log()
        .x_range(0.1, 100.0)
        .legend(LegendPosition::BottomLeft);
    let mut any = false;
    for (psd, name) in psds.iter().zip(POINT_NAMES) {
        let Some(psd) = psd else { continue };
        let keep: Vec<usize> = (0..psd.freq.len())
            .filter(|&k| psd.freq[k] >= 0.1 && psd.freq[k] <= 100.0)
            .collect();
        let f: Vec<f64> = keep.iter().map(|&k| psd.freq[k]).collect();
        let g: Vec<f64> = keep.iter().map(|&k| psd.density[k]).collect();
        any |= g.iter().any(|v| *v > 0.0);
        c.push(Series::line(name, f, g));
    }
    // Nine decades below the highest line: the interesting range, not the FFT noise floor.
    let top = c
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if top > 0.0 {
        let hi = 10f64.powf(top.log10().ceil());
        c = c.y_range(hi * 1e-9, hi);
    }
    any.then_some(c)
}

/// Welch PSD of the accelerations after settling, with the weighting curves.
pub fn psd_figure(i: &PlotInput<'_>) -> Figure {
    let mut f = Figure::new()
        .title(format!(
            "Carbody acceleration spectra and weightings, {}",
            i.label
        ))
        .panel_size(900.0, 340.0);
    if let Some(c) = psd_chart(
        "Vertical acceleration PSD (after settling)",
        &i.data.psd(ACC_V),
    ) {
        f.push(c);
    }
    if excited(i, ACC_L) {
        if let Some(c) = psd_chart(
            "Lateral acceleration PSD (after settling)",
            &i.data.psd(ACC_L),
        ) {
            f.push(c);
        }
    }
    let fr = log_freqs();
    let mut w = Chart::new("Weighting curves (ISO 8041, Sperling)")
        .x_label("f [Hz]")
        .y_label("|W(f)| [-]")
        .x_log()
        .y_log()
        .x_range(0.1, 100.0)
        .legend(LegendPosition::BottomLeft);
    for (name, wt) in [
        ("Wk (ISO 2631-1 z)", Weighting::Wk),
        (
            "Wb ISO 8041 (ISO 2631-4 z)",
            Weighting::Wb(WbVariant::Iso8041),
        ),
        (
            "Wb EN 12299 (comfpy/pyridy)",
            Weighting::Wb(WbVariant::En12299AsCodedByComfpy),
        ),
        ("Wd (x, y)", Weighting::Wd),
    ] {
        w.push(Series::line(
            name,
            fr.clone(),
            fr.iter().map(|&f| wt.magnitude(f)).collect(),
        ));
    }
    for (name, idx, dir) in [
        (
            "Sperling B_RC vertical",
            SperlingIndex::RideComfort,
            Direction::Vertical,
        ),
        (
            "Sperling B_RC lateral",
            SperlingIndex::RideComfort,
            Direction::Lateral,
        ),
        (
            "Sperling B_RQ",
            SperlingIndex::RideQuality,
            Direction::Vertical,
        ),
    ] {
        w.push(
            Series::line(
                name,
                fr.clone(),
                fr.iter().map(|&f| b_weight(idx, dir, f)).collect(),
            )
            .dashed(),
        );
    }
    f.push(w);
    f
}

/// Stems of the three figures.
pub const STEMS: [&str; 3] = ["acceleration", "displacement", "psd"];

/// Writes the three figures into `dir` as SVG, each with its plotted points as CSV beside
/// it when `with_data` (`railcosim_plot::data`: what `study paper` draws its Figs. 16-17
/// from); returns the files written. No PNG here: a study writes these for every case, and
/// rendering them would cost more than the run's own output.
pub fn write_all(
    dir: &Path,
    i: &PlotInput<'_>,
    with_data: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut out = Vec::new();
    for (stem, fig) in STEMS.into_iter().zip([
        acceleration_figure(i),
        displacement_figure(i),
        psd_figure(i),
    ]) {
        let p = dir.join(format!("{stem}.svg"));
        fig.save(&p)?;
        out.push(p);
        if !with_data {
            continue;
        }
        let p = dir.join(format!("{stem}.csv"));
        std::fs::write(&p, fig.to_csv()).map_err(|source| PlotError::Io {
            path: p.clone(),
            source,
        })?;
        out.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_order() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut y: Vec<f64> = (0..n).map(|k| (k as f64 * 1e-3).sin()).collect();
        y[54_321] = 9.0;
        y[7] = -9.0;
        let (xt, xy) = thin(&t, &y);
        assert!(xt.len() <= MAX_DRAWN + 3 && xt.len() > MAX_DRAWN / 2);
        assert!(xt.windows(2).all(|w| w[0] < w[1]));
        assert!(xy.contains(&9.0) && xy.contains(&-9.0));
        let (st, _) = thin(&t[..10], &y[..10]);
        assert_eq!(st.len(), 10);
    }

    #[test]
    fn figures_hold_the_expected_panels() {
        let fs = 1000.0;
        let n = 12_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|t| 0.2 * (2.0 * std::f64::consts::PI * 1.5 * t).sin())
            .collect();
        let mut data = PlotData::new(n, 1.0 / fs, 2.0);
        for (k, &v) in a.iter().enumerate() {
            let _ = t[k];
            data.push([&[v; 3], &[0.0; 3], &[v, 0.0, 0.0], &[0.0; 3]]);
        }
        let i = PlotInput {
            data: &data,
            label: "test",
        };
        assert_eq!(
            acceleration_figure(&i).panels.len(),
            1,
            "no lateral panel without lateral motion"
        );
        let p = psd_figure(&i);
        assert_eq!(p.panels.len(), 2);
        let svg = p.to_svg();
        assert!(svg.contains("Sperling B_RQ") && svg.contains("Wk (ISO 2631-1 z)"));
        // The PSD of a 1.5 Hz tone peaks at 1.5 Hz.
        let s = &p.panels[0].series[0];
        let (k, _) =
            s.y.iter()
                .enumerate()
                .fold((0, 0.0), |m, (k, &v)| if v > m.1 { (k, v) } else { m });
        assert!((s.x[k] - 1.5).abs() < 0.11, "peak at {}", s.x[k]);
    }
}
