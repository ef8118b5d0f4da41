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
//! work with the motion. [`Drive`] is the one a path task holds.

mod gait;
mod motor;
mod motor_block;
mod nested;
mod servo;
mod torque;

pub use gait::PrescribedLoop;
pub use motor::{MotorConfig, MotorJoints, MotorReport};
pub use nested::TorqueLoop;
pub use servo::JointServo;
pub use torque::{LimitedTorque, TorqueDrive};

use crate::error::Result;
use crate::fluid::Flow;
use crate::guidance::{GaitCommand, InnerLoop};
use crate::swimmer::Swimmer;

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
    /// The robot.
    pub fn swimmer(&self) -> &Swimmer {
        match self {
            Drive::Gait(g) => g.swimmer(),
            Drive::Joint(j) => j.swimmer(),
            Drive::Torque(d) => d.swimmer(),
        }
    }

    /// Replaces the robot's fluid field (e.g. a new current per episode).
    pub fn set_flow(&mut self, flow: Flow) {
        match self {
            Drive::Gait(g) => g.set_flow(flow),
            Drive::Joint(j) => j.set_flow(flow),
            Drive::Torque(d) => d.set_flow(flow),
        }
    }

    /// Sets the clock to `t` (s), a caller's exact count of sub-steps that
    /// the drive's own running sum `t + dt` only approximates (it drifts by
    /// an ulp per step); `t` must be within round-off of [`Drive::time`].
    pub fn snap_time(&mut self, t: f64) {
        debug_assert!((t - self.time()).abs() <= 1e-9 * t.abs().max(1.0));
        match self {
            Drive::Gait(g) => g.snap_time(t),
            Drive::Joint(j) => j.snap_time(t),
            Drive::Torque(d) => d.snap_time(t),
        }
    }

    /// Time now (s).
    pub fn time(&self) -> f64 {
        match self {
            Drive::Gait(g) => g.time(),
            Drive::Joint(j) => j.time(),
            Drive::Torque(d) => d.time(),
        }
    }

    /// Head pose (theta_N rad, q_x m, q_y m) now.
    pub fn head_pose(&self) -> [f64; 3] {
        match self {
            Drive::Gait(g) => g.head_pose(),
            Drive::Joint(j) => j.head_pose(),
            Drive::Torque(d) => d.head_pose(),
        }
    }

    /// Starts over at time `t0` with the head in pose (theta_head, q), the
    /// energies at zero.
    pub fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        match self {
            Drive::Gait(g) => g.restart(theta_head, q, t0),
            Drive::Joint(j) => {
                j.restart(theta_head, q, t0);
                Ok(())
            }
            Drive::Torque(d) => d.restart(theta_head, q, t0),
        }
    }

    /// The motors (motor actuation of the waveform, heading and joint modes).
    pub fn motor(&self) -> Option<&MotorJoints> {
        match self {
            Drive::Gait(g) => g.motor(),
            Drive::Joint(j) => j.motor(),
            Drive::Torque(_) => None,
        }
    }

    /// Starts a new motor report (a decision's), with motor actuation.
    pub fn mark_motor(&mut self) {
        let m = match self {
            Drive::Gait(g) => g.motor_mut(),
            Drive::Joint(j) => j.motor_mut(),
            Drive::Torque(_) => None,
        };
        if let Some(m) = m {
            m.mark();
        }
    }

    /// The gait command in force (waveform and heading modes).
    pub fn command(&self) -> Option<GaitCommand> {
        match self {
            Drive::Gait(g) => Some(g.command()),
            _ => None,
        }
    }

    /// Writes the joint angles (rad) and rates (rad/s) now, tail joint first.
    pub fn joint_state(&mut self, alpha: &mut [f64], rate: &mut [f64]) -> Result<()> {
        match self {
            Drive::Gait(g) => {
                let (a, r) = g.joint_state();
                alpha.copy_from_slice(a);
                rate.copy_from_slice(r);
            }
            Drive::Joint(j) => {
                let (a, r) = j.joint_state();
                alpha.copy_from_slice(a);
                rate.copy_from_slice(r);
            }
            Drive::Torque(d) => d.joint_state(alpha, rate)?,
        }
        Ok(())
    }

    /// Writes every link's (theta_i, x_i, y_i) (rad, m; index 0 the tail tip)
    /// into `out` (3 N), with `z` (N+2) as scratch. Allocates nothing.
    pub fn write_link_poses(&mut self, z: &mut [f64], out: &mut [f64]) -> Result<()> {
        match self {
            Drive::Gait(g) => g.write_link_poses(z, out),
            Drive::Joint(j) => j.write_link_poses(z, out),
            Drive::Torque(d) => d.write_link_poses(out),
        }
    }

    /// (Total joint power, fluid dissipation) now (W).
    pub fn power(&mut self) -> Result<(f64, f64)> {
        match self {
            Drive::Gait(g) => g.power(),
            Drive::Joint(j) => j.power(),
            Drive::Torque(d) => d.power(),
        }
    }

    /// (Energy dissipated in the fluid, joint work) since the restart (J),
    /// integrated over every physics step.
    pub fn energy(&self) -> (f64, f64) {
        match self {
            Drive::Gait(g) => g.energy(),
            Drive::Joint(j) => j.energy(),
            Drive::Torque(d) => d.energy(),
        }
    }
}
