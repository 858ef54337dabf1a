//! The study's figures, each as SVG, PNG and the plotted points as CSV in the study folder:
//!
//! - `study-<track>`: the indices against speed per strategy (the paper's Tables 4-7 as
//!   curves, [`super::track_figure`]);
//! - `fig16-<track>-<V>kmh`: the carbody vertical acceleration time history of every
//!   strategy at one speed, one panel per strategy on a common scale (cf. the paper's
//!   Fig. 16);
//! - `fig17-<track>-<V>kmh`: the Welch PSD of that acceleration after settling, every
//!   strategy on one log-log panel (cf. Fig. 17).
//!
//! Figs. 16-17 are drawn at the study's highest speed (the most severe case, and the one
//! where the strategies differ most), at the tables' carbody point, from the plot data each
//! case's recorder writes beside its SVG plots (`acceleration.csv`, `psd.csv`: the
//! thinned history and the streaming PSD, `railcosim_recorder::plots`). A case that failed
//! or has no plot data is left out of them and named in the log.

use super::{slug, track_figure, Case, CaseResult};
use railcosim_plot::{read_csv, Chart, DataRow, Figure, LegendPosition, Series};
use railcosim_recorder::POINT_NAMES;
use std::path::{Path, PathBuf};

/// Panel of the recorder's `acceleration.csv` drawn in Fig. 16.
const ACC_PANEL: &str = "Vertical acceleration";
/// Panel of the recorder's `psd.csv` drawn in Fig. 17.
const PSD_PANEL: &str = "Vertical acceleration PSD (after settling)";

/// The speed of Figs. 16-17: the study's highest [km/h].
pub fn drawn_speed(speeds: &[f64]) -> f64 {
    speeds.iter().copied().fold(f64::NAN, f64::max)
}

/// One strategy's curve read from its case folder.
struct Curve {
    case: String,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// The `(x, y)` of `panel`/`series` in the recorder's `<stem>.csv` of run folder `dir`.
fn read_series(dir: &Path, stem: &str, panel: &str, series: &str) -> Result<Curve, String> {
    let p = dir.join(format!("{stem}.csv"));
    let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let rows: Vec<DataRow> = read_csv(&text)
        .map_err(|e| format!("{}: {e}", p.display()))?
        .into_iter()
        .filter(|r| r.panel == panel && r.series == series)
        .collect();
    if rows.is_empty() {
        return Err(format!("{}: no {panel:?} / {series:?}", p.display()));
    }
    Ok(Curve {
        case: String::new(),
        x: rows.iter().map(|r| r.x).collect(),
        y: rows.iter().map(|r| r.y).collect(),
    })
}

/// The curves of every successful case of `track` at `speed`.
fn curves(
    results: &[CaseResult],
    cases: &[Case],
    track: &str,
    speed: f64,
    what: (&str, &str, &str),
) -> Vec<Curve> {
    let mut out = Vec::new();
    for c in cases {
        let Some(r) = results
            .iter()
            .find(|r| r.track == track && r.speed_kmh == speed && r.case == c.label)
            .filter(|r| r.error.is_none())
        else {
            continue;
        };
        match read_series(Path::new(&r.dir), what.0, what.1, what.2) {
            Ok(curve) => out.push(Curve {
                case: c.label.clone(),
                ..curve
            }),
            Err(e) => tracing::warn!("figure of {track} at {speed} km/h without {}: {e}", c.label),
        }
    }
    out
}

/// Fig. 16: one time-history panel per strategy, on a common symmetric scale.
fn fig16(track: &str, speed: f64, point: &str, curves: &[Curve]) -> Figure {
    let peak = curves
        .iter()
        .flat_map(|c| c.y.iter().map(|v| v.abs()))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let lim = if peak > 0.0 { peak * 1.05 } else { 1.0 };
    let mut f = Figure::new()
        .title(format!(
            "Carbody vertical acceleration at the {point}, track {track}, {speed} km/h (cf. Fig. 16)"
        ))
        .columns(2)
        .panel_size(520.0, 280.0);
    for (k, c) in curves.iter().enumerate() {
        f.push(
            Chart::new(c.case.clone())
                .x_label("t [s]")
                .y_label("a_z [m/s^2]")
                .y_range(-lim, lim)
                .legend(LegendPosition::Hidden)
                .series(
                    Series::line(c.case.clone(), c.x.clone(), c.y.clone())
                        .color(railcosim_plot::PALETTE[k % 10]),
                ),
        );
    }
    f
}

/// Fig. 17: the PSDs of every strategy on one log-log panel, 0.1-100 Hz, nine decades
/// below the highest line (as the recorder's own PSD plot).
fn fig17(track: &str, speed: f64, point: &str, curves: &[Curve]) -> Figure {
    let mut c = Chart::new(format!("Welch PSD after settling, {point}"))
        .x_label("f [Hz]")
        .y_label("PSD of a_z [(m/s^2)^2/Hz]")
        .x_log()
        .y_log()
        .x_range(0.1, 100.0)
        .legend(LegendPosition::TopRight);
    for cu in curves {
        c.push(Series::line(cu.case.clone(), cu.x.clone(), cu.y.clone()));
    }
    let top = curves
        .iter()
        .flat_map(|c| c.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    if top > 0.0 {
        let hi = 10f64.powf(top.log10().ceil());
        c = c.y_range(hi * 1e-9, hi);
    }
    Figure::new()
        .title(format!(
            "Carbody vertical acceleration spectra, track {track}, {speed} km/h (cf. Fig. 17)"
        ))
        .panel_size(900.0, 420.0)
        .panel(c)
}

/// The indices against speed with one legend, in the first panel, above the data (every
/// panel has the same strategies in the same colours; a legend in each panel hid the
/// curves at the low speeds): that panel's axis gets headroom for it.
fn index_panels(mut f: Figure, strategies: usize) -> Figure {
    for (k, c) in f.panels.iter_mut().enumerate() {
        if k == 0 {
            // Legend rows of about 7 % of the plot height each, plus a margin.
            *c = c
                .clone()
                .headroom((0.1 + 0.07 * strategies as f64).min(0.6));
        } else {
            c.legend = LegendPosition::Hidden;
        }
    }
    f
}

/// One figure of the study, for the files list and the HTML report.
pub struct Drawn {
    /// File stem in the study folder.
    pub stem: String,
    /// Caption.
    pub caption: String,
    /// The figure.
    pub figure: Figure,
}

/// Draws one per-strategy figure: `(track, speed [km/h], point, curves)`.
type DrawCurves = fn(&str, f64, &str, &[Curve]) -> Figure;

/// The per-strategy figures at the top speed: `(stem prefix, data file, panel, caption,
/// drawing)`.
const PER_STRATEGY: [(&str, &str, &str, &str, DrawCurves); 2] = [
    (
        "fig16",
        "acceleration",
        ACC_PANEL,
        "Carbody vertical acceleration",
        fig16,
    ),
    (
        "fig17",
        "psd",
        PSD_PANEL,
        "Vertical acceleration PSD",
        fig17,
    ),
];

/// Every figure of the study, in report order.
pub fn draw(
    tracks: &[String],
    speeds: &[f64],
    cases: &[Case],
    results: &[CaseResult],
    point: usize,
) -> Vec<Drawn> {
    let pname = POINT_NAMES[point];
    let speed = drawn_speed(speeds);
    let mut out = Vec::new();
    for track in tracks {
        let s = slug(track);
        out.push(Drawn {
            stem: format!("study-{s}"),
            caption: format!("Ride indices against speed, track {track}, carbody {pname}"),
            figure: index_panels(
                track_figure(track, speeds, cases, results, point),
                cases.len(),
            ),
        });
        for (fig, file, panel, what, draw) in PER_STRATEGY {
            let c = curves(results, cases, track, speed, (file, panel, pname));
            if !c.is_empty() {
                out.push(Drawn {
                    stem: format!("{fig}-{s}-{speed}kmh"),
                    caption: format!("{what} per strategy, track {track}, {speed} km/h"),
                    figure: draw(track, speed, pname, &c),
                });
            }
        }
    }
    out
}

/// Writes every figure of `drawn` into `out` as SVG, PNG and CSV; returns the file names.
pub fn write(out: &Path, drawn: &[Drawn]) -> anyhow::Result<Vec<String>> {
    let mut files = Vec::new();
    for d in drawn {
        let written: Vec<PathBuf> = d.figure.save_all(out, &d.stem)?;
        files.extend(
            written
                .iter()
                .filter_map(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned()),
        );
    }
    Ok(files)
}
