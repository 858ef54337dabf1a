//! The objective `tune` minimises: the law's ride quantity relative to the passive
//! suspension (PSS) on the same track, speed and seed, averaged over the tuned points,
//! speeds and tracks, plus the constraint penalties (docs/controller-study.md §3).
//!
//! J = mean over cells of sum_q w_q x_q / x_q(PSS) / sum_q w_q, so J = 1 is passive, J < 1
//! better, and 100 (1 - J) is the objective's PRI against passive. A constraint a run
//! breaks adds `PENALTY` per unit of relative excess (a peak stroke 10 % over the limit adds
//! 0.1 PENALTY); a failed run, or a quantity that is n/a, scores `FAILED`.

use crate::cli::study::controllers::eval::{DamperPeaks, Outcome};
use anyhow::bail;
use railcosim_recorder::Headline;

/// Penalty weight per unit of relative constraint excess [-].
pub const PENALTY: f64 = 10.0;
/// Score of a failed run or of a quantity that is n/a [-].
pub const FAILED: f64 = 100.0;

/// Weights of the objective's quantities.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Objective {
    /// Weight of the rms vertical acceleration.
    pub acc: f64,
    /// Weight of Sperling's Wz comfort (vertical).
    pub sperling: f64,
    /// Weight of EN 12299 N_MV.
    pub n_mv: f64,
}

/// Objective names.
pub const OBJECTIVES: [&str; 4] = ["rms-acc", "sperling", "n-mv", "weighted"];

impl Objective {
    /// `name` (one of [`OBJECTIVES`]); `weighted` takes `weights` (`acc=1,sperling=0.5,n-mv=1`).
    pub fn parse(name: &str, weights: &[String]) -> anyhow::Result<Self> {
        let one = |acc, sperling, n_mv| Self {
            acc,
            sperling,
            n_mv,
        };
        let o = match name {
            "rms-acc" => one(1.0, 0.0, 0.0),
            "sperling" => one(0.0, 1.0, 0.0),
            "n-mv" => one(0.0, 0.0, 1.0),
            "weighted" => {
                let mut o = one(0.0, 0.0, 0.0);
                for w in weights {
                    let (k, v) = w
                        .split_once('=')
                        .ok_or_else(|| anyhow::anyhow!("--weights {w:?}: expected NAME=WEIGHT"))?;
                    let v: f64 = v
                        .trim()
                        .parse()
                        .map_err(|_| anyhow::anyhow!("--weights {w:?}: {v:?} is not a number"))?;
                    if !(v.is_finite() && v >= 0.0) {
                        bail!("--weights {w:?}: a weight must be >= 0");
                    }
                    match k.trim() {
                        "acc" => o.acc = v,
                        "sperling" => o.sperling = v,
                        "n-mv" => o.n_mv = v,
                        other => {
                            bail!("--weights: unknown quantity {other:?} (acc, sperling, n-mv)")
                        }
                    }
                }
                o
            }
            other => bail!(
                "unknown objective {other:?} (known: {})",
                OBJECTIVES.join(", ")
            ),
        };
        if o.acc + o.sperling + o.n_mv <= 0.0 {
            bail!("--weights: give at least one positive weight (acc, sperling, n-mv)");
        }
        Ok(o)
    }

    /// Needs the 5-s-block indices (Sperling, N_MV).
    pub fn needs_blocks(&self) -> bool {
        self.sperling > 0.0 || self.n_mv > 0.0
    }

    fn cell(&self, law: &Headline, pss: &Headline) -> f64 {
        let terms = [
            (self.acc, law.rms_acc_vertical, pss.rms_acc_vertical),
            (
                self.sperling,
                law.wz_comfort_vertical,
                pss.wz_comfort_vertical,
            ),
            (self.n_mv, law.n_mv, pss.n_mv),
        ];
        let mut sum = 0.0;
        for (w, x, b) in terms.into_iter().filter(|t| t.0 > 0.0) {
            let r = x / b;
            if !r.is_finite() {
                return FAILED;
            }
            sum += w * r;
        }
        sum / (self.acc + self.sperling + self.n_mv)
    }
}

/// Constraint limits (none by default).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Limits {
    /// Peak |stroke| [m].
    pub stroke_m: Option<f64>,
    /// Peak |damper force| [N].
    pub force_n: Option<f64>,
    /// Peak |command rate| [1/s].
    pub command_rate_per_s: Option<f64>,
}

impl Limits {
    /// The penalty of one run's peaks.
    pub fn penalty(&self, d: &DamperPeaks) -> f64 {
        let over = |lim: Option<f64>, x: f64| lim.map_or(0.0, |l| (x / l - 1.0).max(0.0));
        PENALTY
            * (over(self.stroke_m, d.stroke_m)
                + over(self.force_n, d.force_n)
                + over(self.command_rate_per_s, d.command_rate_per_s))
    }
}

/// A score: the objective and the penalty, each a mean over the runs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Score {
    /// Objective J [-] (1 = passive).
    pub objective: f64,
    /// Constraint penalty [-].
    pub penalty: f64,
}

impl Score {
    /// Objective plus penalty.
    pub fn total(&self) -> f64 {
        self.objective + self.penalty
    }
}

/// Scores the law's runs `law` against the passive runs `pss` (the same tracks and speeds,
/// in the same order) at the carbody points `points`.
pub fn score(
    o: &Objective,
    lim: &Limits,
    points: &[usize],
    pss: &[Outcome],
    law: &[Outcome],
) -> Score {
    let mut j = Vec::new();
    let mut pen = Vec::new();
    for (b, x) in pss.iter().zip(law) {
        let (Some(d), None) = (x.damper, &x.result.error) else {
            j.push(FAILED);
            pen.push(0.0);
            continue;
        };
        pen.push(lim.penalty(&d));
        for &p in points {
            let h = (
                x.result.points.get(p).copied().flatten(),
                b.result.points.get(p).copied().flatten(),
            );
            j.push(match h {
                (Some(h), Some(hb)) if b.result.error.is_none() => o.cell(&h, &hb),
                _ => FAILED,
            });
        }
    }
    let mean = |v: &[f64]| {
        if v.is_empty() {
            FAILED
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    Score {
        objective: mean(&j),
        penalty: mean(&pen),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objectives_and_their_errors() {
        assert_eq!(Objective::parse("rms-acc", &[]).unwrap().acc, 1.0);
        let w = Objective::parse("weighted", &["acc=2".into(), "n-mv=1".into()]).unwrap();
        assert_eq!((w.acc, w.sperling, w.n_mv), (2.0, 0.0, 1.0));
        assert!(w.needs_blocks());
        let e = Objective::parse("comfort", &[]).unwrap_err().to_string();
        assert!(
            e.contains("unknown objective \"comfort\"") && e.contains("rms-acc"),
            "{e}"
        );
        assert!(Objective::parse("weighted", &[]).is_err());
        assert!(Objective::parse("weighted", &["jerk=1".into()]).is_err());
        let pss = Headline {
            rms_acc_vertical: 0.2,
            ..Default::default()
        };
        let law = Headline {
            rms_acc_vertical: 0.15,
            ..Default::default()
        };
        assert!((Objective::parse("rms-acc", &[]).unwrap().cell(&law, &pss) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn constraints_penalise_the_relative_excess() {
        let lim = Limits {
            stroke_m: Some(0.02),
            force_n: Some(5000.0),
            command_rate_per_s: None,
        };
        let d = DamperPeaks {
            stroke_m: 0.022,
            force_n: 4000.0,
            command_rate_per_s: 1e3,
        };
        assert!((lim.penalty(&d) - 0.1 * PENALTY).abs() < 1e-9);
        assert_eq!(Limits::default().penalty(&d), 0.0);
    }
}
