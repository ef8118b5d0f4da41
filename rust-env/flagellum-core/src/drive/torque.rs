//! Joint torques on the torque-driven dynamics, with one-sided spring stops
//! at the joint limits (the `Swim` task and the path tasks' `torque` mode).

use crate::config::{Model, RobotConfig};
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::swimmer::{ENERGY_SLOTS, Swimmer};

use super::level::{ActionScale, JointLevel, component};
use super::ode::DriveOde;

/// The torque-driven ODE with the joint torques `action_torque` held and
/// spring stops at +-`limit` rad of stiffness `stiffness` N m/rad: the torque
/// acting at joint k is `u_k - stiffness (|alpha_k| - limit) sign(alpha_k)`
/// beyond the limit. With `energy` the state carries [`ENERGY_SLOTS`] more
/// entries: the energy dissipated in the fluid and the work of the acting
/// joint torques (J), integrated with the motion. The acting torques of the
/// last evaluation are left in `total`.
pub struct LimitedTorque<'a> {
    /// The robot.
    pub swimmer: &'a mut Swimmer,
    /// Joint torques of the action (N m).
    pub action_torque: &'a [f64],
    /// Acting torques, action plus stops (N m), written.
    pub total: &'a mut [f64],
    /// Joint limit (rad).
    pub limit: f64,
    /// Stop stiffness (N m/rad).
    pub stiffness: f64,
    /// Integrate the energies.
    pub energy: bool,
}

impl OdeSystem for LimitedTorque<'_> {
    fn dim(&self) -> usize {
        self.swimmer.state_dim() + if self.energy { ENERGY_SLOTS } else { 0 }
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        for (k, u) in self.total.iter_mut().enumerate() {
            let alpha = y[k + 1] - y[k];
            let excess = alpha.abs() - self.limit;
            *u = self.action_torque[k];
            if excess > 0.0 {
                *u -= self.stiffness * excess * alpha.signum();
            }
        }
        let d = self.swimmer.state_dim();
        self.swimmer
            .torque_rhs(t, &y[..d], self.total, &mut dydt[..d])?;
        if self.energy {
            let m = self.swimmer.n_links() + 2;
            let zdot: &[f64] = match self.swimmer.model() {
                Model::LowRe => &dydt[..m],
                Model::MediumRe => &y[m..2 * m],
            };
            // Copy the rates out: power_totals reuses the swimmer's workspace.
            let mut rates = [0.0; 64];
            let (p_diss, p_joint) = if m <= rates.len() {
                rates[..m].copy_from_slice(zdot);
                self.swimmer
                    .power_totals(t, &y[..m], &rates[..m], self.total)
            } else {
                let rates = zdot.to_vec();
                self.swimmer.power_totals(t, &y[..m], &rates, self.total)
            };
            dydt[d] = p_diss;
            dydt[d + 1] = p_joint;
        }
        Ok(())
    }
}

/// Joint torques on the torque-driven dynamics, with spring stops at the
/// joint limits, the energies integrated alongside.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct TorqueDrive {
    /// The robot, its state with the energies, the rule and the clock.
    ode: DriveOde,
    torque: Vec<f64>,
    total: Vec<f64>,
    limit: f64,
    stiffness: f64,
}

impl TorqueDrive {
    /// The robot of `cfg` (built `swimmer`); joint stops at +-`limit` rad with
    /// stiffness `stiffness` N m/rad; fixed RK4 steps of `sim.dt` until
    /// [`DriveOde::set_stepper`].
    pub fn new(
        swimmer: Swimmer,
        cfg: &RobotConfig,
        limit: f64,
        stiffness: f64,
    ) -> Result<TorqueDrive> {
        let (dim, pose_at) = (swimmer.state_dim(), swimmer.n_links() - 1);
        let nj = swimmer.n_joints();
        Ok(TorqueDrive {
            ode: DriveOde::new(swimmer, dim, pose_at, cfg.sim.dt)?,
            torque: vec![0.0; nj],
            total: vec![0.0; nj],
            limit,
            stiffness,
        })
    }

    /// Holds the joint torques `torque` (N m) for `h` s.
    pub fn advance(&mut self, torque: &[f64], h: f64) -> Result<()> {
        self.torque.copy_from_slice(torque);
        self.hold(h)
    }

    /// Integrates `h` s with the joint torques held.
    fn hold(&mut self, h: f64) -> Result<()> {
        let t = self.ode.t;
        let mut sys = LimitedTorque {
            swimmer: &mut self.ode.swimmer,
            action_torque: &self.torque,
            total: &mut self.total,
            limit: self.limit,
            stiffness: self.stiffness,
            energy: true,
        };
        self.ode
            .stepper
            .advance(&mut sys, t, &mut self.ode.state, h)?;
        self.ode.t = t + h;
        if self.ode.state.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite state at t = {}",
                self.ode.t
            )));
        }
        Ok(())
    }

    /// Evaluates the right-hand side now: `deriv` then holds the state's rate
    /// and `total` the acting torques.
    fn evaluate(&mut self) -> Result<()> {
        let mut sys = LimitedTorque {
            swimmer: &mut self.ode.swimmer,
            action_torque: &self.torque,
            total: &mut self.total,
            limit: self.limit,
            stiffness: self.stiffness,
            energy: true,
        };
        sys.rhs(self.ode.t, &self.ode.state, &mut self.ode.deriv)
    }
}

impl JointLevel for TorqueDrive {
    fn ode(&self) -> &DriveOde {
        &self.ode
    }

    fn ode_mut(&mut self) -> &mut DriveOde {
        &mut self.ode
    }

    fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        let alpha = vec![0.0; self.ode.swimmer.n_joints()];
        let z = self.ode.swimmer.initial_state(theta_head, q, &alpha)?;
        self.ode.state.fill(0.0);
        self.ode.state[..z.len()].copy_from_slice(&z);
        self.torque.fill(0.0);
        self.ode.t = t0;
        self.ode.stepper.reset();
        Ok(())
    }

    /// The torque mode's action: joint k's torque a_k max_torque, held.
    fn begin_decision(&mut self, action: &[f32], scale: &ActionScale, _dt: f64) -> Result<()> {
        for (k, u) in self.torque.iter_mut().enumerate() {
            *u = component(action, k) * scale.max_torque;
        }
        Ok(())
    }

    fn sub_step(&mut self, h: f64) -> Result<()> {
        self.hold(h)
    }

    fn write_joint_state(&mut self, alpha: &mut [f64], rate: &mut [f64]) -> Result<()> {
        self.evaluate()?;
        let m = self.ode.swimmer.n_links() + 2;
        let zdot = match self.ode.swimmer.model() {
            Model::LowRe => &self.ode.deriv[..m],
            Model::MediumRe => &self.ode.state[m..2 * m],
        };
        for k in 0..alpha.len() {
            alpha[k] = self.ode.state[k + 1] - self.ode.state[k];
            rate[k] = zdot[k + 1] - zdot[k];
        }
        Ok(())
    }

    fn write_link_poses(&mut self, _z: &mut [f64], out: &mut [f64]) -> Result<()> {
        let m = self.ode.swimmer.n_links() + 2;
        self.ode.swimmer.write_link_poses(&self.ode.state[..m], out)
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        self.evaluate()?;
        let d = self.ode.swimmer.state_dim();
        Ok((self.ode.deriv[d + 1], self.ode.deriv[d]))
    }
}
