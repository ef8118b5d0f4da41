//! What a path task asks of its joint level, whatever the action mode
//! ([`JointLevel`]), and the full-scale values an action maps to
//! ([`ActionScale`]).
//!
//! Each drive implements [`JointLevel`]: how it reads a decision's action
//! ([`JointLevel::begin_decision`]), how it runs a sub-step, and what the
//! observation and the reward read of it (clock, poses, joint state, power,
//! energy). [`super::Drive`] hands out the one in use, so the env never
//! matches on the action mode to step or observe the robot. The heading mode
//! is the gait drive commanded by the guidance at every sub-step, composed
//! above both (the env's heading loop), not a drive of its own.

use super::MotorJoints;
use super::ode::DriveOde;
use crate::error::Result;
use crate::fluid::Flow;
use crate::guidance::GaitCommand;
use crate::swimmer::Swimmer;

/// What an action component of +-1 means in each mode (the task config's
/// `phi_max`, `joint_max`, `max_torque`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActionScale {
    /// Waveform mode: phi_t at full scale (rad); alpha_w spans [0, 1].
    pub phi_max: f64,
    /// Joint mode: joint reference at full scale (rad).
    pub joint_max: f64,
    /// Torque mode: joint torque at full scale (N m).
    pub max_torque: f64,
}

/// The joint level of one path-task environment, as the env uses it.
pub trait JointLevel {
    /// The robot and the state the drive integrates.
    fn ode(&self) -> &DriveOde;

    /// The same, to change.
    fn ode_mut(&mut self) -> &mut DriveOde;

    /// The robot.
    fn swimmer(&self) -> &Swimmer {
        self.ode().swimmer()
    }

    /// Replaces the robot's fluid field (e.g. a new current per episode).
    fn set_flow(&mut self, flow: Flow) {
        self.ode_mut().swimmer.set_flow(flow);
    }

    /// Time now (s).
    fn time(&self) -> f64 {
        self.ode().time()
    }

    /// Sets the clock to `t` (s), a caller's exact count of sub-steps that
    /// the drive's own running sum `t + dt` only approximates (it drifts by
    /// an ulp per step); `t` must be within round-off of [`JointLevel::time`].
    fn snap_time(&mut self, t: f64) {
        self.ode_mut().t = t;
    }

    /// Head pose (theta_N rad, q_x m, q_y m) now.
    fn head_pose(&self) -> [f64; 3] {
        self.ode().head_pose()
    }

    /// Starts over at time `t0` with the head in pose (theta_head, q), the
    /// energies at zero.
    fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()>;

    /// Starts a decision of `dt` s from `action` (components in [-1, 1],
    /// scaled by `scale` as the mode reads them).
    fn begin_decision(&mut self, action: &[f32], scale: &ActionScale, dt: f64) -> Result<()>;

    /// Integrates `h` s of the decision begun last.
    fn sub_step(&mut self, h: f64) -> Result<()>;

    /// Writes the joint angles (rad) and rates (rad/s) now, tail joint first.
    fn write_joint_state(&mut self, alpha: &mut [f64], rate: &mut [f64]) -> Result<()>;

    /// Writes every link's (theta_i, x_i, y_i) (rad, m; index 0 the tail
    /// tip) into `out` (3 N), with `z` (N+2) as scratch. Allocates nothing.
    fn write_link_poses(&mut self, z: &mut [f64], out: &mut [f64]) -> Result<()>;

    /// (Total joint power, fluid dissipation) now (W).
    fn power(&mut self) -> Result<(f64, f64)>;

    /// (Energy dissipated in the fluid, joint work) since the restart (J),
    /// integrated over every physics step.
    fn energy(&self) -> (f64, f64) {
        self.ode().energy()
    }

    /// The motors, with motor actuation.
    fn motor(&self) -> Option<&MotorJoints> {
        self.ode().motor.as_deref()
    }

    /// The motors, with motor actuation, to mark a decision's report.
    fn motor_mut(&mut self) -> Option<&mut MotorJoints> {
        self.ode_mut().motor.as_deref_mut()
    }

    /// The gait command in force (the gait drive's; none by default).
    fn command(&self) -> Option<GaitCommand> {
        None
    }
}

/// Copies joint angles and rates `(a, r)` into `alpha`, `rate`.
pub(super) fn copy_joints((a, r): (&[f64], &[f64]), alpha: &mut [f64], rate: &mut [f64]) {
    alpha.copy_from_slice(a);
    rate.copy_from_slice(r);
}

/// Action component `k` clamped to [-1, 1].
pub(super) fn component(action: &[f32], k: usize) -> f64 {
    f64::from(action[k].clamp(-1.0, 1.0))
}
