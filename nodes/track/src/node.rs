//! The track node: samples a [`Profile`] under every wheelset at the RK4 stage times.

use crate::bump::Bump;
use crate::eq19::HarmonicProfile;
use crate::profile::Profile;
use railcosim_msgs::{MsgKind, RailSample, TrackIrregularity, STAGES, WHEELSETS};
use railcosim_runtime::{Inbox, Node, NodeError, Outbox, TickCtx};
use serde::{Deserialize, Serialize};

/// Distance of wheelset j behind the leading axle, l = (0, 2D, 2L, 2L + 2D) [m] with
/// 2D = 2.56 m and 2L = 14.90 m (vehicle-model.md §1).
pub const WHEELSET_OFFSETS: [f64; WHEELSETS] = [0.0, 2.56, 14.90, 17.46];

/// Profile choice and parameters, as written in a launch file's `[nodes.<name>.config]`.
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

/// Track node configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackConfig {
    /// Vehicle speed V [m/s] (from the run section).
    pub speed: f64,
    /// Position of the leading wheelset at t = 0 [m]; the default l_4 = 17.46 m puts the
    /// last wheelset at x = 0, where every fade-in starts.
    pub x0: f64,
}

impl TrackConfig {
    /// Config at `speed` [m/s] with the default start position.
    pub fn at_speed(speed: f64) -> Self {
        Self {
            speed,
            x0: WHEELSET_OFFSETS[WHEELSETS - 1],
        }
    }
}

impl ProfileConfig {
    /// Builds the profile for a run at `cfg`.
    pub fn build(&self, cfg: &TrackConfig) -> Result<Box<dyn Profile>, NodeError> {
        let pos = |v: f64, what: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(NodeError::Config(format!("track {what} must be >= 0, got {v}")))
            }
        };
        Ok(match *self {
            ProfileConfig::Eq19 { amplitude, wavelength, fade_in } => {
                if !(wavelength > 0.0) {
                    return Err(NodeError::Config(format!(
                        "track wavelength must be > 0 m, got {wavelength}"
                    )));
                }
                Box::new(HarmonicProfile {
                    amplitude: pos(amplitude, "amplitude")?,
                    wavelength,
                    fade_in: pos(fade_in, "fade_in")?,
                })
            }
            ProfileConfig::Bump { amplitude, t0, duration, sign } => {
                if sign != 1.0 && sign != -1.0 {
                    return Err(NodeError::Config(format!("bump sign must be +1 or -1, got {sign}")));
                }
                Box::new(Bump {
                    amplitude: pos(amplitude, "amplitude")?,
                    start: cfg.x0 + cfg.speed * pos(t0, "t0")?,
                    length: cfg.speed * pos(duration, "duration")?,
                    sign,
                })
            }
        })
    }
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
        let p = self.profile.sample(self.cfg.x0 + v * t - WHEELSET_OFFSETS[j]);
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
                *r = self.rail(j, t + ctx.dt * s as f64 / (STAGES - 1) as f64);
            }
        }
        out.track = Some(msg);
    }
}

impl Node for TrackNode {
    fn kind(&self) -> &'static str {
        "track"
    }
    fn inputs(&self) -> &'static [MsgKind] {
        &[]
    }
    fn outputs(&self) -> &'static [MsgKind] {
        &[MsgKind::Track]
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

    #[test]
    fn wheelsets_lag_by_position() {
        let v = 30.0;
        let node = TrackNode::new(
            Box::new(HarmonicProfile { fade_in: 0.0, ..Default::default() }),
            TrackConfig::at_speed(v),
        );
        let t = 2.0;
        for j in 1..WHEELSETS {
            let lag = WHEELSET_OFFSETS[j] / v;
            assert!((node.rail(j, t + lag).z_left - node.rail(0, t).z_left).abs() < 1e-12);
        }
    }

    #[test]
    fn config_parses_and_rejects_unknown_keys() {
        let c: ProfileConfig = toml::from_str("profile = \"eq19\"\namplitude = 0.005").unwrap();
        assert!(matches!(c, ProfileConfig::Eq19 { amplitude, .. } if amplitude == 0.005));
        let e = toml::from_str::<ProfileConfig>("profile = \"eq19\"\namplitud = 0.005").unwrap_err();
        assert!(e.to_string().contains("amplitud"), "{e}");
    }
}
