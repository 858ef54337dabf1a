//! Every parameter of the 23-DOF vehicle, with the values of docs/vehicle-model.md §8 ("Rust-ready
//! parameter block") as defaults.
//!
//! Source tags as in the spec: **[P]** the paper, **[S]** a retrieved source (docs/vehicle-model.md §9),
//! **[K]** textbook knowledge, **[C]** computed by the spec's reference model, **[A]** an
//! assumption of this crate (documented where it is made).
//!
//! The serde names are the keys of the spec's TOML block (`Ix`, `L`, `Fmax`, `K_py`, `W_axle`,
//! ...), so that block can be pasted into a launch file. Every table is optional and every key
//! inside a table is optional: a missing key keeps its default. Unknown keys are rejected
//! (`deny_unknown_fields`), so a misspelt override fails loudly instead of being ignored.
//!
//! ```
//! use railcosim_plant::vehicle::VehicleParams;
//! let p: VehicleParams = toml::from_str("[bogie]\nm = 2500.0\n[wheel_rail]\nlambda = 0.2\n").unwrap();
//! assert_eq!(p.bogie.m, 2500.0);
//! assert_eq!(p.bogie.iz, 3387.0); // untouched keys keep the bogie's default, not another body's
//! assert_eq!(p.wheel_rail.lambda, 0.2);
//! assert!(toml::from_str::<VehicleParams>("[bogie]\nmass = 2500.0\n").is_err());
//! ```

use crate::springs::ExpQuadSpring;
use railcosim_damper::{SineDamper, TanhDamper};
use serde::{Deserialize, Deserializer, Serialize};

/// Standard gravity [m/s^2].
pub const G: f64 = 9.81;

/// Mass and principal inertias of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BodyInertia {
    /// Mass [kg].
    pub m: f64,
    /// Roll inertia about x [kg m^2].
    #[serde(rename = "Ix")]
    pub ix: f64,
    /// Pitch inertia about y [kg m^2].
    #[serde(rename = "Iy")]
    pub iy: f64,
    /// Yaw inertia about z [kg m^2].
    #[serde(rename = "Iz")]
    pub iz: f64,
}

/// Vehicle geometry (docs/vehicle-model.md §2.1). Heights are above the rail top unless stated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Geometry {
    /// Half bogie-centre distance L [m] (2L = 14.9 m) [P].
    #[serde(rename = "L")]
    pub l: f64,
    /// Half wheelbase D [m] (2D = 2.56 m) [P].
    #[serde(rename = "D")]
    pub d: f64,
    /// Primary half lateral spacing b_p [m] [P].
    pub b_p: f64,
    /// Secondary half lateral spacing b_s [m] [P].
    pub b_s: f64,
    /// Yaw damper half lateral spacing b_yd [m] (assumed = b_s; 1.3 m raises V_crit by
    /// about 20 km/h [C]).
    pub b_yd: f64,
    /// Half distance between the contact points a [m] (1 676 mm broad gauge) [P].
    pub a: f64,
    /// Nominal rolling radius r0 [m] (915 mm new LHB wheel) [K].
    pub r0: f64,
    /// Bogie CG above rail h_b [m] (Manchester block) [S].
    pub h_b: f64,
    /// Secondary plane above the bogie CG h_bs = p_ts [m] [P].
    pub h_bs: f64,
    /// Carbody CG above the secondary plane h_cs = p_cs [m] [P]; h_c = h_b + h_bs + h_cs
    /// = 2.177 m.
    pub h_cs: f64,
    /// Primary lateral plane above the axle h_wp = p_wp [m] [P].
    pub h_wp: f64,
    /// Primary lateral plane above the bogie CG h_bp [m] (= r0 + h_wp - h_b; the paper's
    /// -0.452 is rejected, docs/vehicle-model.md §2.1).
    pub h_bp: f64,
    /// Floor level above rail h_floor [m] where the lateral accelerations and displacements
    /// of [`railcosim_msgs::PlantState`] are taken [A: typical coach floor 1.2 m; not in the
    /// spec]. Set it to h_c (2.177 m) to get lateral outputs at the CG height.
    pub h_floor: f64,
}

impl Geometry {
    /// Carbody CG height above rail h_c = h_b + h_bs + h_cs [m].
    pub fn h_c(&self) -> f64 {
        self.h_b + self.h_bs + self.h_cs
    }
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            l: 7.45,
            d: 1.28,
            b_p: 1.0,
            b_s: 1.0,
            b_yd: 1.0,
            a: 0.838,
            r0: 0.4575,
            h_b: 0.60,
            h_bs: 0.217,
            h_cs: 1.36,
            h_wp: 0.18,
            h_bp: 0.0375,
            h_floor: 1.2,
        }
    }
}

/// Primary vertical spring, per axle-box (8), Eq. 1 in the incremental form (docs/vehicle-model.md §2.3,
/// Option A): F(x) = a1 (e^{-a2 x} - 1) + a3 x^2, tension positive, x = extension from
/// static equilibrium. Tangent at equilibrium -a1 a2 = 602 kN/m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PrimarySpring {
    /// a1 [N] (the preload, -70.0 kN against a 67.8 kN static load) [P].
    pub a1: f64,
    /// a2 [1/m] [P].
    pub a2: f64,
    /// a3 [N/m^2] [P].
    pub a3: f64,
}

impl Default for PrimarySpring {
    fn default() -> Self {
        let s = ExpQuadSpring::PRIMARY;
        Self {
            a1: s.c1,
            a2: s.c2,
            a3: s.c3,
        }
    }
}

impl PrimarySpring {
    /// The law.
    pub fn law(&self) -> ExpQuadSpring {
        ExpQuadSpring {
            c1: self.a1,
            c2: self.a2,
            c3: self.a3,
        }
    }
}

/// Secondary vertical spring, per bogie side (4), Eq. 2 incremental:
/// F(x) = b1 (e^{-b2 x} - 1) + b3 x^2. Tangent at equilibrium -b1 b2 = 1.112 MN/m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SecondarySpring {
    /// b1 [N] [P].
    pub b1: f64,
    /// b2 [1/m] [P].
    pub b2: f64,
    /// b3 [N/m^2] [P].
    pub b3: f64,
}

impl Default for SecondarySpring {
    fn default() -> Self {
        let s = ExpQuadSpring::SECONDARY;
        Self {
            b1: s.c1,
            b2: s.c2,
            b3: s.c3,
        }
    }
}

impl SecondarySpring {
    /// The law.
    pub fn law(&self) -> ExpQuadSpring {
        ExpQuadSpring {
            c1: self.b1,
            c2: self.b2,
            c3: self.b3,
        }
    }
}

/// Sine-law damper F = Fmax (sin(clamp(g v + h, -pi/2, pi/2)) - sin h) (docs/vehicle-model.md §2.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SineLaw {
    /// Force scale Fmax [N] (not in the paper; proposed in docs/vehicle-model.md §2.4).
    #[serde(rename = "Fmax")]
    pub fmax: f64,
    /// Velocity gain g [s/m] [P, Table 1].
    pub g: f64,
    /// Phase h [rad] [P, Table 1].
    pub h: f64,
}

impl SineLaw {
    /// The law.
    pub fn law(&self) -> SineDamper {
        SineDamper {
            fmax: self.fmax,
            g: self.g,
            h: self.h,
        }
    }
}

impl From<SineDamper> for SineLaw {
    fn from(d: SineDamper) -> Self {
        Self {
            fmax: d.fmax,
            g: d.g,
            h: d.h,
        }
    }
}

/// Tanh-law (yaw) damper F = Fmax (tanh(g v + h) - tanh h) (docs/vehicle-model.md §2.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TanhLaw {
    /// Force scale Fmax [N] (proposed 10 kN, docs/vehicle-model.md §2.4).
    #[serde(rename = "Fmax")]
    pub fmax: f64,
    /// Velocity gain g [s/m] (the duplicated Table 1 row, docs/vehicle-model.md §2.2) [P].
    pub g: f64,
    /// Phase h [rad] [P].
    pub h: f64,
}

impl Default for TanhLaw {
    fn default() -> Self {
        let d = TanhDamper::YAW;
        Self {
            fmax: d.fmax,
            g: d.g,
            h: d.h,
        }
    }
}

impl TanhLaw {
    /// The law.
    pub fn law(&self) -> TanhDamper {
        TanhDamper {
            fmax: self.fmax,
            g: self.g,
            h: self.h,
        }
    }
}

/// The nonlinear dampers (docs/vehicle-model.md §2.2 reading of Table 1, §2.4 Fmax).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dampers {
    /// Primary vertical, per axle-box (8): Fmax 2 110 N, g 4.739, h 7.63e-5 (c0 = 10 kN s/m).
    #[serde(deserialize_with = "de_pzd")]
    pub pzd: SineLaw,
    /// Secondary vertical, per bogie side (4): Fmax 11 450 N, g 2.621, h -0.00202
    /// (c0 = 30 kN s/m). Replaced by the external (MR) damper in `replaces` mode.
    #[serde(deserialize_with = "de_szd")]
    pub szd: SineLaw,
    /// Secondary lateral, per bogie (2): Fmax 6 680 N, g 4.791, h -0.00357 (c0 = 32 kN s/m).
    #[serde(deserialize_with = "de_syd")]
    pub syd: SineLaw,
    /// Yaw damper, per bogie side (4), tanh law: Fmax 10 kN, g 26.929, h 0.016387
    /// (c0 = 269 kN s/m).
    pub sxd: TanhLaw,
}

impl Default for Dampers {
    fn default() -> Self {
        Self {
            pzd: SineDamper::PRIMARY_VERTICAL.into(),
            szd: SineDamper::SECONDARY_VERTICAL.into(),
            syd: SineDamper::SECONDARY_LATERAL.into(),
            sxd: TanhLaw::default(),
        }
    }
}

/// Linear suspension elements (docs/vehicle-model.md §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Linear {
    /// Primary lateral stiffness per axle-box K_py [N/m] (Manchester vehicle 1) [S].
    #[serde(rename = "K_py")]
    pub k_py: f64,
    /// Primary longitudinal stiffness per axle-box K_px [N/m] [S].
    #[serde(rename = "K_px")]
    pub k_px: f64,
    /// Primary lateral damping per axle-box C_py [N s/m] (0 baseline; 2 kN s/m optional) [S].
    #[serde(rename = "C_py")]
    pub c_py: f64,
    /// Primary longitudinal damping per axle-box C_px [N s/m] (0 baseline; 15 kN s/m
    /// optional) [S].
    #[serde(rename = "C_px")]
    pub c_px: f64,
    /// Secondary lateral stiffness per bogie side K_sy [N/m] [S].
    #[serde(rename = "K_sy")]
    pub k_sy: f64,
    /// Secondary longitudinal stiffness per bogie side K_sx [N/m] (yaw stiffness
    /// 2 K_sx b_s^2 = 320 kN m/rad per bogie) [S].
    #[serde(rename = "K_sx")]
    pub k_sx: f64,
}

impl Default for Linear {
    fn default() -> Self {
        Self {
            k_py: 3.884e6,
            k_px: 31.391e6,
            c_py: 0.0,
            c_px: 0.0,
            k_sy: 160e3,
            k_sx: 160e3,
        }
    }
}

/// Wheel-rail contact: linear Kalker creep on conical wheels (docs/vehicle-model.md §2.5, §3.5), in
/// descriptive names (never the paper's shuffled f11/f22/f33).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WheelRail {
    /// Equivalent conicity lambda [-] (0.10 baseline) [C].
    pub lambda: f64,
    /// Creep reduction factor kappa [-] applied to all four creep coefficients (1 = Kalker
    /// nominal; 0.7 for sensitivity) [K].
    pub kappa: f64,
    /// Longitudinal creep coefficient f_long [N] (Kalker f11) [C].
    pub f_long: f64,
    /// Lateral creep coefficient f_lat [N] (Kalker f22) [C].
    pub f_lat: f64,
    /// Lateral/spin creep coefficient f_ls [N m] (Kalker f23) [C].
    pub f_ls: f64,
    /// Spin creep coefficient f_spin [N m^2] (Kalker f33) [C].
    pub f_spin: f64,
    /// Axle load W [N]; `None` (the default) derives it as (m_c + 2 m_b + 4 m_w) g / 4
    /// = 153 458 N, so it follows mass overrides.
    #[serde(rename = "W_axle")]
    pub w_axle: Option<f64>,
    /// Include the wheelset gyroscopic yaw moment -I_wy (V/r0) dphi_w (optional in docs/vehicle-model.md
    /// §3.5; off by default like the reference model).
    pub gyroscopic: bool,
    /// Flange contact: lateral play |y_w - y_t| before the flange touches [m] (docs/vehicle-model.md §3.5
    /// note and §7.4: about 8-10 mm [K]).
    pub flange_gap: f64,
    /// Flange contact stiffness beyond the gap [N/m] (spec: 10-15 MN/m [K]; 0 disables the
    /// contact). Zero at equilibrium, so it does not change the linear modes.
    pub flange_stiffness: f64,
}

impl Default for WheelRail {
    fn default() -> Self {
        Self {
            lambda: 0.10,
            kappa: 1.0,
            f_long: 1.161e7,
            f_lat: 1.069e7,
            f_ls: 2.468e4,
            f_spin: 90.9,
            w_axle: None,
            gyroscopic: false,
            flange_gap: 0.009,
            flange_stiffness: 10.0e6,
        }
    }
}

/// Run guards: where the model stops with an error instead of producing nonsense.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Lowest speed the model accepts [m/s] (creep damping grows as 1/V; docs/vehicle-model.md §7.1: never
    /// run at V -> 0). Default 5 m/s = 18 km/h, where RK4 at 1 ms is still stable (§6.3:
    /// h_max = 0.53 ms at 10 km/h, 1.07 ms at 20 km/h; below 25 km/h use 2 sub-steps).
    pub min_speed: f64,
    /// Derailment guard [m]: |y_w - y_t| beyond it ends the run. The flange contact
    /// (`wheel_rail.flange_gap`, `flange_stiffness`) acts from 9 mm; 20 mm is well past
    /// flange climb on real profiles, so results there mean nothing [A].
    pub flange_clearance: f64,
    /// Largest |displacement| of any body DOF [m] or [rad] before the run is declared
    /// diverged [A].
    pub max_displacement: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            min_speed: 5.0,
            flange_clearance: 0.020,
            max_displacement: 0.5,
        }
    }
}

/// All parameters of the 23-DOF vehicle (docs/vehicle-model.md §8), defaults = the spec's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Carbody: 50 500 kg; 5.69e4, 1.307e6, 1.309e6 kg m^2 [P].
    #[serde(deserialize_with = "de_carbody")]
    pub carbody: BodyInertia,
    /// Bogie frame: 2 410 kg; 2 159, 1 389, 3 387 kg m^2 [P].
    #[serde(deserialize_with = "de_bogie")]
    pub bogie: BodyInertia,
    /// Wheelset: 1 813 kg; 1 120, 112, 1 120 kg m^2 (Manchester vehicle 1) [S]. Only m, Iy
    /// (gyroscopic option) and Iz enter the model (wheelset roll follows the rails).
    #[serde(deserialize_with = "de_wheelset")]
    pub wheelset: BodyInertia,
    /// Geometry.
    pub geometry: Geometry,
    /// Primary vertical spring law (per axle-box).
    pub primary_spring: PrimarySpring,
    /// Secondary vertical spring law (per bogie side).
    pub secondary_spring: SecondarySpring,
    /// Nonlinear dampers.
    pub dampers: Dampers,
    /// Linear elements.
    pub linear: Linear,
    /// Wheel-rail contact.
    pub wheel_rail: WheelRail,
    /// Run guards.
    pub limits: Limits,
    /// Gravity [m/s^2] (enters only the preload geometric stiffness and W).
    pub g: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            carbody: CARBODY,
            bogie: BOGIE,
            wheelset: WHEELSET,
            geometry: Geometry::default(),
            primary_spring: PrimarySpring::default(),
            secondary_spring: SecondarySpring::default(),
            dampers: Dampers::default(),
            linear: Linear::default(),
            wheel_rail: WheelRail::default(),
            limits: Limits::default(),
            g: G,
        }
    }
}

const CARBODY: BodyInertia = BodyInertia {
    m: 50_500.0,
    ix: 5.69e4,
    iy: 1.307e6,
    iz: 1.309e6,
};
const BOGIE: BodyInertia = BodyInertia {
    m: 2_410.0,
    ix: 2_159.0,
    iy: 1_389.0,
    iz: 3_387.0,
};
const WHEELSET: BodyInertia = BodyInertia {
    m: 1_813.0,
    ix: 1_120.0,
    iy: 112.0,
    iz: 1_120.0,
};

impl VehicleParams {
    /// Axle load W [N]: the override, or (m_c + 2 m_b + 4 m_w) g / 4.
    pub fn axle_load(&self) -> f64 {
        self.wheel_rail
            .w_axle
            .unwrap_or((self.carbody.m + 2.0 * self.bogie.m + 4.0 * self.wheelset.m) * self.g / 4.0)
    }

    /// Bogie preload geometric stiffness G_b = g [(m_c/2) h_bs - (m_c/2 + m_b) h_bp]
    /// [N m/rad] (docs/vehicle-model.md §3.6; positive = destabilising), about 43.6 kN m/rad.
    pub fn bogie_preload_stiffness(&self) -> f64 {
        let half = 0.5 * self.carbody.m;
        self.g * (half * self.geometry.h_bs - (half + self.bogie.m) * self.geometry.h_bp)
    }

    /// Checks that every value is usable (finite, and positive where it must be).
    pub fn validate(&self) -> Result<(), String> {
        let mut bad = Vec::new();
        let mut pos = |name: &str, v: f64| {
            if !(v.is_finite() && v > 0.0) {
                bad.push(format!("{name} = {v} (must be finite and > 0)"));
            }
        };
        for (body, b) in [
            ("carbody", &self.carbody),
            ("bogie", &self.bogie),
            ("wheelset", &self.wheelset),
        ] {
            pos(&format!("{body}.m"), b.m);
            pos(&format!("{body}.Ix"), b.ix);
            pos(&format!("{body}.Iy"), b.iy);
            pos(&format!("{body}.Iz"), b.iz);
        }
        let g = &self.geometry;
        for (n, v) in [
            ("L", g.l),
            ("D", g.d),
            ("b_p", g.b_p),
            ("b_s", g.b_s),
            ("b_yd", g.b_yd),
            ("a", g.a),
            ("r0", g.r0),
        ] {
            pos(&format!("geometry.{n}"), v);
        }
        pos("g", self.g);
        pos("wheel_rail.kappa", self.wheel_rail.kappa);
        pos("limits.min_speed", self.limits.min_speed);
        pos("limits.flange_clearance", self.limits.flange_clearance);
        pos("limits.max_displacement", self.limits.max_displacement);
        for (n, d) in [
            ("pzd", &self.dampers.pzd),
            ("szd", &self.dampers.szd),
            ("syd", &self.dampers.syd),
        ] {
            pos(&format!("dampers.{n}.Fmax"), d.fmax);
            pos(&format!("dampers.{n}.g"), d.g);
        }
        pos("dampers.sxd.Fmax", self.dampers.sxd.fmax);
        pos("dampers.sxd.g", self.dampers.sxd.g);
        if let Some(w) = self.wheel_rail.w_axle {
            pos("wheel_rail.W_axle", w);
        }
        let mut fin = |name: &str, v: f64| {
            if !v.is_finite() {
                bad.push(format!("{name} = {v} (must be finite)"));
            }
        };
        for (n, v) in [
            ("geometry.h_b", g.h_b),
            ("geometry.h_bs", g.h_bs),
            ("geometry.h_cs", g.h_cs),
            ("geometry.h_wp", g.h_wp),
            ("geometry.h_bp", g.h_bp),
            ("geometry.h_floor", g.h_floor),
            ("primary_spring.a1", self.primary_spring.a1),
            ("primary_spring.a2", self.primary_spring.a2),
            ("primary_spring.a3", self.primary_spring.a3),
            ("secondary_spring.b1", self.secondary_spring.b1),
            ("secondary_spring.b2", self.secondary_spring.b2),
            ("secondary_spring.b3", self.secondary_spring.b3),
            ("dampers.pzd.h", self.dampers.pzd.h),
            ("dampers.szd.h", self.dampers.szd.h),
            ("dampers.syd.h", self.dampers.syd.h),
            ("dampers.sxd.h", self.dampers.sxd.h),
            ("wheel_rail.lambda", self.wheel_rail.lambda),
            ("wheel_rail.f_long", self.wheel_rail.f_long),
            ("wheel_rail.f_lat", self.wheel_rail.f_lat),
            ("wheel_rail.f_ls", self.wheel_rail.f_ls),
            ("wheel_rail.f_spin", self.wheel_rail.f_spin),
        ] {
            fin(n, v);
        }
        let l = &self.linear;
        for (n, v) in [
            ("K_py", l.k_py),
            ("K_px", l.k_px),
            ("C_py", l.c_py),
            ("C_px", l.c_px),
            ("K_sy", l.k_sy),
            ("K_sx", l.k_sx),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bad.push(format!("linear.{n} = {v} (must be finite and >= 0)"));
            }
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(format!("vehicle parameters: {}", bad.join("; ")))
        }
    }
}

/// Overrides of one [`BodyInertia`]: each missing key keeps the default of *that* body.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyInertiaPatch {
    m: Option<f64>,
    #[serde(rename = "Ix")]
    ix: Option<f64>,
    #[serde(rename = "Iy")]
    iy: Option<f64>,
    #[serde(rename = "Iz")]
    iz: Option<f64>,
}

impl BodyInertiaPatch {
    fn apply(self, d: BodyInertia) -> BodyInertia {
        BodyInertia {
            m: self.m.unwrap_or(d.m),
            ix: self.ix.unwrap_or(d.ix),
            iy: self.iy.unwrap_or(d.iy),
            iz: self.iz.unwrap_or(d.iz),
        }
    }
}

/// Overrides of one [`SineLaw`], over the default of that damper.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SineLawPatch {
    #[serde(rename = "Fmax")]
    fmax: Option<f64>,
    g: Option<f64>,
    h: Option<f64>,
}

impl SineLawPatch {
    fn apply(self, d: SineDamper) -> SineLaw {
        SineLaw {
            fmax: self.fmax.unwrap_or(d.fmax),
            g: self.g.unwrap_or(d.g),
            h: self.h.unwrap_or(d.h),
        }
    }
}

macro_rules! patched {
    ($name:ident, $patch:ty, $out:ty, $default:expr) => {
        fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<$out, D::Error> {
            Ok(<$patch>::deserialize(d)?.apply($default))
        }
    };
}

patched!(de_carbody, BodyInertiaPatch, BodyInertia, CARBODY);
patched!(de_bogie, BodyInertiaPatch, BodyInertia, BOGIE);
patched!(de_wheelset, BodyInertiaPatch, BodyInertia, WHEELSET);
patched!(de_pzd, SineLawPatch, SineLaw, SineDamper::PRIMARY_VERTICAL);
patched!(
    de_szd,
    SineLawPatch,
    SineLaw,
    SineDamper::SECONDARY_VERTICAL
);
patched!(de_syd, SineLawPatch, SineLaw, SineDamper::SECONDARY_LATERAL);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_match_spec_block() {
        let p = VehicleParams::default();
        assert!((p.axle_load() - 153_458.0).abs() < 1.0);
        assert!((p.bogie_preload_stiffness() - 43.6e3).abs() < 100.0);
        assert!((p.geometry.h_c() - 2.177).abs() < 1e-12);
        assert!((p.geometry.r0 + p.geometry.h_wp - p.geometry.h_b - p.geometry.h_bp).abs() < 1e-12);
        p.validate().unwrap();
    }

    #[test]
    fn nested_overrides_keep_their_own_defaults_and_unknown_keys_fail() {
        let p: VehicleParams = toml::from_str(
            "g = 9.80665\n[dampers]\nszd = { Fmax = 20000.0 }\n[wheelset]\nIz = 967.0\n[linear]\nK_sy = 250e3\n",
        )
        .unwrap();
        assert_eq!(p.dampers.szd.fmax, 20_000.0);
        assert_eq!(p.dampers.szd.g, 2.621);
        assert_eq!(p.dampers.pzd, SineDamper::PRIMARY_VERTICAL.into());
        assert_eq!(p.wheelset.iz, 967.0);
        assert_eq!(p.wheelset.m, 1_813.0);
        assert_eq!(p.linear.k_sy, 250e3);
        assert_eq!(p.linear.k_px, 31.391e6);
        for bad in [
            "[geometry]\nh_flor = 1.0\n",
            "[dampers]\nszd = { fmax = 1.0 }\n",
            "[carbody]\nmass = 1.0\n",
            "lambda = 0.2\n",
        ] {
            let e = toml::from_str::<VehicleParams>(bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains("unknown field"), "{bad}: {e}");
        }
        let bad = VehicleParams {
            carbody: BodyInertia { m: -1.0, ..CARBODY },
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("carbody.m"));
    }
}
