//! ISO 8041 / ISO 2631-1 frequency weightings: analog definitions and their digital filters.
//!
//! H(s) = K · Hh(s) · Hl(s) · Ht(s) · Hs(s) with ωi = 2π fi (`docs/ride-indices.md` §2.1, from
//! ISO 8041:2005 as printed in the Larson Davis HVM200 manual Table 3.1):
//!
//! - Hh = s²/(s² + ω1 s/Q1 + ω1²), band-limiting high-pass, Q1 = 1/√2;
//! - Hl = ω2²/(s² + ω2 s/Q2 + ω2²), band-limiting low-pass, Q2 = 1/√2;
//! - Ht = (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²), acceleration–velocity transition;
//! - Hs = (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²), upward step (DC gain (ω5/ω6)², HF gain 1).

use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_1_SQRT_2, PI};

use crate::filter::{AnalogFilter, AnalogSection, DigitalFilter, Discretization};
use crate::RideError;

/// The two Wb parameter sets in circulation (docs/ride-indices.md §2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WbVariant {
    /// ISO 8041 / ISO 2631-4 (= BS 6841): f3 = f4 = 16 Hz, Q4 = 0.55, f5 = 2.5 Hz, Q5 = 0.9,
    /// f6 = 4 Hz, Q6 = 0.95, K = 1.024.
    #[default]
    Iso8041,
    /// EN 12299:2009 as coded in tobias-bettinger/comfpy `filters.py::Wb` and ifs-rwth-aachen
    /// PyRidy `comfort.py`: Q4 = 0.63, Q5 = Q6 = 0.8, K = 0.4 on a DC-normalised step (= 1.024 in
    /// the ISO convention). Not checked against the EN 12299 text (docs/ride-indices.md §2.1).
    En12299AsCodedByComfpy,
}

impl WbVariant {
    /// Short stable name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            WbVariant::Iso8041 => "Wb (ISO 8041)",
            WbVariant::En12299AsCodedByComfpy => "Wb (EN 12299 as coded by comfpy/pyridy)",
        }
    }
}

/// A frequency weighting of ISO 8041 (plus the EN 12299 Wp and the band-limiting filter alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Weighting {
    /// Vertical, rail vehicles (ISO 2631-4; EN 12299 floor z).
    Wb(WbVariant),
    /// Seat back x.
    Wc,
    /// Horizontal x and y.
    Wd,
    /// Rotational.
    We,
    /// Motion sickness (0.08–0.63 Hz band).
    Wf,
    /// Head, recumbent.
    Wj,
    /// Vertical, general (ISO 2631-1).
    Wk,
    /// EN 12299 Wp: Wd without the high-pass (comfpy/pyridy), for discrete-event/curve indices.
    Wp,
    /// Band limiting only, Hh·Hl over 0.4–100 Hz (the ISO 8041 "band-limiting factor").
    BandLimit,
}

/// ISO 8041 parameters of one weighting. `None` means ∞ (stage absent or numerator 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IsoParameters {
    /// High-pass corner \[Hz\]; `None` = no high-pass.
    pub f1: Option<f64>,
    /// Low-pass corner \[Hz\]; `None` = no low-pass.
    pub f2: Option<f64>,
    /// Transition numerator corner \[Hz\]; `None` = numerator 1.
    pub f3: Option<f64>,
    /// Transition denominator corner \[Hz\]; `None` = no transition stage.
    pub f4: Option<f64>,
    /// Transition quality factor.
    pub q4: f64,
    /// Upward-step numerator corner \[Hz\]; `None` (with `f6`) = no step.
    pub f5: Option<f64>,
    /// Upward-step numerator quality factor.
    pub q5: f64,
    /// Upward-step denominator corner \[Hz\].
    pub f6: Option<f64>,
    /// Upward-step denominator quality factor.
    pub q6: f64,
    /// Gain K in the ISO convention (step without the (ω6/ω5)² factor).
    pub k: f64,
}

impl Weighting {
    /// Parameters from ISO 8041:2005 (via HVM200 manual Table 3.1, docs/ride-indices.md §2.1) and, for
    /// `Wb(En12299AsCodedByComfpy)` and `Wp`, from comfpy/pyridy (docs/ride-indices.md §2.1).
    pub fn parameters(self) -> IsoParameters {
        let base = IsoParameters {
            f1: Some(0.4),
            f2: Some(100.0),
            f3: None,
            f4: None,
            q4: 0.0,
            f5: None,
            q5: 0.0,
            f6: None,
            q6: 0.0,
            k: 1.0,
        };
        let hv = |f: f64, q4: f64| IsoParameters {
            f3: Some(f),
            f4: Some(f),
            q4,
            ..base
        };
        match self {
            Weighting::Wb(WbVariant::Iso8041) => IsoParameters {
                f5: Some(2.5),
                q5: 0.9,
                f6: Some(4.0),
                q6: 0.95,
                k: 1.024,
                ..hv(16.0, 0.55)
            },
            Weighting::Wb(WbVariant::En12299AsCodedByComfpy) => IsoParameters {
                f5: Some(2.5),
                q5: 0.8,
                f6: Some(4.0),
                q6: 0.8,
                // 0.4 on the DC-normalised step = 0.4·(4/2.5)² = 1.024 here (docs/ride-indices.md §2.1).
                k: 0.4 * (4.0f64 / 2.5).powi(2),
                ..hv(16.0, 0.63)
            },
            Weighting::Wc => hv(8.0, 0.63),
            Weighting::Wd => hv(2.0, 0.63),
            Weighting::We => hv(1.0, 0.63),
            Weighting::Wf => IsoParameters {
                f1: Some(0.08),
                f2: Some(0.63),
                f3: None,
                f4: Some(0.25),
                q4: 0.86,
                f5: Some(0.0625),
                q5: 0.80,
                f6: Some(0.10),
                q6: 0.80,
                k: 1.0,
            },
            Weighting::Wj => IsoParameters {
                f5: Some(3.75),
                q5: 0.91,
                f6: Some(5.32),
                q6: 0.91,
                ..base
            },
            Weighting::Wk => IsoParameters {
                f5: Some(2.37),
                q5: 0.91,
                f6: Some(3.35),
                q6: 0.91,
                ..hv(12.5, 0.63)
            },
            Weighting::Wp => IsoParameters {
                f1: None,
                ..hv(2.0, 0.63)
            },
            Weighting::BandLimit => base,
        }
    }

    /// Short stable name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wb(v) => v.name(),
            Weighting::Wc => "Wc",
            Weighting::Wd => "Wd",
            Weighting::We => "We",
            Weighting::Wf => "Wf",
            Weighting::Wj => "Wj",
            Weighting::Wk => "Wk",
            Weighting::Wp => "Wp",
            Weighting::BandLimit => "band limiting",
        }
    }

    /// The ISO 8041 reference frequency \[Hz\]: 100 rad/s = 15.915 Hz, or 2.5 rad/s = 0.3979 Hz
    /// for Wf (docs/ride-indices.md §2.2).
    pub fn reference_frequency(self) -> f64 {
        match self {
            Weighting::Wf => 2.5 / (2.0 * PI),
            _ => 100.0 / (2.0 * PI),
        }
    }

    /// The analog filter as a cascade of sections (docs/ride-indices.md §2.5 stage table), K on the cascade.
    pub fn analog(self) -> AnalogFilter {
        let p = self.parameters();
        let w = |f: f64| 2.0 * PI * f;
        let q12 = FRAC_1_SQRT_2;
        let mut sections = Vec::with_capacity(4);
        if let Some(f1) = p.f1 {
            let w1 = w(f1);
            sections.push(AnalogSection {
                num: [1.0, 0.0, 0.0],
                den: [1.0, w1 / q12, w1 * w1],
            });
        }
        if let Some(f2) = p.f2 {
            let w2 = w(f2);
            sections.push(AnalogSection {
                num: [0.0, 0.0, w2 * w2],
                den: [1.0, w2 / q12, w2 * w2],
            });
        }
        if let Some(f4) = p.f4 {
            let w4 = w(f4);
            let b1 = p.f3.map_or(0.0, |f3| w4 * w4 / w(f3));
            sections.push(AnalogSection {
                num: [0.0, b1, w4 * w4],
                den: [1.0, w4 / p.q4, w4 * w4],
            });
        }
        if let (Some(f5), Some(f6)) = (p.f5, p.f6) {
            let (w5, w6) = (w(f5), w(f6));
            sections.push(AnalogSection {
                num: [1.0, w5 / p.q5, w5 * w5],
                den: [1.0, w6 / p.q6, w6 * w6],
            });
        }
        AnalogFilter {
            gain: p.k,
            sections,
        }
    }

    /// |W(f)| of the analog definition at `f_hz` \[Hz\].
    pub fn magnitude(self, f_hz: f64) -> f64 {
        self.analog().magnitude(f_hz)
    }

    /// The restartable digital filter at sample rate `fs` \[Hz\].
    pub fn digital(self, fs: f64, method: Discretization) -> Result<DigitalFilter, RideError> {
        self.analog().discretize(fs, method)
    }
}

/// ISO 8041-1:2017 Tables 4–5 tolerance limits (as transcribed in jmrplens/phonometry, docs/ride-indices.md §2.2)
/// for the whole-body weightings, as factors `(lower, upper)` on the design value at `f_hz` \[Hz\]:
/// +12 %/−11 % for 0.631–63.1 Hz, +26 %/−21 % for 0.251–0.631 Hz and 63.1–158.5 Hz,
/// +26 %/−100 % outside.
pub fn whole_body_tolerance(f_hz: f64) -> (f64, f64) {
    let ft1 = 10f64.powf(-0.6);
    let ft2 = 10f64.powf(-0.2);
    let ft3 = 10f64.powf(1.8);
    let ft4 = 10f64.powf(2.2);
    if (ft2..=ft3).contains(&f_hz) {
        (0.89, 1.12)
    } else if (f_hz > ft1 && f_hz < ft2) || (f_hz > ft3 && f_hz < ft4) {
        (0.79, 1.26)
    } else {
        (0.0, 1.26)
    }
}
