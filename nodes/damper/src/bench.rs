//! Cost of the four-damper step, for `railcosim bench`.

use crate::mr::MrConfig;
use crate::node::{DamperConfig, DamperModelConfig, DamperNode};
use railcosim_msgs::{DamperCommand, PlantState, SenderId, CORNERS};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

/// Ticks of the precomputed input cycle (1 s at 1 ms: every stroke is periodic in it).
const CYCLE: usize = 1000;

/// Nanoseconds per 1 ms tick of [`DamperNode::step`] with the default MR model (S = 6,
/// exponential scheme, 4 sub-steps), four dampers, after `ticks` ticks (at least 1000).
///
/// Input: each corner's stroke is a sum of a carbody-like 1 Hz and a bogie-like 7 Hz
/// sinusoid (about 0.1-0.3 m/s peak rates, a reversal roughly every 30 ms) with a switching
/// on/off command, precomputed outside the timed loop.
pub fn bench_four_dampers(ticks: usize) -> f64 {
    let ticks = ticks.max(CYCLE);
    let ctl = SenderId::new("controller").unwrap_or_default();
    let plant = SenderId::new("plant").unwrap_or_default();
    let cfg = DamperConfig {
        model: DamperModelConfig::Mr(MrConfig::default()),
        active: ctl,
        ..Default::default()
    };
    let Ok(mut node) = DamperNode::new(&cfg) else {
        return f64::NAN;
    };
    let dt = 1e-3;
    let mut states = Vec::with_capacity(CYCLE);
    let mut commands = Vec::with_capacity(CYCLE);
    for k in 0..CYCLE {
        let t = k as f64 * dt;
        let mut s = PlantState {
            t,
            ..Default::default()
        };
        let mut c = DamperCommand::default();
        for corner in 0..CORNERS {
            let ph = corner as f64 * 0.7;
            let (w1, w2) = (2.0 * PI, 14.0 * PI);
            s.stroke[corner] = 0.02 * (w1 * t + ph).sin() + 0.003 * (w2 * t + 2.0 * ph).sin();
            s.stroke_rate[corner] =
                0.02 * w1 * (w1 * t + ph).cos() + 0.003 * w2 * (w2 * t + 2.0 * ph).cos();
            c.command[corner] = if (k / 37 + corner) % 3 == 0 { 1.0 } else { 0.1 };
        }
        states.push(s);
        commands.push(c);
    }
    let mut out = Outbox::default();
    let _ = node.init(&TickCtx { tick: 0, dt }, &mut out);
    let mut inbox = Inbox::default();
    let start = Instant::now();
    for k in 1..=ticks as u64 {
        let i = ((k - 1) as usize) % CYCLE;
        inbox.state = Some(Stamped {
            tick: k - 1,
            sender: plant,
            stale: false,
            body: states[i],
        });
        inbox.command = Some(Stamped {
            tick: k - 1,
            sender: ctl,
            stale: false,
            body: commands[i],
        });
        out.clear();
        if node
            .step(&TickCtx { tick: k, dt }, black_box(&inbox), &mut out)
            .is_err()
        {
            return f64::NAN;
        }
        black_box(&out);
    }
    start.elapsed().as_secs_f64() * 1e9 / ticks as f64
}

#[cfg(test)]
mod tests {
    #[test]
    fn bench_runs() {
        let ns = super::bench_four_dampers(20_000);
        println!("four-damper step: {ns:.0} ns per 1 ms tick");
        assert!(ns.is_finite() && ns > 0.0);
    }
}
