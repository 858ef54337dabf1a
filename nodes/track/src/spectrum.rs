//! Track irregularity power spectral densities (docs/vehicle-model.md §4.2).
//!
//! All densities here are **one-sided**, in m²/(rad/m), of the wavenumber Ω [rad/m]
//! (wavelength λ = 2π/Ω), so that the variance in a band is ∫ S(Ω) dΩ over it.
//!
//! * **FRA / US classes 1-6**: Hamid, Rasmussen, Baluja & Yang, *Analytical Descriptions of
//!   Track Geometry Variations*, FRA technical report; tabulated in Garg & Dukkipati,
//!   *Dynamics of Railway Vehicle Systems* (1984). With k = 0.25, Ω_c = 0.8245 rad/m,
//!   Ω_s = 0.4380 rad/m, A in cm²·rad/m (×10⁻⁴ for m²):
//!   S_v = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)), S_a = k A_a Ω_c² / (Ω² (Ω² + Ω_c²)),
//!   cross-level (height difference of the rails) S_c = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)).
//!   Valid for wavelengths of about 1.524-304.8 m (5-1000 ft).
//! * **German high-speed spectra, low / high interference** (ORE/ERRI B176 family):
//!   with Ω_c = 0.8246, Ω_r = 0.0206, Ω_s = 0.4380 rad/m, A in m·rad, b = 0.75 m:
//!   S_v = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), S_a the same with A_a, cross-level angle
//!   S_c = A_v b⁻² Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)) [rad²/(rad/m)].
//!   Used over about 1-120 m.
//!
//! The generator needs three processes (docs/vehicle-model.md §4.3): the mean vertical profile z_v, the
//! **half** cross-level d = (z_L − z_R)/2 and the alignment y_t. For the FRA spectra
//! S_d = S_c/4 (S_c is the PSD of the height difference); for the German spectra
//! S_d = b² S_c (S_c is the PSD of the angle (z_L − z_R)/(2b)). The FRA vertical spectrum is
//! used for the mean z_v, so each rail has variance σ_v² + σ_d².
//! The German gauge spectrum is not used: the rails are rigid in the lateral plane here
//! (y_L = y_R = y_t).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// FRA parameters, docs/vehicle-model.md §4.2.
const FRA_K: f64 = 0.25;
const FRA_OMEGA_C: f64 = 0.8245;
const FRA_OMEGA_S: f64 = 0.4380;
/// A_v per class 1..6 [cm²·rad/m].
const FRA_AV: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
/// A_a per class 1..6 [cm²·rad/m].
const FRA_AA: [f64; 6] = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339];
/// cm² to m².
const CM2: f64 = 1e-4;

/// German parameters, docs/vehicle-model.md §4.2.
const GER_OMEGA_C: f64 = 0.8246;
const GER_OMEGA_R: f64 = 0.0206;
const GER_OMEGA_S: f64 = 0.4380;
/// Semi-spacing b [m] that turns the cross-level angle into a half height difference.
pub const GERMAN_SEMI_SPACING: f64 = 0.75;
/// (A_v, A_a) [m·rad] for low and high interference.
const GER_LOW: (f64, f64) = (4.032e-7, 2.119e-7);
const GER_HIGH: (f64, f64) = (1.080e-6, 6.125e-7);

/// A track-quality spectrum of docs/vehicle-model.md §4.2. In TOML and spec strings: `fra-1` .. `fra-6`,
/// `german-low`, `german-high`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Spectrum {
    /// FRA class 1 (worst; 24 km/h passenger limit).
    #[serde(rename = "fra-1")]
    Fra1,
    /// FRA class 2 (48 km/h).
    #[serde(rename = "fra-2")]
    Fra2,
    /// FRA class 3 (97 km/h).
    #[serde(rename = "fra-3")]
    Fra3,
    /// FRA class 4 (129 km/h).
    #[serde(rename = "fra-4")]
    Fra4,
    /// FRA class 5 (145 km/h).
    #[serde(rename = "fra-5")]
    Fra5,
    /// FRA class 6 (best; 177 km/h).
    #[serde(rename = "fra-6")]
    Fra6,
    /// German high-speed spectrum, low interference (good track).
    #[serde(rename = "german-low")]
    GermanLow,
    /// German high-speed spectrum, high interference.
    #[serde(rename = "german-high")]
    GermanHigh,
}

/// One of the three independent processes of docs/vehicle-model.md §4.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Component {
    /// Mean vertical profile z_v = (z_L + z_R)/2.
    Vertical,
    /// Half cross-level d = (z_L − z_R)/2.
    CrossLevel,
    /// Alignment y_t (both rails).
    Alignment,
}

impl Component {
    /// The three components in storage order.
    pub const ALL: [Component; 3] = [
        Component::Vertical,
        Component::CrossLevel,
        Component::Alignment,
    ];

    /// The TOML name.
    pub fn name(self) -> &'static str {
        match self {
            Component::Vertical => "vertical",
            Component::CrossLevel => "cross-level",
            Component::Alignment => "alignment",
        }
    }
}

impl Spectrum {
    /// Every spectrum, FRA 1-6 then German low, high.
    pub const ALL: [Spectrum; 8] = [
        Spectrum::Fra1,
        Spectrum::Fra2,
        Spectrum::Fra3,
        Spectrum::Fra4,
        Spectrum::Fra5,
        Spectrum::Fra6,
        Spectrum::GermanLow,
        Spectrum::GermanHigh,
    ];

    /// The TOML / spec-string name (`fra-5`, `german-high`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Spectrum::Fra1 => "fra-1",
            Spectrum::Fra2 => "fra-2",
            Spectrum::Fra3 => "fra-3",
            Spectrum::Fra4 => "fra-4",
            Spectrum::Fra5 => "fra-5",
            Spectrum::Fra6 => "fra-6",
            Spectrum::GermanLow => "german-low",
            Spectrum::GermanHigh => "german-high",
        }
    }

    /// FRA class 1..6, or `None` for the German spectra.
    pub fn fra_class(self) -> Option<usize> {
        match self {
            Spectrum::Fra1 => Some(1),
            Spectrum::Fra2 => Some(2),
            Spectrum::Fra3 => Some(3),
            Spectrum::Fra4 => Some(4),
            Spectrum::Fra5 => Some(5),
            Spectrum::Fra6 => Some(6),
            Spectrum::GermanLow | Spectrum::GermanHigh => None,
        }
    }

    /// Default wavelength band (λ_min, λ_max) [m]: 1.524-304.8 m for FRA (the range of the
    /// FRA fits), 1-120 m for the German spectra (docs/vehicle-model.md §4.2).
    pub fn default_band(self) -> (f64, f64) {
        match self.fra_class() {
            Some(_) => (1.524, 304.8),
            None => (1.0, 120.0),
        }
    }

    /// One-sided PSD of `component` at wavenumber `omega` [rad/m], in m²/(rad/m).
    /// Vertical is the mean profile z_v, cross-level the half difference d.
    pub fn psd(self, component: Component, omega: f64) -> f64 {
        let w2 = omega * omega;
        match self.fra_class() {
            Some(class) => {
                let (av, aa) = (FRA_AV[class - 1], FRA_AA[class - 1]);
                let c2 = FRA_OMEGA_C * FRA_OMEGA_C;
                match component {
                    Component::Vertical => CM2 * FRA_K * av * c2 / (w2 * (w2 + c2)),
                    Component::Alignment => CM2 * FRA_K * aa * c2 / (w2 * (w2 + c2)),
                    // S_d = S_c / 4 with S_c = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)).
                    Component::CrossLevel => {
                        CM2 * FRA_K * av * c2 / ((w2 + c2) * (w2 + FRA_OMEGA_S * FRA_OMEGA_S))
                    }
                }
            }
            None => {
                let (av, aa) = if self == Spectrum::GermanLow {
                    GER_LOW
                } else {
                    GER_HIGH
                };
                let c2 = GER_OMEGA_C * GER_OMEGA_C;
                let base = c2 / ((w2 + GER_OMEGA_R * GER_OMEGA_R) * (w2 + c2));
                match component {
                    Component::Vertical => av * base,
                    Component::Alignment => aa * base,
                    // S_d = b² S_c = A_v Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²)).
                    Component::CrossLevel => av * base * w2 / (w2 + GER_OMEGA_S * GER_OMEGA_S),
                }
            }
        }
    }

    /// Variance ∫ S dΩ of `component` over the wavelength band [λ_min, λ_max] [m²], by
    /// composite Simpson in ln Ω (2 000 panels; relative error < 1e-9 on these spectra).
    pub fn band_variance(
        self,
        component: Component,
        wavelength_min: f64,
        wavelength_max: f64,
    ) -> f64 {
        let (a, b) = (
            (2.0 * PI / wavelength_max).ln(),
            (2.0 * PI / wavelength_min).ln(),
        );
        let n = 2000;
        let h = (b - a) / n as f64;
        let f = |u: f64| {
            let w = u.exp();
            self.psd(component, w) * w
        };
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }
}

impl fmt::Display for Spectrum {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Spectrum {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Spectrum::ALL
            .into_iter()
            .find(|sp| sp.name() == s)
            .ok_or_else(|| format!("unknown spectrum '{s}'"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_roundtrip() {
        for sp in Spectrum::ALL {
            assert_eq!(sp.name().parse::<Spectrum>(), Ok(sp));
            let t: toml::Value = toml::from_str(&format!("s = \"{sp}\"")).unwrap();
            let back: Spectrum = t["s"].clone().try_into().unwrap();
            assert_eq!(back, sp);
        }
        assert!("fra-7".parse::<Spectrum>().is_err());
    }

    #[test]
    fn formulas_at_one_point() {
        // Hand-evaluated at Ω = 1 rad/m.
        let c2: f64 = 0.8245 * 0.8245;
        let fra5_v = 1e-4 * 0.25 * 0.2095 * c2 / (1.0 + c2);
        assert!((Spectrum::Fra5.psd(Component::Vertical, 1.0) / fra5_v - 1.0).abs() < 1e-14);
        let g2: f64 = 0.8246 * 0.8246;
        let gh_d = 1.080e-6 * g2 / ((1.0 + 0.0206 * 0.0206) * (1.0 + g2) * (1.0 + 0.438 * 0.438));
        assert!((Spectrum::GermanHigh.psd(Component::CrossLevel, 1.0) / gh_d - 1.0).abs() < 1e-14);
    }

    /// docs/vehicle-model.md §4.3 item 5 (3 significant figures, so 0.6 % covers the rounding).
    #[test]
    fn band_variance_matches_spec_table() {
        use Component::*;
        // (spectrum, vertical 1-120, vertical long band, alignment 1-120, alignment long, d 1-120) [mm]
        let table = [
            (Spectrum::GermanLow, 2.57, 3.80, 1.86, 2.76, 0.91),
            (Spectrum::GermanHigh, 4.21, 6.22, 3.17, 4.69, 1.48),
            (Spectrum::Fra6, 3.83, 6.29, 3.83, 6.29, 1.32),
            (Spectrum::Fra5, 9.51, 15.6, 5.74, 9.43, 3.29),
            (Spectrum::Fra4, 15.2, 25.0, 11.4, 18.8, 5.27),
        ];
        for (sp, v1, v2, a1, a2, d1) in table {
            let long = if sp.fra_class().is_some() {
                (1.524, 304.8)
            } else {
                (1.5, 300.0)
            };
            let rms = |c, band: (f64, f64)| 1e3 * sp.band_variance(c, band.0, band.1).sqrt();
            for (got, want) in [
                (rms(Vertical, (1.0, 120.0)), v1),
                (rms(Vertical, long), v2),
                (rms(Alignment, (1.0, 120.0)), a1),
                (rms(Alignment, long), a2),
                (rms(CrossLevel, (1.0, 120.0)), d1),
            ] {
                assert!(
                    (got / want - 1.0).abs() < 6e-3,
                    "{sp}: {got} mm vs table {want} mm"
                );
            }
        }
    }
}
