//! What the guidance loops ask of the joint level: something that takes the
//! gait command (phi_t, alpha_w) and moves the robot. The implementations live
//! in [`crate::drive`]: [`crate::drive::PrescribedLoop`] (ideal joint servos)
//! and [`crate::drive::TorqueLoop`] (actuators and joint controllers).

use crate::error::Result;

/// What the guidance loops ask of the joint level.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaitCommand {
    /// Turning offset phi_t (rad) on the joint next to the head (MODEL.md section 5).
    pub phi_t: f64,
    /// Fractional order alpha_w of the waveform, in [0, 1] (used by the
    /// fractional shape only).
    pub alpha_w: f64,
}

/// The joint level: holds the robot's state and advances it under a gait command.
///
/// A torque-driven joint loop implements it by holding the full state
/// (z or (z, zdot)), building alpha_ref(t) from the waveform with the
/// commanded phi_t and alpha_w, and running its joint controllers and
/// actuators inside [`InnerLoop::advance`]; [`crate::follow::follow_with`] then drives it
/// unchanged.
pub trait InnerLoop {
    /// Current time (s).
    fn time(&self) -> f64;
    /// Head pose (theta_N rad, q_x m, q_y m) now; q is the head's centre of mass.
    fn head_pose(&self) -> [f64; 3];
    /// Beat period of the waveform (s).
    fn period(&self) -> f64;
    /// Number of tail links N_u (joints).
    fn n_joints(&self) -> usize;
    /// Total chain length (m).
    fn body_length(&self) -> f64;
    /// Advances by `h` s while the command moves linearly from the last one to
    /// `cmd` (along a smoothstep over the interval, with consistent joint rates).
    fn advance(&mut self, cmd: GaitCommand, h: f64) -> Result<()>;
    /// (Total joint power sum_k u_k alphadot_k, fluid dissipation) now (W).
    fn power(&mut self) -> Result<(f64, f64)>;
    /// Electrical energy drawn by the motors since t = 0 (J); None without motors.
    fn electrical_energy(&self) -> Option<f64> {
        None
    }
}
