//! The recorder's launch-file options (`[nodes.recorder.config]`).

use railcosim_ride::{RideConfig, WbVariant, WeightingMethod};
use serde::{Deserialize, Serialize};

/// Recorder options as written in a launch file; every key is optional.
///
/// ```toml
/// [nodes.recorder.config]
/// settle_s = 5.0            # discarded before the indices [s]; default run.settle_s, else the track fade-in
/// window_s = 5.0            # live window of the published indices [s]
/// sperling_classic = true   # also the classic spectral-sum Sperling form
/// en12299_wb = "en12299"    # Wb set of N_MV: "en12299" (as coded by comfpy/pyridy) or "iso8041"
/// iso_wb = "iso8041"        # Wb set of the ISO 2631-4 vertical value
/// weighting = "iir"         # "iir" (bilinear biquads) or "fft" (exact)
/// mcap = true               # write run.mcap
/// timeseries = "every"      # per-tick rows in timeseries.csv / run.mcap: "every", "decimate:N" (every N-th tick) or "off"
/// csv = "every"             # of those, the rows of timeseries.csv: "every", "decimate:N" or "off" (MCAP only)
/// rotate_s = 600            # start new per-tick files every 600 simulated seconds (default: one file each, hourly parts past an hour)
/// plots = true              # write the SVG plots
/// plot_data = true          # and each plot's points as CSV beside it
/// linger_s = 0.0            # keep the final summary queryable this long after the end [s]
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderOptions {
    /// Settling time [s]; overrides `run.settle_s`.
    pub settle_s: Option<f64>,
    /// Window of the live indices [s]; default 5 s.
    pub window_s: f64,
    /// Also compute the classic (spectral-sum) Sperling form; default `false`.
    pub sperling_classic: bool,
    /// Wb parameter set of EN 12299 N_MV: `en12299` (default) or `iso8041`.
    pub en12299_wb: String,
    /// Wb parameter set of the ISO 2631-4 vertical a_w: `iso8041` (default) or `en12299`.
    pub iso_wb: String,
    /// ISO weighting method: `iir` (default) or `fft`.
    pub weighting: String,
    /// Write `run.mcap`; default `true`.
    pub mcap: bool,
    /// Per-tick rows of `timeseries.csv` and of the tick channels of `run.mcap`: `every`
    /// (default), `decimate:N` (ticks divisible by N) or `off` (no CSV; the MCAP file keeps
    /// events and live indices only). Indices and statistics always use every tick.
    pub timeseries: String,
    /// Which of the `timeseries` ticks also go to `timeseries.csv`: `every` (default),
    /// `decimate:N` (ticks divisible by N) or `off` (no CSV file). Each output costs
    /// several us per tick (`railcosim bench`, recorder `flush`, measured on a machine at
    /// load 20-28: CSV alone 4.1 us, MCAP alone 8.4 us, both 9.7-11 us, neither 0.4 us):
    /// `csv = "decimate:5"` keeps a 200 Hz CSV beside an every-tick MCAP file.
    pub csv: String,
    /// Rotate the per-tick files every `rotate_s` simulated seconds (>= 1 s):
    /// `timeseries-00000.csv` + `run-00000.mcap` hold the ticks of the first `rotate_s`
    /// seconds, and so on (see [`crate::tick_files`]); default `None`: one file each for a
    /// run of up to an hour, parts of [`AUTO_ROTATE_S`] for a longer one
    /// ([`RecorderOptions::for_run`]). A long run in one file: `rotate_s` >= its duration.
    pub rotate_s: Option<f64>,
    /// Write the SVG plots; default `true`.
    pub plots: bool,
    /// Write each plot's points as CSV beside its SVG (`acceleration.csv`, ...: what
    /// `study paper` draws its Figs. 16-17 from); default `true`.
    pub plot_data: bool,
    /// Process runs: keep answering summary queries with the final summary this long after
    /// the end [s]; default 0.
    pub linger_s: f64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            settle_s: None,
            window_s: 5.0,
            sperling_classic: false,
            en12299_wb: "en12299".into(),
            iso_wb: "iso8041".into(),
            weighting: "iir".into(),
            mcap: true,
            timeseries: "every".into(),
            csv: "every".into(),
            rotate_s: None,
            plots: true,
            plot_data: true,
            linger_s: 0.0,
        }
    }
}

/// A Wb parameter set by name: `iso8041` (or `iso`) and `en12299` (or `comfpy`, `en`).
pub fn wb_by_name(name: &str) -> Result<WbVariant, String> {
    match name
        .trim()
        .to_ascii_lowercase()
        .replace(['_', ' '], "-")
        .as_str()
    {
        "iso8041" | "iso" | "iso-8041" | "iso2631-4" => Ok(WbVariant::Iso8041),
        "en12299" | "en" | "en-12299" | "comfpy" | "en12299-comfpy" => {
            Ok(WbVariant::En12299AsCodedByComfpy)
        }
        other => Err(format!(
            "unknown Wb parameter set {other:?} (use \"iso8041\" or \"en12299\")"
        )),
    }
}

/// Which ticks are written to the per-tick outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timeseries {
    /// Every tick.
    Every,
    /// Ticks divisible by N (N >= 1).
    Decimate(u64),
    /// None.
    Off,
}

impl Timeseries {
    /// Parses `every`, `decimate:N` or `off`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let t = text.trim().to_ascii_lowercase();
        let bad = || format!("must be \"every\", \"decimate:N\" (N >= 1) or \"off\", got {text:?}");
        match t.as_str() {
            "every" => Ok(Self::Every),
            "off" => Ok(Self::Off),
            _ => match t.strip_prefix("decimate:").map(|n| n.trim().parse::<u64>()) {
                Some(Ok(n)) if n >= 1 => Ok(Self::Decimate(n)),
                _ => Err(bad()),
            },
        }
    }

    /// Whether tick `tick` is written.
    #[inline]
    pub fn keeps(self, tick: u64) -> bool {
        match self {
            Self::Every => true,
            Self::Decimate(n) => tick.is_multiple_of(n),
            Self::Off => false,
        }
    }
}

/// A weighting method by name: `iir` or `fft`.
pub fn method_by_name(name: &str) -> Result<WeightingMethod, String> {
    match name.trim().to_ascii_lowercase().as_str() {
        "iir" => Ok(WeightingMethod::Iir),
        "fft" => Ok(WeightingMethod::Fft),
        other => Err(format!(
            "unknown weighting method {other:?} (use \"iir\" or \"fft\")"
        )),
    }
}

/// Part length of a run longer than this when `rotate_s` is not set [s]: an hour. The `mcap`
/// crate keeps each chunk's index in memory until the file ends (one chunk per 1000-tick
/// flush, about 330 B each; `crate::mcap`), so hourly parts bound it to 1.2 MB at 1 kHz and
/// keep the recorder's memory flat over runs of any length (docs/cosim-protocol.md §7).
pub const AUTO_ROTATE_S: f64 = 3600.0;

impl RecorderOptions {
    /// These options as used by a run of `duration` [s]: without `rotate_s`, a run longer
    /// than [`AUTO_ROTATE_S`] is rotated every [`AUTO_ROTATE_S`].
    ///
    /// ```
    /// use railcosim_recorder::options::{RecorderOptions, AUTO_ROTATE_S};
    /// let o = RecorderOptions::default();
    /// assert_eq!(o.for_run(3600.0).rotate_s, None);
    /// assert_eq!(o.for_run(8.0 * 3600.0).rotate_s, Some(AUTO_ROTATE_S));
    /// let one_file = RecorderOptions { rotate_s: Some(8.0 * 3600.0), ..o };
    /// assert_eq!(one_file.for_run(8.0 * 3600.0).rotate_s, Some(8.0 * 3600.0));
    /// ```
    pub fn for_run(&self, duration: f64) -> Self {
        let auto = (duration > AUTO_ROTATE_S).then_some(AUTO_ROTATE_S);
        Self {
            rotate_s: self.rotate_s.or(auto),
            ..self.clone()
        }
    }

    /// The ride-index settings these options select.
    pub fn ride_config(&self) -> Result<RideConfig, String> {
        let mut c = RideConfig::default();
        c.sperling.classic = self.sperling_classic;
        c.en12299.wb = wb_by_name(&self.en12299_wb)?;
        c.iso.wb = wb_by_name(&self.iso_wb)?;
        c.iso.method = method_by_name(&self.weighting)?;
        Ok(c)
    }

    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(s) = self.settle_s {
            if !(s.is_finite() && s >= 0.0) {
                return Err(format!("settle_s must be finite and >= 0, got {s}"));
            }
        }
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return Err(format!("window_s must be > 0 s, got {}", self.window_s));
        }
        if !(self.linger_s.is_finite() && (0.0..=3600.0).contains(&self.linger_s)) {
            return Err(format!(
                "linger_s must be in [0, 3600] s, got {}",
                self.linger_s
            ));
        }
        if let Some(r) = self.rotate_s {
            if !(r.is_finite() && r >= 1.0) {
                return Err(format!(
                    "rotate_s must be a number of simulated seconds >= 1, got {r}"
                ));
            }
        }
        self.timeseries_mode()?;
        self.csv_mode()?;
        self.ride_config().map(|_| ())
    }

    /// The parsed `timeseries` option.
    pub fn timeseries_mode(&self) -> Result<Timeseries, String> {
        Timeseries::parse(&self.timeseries).map_err(|e| format!("timeseries: {e}"))
    }

    /// The parsed `csv` option.
    pub fn csv_mode(&self) -> Result<Timeseries, String> {
        Timeseries::parse(&self.csv).map_err(|e| format!("csv: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_validation() {
        assert_eq!(wb_by_name("ISO8041"), Ok(WbVariant::Iso8041));
        assert_eq!(wb_by_name("en12299"), Ok(WbVariant::En12299AsCodedByComfpy));
        assert!(wb_by_name("wk").unwrap_err().contains("\"wk\""));
        let mut o = RecorderOptions::default();
        assert!(o.validate().is_ok());
        let c = o.ride_config().unwrap();
        assert_eq!(c.en12299.wb, WbVariant::En12299AsCodedByComfpy);
        o.window_s = 0.0;
        assert!(o.validate().unwrap_err().contains("window_s"));
        o.window_s = 5.0;
        o.weighting = "fir".into();
        assert!(o.validate().unwrap_err().contains("\"fir\""));
        let parsed: RecorderOptions =
            toml::from_str("sperling_classic = true\nmcap = false").unwrap();
        assert!(parsed.sperling_classic && !parsed.mcap && parsed.plots);
        assert!(toml::from_str::<RecorderOptions>("windw_s = 1").is_err());
        assert_eq!(
            Timeseries::parse("decimate:10"),
            Ok(Timeseries::Decimate(10))
        );
        assert!(Timeseries::Decimate(10).keeps(20) && !Timeseries::Decimate(10).keeps(21));
        assert!(!Timeseries::Off.keeps(0) && Timeseries::Every.keeps(7));
        for bad in ["decimate:0", "decimate:x", "sometimes"] {
            o.timeseries = bad.into();
            assert!(o.validate().unwrap_err().contains("timeseries"), "{bad}");
            o.timeseries = "every".into();
            o.csv = bad.into();
            assert!(o.validate().unwrap_err().starts_with("csv:"), "{bad}");
            o.csv = "every".into();
        }
        let parsed: RecorderOptions = toml::from_str("rotate_s = 600").unwrap();
        assert_eq!(parsed.rotate_s, Some(600.0));
        for bad in [0.5, 0.0, -3.0, f64::NAN] {
            o.rotate_s = Some(bad);
            assert!(o.validate().unwrap_err().contains("rotate_s"), "{bad}");
        }
    }
}
