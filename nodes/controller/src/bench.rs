//! Cost probes for `railcosim anfis benchmark` and `railcosim bench`: medians over repeats,
//! inputs precomputed outside the timed loops.

use crate::inverse::InverseModel;
use crate::strategy::{StrategyConfig, StrategyInput};
use railcosim_msgs::{DamperForce, PlantState, CORNERS};
use railcosim_runtime::NodeError;
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Median, min and max of repeated timings [ns per call].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Median over the repeats [ns].
    pub median_ns: f64,
    /// Fastest repeat [ns].
    pub min_ns: f64,
    /// Slowest repeat [ns].
    pub max_ns: f64,
    /// Repeats.
    pub repeats: usize,
    /// Calls per repeat.
    pub calls: usize,
}

fn summarise(mut v: Vec<f64>, calls: usize) -> Timing {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Timing {
        median_ns: median,
        min_ns: v[0],
        max_ns: v[n - 1],
        repeats: n,
        calls,
    }
}

/// Plant states and forces cycling through a realistic range (1 Hz carbody, 7 Hz bogie).
fn inputs(n: usize) -> Vec<(PlantState, DamperForce)> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut s = PlantState {
                t,
                ..Default::default()
            };
            let mut f = DamperForce::default();
            for c in 0..CORNERS {
                let ph = c as f64 * 0.9;
                let (w1, w2) = (2.0 * std::f64::consts::PI, 14.0 * std::f64::consts::PI);
                s.body_velocity[c] = 0.05 * (w1 * t + ph).cos();
                s.bogie_velocity[c] = 0.05 * (w1 * t + ph).cos() - 0.04 * (w2 * t).cos();
                s.stroke_rate[c] = s.body_velocity[c] - s.bogie_velocity[c];
                s.stroke[c] = 0.01 * (w2 * t).sin() / w2;
                s.body_acc[c] = -0.05 * w1 * (w1 * t + ph).sin();
                f.force[c] = 30_000.0 * s.stroke_rate[c];
            }
            (s, f)
        })
        .collect()
}

/// ns per `Strategy::command` call (all four corners) of strategy `cfg`.
pub fn bench_strategy(
    cfg: &StrategyConfig,
    repeats: usize,
    calls: usize,
) -> Result<Timing, NodeError> {
    let mut s = cfg.build()?;
    let data = inputs(1024);
    let calls = calls.max(1);
    let mut acc = 0.0;
    let mut times = Vec::with_capacity(repeats.max(1));
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        for k in 0..calls {
            let (st, f) = &data[k % data.len()];
            let c = s.command(&StrategyInput {
                dt: 1e-3,
                state: black_box(st),
                force: Some(f),
            });
            acc += c[0];
        }
        times.push(start.elapsed().as_secs_f64() * 1e9 / calls as f64);
    }
    black_box(acc);
    Ok(summarise(times, calls))
}

/// ns per evaluation of the shipped 27-rule inverse model through the Sa-C path
/// ([`InverseModel::command`]: clamp, ANFIS, clip), one corner per call.
pub fn bench_inverse_command(repeats: usize, calls: usize) -> Result<Timing, NodeError> {
    let mut m = InverseModel::shipped()?;
    let data = inputs(1024);
    let calls = calls.max(1);
    let mut acc = 0.0;
    let mut times = Vec::with_capacity(repeats.max(1));
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        for k in 0..calls {
            let (st, _) = &data[k % data.len()];
            let c = k % CORNERS;
            acc += m.command(
                black_box(st.stroke[c]),
                st.stroke_rate[c],
                50_000.0 * st.body_velocity[c] + 2000.0,
            );
        }
        times.push(start.elapsed().as_secs_f64() * 1e9 / calls as f64);
    }
    black_box(acc);
    Ok(summarise(times, calls))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timings_are_positive_and_ordered() {
        let t = bench_inverse_command(3, 1000).unwrap();
        assert!(t.min_ns > 0.0 && t.min_ns <= t.median_ns && t.median_ns <= t.max_ns);
        let t = bench_strategy(&StrategyConfig::defaults("fuzzy").unwrap(), 3, 1000).unwrap();
        assert_eq!((t.repeats, t.calls), (3, 1000));
    }
}
