//! The joint level: what drives the joints during a decision.
//!
//! * [`PrescribedLoop`]: the discretized waveform under a gait command
//!   (phi_t, alpha_w), ideal servos (the path tasks' `waveform` and `heading`
//!   modes, `flagellum follow`).
//! * [`JointServo`]: ideal servos to joint references along a smoothstep
//!   (the `joint` mode).
//! * [`TorqueDrive`]: joint torques with spring stops on the torque-driven
//!   dynamics (the `torque` mode; the stops' ODE [`LimitedTorque`] is also the
//!   `Swim` task's).
//! * [`TorqueLoop`]: the full nested torque loop, joint controllers and
//!   actuators tracking the waveform (Figure 4.11).
//!
//! The prescribed drives integrate one ODE adapter
//! ([`crate::swimmer::PrescribedOde`]), the torque drives the torque-driven
//! dynamics; each integrates the energy dissipated in the fluid and the joint
//! work with the motion. [`Drive`] is the one a path task holds; each of its
//! drives is a [`JointLevel`], which the env asks through [`Drive::level`]
//! (how an action is read, the sub-steps, what is observed), never matching
//! on the action mode.

mod gait;
mod level;
mod motor;
mod motor_block;
mod nested;
mod ode;
mod servo;
mod torque;

pub use gait::PrescribedLoop;
pub use level::{ActionScale, JointLevel};
pub use motor::{MotorConfig, MotorJoints, MotorReport};
pub use nested::TorqueLoop;
pub use ode::DriveOde;
pub use servo::JointServo;
pub use torque::{LimitedTorque, TorqueDrive};

/// The joint level of one path-task environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Drive {
    /// Waveform and heading modes.
    Gait(Box<PrescribedLoop>),
    /// Joint mode.
    Joint(JointServo),
    /// Torque mode.
    Torque(TorqueDrive),
}

impl Drive {
    /// The joint level in use: what the env steps, observes and rewards.
    pub fn level(&self) -> &dyn JointLevel {
        match self {
            Drive::Gait(g) => g.as_ref(),
            Drive::Joint(j) => j,
            Drive::Torque(d) => d,
        }
    }

    /// The joint level in use, to drive.
    pub fn level_mut(&mut self) -> &mut dyn JointLevel {
        match self {
            Drive::Gait(g) => g.as_mut(),
            Drive::Joint(j) => j,
            Drive::Torque(d) => d,
        }
    }

    /// The gait drive, which the heading mode's loop commands at every
    /// sub-step (waveform and heading modes).
    pub fn gait_mut(&mut self) -> Option<&mut PrescribedLoop> {
        match self {
            Drive::Gait(g) => Some(g),
            _ => None,
        }
    }

    /// Starts a new motor report (a decision's), with motor actuation.
    pub fn mark_motor(&mut self) {
        if let Some(m) = self.level_mut().motor_mut() {
            m.mark();
        }
    }
}
