//! `anfis identify-damper --plot DIR`: the paper's Figs. 7-9 for the rail-scale damper (the
//! models Sa-C uses), on the checking data (the odd samples of the interleaved split,
//! never trained on):
//!
//! - `fig07-piston-velocity`: the stroke rate of the GWN excitation [m/s];
//! - `fig08-inverse-current`: the inverse model's current against the target [A];
//! - `fig09-forward-force`: the forward model's force against the target [kN].
//!
//! Each as `.svg`, `.png` and `.csv` (the plotted points, `railcosim_plot::data`). The
//! figures show the first [`PLOT_WINDOW_S`] of the record: a few strokes of the
//! band-limited excitation, so that the tracking of each stroke (and the inverse model's
//! spikes at the stroke reversals, where the force hardly depends on the current) can be
//! seen; the error norms
//! E_t, E_x, E_xdot of the report are over the first 10 s.
//! The model outputs are drawn as the models give them (no clamping to the command range),
//! so an excursion of the inverse model outside 0..i_max shows.

use railcosim_anfis::Anfis;
use railcosim_identify::{simulate, DamperRecord, IdentifyOptions};
use railcosim_plot::{Chart, Figure, LegendPosition, Series};
use std::path::{Path, PathBuf};

/// Span of the record drawn [s] (from its start, after the excitation's lead-in).
pub const PLOT_WINDOW_S: f64 = 2.0;

/// File stems of the three figures.
pub const STEMS: [&str; 3] = [
    "fig07-piston-velocity",
    "fig08-inverse-current",
    "fig09-forward-force",
];

/// Checking samples (odd indices) in the plotted window.
fn checking(rec: &DamperRecord) -> Vec<usize> {
    (0..rec.len())
        .filter(|&i| i % 2 == 1 && rec.t[i] < PLOT_WINDOW_S)
        .collect()
}

fn one_panel(title: String, chart: Chart) -> Figure {
    Figure::new()
        .title(title)
        .panel_size(900.0, 320.0)
        .panel(chart)
}

/// Predicted (solid) against target (dashed, drawn first so the prediction lies on top).
fn versus(title: &str, y_label: &str, t: &[f64], target: Vec<f64>, predicted: Vec<f64>) -> Chart {
    Chart::new(title)
        .x_label("t [s]")
        .y_label(y_label)
        .legend(LegendPosition::TopRight)
        .series(Series::line("target", t.to_vec(), target).color(railcosim_plot::PALETTE[7]))
        .series(Series::line("ANFIS", t.to_vec(), predicted).color(railcosim_plot::PALETTE[3]))
        .headroom(0.2)
}

/// The three figures of the identification with `opts` and its trained models.
pub fn figures(
    opts: &IdentifyOptions,
    forward: &Anfis,
    inverse: &Anfis,
) -> anyhow::Result<[Figure; 3]> {
    // The identification simulated exactly this record (same damper, same seeded
    // excitation); simulating it again is cheaper than carrying it out of `identify`.
    let rec = simulate(&opts.damper, &opts.excitation)?;
    let idx = checking(&rec);
    let t: Vec<f64> = idx.iter().map(|&i| rec.t[i]).collect();
    let pick = |v: &[f64], scale: f64| -> Vec<f64> { idx.iter().map(|&i| v[i] * scale).collect() };
    let i_max = opts.damper.command_map.i_max;
    let (mut sf, mut si) = (forward.scratch(), inverse.scratch());
    let force: Vec<f64> = idx
        .iter()
        .map(|&i| 1e-3 * forward.eval(&[rec.x[i], rec.xd[i], rec.c[i]], &mut sf))
        .collect();
    let current: Vec<f64> = idx
        .iter()
        .map(|&i| i_max * inverse.eval(&[rec.x[i], rec.xd[i], rec.f[i]], &mut si))
        .collect();
    let scale = opts.damper.scale;
    let velocity = Chart::new("Piston velocity of the excitation (checking samples)")
        .x_label("t [s]")
        .y_label("ẋ [m/s]")
        .legend(LegendPosition::Hidden)
        .series(Series::line("ẋ", t.clone(), pick(&rec.xd, 1.0)));
    Ok([
        one_panel(
            format!("Fig. 7: GWN identification input, MR damper S = {scale}"),
            velocity,
        ),
        one_panel(
            format!("Fig. 8: inverse ANFIS (x, ẋ, F → i), checking data, S = {scale}"),
            versus(
                "Command current: target and predicted",
                "i [A]",
                &t,
                pick(&rec.c, i_max),
                current,
            ),
        ),
        one_panel(
            format!("Fig. 9: forward ANFIS (x, ẋ, i → F), checking data, S = {scale}"),
            versus(
                "Damper force: target and predicted",
                "F [kN]",
                &t,
                pick(&rec.f, 1e-3),
                force,
            ),
        ),
    ])
}

/// Writes the three figures into `dir` (created); returns the files written.
pub fn write(
    dir: &Path,
    opts: &IdentifyOptions,
    forward: &Anfis,
    inverse: &Anfis,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (fig, stem) in figures(opts, forward, inverse)?.iter().zip(STEMS) {
        files.extend(fig.save_all(dir, stem)?);
    }
    Ok(files)
}
