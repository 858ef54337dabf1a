//! Step benchmark of the 23-DOF plant node, for `railcosim bench`.
//!
//! Times [`PlantNode::step`] (rail input, RK4 with one sub-step, run guards, outputs) at
//! a 1 ms tick on the paper's Eq. 19 cusp profile (A = 10 mm, both rails, docs/vehicle-model.md §4.1), in
//! `parallel` damper mode (the passive d_sz inside the plant *and* the corner forces
//! applied: the most expensive configuration). The track and force messages are built
//! before the clock starts, as a ring of [`RING`] ticks.

use crate::node::{PlantModelConfig, PlantNode};
use crate::vehicle::{DamperMode, VehicleError};
use railcosim_msgs::{
    stage_time, DamperForce, RailSample, SenderId, TrackIrregularity, STAGES, WHEELSETS,
};
use railcosim_runtime::{Inbox, Node, Outbox, Stamped, TickCtx};
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt;
use std::time::Instant;

/// Ticks of precomputed inputs the benchmark cycles through.
pub const RING: usize = 1000;
/// Tick length of the benchmark [s].
pub const DT: f64 = 1e-3;

/// Benchmark result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchFigures {
    /// Ticks timed.
    pub ticks: u64,
    /// Speed [m/s].
    pub speed_mps: f64,
    /// Tick length [s].
    pub dt: f64,
    /// RK4 sub-steps per tick.
    pub substeps: u32,
    /// Wall time per plant step [ns].
    pub ns_per_tick: f64,
    /// Simulated seconds per wall-clock second (1000 = 1000 x real time).
    pub sim_seconds_per_wall_second: f64,
    /// exp/sin/tanh calls per tick (nonlinear laws only).
    pub transcendentals_per_tick: usize,
}

impl fmt::Display for BenchFigures {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "vehicle plant step: {:.0} ns/tick ({} ticks of {} ms, {} sub-step(s), {:.1} km/h, {} transcendental calls/tick) = {:.0} x real time",
            self.ns_per_tick,
            self.ticks,
            self.dt * 1e3,
            self.substeps,
            self.speed_mps * 3.6,
            self.transcendentals_per_tick,
            self.sim_seconds_per_wall_second
        )
    }
}

/// Eq. 19 profile Z(x) = (4A/pi)[cos(W x)/3 - cos(2W x)/15 + cos(3W x)/35], W = 2 pi/25 m,
/// and its slope dZ/dx.
pub(crate) fn eq19(a: f64, x: f64) -> (f64, f64) {
    let w = 2.0 * PI / 25.0;
    let c = 4.0 * a / PI;
    let (s1, c1) = (w * x).sin_cos();
    let (s2, c2) = (2.0 * w * x).sin_cos();
    let (s3, c3) = (3.0 * w * x).sin_cos();
    (
        c * (c1 / 3.0 - c2 / 15.0 + c3 / 35.0),
        c * w * (-s1 / 3.0 + 2.0 * s2 / 15.0 - 3.0 * s3 / 35.0),
    )
}

/// Lags of the wheelsets behind the leading one l_j [m] (docs/vehicle-model.md §1).
pub(crate) const LAGS: [f64; WHEELSETS] = [0.0, 2.56, 14.90, 17.46];

/// Track message of tick `tick` (over [t, t + dt], t = tick dt) for the Eq. 19 profile of
/// amplitude `a` [m] on both rails at speed `v` [m/s], wheelset j at x = x0 + V t - l_j,
/// x0 = l_4; stage s at [`railcosim_msgs::stage_time`], as the track node samples it.
pub(crate) fn eq19_track(tick: u64, dt: f64, v: f64, a: f64) -> TrackIrregularity {
    let mut m = TrackIrregularity {
        t: tick as f64 * dt,
        dt,
        speed: v,
        ..Default::default()
    };
    for (j, stages) in m.wheelset.iter_mut().enumerate() {
        for (s, r) in stages.iter_mut().enumerate().take(STAGES) {
            let x = LAGS[3] + v * stage_time(tick, s, dt) - LAGS[j];
            let (z, dz) = eq19(a, x);
            *r = RailSample {
                z_left: z,
                z_right: z,
                dz_left: v * dz,
                dz_right: v * dz,
                ..Default::default()
            };
        }
    }
    m
}

/// Times `ticks` steps of the vehicle plant node at `speed_mps` [m/s].
///
/// ```
/// let b = railcosim_plant::bench::bench_step(300.0 / 3.6, 200).unwrap();
/// assert!(b.ns_per_tick > 0.0);
/// ```
pub fn bench_step(speed_mps: f64, ticks: u64) -> Result<BenchFigures, VehicleError> {
    let cfg = PlantModelConfig::Vehicle {
        substeps: 1,
        damper_mode: DamperMode::Parallel,
        conicity: None,
        params: Box::default(),
        initial: Default::default(),
    };
    let mut node =
        PlantNode::new(&cfg, speed_mps).map_err(|e| VehicleError::Invalid(e.to_string()))?;
    let transcendentals_per_tick = node.vehicle().map_or(0, |m| m.transcendentals_per_tick(1));
    let sender = SenderId::default();
    let inboxes: Vec<Inbox> = (0..RING)
        .map(|k| Inbox {
            track: Some(Stamped {
                tick: k as u64,
                sender,
                stale: false,
                body: eq19_track(k as u64, DT, speed_mps, 0.010),
            }),
            force: Some(Stamped {
                tick: k as u64,
                sender,
                stale: false,
                body: DamperForce::default(),
            }),
            ..Default::default()
        })
        .collect();
    let mut out = Outbox::default();
    node.init(&TickCtx { tick: 0, dt: DT }, &mut out)
        .map_err(|e| VehicleError::Invalid(e.to_string()))?;
    let start = Instant::now();
    for k in 1..=ticks {
        out.state = None;
        let inbox = &inboxes[(k as usize - 1) % RING];
        node.step(&TickCtx { tick: k, dt: DT }, inbox, &mut out)
            .map_err(|e| VehicleError::Invalid(e.to_string()))?;
    }
    let wall = start.elapsed().as_secs_f64().max(1e-12);
    std::hint::black_box(&out);
    Ok(BenchFigures {
        ticks,
        speed_mps,
        dt: DT,
        substeps: 1,
        ns_per_tick: wall * 1e9 / ticks.max(1) as f64,
        sim_seconds_per_wall_second: ticks as f64 * DT / wall,
        transcendentals_per_tick,
    })
}
