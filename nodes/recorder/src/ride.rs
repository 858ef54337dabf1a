//! Ride indices of a whole run at the three carbody points (CG, floor above the front and
//! the rear bogie), computed at the end with [`railcosim_ride::RideIndices::compute`].

use railcosim_ride::{RideConfig, RideIndices, SignalSet};
use serde::{Deserialize, Serialize};

/// Names of the carbody points, in [`railcosim_msgs::POINTS`] order.
pub const POINT_NAMES: [&str; 3] = ["cg", "front", "rear"];

/// The headline numbers of one point: what the study tables and the launcher print.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// rms vertical acceleration after settling [m/s^2].
    pub rms_acc_vertical: f64,
    /// rms lateral acceleration [m/s^2].
    pub rms_acc_lateral: f64,
    /// rms vertical displacement [m].
    pub rms_disp_vertical: f64,
    /// rms lateral displacement [m].
    pub rms_disp_lateral: f64,
    /// Sperling ride quality Wz, vertical, filter form, whole record [-].
    pub wz_quality_vertical: f64,
    /// Sperling ride comfort Wz, vertical [-].
    pub wz_comfort_vertical: f64,
    /// Sperling ride quality Wz, lateral [-].
    pub wz_quality_lateral: f64,
    /// Sperling ride comfort Wz, lateral [-].
    pub wz_comfort_lateral: f64,
    /// Classic-form ride quality, vertical (if computed) [-].
    pub wz_quality_vertical_classic: Option<f64>,
    /// Classic-form ride comfort, vertical (if computed) [-].
    pub wz_comfort_vertical_classic: Option<f64>,
    /// ISO 2631-1 weighted rms, vertical, Wk [m/s^2].
    pub a_w_vertical_wk: f64,
    /// ISO 2631-4 weighted rms, vertical, Wb [m/s^2].
    pub a_w_vertical_wb: f64,
    /// ISO 2631-1 weighted rms, lateral, Wd [m/s^2].
    pub a_w_lateral_wd: f64,
    /// ISO 2631-1 comfort vibration total value (Wd, Wd, Wk) [m/s^2].
    pub a_v_comfort: f64,
    /// EN 12299 mean comfort N_MV, standard method [-].
    pub n_mv: f64,
    /// Whether N_MV rests on at least one full 5-min section.
    pub n_mv_full_section: bool,
}

impl Headline {
    /// The headline of a full computation.
    pub fn of(r: &RideIndices) -> Self {
        let f = &r.sperling.filter;
        let c = r.sperling.classic.as_ref();
        Self {
            rms_acc_vertical: r.rms.vertical_acc,
            rms_acc_lateral: r.rms.lateral_acc,
            rms_disp_vertical: r.rms.vertical_disp.unwrap_or(f64::NAN),
            rms_disp_lateral: r.rms.lateral_disp.unwrap_or(f64::NAN),
            wz_quality_vertical: f.vertical.ride_quality.whole_record,
            wz_comfort_vertical: f.vertical.ride_comfort.whole_record,
            wz_quality_lateral: f.lateral.ride_quality.whole_record,
            wz_comfort_lateral: f.lateral.ride_comfort.whole_record,
            wz_quality_vertical_classic: c.map(|c| c.vertical.ride_quality.whole_record),
            wz_comfort_vertical_classic: c.map(|c| c.vertical.ride_comfort.whole_record),
            a_w_vertical_wk: r.iso2631.vertical_wk.a_w_rms,
            a_w_vertical_wb: r.iso2631.vertical_wb.a_w_rms,
            a_w_lateral_wd: r.iso2631.lateral_wd.a_w_rms,
            a_v_comfort: r.iso2631.a_v_comfort,
            n_mv: r.en12299.n_mv,
            n_mv_full_section: r.en12299.full_section,
        }
    }
}

/// Ride indices of one point, or why there are none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRide {
    /// Point name (`cg`, `front`, `rear`).
    pub point: String,
    /// Headline numbers (absent when the indices could not be computed).
    pub headline: Option<Headline>,
    /// Every index ([`RideIndices`]).
    pub indices: Option<RideIndices>,
    /// Why the indices are missing (a record shorter than settling plus one 5-s block, ...).
    pub error: Option<String>,
}

/// The signals of one point over the whole run.
#[derive(Debug, Clone, Copy)]
pub struct PointSignals<'a> {
    /// Vertical acceleration [m/s^2].
    pub acc_vertical: &'a [f64],
    /// Lateral acceleration [m/s^2].
    pub acc_lateral: &'a [f64],
    /// Vertical displacement [m].
    pub disp_vertical: &'a [f64],
    /// Lateral displacement [m].
    pub disp_lateral: &'a [f64],
}

/// Computes the indices of one point sampled at `fs` [Hz] after `settle_s` [s].
pub fn point_ride(
    name: &str,
    s: &PointSignals<'_>,
    fs: f64,
    settle_s: f64,
    cfg: &RideConfig,
) -> PointRide {
    let set = SignalSet::new(s.acc_vertical, s.acc_lateral, fs, settle_s)
        .with_displacements(Some(s.disp_vertical), Some(s.disp_lateral));
    match RideIndices::compute(&set, cfg) {
        Ok(r) => PointRide {
            point: name.to_owned(),
            headline: Some(Headline::of(&r)),
            indices: Some(r),
            error: None,
        },
        Err(e) => PointRide {
            point: name.to_owned(),
            headline: None,
            indices: None,
            error: Some(e.to_string()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn single_tone_at_the_point_matches_the_spec_vector() {
        // docs/ride-indices.md §3.1: 0.1 m/s^2 peak at 1 Hz, vertical ride comfort filter form = 1.6100.
        let fs = 1000.0;
        let n = 20_000;
        let az: Vec<f64> = (0..n)
            .map(|k| 0.1 * (2.0 * PI * k as f64 / fs).sin())
            .collect();
        let zero = vec![0.0; n];
        let s = PointSignals {
            acc_vertical: &az,
            acc_lateral: &zero,
            disp_vertical: &zero,
            disp_lateral: &zero,
        };
        let p = point_ride("cg", &s, fs, 5.0, &RideConfig::default());
        let h = p.headline.expect("indices");
        assert!(
            (h.wz_comfort_vertical / 1.6100 - 1.0).abs() < 1e-3,
            "{}",
            h.wz_comfort_vertical
        );
        assert!((h.rms_acc_vertical - 0.1 / 2f64.sqrt()).abs() < 1e-6);
        assert_eq!(h.wz_comfort_lateral, 0.0);
        // Too short a record: a clear reason, no panic.
        let short = PointSignals {
            acc_vertical: &az[..1000],
            acc_lateral: &zero[..1000],
            disp_vertical: &zero[..1000],
            disp_lateral: &zero[..1000],
        };
        let p = point_ride("front", &short, fs, 0.5, &RideConfig::default());
        assert!(p.headline.is_none());
        assert!(
            p.error.unwrap().contains("samples"),
            "reason names the shortfall"
        );
    }
}
