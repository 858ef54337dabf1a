//! `pi`: the PID law of [`crate::pid`] without the derivative term (docs/damper-and-control.md §5.3),
//! F_d = K_p z'_c + K_i ∫ z'_c dt, with the same anti-windup and bumpless take-over.

use crate::pid::{Pid, DEFAULT_KI, DEFAULT_KP};
use crate::realise::Realiser;
use crate::strategy::{Law, Strategy, StrategyInput};
use railcosim_msgs::CORNERS;
use railcosim_runtime::NodeError;

/// PI regulation of the carbody velocity.
#[derive(Debug, Clone)]
pub struct Pi(Pid);

impl Pi {
    /// Gains `kp` [N s/m] and `ki` [N/m], saturation force `f_max` [N].
    pub fn new(kp: f64, ki: f64, f_max: f64, realiser: Realiser) -> Result<Self, NodeError> {
        Ok(Self(Pid::new(kp, ki, 0.0, f_max, realiser)?))
    }

    /// The PID core (gains, integrator).
    pub fn core(&self) -> &Pid {
        &self.0
    }
}

impl Strategy for Pi {
    fn name(&self) -> &'static str {
        "pi"
    }
    fn command(&mut self, input: &StrategyInput<'_>) -> [f64; CORNERS] {
        self.0.step(input)
    }
    fn take_over(&mut self, _previous_command: &[f64; CORNERS]) {
        self.0.arm_take_over();
    }
}

crate::realise::realised_params! {
    "pi",
    /// Proportional gain [N s/m] ([`DEFAULT_KP`]).
    kp: f64 = DEFAULT_KP,
    /// Integral gain [N/m] ([`DEFAULT_KI`]).
    ki: f64 = DEFAULT_KI,
}

impl Law for Pi {
    type Params = Params;

    fn from_params(p: &Params) -> Result<Self, NodeError> {
        Self::new(p.kp, p.ki, p.f_max, p.realiser()?)
    }
}
