//! `compare-controllers --plot DIR`: the paper's Fig. 12, the carbody velocity above the
//! front damper of every controller on the Eq. 34 event, one panel per track case, with
//! the Table 3 figures (overshoot, settling time) in each legend entry.
//!
//! Written as `fig12-controllers.svg`, `.png` and `.csv` (the plotted points). The panels
//! start [`LEAD_S`] before the onset and draw every [`EVERY`]-th tick: the body velocity is
//! smooth at that rate (its modes are below 10 Hz), and five 1-kHz series would make an
//! SVG of megabytes.

use super::{Row, CASES, ONSET_S};
use railcosim_plot::{Chart, Figure, LegendPosition, Series};
use std::path::{Path, PathBuf};

/// File stem.
pub const STEM: &str = "fig12-controllers";
/// Time drawn before the onset [s].
pub const LEAD_S: f64 = 1.0;
/// Ticks per drawn point (1 ms ticks: 200 Hz drawn).
pub const EVERY: usize = 5;

/// Legend entry: the controller and its Table 3 figures.
pub fn legend(r: &Row) -> String {
    format!(
        "{}: OS {:.1} %, ts {:.2} s",
        r.controller, r.metrics.overshoot_pct, r.metrics.settling_s
    )
}

/// The figure of `rows` (every case of [`CASES`] present in them).
pub fn figure(rows: &[Row]) -> Figure {
    let mut fig = Figure::new()
        .title("Fig. 12: carbody velocity above the front damper, 2-DOF half vehicle, Eq. 34 event")
        .panel_size(900.0, 380.0);
    for (case, _) in CASES {
        let mut c = Chart::new(format!(
            "{case} case (OS: overshoot, ts: settling time from the onset at {ONSET_S} s)"
        ))
        .x_label("t [s]")
        .y_label("ż_c [m/s]")
        .legend(LegendPosition::TopRight);
        for r in rows.iter().filter(|r| r.case == case) {
            let keep: Vec<usize> = (0..r.trace.t.len())
                .filter(|&k| r.trace.t[k] >= ONSET_S - LEAD_S)
                .step_by(EVERY)
                .collect();
            c.push(Series::line(
                legend(r),
                keep.iter().map(|&k| r.trace.t[k]).collect(),
                keep.iter().map(|&k| r.trace.v[k]).collect(),
            ));
        }
        if !c.series.is_empty() {
            fig.push(c);
        }
    }
    fig
}

/// Writes the figure into `dir` (created); returns the files.
pub fn write(dir: &Path, rows: &[Row]) -> anyhow::Result<Vec<PathBuf>> {
    Ok(figure(rows).save_all(dir, STEM)?)
}
