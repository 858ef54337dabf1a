//! Plant state message: what the vehicle tells the damper, the controller and the recorder.

use crate::kind::{check_finite, Message, MsgKind};
use crate::{CORNERS, POINTS};
use serde::{Deserialize, Serialize};

/// Vehicle outputs at t_k.
///
/// Points are 0 = carbody centre of gravity, 1 = floor above the front bogie (x = +L),
/// 2 = floor above the rear bogie (x = -L). Corners are the secondary vertical damper
/// positions 0 front-left, 1 front-right, 2 rear-left, 3 rear-right (x = ±L, y = ±b_s).
/// Relative motion is extension positive (carbody point minus bogie point).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantState {
    /// Time t_k [s].
    pub t: f64,
    /// Carbody vertical acceleration at each point, up positive [m/s^2].
    pub acc_vertical: [f64; POINTS],
    /// Carbody lateral acceleration at each point (floor level), left positive [m/s^2].
    pub acc_lateral: [f64; POINTS],
    /// Carbody vertical displacement from equilibrium at each point [m].
    pub disp_vertical: [f64; POINTS],
    /// Carbody lateral displacement at each point (floor level) [m].
    pub disp_lateral: [f64; POINTS],
    /// Secondary vertical relative displacement at each corner, extension positive [m].
    pub stroke: [f64; CORNERS],
    /// Secondary vertical relative velocity at each corner [m/s].
    pub stroke_rate: [f64; CORNERS],
    /// Absolute vertical velocity of the carbody above each corner [m/s] (skyhook input).
    pub body_velocity: [f64; CORNERS],
    /// Absolute vertical acceleration of the carbody above each corner [m/s^2].
    pub body_acc: [f64; CORNERS],
    /// Absolute vertical displacement of the carbody above each corner [m].
    pub body_disp: [f64; CORNERS],
    /// Absolute vertical velocity of the bogie frame at each corner [m/s] (groundhook input).
    pub bogie_velocity: [f64; CORNERS],
}

impl Message for PlantState {
    const KIND: MsgKind = MsgKind::State;

    fn validate(&self) -> Result<(), String> {
        check_finite("t", &[self.t])?;
        check_finite("acc_vertical", &self.acc_vertical)?;
        check_finite("acc_lateral", &self.acc_lateral)?;
        check_finite("disp_vertical", &self.disp_vertical)?;
        check_finite("disp_lateral", &self.disp_lateral)?;
        check_finite("stroke", &self.stroke)?;
        check_finite("stroke_rate", &self.stroke_rate)?;
        check_finite("body_velocity", &self.body_velocity)?;
        check_finite("body_acc", &self.body_acc)?;
        check_finite("body_disp", &self.body_disp)?;
        check_finite("bogie_velocity", &self.bogie_velocity)
    }
}
