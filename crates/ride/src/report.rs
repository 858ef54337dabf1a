//! Human-readable tables (`Display`) and PRI comparisons of ride-index results.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::csv::CsvReport;
use crate::indices::{RideIndices, SperlingSet};
use crate::stats::PriEntry;
use crate::RideError;

fn opt(v: Option<f64>, scale: f64, prec: usize) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{:.*}", prec, v * scale))
}

fn row(f: &mut fmt::Formatter<'_>, label: &str, v: String, l: String, x: String) -> fmt::Result {
    writeln!(f, "  {label:<52} {v:>10} {l:>10} {x:>12}")
}

fn sperling_rows(f: &mut fmt::Formatter<'_>, s: &SperlingSet, form: &str) -> fmt::Result {
    let n = s.vertical.ride_quality.blocks.len();
    let items = [
        (
            "ride quality",
            &s.vertical.ride_quality,
            &s.lateral.ride_quality,
        ),
        (
            "ride comfort",
            &s.vertical.ride_comfort,
            &s.lateral.ride_comfort,
        ),
    ];
    for (name, v, l) in items {
        row(
            f,
            &format!("Sperling {name} Wz, {form}, whole record"),
            format!("{:.3}", v.whole_record),
            format!("{:.3}", l.whole_record),
            "-".into(),
        )?;
        row(
            f,
            &format!("Sperling {name} Wz, {form}, max of {n} blocks"),
            format!("{:.3}", v.block_max),
            format!("{:.3}", l.block_max),
            "-".into(),
        )?;
    }
    Ok(())
}

impl fmt::Display for RideIndices {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Ride indices: {:.3} s analysed ({} samples at {} Hz) after {:.3} s settling",
            self.duration_s, self.samples, self.fs_hz, self.settle_s
        )?;
        row(
            f,
            "",
            "vertical".into(),
            "lateral".into(),
            "longitudinal".into(),
        )?;
        let r = &self.rms;
        row(
            f,
            "rms acceleration [m/s^2]",
            format!("{:.4}", r.vertical_acc),
            format!("{:.4}", r.lateral_acc),
            opt(r.longitudinal_acc, 1.0, 4),
        )?;
        if r.vertical_disp.is_some() || r.lateral_disp.is_some() {
            row(
                f,
                "rms displacement [mm]",
                opt(r.vertical_disp, 1e3, 3),
                opt(r.lateral_disp, 1e3, 3),
                "-".into(),
            )?;
        }
        let s = &self.sperling;
        sperling_rows(f, &s.filter, "filter")?;
        if let Some(c) = &s.classic {
            sperling_rows(f, c, "classic")?;
        }
        let i = &self.iso2631;
        let lon = i.longitudinal_wd.as_ref();
        row(
            f,
            "ISO 2631-1 a_w [m/s^2] (Wk z, Wd y, Wd x)",
            format!("{:.4}", i.vertical_wk.a_w_rms),
            format!("{:.4}", i.lateral_wd.a_w_rms),
            opt(lon.map(|a| a.a_w_rms), 1.0, 4),
        )?;
        row(
            f,
            "ISO 2631-4 a_w, Wb z [m/s^2]",
            format!("{:.4}", i.vertical_wb.a_w_rms),
            "-".into(),
            "-".into(),
        )?;
        row(
            f,
            "MTVV (1 s) [m/s^2]",
            format!("{:.4}", i.vertical_wk.mtvv),
            format!("{:.4}", i.lateral_wd.mtvv),
            opt(lon.map(|a| a.mtvv), 1.0, 4),
        )?;
        row(
            f,
            "VDV [m/s^1.75]",
            format!("{:.4}", i.vertical_wk.vdv),
            format!("{:.4}", i.lateral_wd.vdv),
            opt(lon.map(|a| a.vdv), 1.0, 4),
        )?;
        row(
            f,
            "crest factor [-]",
            format!("{:.2}", i.vertical_wk.crest_factor),
            format!("{:.2}", i.lateral_wd.crest_factor),
            opt(lon.map(|a| a.crest_factor), 1.0, 2),
        )?;
        writeln!(
            f,
            "  ISO 2631-1 comfort a_v (Wd, Wd, Wk) = {:.4} m/s^2; with Wb on z = {:.4} m/s^2",
            i.a_v_comfort, i.a_v_rail
        )?;
        let e = &self.en12299;
        let sec = e.sections.iter().max_by(|a, b| a.n_mv.total_cmp(&b.n_mv));
        writeln!(
            f,
            "  EN 12299 N_MV = {:.3} ({}; {} blocks, {}{}){}",
            e.n_mv,
            e.wb.name(),
            e.blocks,
            e.sections.len(),
            if e.full_section {
                " full 5-min section(s)"
            } else {
                " partial section (< 5 min)"
            },
            sec.map_or(String::new(), |s| format!(
                "; P95 x {:.4}, y {:.4}, z {:.4} m/s^2",
                s.a_x_p95, s.a_y_p95, s.a_z_p95
            ))
        )?;
        match self.iir_max_error_pct {
            Some(p) => writeln!(
                f,
                "  weighting: IIR (bilinear), worst deviation from the analog weighting 0.5-30 Hz: {p:.3} %"
            ),
            None => writeln!(f, "  weighting: exact frequency-domain (FFT)"),
        }
    }
}

impl fmt::Display for CsvReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.columns;
        writeln!(
            f,
            "{}: {} rows, fs = {} Hz ({}); vertical = {}, lateral = {}{}",
            self.file,
            self.data_rows,
            self.fs_hz,
            self.fs_source,
            c.vertical,
            c.lateral,
            c.longitudinal
                .as_ref()
                .map_or(String::new(), |x| format!(", longitudinal = {x}"))
        )?;
        write!(f, "{}", self.indices)
    }
}

/// PRI of every headline index of a case against a named baseline case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PriTable {
    /// Baseline name, e.g. `"PSS"`.
    pub baseline: String,
    /// Case name, e.g. `"Sa-C"`.
    pub case: String,
    /// One entry per quantity.
    pub entries: Vec<PriEntry>,
}

impl PriTable {
    /// Compare `case` against `baseline`: PRI = (baseline − case)/baseline·100 for rms
    /// acceleration and displacement (when both have it), Sperling filter-form whole-record Wz
    /// (RQ and RC, vertical and lateral), ISO a_w and N_MV. Quantities whose baseline is zero
    /// are skipped.
    pub fn compare(
        baseline_name: &str,
        baseline: &RideIndices,
        case_name: &str,
        case: &RideIndices,
    ) -> Result<Self, RideError> {
        let (b, c) = (baseline, case);
        let mut pairs: Vec<(&str, f64, f64)> = vec![
            (
                "rms acceleration vertical [m/s^2]",
                b.rms.vertical_acc,
                c.rms.vertical_acc,
            ),
            (
                "rms acceleration lateral [m/s^2]",
                b.rms.lateral_acc,
                c.rms.lateral_acc,
            ),
        ];
        if let (Some(x), Some(y)) = (b.rms.vertical_disp, c.rms.vertical_disp) {
            pairs.push(("rms displacement vertical [m]", x, y));
        }
        if let (Some(x), Some(y)) = (b.rms.lateral_disp, c.rms.lateral_disp) {
            pairs.push(("rms displacement lateral [m]", x, y));
        }
        let (bs, cs) = (&b.sperling.filter, &c.sperling.filter);
        pairs.extend([
            (
                "Sperling ride quality vertical",
                bs.vertical.ride_quality.whole_record,
                cs.vertical.ride_quality.whole_record,
            ),
            (
                "Sperling ride quality lateral",
                bs.lateral.ride_quality.whole_record,
                cs.lateral.ride_quality.whole_record,
            ),
            (
                "Sperling ride comfort vertical",
                bs.vertical.ride_comfort.whole_record,
                cs.vertical.ride_comfort.whole_record,
            ),
            (
                "Sperling ride comfort lateral",
                bs.lateral.ride_comfort.whole_record,
                cs.lateral.ride_comfort.whole_record,
            ),
            (
                "ISO 2631-1 a_w vertical Wk [m/s^2]",
                b.iso2631.vertical_wk.a_w_rms,
                c.iso2631.vertical_wk.a_w_rms,
            ),
            (
                "ISO 2631-4 a_w vertical Wb [m/s^2]",
                b.iso2631.vertical_wb.a_w_rms,
                c.iso2631.vertical_wb.a_w_rms,
            ),
            (
                "ISO 2631-1 a_w lateral Wd [m/s^2]",
                b.iso2631.lateral_wd.a_w_rms,
                c.iso2631.lateral_wd.a_w_rms,
            ),
            ("EN 12299 N_MV", b.en12299.n_mv, c.en12299.n_mv),
        ]);
        let entries = pairs
            .into_iter()
            .filter(|(_, bv, _)| *bv != 0.0)
            .map(|(q, bv, cv)| PriEntry::new(q, baseline_name, bv, cv))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(PriTable {
            baseline: baseline_name.to_string(),
            case: case_name.to_string(),
            entries,
        })
    }
}

impl fmt::Display for PriTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "PRI of {} against {} (positive = reduction)",
            self.case, self.baseline
        )?;
        for e in &self.entries {
            writeln!(
                f,
                "  {:<40} {:>12.5} {:>12.5} {:>8.2} %",
                e.quantity, e.baseline_value, e.value, e.pri_pct
            )?;
        }
        Ok(())
    }
}
