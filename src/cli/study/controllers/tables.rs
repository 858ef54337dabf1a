//! The controller study's ranking, Markdown tables, CSV and figures.

use super::eval::{Outcome, REFERENCE};
use railcosim_plot::{Chart, Figure, LegendPosition, Series};
use railcosim_recorder::format::number;
use railcosim_recorder::{Headline, POINT_NAMES};
use std::fmt::Write as _;

/// A ride quantity of a carbody point.
pub struct Quantity {
    /// Key in the CSV.
    pub key: &'static str,
    /// Title.
    pub title: &'static str,
    /// Unit in the tables.
    pub unit: &'static str,
    /// Table scale (m to mm).
    pub scale: f64,
    /// Value of a headline.
    pub get: fn(&Headline) -> f64,
}

/// The vertical quantities of the study, per point.
pub const QUANTITIES: [Quantity; 6] = [
    Quantity {
        key: "rms_acc_vertical",
        title: "rms vertical acceleration",
        unit: "m/s^2",
        scale: 1.0,
        get: |h| h.rms_acc_vertical,
    },
    Quantity {
        key: "rms_disp_vertical",
        title: "rms vertical displacement",
        unit: "mm",
        scale: 1e3,
        get: |h| h.rms_disp_vertical,
    },
    Quantity {
        key: "wz_comfort_vertical",
        title: "Sperling Wz comfort (vertical)",
        unit: "-",
        scale: 1.0,
        get: |h| h.wz_comfort_vertical,
    },
    Quantity {
        key: "wz_quality_vertical",
        title: "Sperling Wz ride quality (vertical)",
        unit: "-",
        scale: 1.0,
        get: |h| h.wz_quality_vertical,
    },
    Quantity {
        key: "a_w_vertical_wk",
        title: "ISO 2631-1 a_w (Wk, vertical)",
        unit: "m/s^2",
        scale: 1.0,
        get: |h| h.a_w_vertical_wk,
    },
    Quantity {
        key: "n_mv",
        title: "EN 12299 N_MV",
        unit: "-",
        scale: 1.0,
        get: |h| h.n_mv,
    },
];

/// One law's line of the ranking.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Rank {
    /// Law.
    pub law: String,
    /// Mean PRI of the rms vertical acceleration over every track, speed and point [%].
    pub mean_pri_acc: f64,
    /// Worst such PRI [%].
    pub worst_pri_acc: f64,
    /// Cells (track, speed, point) where the law is no worse than PSS.
    pub cells_no_worse: usize,
    /// Cells with a PRI.
    pub cells: usize,
    /// Mean PRI of the other quantities, in [`QUANTITIES`] order from the second [%].
    pub mean_pri_other: Vec<f64>,
    /// Peak |stroke| over every run [m].
    pub max_stroke_m: f64,
    /// Peak |force| over every run [N].
    pub max_force_n: f64,
    /// Failed runs.
    pub failed: usize,
}

/// The study's results on their grid.
pub struct Grid<'a> {
    /// Track names.
    pub tracks: &'a [String],
    /// Speeds [km/h].
    pub speeds: &'a [f64],
    /// Laws (without the reference).
    pub laws: &'a [String],
    /// Every outcome.
    pub outcomes: &'a [Outcome],
}

fn mean(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        f64::NAN
    } else {
        f.iter().sum::<f64>() / f.len() as f64
    }
}

fn fmt(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "n/a".into()
    }
}

impl Grid<'_> {
    fn find(&self, track: &str, v: f64, label: &str) -> Option<&Outcome> {
        self.outcomes
            .iter()
            .find(|o| o.result.track == track && o.result.speed_kmh == v && o.result.case == label)
    }

    /// Value of `q` at `point` for one case, when the run succeeded.
    pub fn value(&self, track: &str, v: f64, label: &str, point: usize, q: &Quantity) -> f64 {
        self.find(track, v, label)
            .filter(|o| o.result.error.is_none())
            .and_then(|o| o.result.points.get(point).copied().flatten())
            .map_or(f64::NAN, |h| (q.get)(&h))
    }

    /// PRI of `law` against the reference [%], NaN when either is missing.
    pub fn pri(&self, track: &str, v: f64, law: &str, point: usize, q: &Quantity) -> f64 {
        let b = self.value(track, v, REFERENCE, point, q);
        let x = self.value(track, v, law, point, q);
        railcosim_ride::pri(b, x).unwrap_or(f64::NAN)
    }

    fn cells(&self) -> impl Iterator<Item = (&String, f64, usize)> + '_ {
        self.tracks.iter().flat_map(move |t| {
            self.speeds
                .iter()
                .flat_map(move |&v| (0..POINT_NAMES.len()).map(move |p| (t, v, p)))
        })
    }

    /// The ranking, best mean PRI first (ties by name; laws without a PRI last).
    pub fn ranking(&self) -> Vec<Rank> {
        let mut out: Vec<Rank> = self.laws.iter().map(|l| self.rank(l)).collect();
        out.sort_by(|a, b| {
            let key = |r: &Rank| {
                if r.mean_pri_acc.is_finite() {
                    -r.mean_pri_acc
                } else {
                    f64::INFINITY
                }
            };
            key(a).total_cmp(&key(b)).then_with(|| a.law.cmp(&b.law))
        });
        out
    }

    fn rank(&self, law: &str) -> Rank {
        let acc: Vec<f64> = self
            .cells()
            .map(|(t, v, p)| self.pri(t, v, law, p, &QUANTITIES[0]))
            .collect();
        let finite: Vec<f64> = acc.iter().copied().filter(|x| x.is_finite()).collect();
        let runs: Vec<&Outcome> = self
            .outcomes
            .iter()
            .filter(|o| o.result.case == law)
            .collect();
        let peak = |f: fn(&super::eval::DamperPeaks) -> f64| {
            runs.iter()
                .filter_map(|o| o.damper.as_ref().map(f))
                .fold(f64::NAN, f64::max)
        };
        Rank {
            law: law.to_owned(),
            mean_pri_acc: mean(&acc),
            worst_pri_acc: finite.iter().copied().fold(f64::NAN, f64::min),
            cells_no_worse: finite.iter().filter(|x| **x >= 0.0).count(),
            cells: finite.len(),
            mean_pri_other: QUANTITIES[1..]
                .iter()
                .map(|q| {
                    let v: Vec<f64> = self
                        .cells()
                        .map(|(t, v, p)| self.pri(t, v, law, p, q))
                        .collect();
                    mean(&v)
                })
                .collect(),
            max_stroke_m: peak(|d| d.stroke_m),
            max_force_n: peak(|d| d.force_n),
            failed: runs.iter().filter(|o| o.result.error.is_some()).count(),
        }
    }

    /// Per track: the PRI of the rms vertical acceleration per point, then every quantity at
    /// the CG and the damper peaks, laws against speed.
    pub fn detail_tables(&self) -> String {
        let mut s = String::new();
        for t in self.tracks {
            let _ = writeln!(s, "## Track {t}\n");
            for (p, pname) in POINT_NAMES.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "### PRI of the rms vertical acceleration at the {pname} [%]\n"
                );
                s.push_str(&self.speed_table(
                    |law, v| fmt(self.pri(t, v, law, p, &QUANTITIES[0]), 1),
                    false,
                ));
            }
            for q in &QUANTITIES {
                let _ = writeln!(s, "### {} at the cg [{}]\n", q.title, q.unit);
                s.push_str(
                    &self.speed_table(|law, v| fmt(self.value(t, v, law, 0, q) * q.scale, 4), true),
                );
            }
            let _ = writeln!(
                s,
                "### Damper peaks: |stroke| [mm] / |force| [kN] / |command rate| [1/s]\n"
            );
            s.push_str(&self.speed_table(
                |law, v| match self.find(t, v, law) {
                    Some(o) if o.result.error.is_some() => "failed".into(),
                    Some(Outcome {
                        damper: Some(d), ..
                    }) => format!(
                        "{:.1} / {:.2} / {:.0}",
                        d.stroke_m * 1e3,
                        d.force_n / 1e3,
                        d.command_rate_per_s
                    ),
                    _ => "-".into(),
                },
                true,
            ));
            for o in self.outcomes.iter().filter(|o| &o.result.track == t) {
                if let Some(e) = &o.result.error {
                    let _ = writeln!(
                        s,
                        "- failed: {} km/h, {}: {e}",
                        o.result.speed_kmh, o.result.case
                    );
                }
            }
            s.push('\n');
        }
        s
    }

    fn speed_table(&self, cell: impl Fn(&str, f64) -> String, with_reference: bool) -> String {
        let mut s = String::from("| law |");
        let mut rule = String::from("|---|");
        for v in self.speeds {
            let _ = write!(s, " {v} km/h |");
            rule.push_str("---:|");
        }
        let _ = writeln!(s, "\n{rule}");
        let reference = [REFERENCE.to_owned()];
        let rows = reference
            .iter()
            .filter(|_| with_reference)
            .chain(self.laws.iter());
        for law in rows {
            let _ = write!(s, "| {law} |");
            for &v in self.speeds {
                let _ = write!(s, " {} |", cell(law, v));
            }
            s.push('\n');
        }
        s.push('\n');
        s
    }

    /// Long-format CSV: one row per track, speed, case, point and quantity (point `damper`
    /// for the damper peaks).
    pub fn csv(&self) -> String {
        let mut s = format!(
            "track,speed_kmh,case,status,point,quantity,unit,value,pri_vs_{REFERENCE}_pct\n"
        );
        for o in self.outcomes {
            let r = &o.result;
            let status = if r.error.is_some() { "failed" } else { "ok" };
            let mut row = |point: &str, key: &str, unit: &str, v: f64, pri: f64| {
                let _ = write!(
                    s,
                    "{},{},{},{status},{point},{key},{unit},",
                    r.track, r.speed_kmh, r.case
                );
                number(&mut s, v);
                s.push(',');
                number(&mut s, pri);
                s.push('\n');
            };
            for (p, pname) in POINT_NAMES.iter().enumerate() {
                for q in &QUANTITIES {
                    let v = self.value(&r.track, r.speed_kmh, &r.case, p, q);
                    let pri = self.pri(&r.track, r.speed_kmh, &r.case, p, q);
                    row(
                        pname,
                        q.key,
                        if q.unit == "mm" { "m" } else { q.unit },
                        v,
                        pri,
                    );
                }
            }
            let d = o.damper.unwrap_or(super::eval::DamperPeaks {
                stroke_m: f64::NAN,
                force_n: f64::NAN,
                command_rate_per_s: f64::NAN,
            });
            row("damper", "peak_stroke", "m", d.stroke_m, f64::NAN);
            row("damper", "peak_force", "N", d.force_n, f64::NAN);
            row(
                "damper",
                "peak_command_rate",
                "1/s",
                d.command_rate_per_s,
                f64::NAN,
            );
        }
        s
    }

    /// One track's panels: PRI of the rms vertical acceleration at each point and of
    /// Sperling, a_w and N_MV at the CG, and the damper peaks, each law against speed.
    pub fn figure(&self, track: &str) -> Figure {
        let mut f = Figure::new()
            .title(format!(
                "Control laws against PSS, track {track} (PRI > 0: better than passive)"
            ))
            .columns(2)
            .panel_size(520.0, 320.0);
        for (p, pname) in POINT_NAMES.iter().enumerate() {
            f.push(self.chart(
                &format!("PRI rms vertical acceleration, {pname}"),
                "PRI [%]",
                |l, v| self.pri(track, v, l, p, &QUANTITIES[0]),
            ));
        }
        for q in &QUANTITIES[2..] {
            f.push(
                self.chart(&format!("PRI {}, cg", q.title), "PRI [%]", |l, v| {
                    self.pri(track, v, l, 0, q)
                }),
            );
        }
        let peak = |l: &str, v: f64, g: fn(&super::eval::DamperPeaks) -> f64| {
            self.find(track, v, l)
                .and_then(|o| o.damper.as_ref().map(g))
                .unwrap_or(f64::NAN)
        };
        f.push(self.chart("peak |stroke|", "[mm]", |l, v| {
            peak(l, v, |d| d.stroke_m * 1e3)
        }));
        f.push(self.chart("peak |damper force|", "[kN]", |l, v| {
            peak(l, v, |d| d.force_n / 1e3)
        }));
        f
    }

    fn chart(&self, title: &str, unit: &str, y: impl Fn(&str, f64) -> f64) -> Chart {
        let mut c = Chart::new(title)
            .x_label("V [km/h]")
            .y_label(unit)
            .legend(LegendPosition::TopLeft);
        for law in self.laws {
            let ys: Vec<f64> = self.speeds.iter().map(|&v| y(law, v)).collect();
            c.push(Series::line_markers(law.clone(), self.speeds.to_vec(), ys));
        }
        c
    }
}

/// The ranking as a Markdown table.
pub fn ranking_table(ranking: &[Rank]) -> String {
    let mut s = String::from(
        "## Ranking (mean PRI of the rms vertical acceleration over every track, speed and point: cg, front, rear)\n\n\
         | rank | law | mean PRI acc [%] | worst PRI acc [%] | cells >= PSS | mean PRI disp [%] | mean PRI Wz comfort [%] | mean PRI Wz quality [%] | mean PRI a_w [%] | mean PRI N_MV [%] | peak stroke [mm] | peak force [kN] | failed |\n\
         |---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (i, r) in ranking.iter().enumerate() {
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {}/{} |",
            i + 1,
            r.law,
            fmt(r.mean_pri_acc, 1),
            fmt(r.worst_pri_acc, 1),
            r.cells_no_worse,
            r.cells
        );
        for x in &r.mean_pri_other {
            let _ = write!(s, " {} |", fmt(*x, 1));
        }
        let _ = writeln!(
            s,
            " {} | {} | {} |",
            fmt(r.max_stroke_m * 1e3, 1),
            fmt(r.max_force_n / 1e3, 2),
            r.failed
        );
    }
    s.push('\n');
    s
}
