//! What every drive of a path task integrates ([`DriveOde`]): the robot, its
//! ODE state with the energies, the integration rule and the clock, once.

use super::MotorJoints;
use crate::error::Result;
use crate::integrate::Stepper;
use crate::swimmer::{ENERGY_SLOTS, Swimmer};

/// The robot and the state a drive integrates: `dim` components of motion
/// (the prescribed body state, or the torque-driven full state), then the
/// [`ENERGY_SLOTS`] energies (dissipated in the fluid, joint work, J), the
/// rule that integrates them and the clock.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DriveOde {
    pub(crate) swimmer: Swimmer,
    pub(crate) state: Vec<f64>,
    pub(crate) deriv: Vec<f64>,
    pub(crate) stepper: Stepper,
    pub(crate) t: f64,
    /// Where (theta_N, q_x, q_y) starts in the state.
    pose_at: usize,
    /// Motor actuation of a prescribed drive: the joints track their
    /// references through PID-controlled DC motors ([`MotorJoints`])
    /// instead of exactly (None: ideal servos).
    #[serde(default)]
    pub(crate) motor: Option<Box<MotorJoints>>,
}

impl DriveOde {
    /// `swimmer` with a `dim`-component motion state (the head pose at
    /// `pose_at`) plus the energies, at rest at t = 0, integrated by fixed RK4
    /// steps of `dt` (the robot's `sim.dt`) until [`DriveOde::set_stepper`].
    pub(crate) fn new(swimmer: Swimmer, dim: usize, pose_at: usize, dt: f64) -> Result<DriveOde> {
        let n = dim + ENERGY_SLOTS;
        Ok(DriveOde {
            stepper: Stepper::fixed("sim.dt", n, dt)?,
            state: vec![0.0; n],
            deriv: vec![0.0; n],
            swimmer,
            t: 0.0,
            pose_at,
            motor: None,
        })
    }

    /// The robot.
    pub fn swimmer(&self) -> &Swimmer {
        &self.swimmer
    }

    /// Time now (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Head pose (theta_N rad, q_x m, q_y m) now.
    pub fn head_pose(&self) -> [f64; 3] {
        let p = self.pose_at;
        [self.state[p], self.state[p + 1], self.state[p + 2]]
    }

    /// (Energy dissipated in the fluid, joint work) since the restart (J).
    pub fn energy(&self) -> (f64, f64) {
        let e = self.state.len() - ENERGY_SLOTS;
        (self.state[e], self.state[e + 1])
    }

    /// Drives the joints by motors (`Some`) or ideal servos (`None`, the
    /// default); takes effect at the drive's next restart.
    pub fn set_motor(&mut self, motor: Option<MotorJoints>) {
        self.motor = motor.map(Box::new);
    }

    /// Number of state components, energies included.
    pub fn dim(&self) -> usize {
        self.state.len()
    }

    /// Replaces the integration rule (its dimension the state's, energies included).
    pub fn set_stepper(&mut self, stepper: Stepper) {
        self.stepper = stepper;
    }
}
