//! The track node: samples a [`Profile`] under every wheelset at the RK4 stage times.

use crate::bump::Bump;
use crate::eq19::HarmonicProfile;
use crate::error::TrackError;
use crate::kind::TrackKind;
use crate::measured::{Interpolation, MeasuredProfile};
use crate::profile::Profile;
use crate::random::{Components, RandomTrack, RandomTrackSpec, DEFAULT_N_FREQ};
use crate::spectrum::{Component, Spectrum};
use railcosim_msgs::{stage_time, MsgKind, RailSample, TrackIrregularity, WHEELSETS};
use railcosim_runtime::{Inbox, Node, NodeError, NodeType, Outbox, TickCtx};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Distance of wheelset j behind the leading axle, l = (0, 2D, 2L, 2L + 2D) [m] with
/// 2D = 2.56 m and 2L = 14.90 m (docs/vehicle-model.md §1).
pub const WHEELSET_OFFSETS: [f64; WHEELSETS] = [0.0, 2.56, 14.90, 17.46];

/// Profile choice and parameters, as written in a launch file's `[nodes.<name>.config]`.
///
/// The variant is chosen by `profile = "eq19" | "bump" | "random" | "csv"`; every other key
/// is optional, unknown keys are rejected.
///
/// ```
/// use railcosim_track::{ProfileConfig, Spectrum};
/// let c: ProfileConfig = toml::from_str(r#"
///     profile = "random"
///     spectrum = "fra-5"
///     seed = 7
///     wavelength_min = 2.0
///     components = ["vertical", "cross-level"]
/// "#).unwrap();
/// assert!(matches!(c, ProfileConfig::Random { spectrum: Spectrum::Fra5, seed: Some(7), .. }));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "profile", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ProfileConfig {
    /// Paper Eq. 19-20.
    Eq19 {
        /// Amplitude A [m].
        #[serde(default = "default_eq19_amplitude")]
        amplitude: f64,
        /// Period [m].
        #[serde(default = "default_wavelength")]
        wavelength: f64,
        /// Linear fade-in [m].
        #[serde(default = "default_fade")]
        fade_in: f64,
    },
    /// Paper Eq. 34, given in time for the leading wheelset.
    Bump {
        /// Amplitude a [m].
        #[serde(default = "default_bump_amplitude")]
        amplitude: f64,
        /// Time the leading wheelset reaches the event [s].
        #[serde(default = "default_t0")]
        t0: f64,
        /// Duration of the event at the run speed [s] (5 s: the paper's 0.1 Hz case; 0.5 s: 1 Hz).
        #[serde(default = "default_duration")]
        duration: f64,
        /// -1 dip (paper as written), +1 bump.
        #[serde(default = "default_sign")]
        sign: f64,
    },
    /// Random irregularities from a docs/vehicle-model.md §4.2 spectrum, synthesised as in §4.3 (see
    /// [`RandomTrack`]).
    Random {
        /// `fra-1` .. `fra-6`, `german-low`, `german-high` (default).
        #[serde(default = "default_spectrum")]
        spectrum: Spectrum,
        /// Phase seed; default: the run seed ([`TrackConfig::seed`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seed: Option<u64>,
        /// Shortest wavelength [m]; default 1 m (German) or 1.524 m (FRA).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        wavelength_min: Option<f64>,
        /// Longest wavelength [m]; default 120 m (German) or 304.8 m (FRA).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        wavelength_max: Option<f64>,
        /// Minimum number of spectral lines in the band (default 3 000).
        #[serde(default = "default_n_freq")]
        n_freq: usize,
        /// Processes to include, any of `vertical`, `cross-level`, `alignment` (default all).
        #[serde(default = "default_components")]
        components: Vec<Component>,
        /// Factor on all amplitudes [-] (default 1).
        #[serde(default = "default_scale")]
        scale: f64,
        /// Linear fade-in [m] (default 50).
        #[serde(default = "default_fade")]
        fade_in: f64,
    },
    /// A measured profile from a CSV file (format in [`crate::measured`]). It must cover
    /// x = max(0, x0 - 17.46 m) .. [`TrackConfig::length`].
    Csv {
        /// The file (relative paths are taken from the working directory).
        path: PathBuf,
        /// `cubic` (default) or `linear`.
        #[serde(default)]
        interpolation: Interpolation,
        /// Linear fade-in [m] (default 0: the file is reproduced as is).
        #[serde(default)]
        fade_in: f64,
    },
}

impl Default for ProfileConfig {
    /// Eq. 19 with its defaults.
    fn default() -> Self {
        ProfileConfig::Eq19 {
            amplitude: default_eq19_amplitude(),
            wavelength: default_wavelength(),
            fade_in: default_fade(),
        }
    }
}

fn default_eq19_amplitude() -> f64 {
    HarmonicProfile::default().amplitude
}
fn default_wavelength() -> f64 {
    HarmonicProfile::default().wavelength
}
fn default_fade() -> f64 {
    HarmonicProfile::default().fade_in
}
fn default_bump_amplitude() -> f64 {
    Bump::default().amplitude
}
fn default_t0() -> f64 {
    5.0
}
fn default_duration() -> f64 {
    5.0
}
fn default_sign() -> f64 {
    -1.0
}
fn default_spectrum() -> Spectrum {
    Spectrum::GermanHigh
}
fn default_n_freq() -> usize {
    DEFAULT_N_FREQ
}
fn default_components() -> Vec<Component> {
    Component::ALL.to_vec()
}
fn default_scale() -> f64 {
    1.0
}

/// Track length used by [`TrackConfig::at_speed`] [m].
pub const DEFAULT_TRACK_LENGTH: f64 = 10_000.0;
/// Track beyond the last sampled position that [`TrackConfig::for_run`] adds [m].
pub const LENGTH_MARGIN: f64 = 100.0;

/// Track node configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackConfig {
    /// Vehicle speed V [m/s] (from the run section).
    pub speed: f64,
    /// Position of the leading wheelset at t = 0 [m]; the default l_4 = 17.46 m puts the
    /// last wheelset at x = 0, where every fade-in starts.
    pub x0: f64,
    /// Run seed: the default phase seed of random tracks.
    pub seed: u64,
    /// Largest track position the run reaches [m], x0 + V·duration plus a margin: random
    /// tracks do not repeat within it, measured profiles must cover it.
    pub length: f64,
}

impl TrackConfig {
    /// Config at `speed` [m/s] with the default start position, seed 0 and a
    /// [`DEFAULT_TRACK_LENGTH`] track (random tracks repeat beyond their period, at least
    /// that long).
    pub fn at_speed(speed: f64) -> Self {
        Self {
            speed,
            x0: WHEELSET_OFFSETS[WHEELSETS - 1],
            seed: 0,
            length: DEFAULT_TRACK_LENGTH,
        }
    }

    /// Config for a run of `duration` [s] at `speed` [m/s] with run seed `seed`: default
    /// start position and length = x0 + V·duration + [`LENGTH_MARGIN`].
    pub fn for_run(speed: f64, duration: f64, seed: u64) -> Self {
        let x0 = WHEELSET_OFFSETS[WHEELSETS - 1];
        Self {
            speed,
            x0,
            seed,
            length: x0 + speed.abs() * duration.max(0.0) + LENGTH_MARGIN,
        }
    }
}

impl ProfileConfig {
    /// Builds the profile for a run at `cfg` (errors as [`NodeError::Config`]).
    pub fn build(&self, cfg: &TrackConfig) -> Result<Box<dyn Profile>, NodeError> {
        self.build_profile(cfg)
            .map_err(|e| NodeError::Config(e.to_string()))
    }

    /// Builds the profile for a run at `cfg`.
    pub fn build_profile(&self, cfg: &TrackConfig) -> Result<Box<dyn Profile>, TrackError> {
        let pos = |v: f64, what: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(TrackError::Config(format!(
                    "track {what} must be >= 0, got {v}"
                )))
            }
        };
        Ok(match self {
            &ProfileConfig::Eq19 {
                amplitude,
                wavelength,
                fade_in,
            } => {
                if !(wavelength > 0.0 && wavelength.is_finite()) {
                    return Err(TrackError::Config(format!(
                        "track wavelength must be > 0 m, got {wavelength}"
                    )));
                }
                Box::new(HarmonicProfile {
                    amplitude: pos(amplitude, "amplitude")?,
                    wavelength,
                    fade_in: pos(fade_in, "fade_in")?,
                })
            }
            &ProfileConfig::Bump {
                amplitude,
                t0,
                duration,
                sign,
            } => {
                if sign != 1.0 && sign != -1.0 {
                    return Err(TrackError::Config(format!(
                        "bump sign must be +1 or -1, got {sign}"
                    )));
                }
                Box::new(Bump {
                    amplitude: pos(amplitude, "amplitude")?,
                    start: cfg.x0 + cfg.speed * pos(t0, "t0")?,
                    length: cfg.speed * pos(duration, "duration")?,
                    sign,
                })
            }
            ProfileConfig::Random {
                spectrum,
                seed,
                wavelength_min,
                wavelength_max,
                n_freq,
                components,
                scale,
                fade_in,
            } => {
                if components.is_empty() {
                    return Err(TrackError::Config(
                        "random track components must list at least one of vertical, \
                         cross-level, alignment"
                            .into(),
                    ));
                }
                let (lmin, lmax) = spectrum.default_band();
                Box::new(RandomTrack::new(&RandomTrackSpec {
                    spectrum: *spectrum,
                    seed: seed.unwrap_or(cfg.seed),
                    wavelength_min: wavelength_min.unwrap_or(lmin),
                    wavelength_max: wavelength_max.unwrap_or(lmax),
                    n_freq: *n_freq,
                    components: Components::from_list(components),
                    scale: *scale,
                    fade_in: *fade_in,
                    length: cfg.length,
                })?)
            }
            ProfileConfig::Csv {
                path,
                interpolation,
                fade_in,
            } => {
                let m = MeasuredProfile::from_csv(path, *interpolation)?.with_fade_in(*fade_in)?;
                m.check_covers(
                    0f64.max(cfg.x0 - WHEELSET_OFFSETS[WHEELSETS - 1]),
                    cfg.length,
                )?;
                Box::new(m)
            }
        })
    }

    /// Parses a spec string of `railcosim track <spec>`: `eq19`, `bump`, `fra-1` ..
    /// `fra-6`, `german-low`, `german-high` (a random track with every default) or
    /// `csv:<path>` (cubic, no fade-in).
    pub fn from_spec(spec: &str) -> Result<Self, TrackError> {
        let spec = spec.trim();
        if let Some(path) = spec.strip_prefix("csv:") {
            if path.is_empty() {
                return Err(TrackError::UnknownSpec(spec.to_string()));
            }
            return Ok(ProfileConfig::Csv {
                path: PathBuf::from(path),
                interpolation: Interpolation::Cubic,
                fade_in: 0.0,
            });
        }
        match spec {
            "eq19" => Ok(ProfileConfig::default()),
            "bump" => Ok(ProfileConfig::Bump {
                amplitude: default_bump_amplitude(),
                t0: default_t0(),
                duration: default_duration(),
                sign: default_sign(),
            }),
            other => {
                let spectrum = other
                    .parse::<Spectrum>()
                    .map_err(|_| TrackError::UnknownSpec(spec.to_string()))?;
                Ok(ProfileConfig::Random {
                    spectrum,
                    seed: None,
                    wavelength_min: None,
                    wavelength_max: None,
                    n_freq: default_n_freq(),
                    components: default_components(),
                    scale: default_scale(),
                    fade_in: default_fade(),
                })
            }
        }
    }
}

/// The profile named by a `railcosim track` spec string (see [`ProfileConfig::from_spec`])
/// for a track of `length` [m] with phase seed `seed`. Positions are track positions
/// (x0 = 0); `bump` is the paper's Eq. 34 case at V = 1 m/s: a 0.1 m dip over x = 5 .. 10 m.
pub fn profile_from_spec(
    spec: &str,
    seed: u64,
    length: f64,
) -> Result<Box<dyn Profile>, TrackError> {
    let cfg = TrackConfig {
        speed: 1.0,
        x0: 0.0,
        seed,
        length,
    };
    ProfileConfig::from_spec(spec)?.build_profile(&cfg)
}

/// Samples a profile under the four wheelsets.
pub struct TrackNode {
    profile: Box<dyn Profile>,
    cfg: TrackConfig,
}

impl TrackNode {
    /// Node for `profile` at `cfg`.
    ///
    /// ```
    /// use railcosim_runtime::{Inbox, Node, Outbox, TickCtx};
    /// use railcosim_track::{HarmonicProfile, TrackConfig, TrackNode};
    /// let mut track = TrackNode::new(Box::new(HarmonicProfile::default()), TrackConfig::at_speed(33.3));
    /// let mut out = Outbox::default();
    /// track.init(&TickCtx { tick: 0, dt: 1e-3 }, &mut out).unwrap();
    /// for k in 1..=100 {
    ///     out.clear();
    ///     track.step(&TickCtx { tick: k, dt: 1e-3 }, &Inbox::default(), &mut out).unwrap();
    /// }
    /// assert!(out.track.unwrap().wheelset[0][2].z_left.is_finite());
    /// ```
    pub fn new(profile: Box<dyn Profile>, cfg: TrackConfig) -> Self {
        Self { profile, cfg }
    }

    /// The profile's description (for run metadata).
    pub fn describe(&self) -> String {
        self.profile.describe()
    }

    /// Rail sample under wheelset `j` at time `t` [s].
    pub fn rail(&self, j: usize, t: f64) -> RailSample {
        let v = self.cfg.speed;
        let p = self
            .profile
            .sample(self.cfg.x0 + v * t - WHEELSET_OFFSETS[j]);
        RailSample {
            z_left: p.z_left,
            z_right: p.z_right,
            y_align: p.y_align,
            dz_left: v * p.dz_left,
            dz_right: v * p.dz_right,
            dy_align: v * p.dy_align,
        }
    }

    fn emit(&self, ctx: &TickCtx, out: &mut Outbox) {
        let t = ctx.t();
        let mut msg = TrackIrregularity {
            t,
            dt: ctx.dt,
            speed: self.cfg.speed,
            ..Default::default()
        };
        for (j, stages) in msg.wheelset.iter_mut().enumerate() {
            for (s, r) in stages.iter_mut().enumerate() {
                *r = self.rail(j, stage_time(ctx.tick, s, ctx.dt));
            }
        }
        out.track = Some(msg);
    }
}

impl Node for TrackNode {
    fn kind(&self) -> &'static str {
        TrackKind::SPEC.name
    }
    fn inputs(&self) -> &'static [MsgKind] {
        TrackKind::SPEC.inputs
    }
    fn outputs(&self) -> &'static [MsgKind] {
        TrackKind::SPEC.outputs
    }
    fn init(&mut self, ctx: &TickCtx, out: &mut Outbox) -> Result<(), NodeError> {
        self.emit(ctx, out);
        Ok(())
    }
    fn step(&mut self, ctx: &TickCtx, _inbox: &Inbox, out: &mut Outbox) -> Result<(), NodeError> {
        self.emit(ctx, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railcosim_msgs::STAGES;

    #[test]
    fn wheelsets_lag_by_position() {
        let v = 30.0;
        let node = TrackNode::new(
            Box::new(HarmonicProfile {
                fade_in: 0.0,
                ..Default::default()
            }),
            TrackConfig::at_speed(v),
        );
        let t = 2.0;
        for (j, l) in WHEELSET_OFFSETS.iter().enumerate().skip(1) {
            let lag = l / v;
            assert!((node.rail(j, t + lag).z_left - node.rail(0, t).z_left).abs() < 1e-12);
        }
    }

    /// A tick's last stage sample equals the next tick's first
    /// ([`railcosim_msgs::stage_time`]): the vehicle plant reuses its end-of-tick
    /// derivative only then.
    #[test]
    fn the_last_stage_sample_of_a_tick_equals_the_first_of_the_next() {
        let cfg = TrackConfig::for_run(250.0 / 3.6, 5.0, 3);
        let profile = ProfileConfig::from_spec("german-high").unwrap();
        let mut node = TrackNode::new(profile.build(&cfg).unwrap(), cfg);
        let mut out = Outbox::default();
        let mut last: Option<TrackIrregularity> = None;
        for tick in 0..5000 {
            out.clear();
            let ctx = TickCtx { tick, dt: 1e-3 };
            node.step(&ctx, &Inbox::default(), &mut out).unwrap();
            let msg = out.track.take().unwrap();
            if let Some(prev) = &last {
                for j in 0..WHEELSETS {
                    assert_eq!(
                        prev.wheelset[j][STAGES - 1],
                        msg.wheelset[j][0],
                        "tick {tick}"
                    );
                }
            }
            last = Some(msg);
        }
        assert!(last.is_some_and(|m| m.wheelset[0][0].z_left != 0.0));
    }

    #[test]
    fn config_parses_and_rejects_unknown_keys() {
        let c: ProfileConfig = toml::from_str("profile = \"eq19\"\namplitude = 0.005").unwrap();
        assert!(matches!(c, ProfileConfig::Eq19 { amplitude, .. } if amplitude == 0.005));
        let e = toml::from_str::<ProfileConfig>("profile = \"eq19\"\namplitud = 0.005")
            .err()
            .unwrap();
        assert!(e.to_string().contains("amplitud"), "{e}");
    }

    #[test]
    fn random_config_keys_and_defaults() {
        let c: ProfileConfig = toml::from_str("profile = \"random\"").unwrap();
        let ProfileConfig::Random {
            spectrum,
            seed,
            wavelength_min,
            n_freq,
            ref components,
            scale,
            fade_in,
            ..
        } = c
        else {
            panic!("{c:?}")
        };
        assert_eq!(spectrum, Spectrum::GermanHigh);
        assert_eq!((seed, wavelength_min, n_freq), (None, None, 3000));
        assert_eq!(components.len(), 3);
        assert_eq!((scale, fade_in), (1.0, 50.0));

        let text = "profile = \"random\"\nspectrum = \"fra-2\"\nseed = 9\nwavelength_min = 2.0\n\
                    wavelength_max = 200.0\nn_freq = 2000\ncomponents = [\"alignment\"]\n\
                    scale = 0.5\nfade_in = 10.0";
        let c: ProfileConfig = toml::from_str(text).unwrap();
        assert_eq!(
            c,
            ProfileConfig::Random {
                spectrum: Spectrum::Fra2,
                seed: Some(9),
                wavelength_min: Some(2.0),
                wavelength_max: Some(200.0),
                n_freq: 2000,
                components: vec![Component::Alignment],
                scale: 0.5,
                fade_in: 10.0,
            }
        );
        let back: ProfileConfig = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        let p = c.build(&TrackConfig::at_speed(30.0)).unwrap();
        let d = p.describe();
        assert!(
            d.contains("fra-2") && d.contains("seed = 9") && d.contains("2-200 m"),
            "{d}"
        );
        assert_eq!(p.sample(500.0).z_left, 0.0);
        assert!(p.sample(500.0).y_align != 0.0);

        for bad in [
            "profile = \"random\"\nspectrum = \"fra-7\"",
            "profile = \"random\"\ncomponents = [\"gauge\"]",
            "profile = \"random\"\nseeds = 3",
            "profile = \"csv\"",
            "profile = \"csv\"\npath = \"a.csv\"\ninterpolation = \"spline\"",
        ] {
            assert!(toml::from_str::<ProfileConfig>(bad).is_err(), "{bad}");
        }
        let empty: ProfileConfig = toml::from_str("profile = \"random\"\ncomponents = []").unwrap();
        let e = empty
            .build(&TrackConfig::at_speed(30.0))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("components"), "{e}");
    }

    #[test]
    fn random_seed_defaults_to_the_run_seed() {
        let c = ProfileConfig::from_spec("german-low").unwrap();
        let cfg = |seed| TrackConfig {
            seed,
            ..TrackConfig::at_speed(20.0)
        };
        let (a, b) = (c.build(&cfg(1)).unwrap(), c.build(&cfg(2)).unwrap());
        assert_ne!(a.sample(300.0).z_left, b.sample(300.0).z_left);
        let pinned: ProfileConfig =
            toml::from_str("profile = \"random\"\nspectrum = \"german-low\"\nseed = 1").unwrap();
        assert_eq!(
            pinned.build(&cfg(2)).unwrap().sample(300.0),
            a.sample(300.0)
        );
    }

    #[test]
    fn run_length_and_seed() {
        let c = TrackConfig::for_run(50.0, 120.0, 4);
        assert_eq!(c.x0, 17.46);
        assert_eq!(c.seed, 4);
        assert!((c.length - (17.46 + 6000.0 + LENGTH_MARGIN)).abs() < 1e-9);
        assert_eq!(TrackConfig::at_speed(3.0).length, DEFAULT_TRACK_LENGTH);
    }

    #[test]
    fn spec_strings() {
        for spec in [
            "eq19",
            "bump",
            "fra-1",
            "fra-2",
            "fra-3",
            "fra-4",
            "fra-5",
            "fra-6",
            "german-low",
            "german-high",
        ] {
            let p = profile_from_spec(spec, 3, 500.0).unwrap();
            let d = p.describe();
            assert!(d.contains(spec) || spec == "bump", "{spec}: {d}");
        }
        let bump = profile_from_spec("bump", 0, 100.0).unwrap();
        assert_eq!(bump.sample(7.5), Bump::default().sample(7.5));
        let eq19 = profile_from_spec("eq19", 0, 100.0).unwrap();
        assert_eq!(eq19.sample(60.0), HarmonicProfile::default().sample(60.0));
        for bad in ["", "fra-0", "German-High", "csv:", "random"] {
            let e = profile_from_spec(bad, 0, 100.0).err().unwrap();
            assert!(matches!(e, TrackError::UnknownSpec(_)), "{bad}: {e}");
        }
        assert!(matches!(
            profile_from_spec("csv:/nonexistent/railcosim.csv", 0, 10.0),
            Err(TrackError::Io { .. })
        ));
    }

    #[test]
    fn csv_profile_from_config_and_spec() {
        let path =
            std::env::temp_dir().join(format!("railcosim-track-cfg-{}.csv", std::process::id()));
        crate::write_profile_csv(&HarmonicProfile::default(), 200.0, 0.1, &path).unwrap();
        let text = format!(
            "profile = \"csv\"\npath = \"{}\"\ninterpolation = \"linear\"",
            path.display()
        );
        let c: ProfileConfig = toml::from_str(&text).unwrap();
        let short = TrackConfig::for_run(10.0, 10.0, 0); // needs 217.46 m
        let e = c.build(&short).err().unwrap().to_string();
        let ok = c.build(&TrackConfig::for_run(10.0, 5.0, 0));
        let spec = profile_from_spec(&format!("csv:{}", path.display()), 0, 150.0);
        std::fs::remove_file(&path).unwrap();
        assert!(e.contains("200") && e.contains("217.46"), "{e}");
        let p = ok.unwrap();
        assert!(p.describe().contains("linear"));
        let x = 80.0;
        assert!((p.sample(x).z_left - HarmonicProfile::default().sample(x).z_left).abs() < 1e-15);
        assert!(
            (spec.unwrap().sample(x + 0.05).z_left
                - HarmonicProfile::default().sample(x + 0.05).z_left)
                .abs()
                < 1e-6
        );
    }
}
