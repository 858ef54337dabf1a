//! Live ride indices: one [`RideMonitor`] per carbody point, fed every tick without
//! allocation, evaluated over the last window at each flush (every 1000 ticks, 1 s at the
//! 1 ms tick) and published as JSON on `railcosim/<run>/recorder/indices`.

use crate::ride::POINT_NAMES;
use railcosim_msgs::POINTS;
use railcosim_ride::{MonitorConfig, RideConfig, RideError, RideMonitor, WindowIndices};
use serde::{Deserialize, Serialize};

/// One published window: the indices of every point over the last `window_s` seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LiveWindow {
    /// Last recorded tick.
    pub tick: u64,
    /// Its time [s].
    pub t: f64,
    /// Window length [s].
    pub window_s: f64,
    /// Settling time before the first window [s].
    pub settle_s: f64,
    /// Indices per point, in [`POINT_NAMES`] order.
    pub points: Vec<LivePoint>,
}

/// The window indices of one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LivePoint {
    /// Point name.
    pub point: String,
    /// Indices over the window.
    #[serde(flatten)]
    pub indices: WindowIndices,
}

/// The three monitors.
#[derive(Debug)]
pub struct LiveIndices {
    monitors: Vec<RideMonitor>,
    settle_s: f64,
}

impl LiveIndices {
    /// Monitors at `fs` [Hz] over windows of `window_s` [s] once `settle_s` [s] have passed,
    /// with the weightings of `ride`.
    pub fn new(
        fs: f64,
        window_s: f64,
        settle_s: f64,
        ride: &RideConfig,
    ) -> Result<Self, RideError> {
        let cfg = MonitorConfig {
            window_s,
            settle_s,
            sperling_band_hz: ride.sperling.band_hz,
            discretization: ride.iso.discretization,
            iso_wb: ride.iso.wb,
            en12299: ride.en12299.clone(),
            longitudinal: false,
        };
        let monitors = (0..POINTS)
            .map(|_| RideMonitor::new(fs, cfg.clone()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { monitors, settle_s })
    }

    /// Feeds one tick of vertical and lateral accelerations [m/s^2] per point. No allocation.
    #[inline]
    pub fn push(&mut self, vertical: &[f64; POINTS], lateral: &[f64; POINTS]) {
        for (p, m) in self.monitors.iter_mut().enumerate() {
            m.push(vertical[p], lateral[p]);
        }
    }

    /// The window ending at `tick` (time `t` [s]), once settling plus one window have passed.
    pub fn window(&mut self, tick: u64, t: f64) -> Option<LiveWindow> {
        let mut points = Vec::with_capacity(POINTS);
        let mut window_s = 0.0;
        for (m, name) in self.monitors.iter_mut().zip(POINT_NAMES) {
            if !m.is_ready() {
                return None;
            }
            let w = m.window().ok()?;
            window_s = w.window_s;
            points.push(LivePoint {
                point: name.to_owned(),
                indices: w,
            });
        }
        Some(LiveWindow {
            tick,
            t,
            window_s,
            settle_s: self.settle_s,
            points,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn windows_after_settling_carry_the_spec_value() {
        let fs = 1000.0;
        let mut live = LiveIndices::new(fs, 5.0, 2.0, &RideConfig::default()).unwrap();
        let mut got = Vec::new();
        for k in 0..10_000u64 {
            let t = k as f64 / fs;
            // 0.1 m/s^2 at 1 Hz vertical at the CG, 0.1 m/s^2 at 4 Hz lateral at the front.
            let v = [0.1 * (2.0 * PI * t).sin(), 0.0, 0.0];
            let l = [0.0, 0.1 * (8.0 * PI * t).sin(), 0.0];
            live.push(&v, &l);
            if (k + 1) % 1000 == 0 {
                if let Some(w) = live.window(k, t) {
                    got.push(w);
                }
            }
        }
        // Ready after 2 s + 5 s: windows at 7, 8, 9, 10 s.
        assert_eq!(got.len(), 4);
        let w = got.last().unwrap();
        assert_eq!(w.points[0].point, "cg");
        assert!((w.points[0].indices.sperling_vertical.ride_comfort - 1.6100).abs() < 2e-3);
        // docs/ride-indices.md §3.1: lateral ride comfort, filter form, 0.1 m/s^2 at 4 Hz = 1.9747.
        assert!((w.points[1].indices.sperling_lateral.ride_comfort - 1.9747).abs() < 2e-3);
        assert_eq!(w.points[2].indices.rms_vertical, 0.0);
        let json = serde_json::to_value(w).unwrap();
        assert!(json["points"][0]["sperling_vertical"]["ride_comfort"].is_number());
    }
}
