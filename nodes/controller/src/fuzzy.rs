//! `fuzzy`: the skyhook-emulating fuzzy controller of docs/damper-and-control.md §5.2 (a).
//!
//! Inputs z'_c / V_s and x' / V_r, clipped to [−1, 1]; seven triangular MFs per input
//! (NB, NM, NS, ZE, PS, PM, PB centred at −1, −2/3, …, 1, half-width 1/3); product
//! inference, singleton outputs, weighted-average defuzzification. The output is the
//! command as a fraction of full field. Rule table (i for z'_c, j for x', both −3…3):
//! `L(i, j) = min(1, |i|/3 · (1 + (3 − |j|)/3))` if i·j > 0, else 0: zero unless the
//! skyhook force is feasible, growing with |z'_c| and shrinking with |x'|.
//!
//! ```text
//! z'c\x'  NB   NM   NS   ZE   PS   PM   PB
//! NB      1    1    1    0    0    0    0
//! NM     .67  .89   1    0    0    0    0
//! NS     .33  .44  .56   0    0    0    0
//! ZE      0    0    0    0    0    0    0
//! PS      0    0    0    0   .56  .44  .33
//! PM      0    0    0    0    1   .89  .67
//! PB      0    0    0    0    1    1    1
//! ```

use crate::corner::{clip01, Corner};
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;
use serde::{Deserialize, Serialize};

/// MFs per input.
pub const N_MF: usize = 7;
/// Default carbody velocity scale V_s [m/s].
pub const DEFAULT_V_S: f64 = 0.05;
/// Default stroke-rate scale V_r [m/s].
pub const DEFAULT_V_R: f64 = 0.1;

/// The rule table `L[i + 3][j + 3]` of the module docs.
pub fn rule_table() -> [[f64; N_MF]; N_MF] {
    let mut t = [[0.0; N_MF]; N_MF];
    for (a, row) in t.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            let (i, j) = (a as i32 - 3, b as i32 - 3);
            if i * j > 0 {
                let (i, j) = (f64::from(i.abs()), f64::from(j.abs()));
                *v = (i / 3.0 * (1.0 + (3.0 - j) / 3.0)).min(1.0);
            }
        }
    }
    t
}

/// Memberships of `u` (clipped to [−1, 1]) in the seven triangles.
#[inline]
pub fn memberships(u: f64) -> [f64; N_MF] {
    let u = if u.is_nan() { 0.0 } else { u.clamp(-1.0, 1.0) };
    std::array::from_fn(|k| {
        let centre = (k as f64 - 3.0) / 3.0;
        (1.0 - 3.0 * (u - centre).abs()).max(0.0)
    })
}

/// The fuzzy controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Fuzzy {
    inv_v_s: f64,
    inv_v_r: f64,
    gain: f64,
    table: [[f64; N_MF]; N_MF],
}

impl Fuzzy {
    /// Controller with scales `v_s`, `v_r` [m/s] and an output gain in (0, 1].
    pub fn new(v_s: f64, v_r: f64, gain: f64) -> Result<Self, NodeError> {
        for (name, v) in [("v_s", v_s), ("v_r", v_r)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(NodeError::Config(format!(
                    "fuzzy {name} must be > 0 m/s, got {v}"
                )));
            }
        }
        if !(gain > 0.0 && gain <= 1.0) {
            return Err(NodeError::Config(format!(
                "fuzzy gain must be in (0, 1], got {gain}"
            )));
        }
        Ok(Self {
            inv_v_s: 1.0 / v_s,
            inv_v_r: 1.0 / v_r,
            gain,
            table: rule_table(),
        })
    }

    /// Command for one corner.
    #[inline]
    pub fn corner(&self, c: &Corner) -> f64 {
        let mu_s = memberships(c.zc_dot * self.inv_v_s);
        let mu_r = memberships(c.xd * self.inv_v_r);
        let (mut num, mut den) = (0.0, 0.0);
        for (row, &a) in self.table.iter().zip(&mu_s) {
            if a == 0.0 {
                continue;
            }
            for (&l, &b) in row.iter().zip(&mu_r) {
                let w = a * b;
                num += w * l;
                den += w;
            }
        }
        if den > 0.0 {
            clip01(self.gain * num / den)
        } else {
            0.0
        }
    }
}

impl Strategy for Fuzzy {
    fn name(&self) -> &'static str {
        "fuzzy"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        std::array::from_fn(|c| self.corner(&Corner::of(input, c)))
    }
}

/// `fuzzy`'s parameters: the keys of the controller's config with
/// `strategy = "fuzzy"`, each optional (the defaults below), unknown keys refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Carbody velocity scale V_s [m/s] ([`DEFAULT_V_S`]).
    pub v_s: f64,
    /// Stroke-rate scale V_r [m/s] ([`DEFAULT_V_R`]).
    pub v_r: f64,
    /// Output gain in (0, 1] (default 1).
    pub gain: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            v_s: DEFAULT_V_S,
            v_r: DEFAULT_V_R,
            gain: 1.0,
        }
    }
}

impl Law for Fuzzy {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.v_s, p.v_r, p.gain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(zc_dot: f64, xd: f64) -> Corner {
        Corner {
            zc_dot,
            xd,
            ..Default::default()
        }
    }

    #[test]
    fn table_matches_spec_5_2() {
        let printed = [
            [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [0.67, 0.89, 1.0, 0.0, 0.0, 0.0, 0.0],
            [0.33, 0.44, 0.56, 0.0, 0.0, 0.0, 0.0],
            [0.0; 7],
            [0.0, 0.0, 0.0, 0.0, 0.56, 0.44, 0.33],
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.89, 0.67],
            [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        ];
        for (r, p) in rule_table().iter().zip(&printed) {
            for (v, q) in r.iter().zip(p) {
                assert!((v - q).abs() < 0.005, "{v} vs {q}");
            }
        }
    }

    #[test]
    fn memberships_are_a_partition_of_unity() {
        for k in -40..=40 {
            let u = k as f64 / 30.0;
            let m = memberships(u);
            assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{u}");
            assert!(m.iter().filter(|&&v| v > 0.0).count() <= 2);
        }
    }

    #[test]
    fn rule_centres_give_the_table_and_interpolate_between() {
        let f = Fuzzy::new(0.05, 0.1, 1.0).unwrap();
        // PM x PS: z'c = 2/3 V_s, x' = 1/3 V_r.
        assert!((f.corner(&at(0.05 * 2.0 / 3.0, 0.1 / 3.0)) - 1.0).abs() < 1e-12);
        // NS x NS.
        let l = 1.0 / 3.0 * (1.0 + 2.0 / 3.0);
        assert!((f.corner(&at(-0.05 / 3.0, -0.1 / 3.0)) - l).abs() < 1e-12);
        // Infeasible (opposite signs) and zero velocity: no field.
        assert_eq!(f.corner(&at(0.04, -0.05)), 0.0);
        assert_eq!(f.corner(&at(0.0, 0.05)), 0.0);
        // Half-way between PS and PM on z'c at x' = PS: the mean of the two entries.
        let mid = f.corner(&at(0.05 * 0.5, 0.1 / 3.0));
        assert!((mid - 0.5 * (l + 1.0)).abs() < 1e-12, "{mid}");
        // Saturated inputs stay in range.
        assert!((f.corner(&at(10.0, 10.0)) - 1.0).abs() < 1e-12);
        assert!(Fuzzy::new(0.0, 0.1, 1.0).is_err());
    }
}
