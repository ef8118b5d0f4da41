//! The joint level of the path tasks, one per action mode (ENVS.md, "Actions").
//!
//! * `waveform` and `heading`: [`PrescribedLoop`] (the joints follow the
//!   discretized waveform exactly, the gait command (alpha_w, phi_t) moves
//!   linearly over each interval).
//! * `joint`: [`JointServo`], ideal servos that move every joint from its angle
//!   to the commanded reference along a smoothstep over the interval,
//!   `alpha(t) = a0 + (a1 - a0) S(tau)`, `S = 3 tau^2 - 2 tau^3`,
//!   `tau = (t - t0) / h`: angles, rates and accelerations are continuous
//!   except the acceleration at the interval ends, and the rate is zero there,
//!   so the reaction on the body is always the one of a consistent motion.
//! * `torque`: [`TorqueDrive`], the joint torques act directly on the
//!   torque-driven dynamics, with one-sided spring stops at the joint limits
//!   (as in the `Swim` task).

use crate::config::{Model, RobotConfig};
use crate::error::{Error, Result};
use crate::guidance::{GaitCommand, InnerLoop, PrescribedLoop, prescribed_power, smoothstep};
use crate::integrate::{OdeSystem, Rk4};
use crate::swimmer::Swimmer;

use super::swim::LimitedTorque;

/// Ideal joint servos tracking piecewise-smoothstep references (prescribed shape).
#[derive(Debug, Clone)]
pub struct JointServo {
    swimmer: Swimmer,
    body: Vec<f64>,
    rk4: Rk4,
    dt: f64,
    t: f64,
    /// The current interval: from `angles` at `t0` to `target` at `t0 + h`.
    angles: Vec<f64>,
    target: Vec<f64>,
    t0: f64,
    h: f64,
    alpha: Vec<f64>,
    alphadot: Vec<f64>,
    alphaddot: Vec<f64>,
}

/// The body ODE of one smoothstep interval.
struct Smoothstep<'a> {
    swimmer: &'a mut Swimmer,
    from: &'a [f64],
    to: &'a [f64],
    t0: f64,
    h: f64,
    alpha: &'a mut [f64],
    alphadot: &'a mut [f64],
    alphaddot: &'a mut [f64],
}

impl Smoothstep<'_> {
    fn shape(&mut self, t: f64) {
        let (s, ds, dds) = smoothstep(t - self.t0, self.h);
        for k in 0..self.alpha.len() {
            let d = self.to[k] - self.from[k];
            self.alpha[k] = self.from[k] + d * s;
            self.alphadot[k] = d * ds;
            self.alphaddot[k] = d * dds;
        }
    }
}

impl OdeSystem for Smoothstep<'_> {
    fn dim(&self) -> usize {
        self.swimmer.body_state_dim()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        self.shape(t);
        self.swimmer
            .prescribed_rhs(t, y, self.alpha, self.alphadot, self.alphaddot, dydt)
    }
}

impl JointServo {
    /// The robot of `cfg` (built `swimmer`), straight and at rest at t = 0.
    pub fn new(swimmer: Swimmer, cfg: &RobotConfig) -> JointServo {
        let nj = swimmer.n_joints();
        let body = vec![0.0; swimmer.body_state_dim()];
        JointServo {
            rk4: Rk4::new(body.len()),
            body,
            swimmer,
            dt: cfg.sim.dt,
            t: 0.0,
            angles: vec![0.0; nj],
            target: vec![0.0; nj],
            t0: 0.0,
            h: 1.0,
            alpha: vec![0.0; nj],
            alphadot: vec![0.0; nj],
            alphaddot: vec![0.0; nj],
        }
    }

    /// Starts over straight and at rest, head pose (theta_head, q), time `t0`.
    pub fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) {
        self.body.fill(0.0);
        self.body[0] = theta_head;
        self.body[1] = q[0];
        self.body[2] = q[1];
        self.t = t0;
        self.t0 = t0;
        for v in [
            &mut self.angles,
            &mut self.target,
            &mut self.alpha,
            &mut self.alphadot,
            &mut self.alphaddot,
        ] {
            v.fill(0.0);
        }
    }

    /// Starts an interval of `h` s that moves every joint from its angle now to
    /// `target` (rad) along a smoothstep; [`JointServo::run`] then integrates it.
    pub fn begin(&mut self, target: &[f64], h: f64) -> Result<()> {
        if target.len() != self.target.len() || target.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "joint targets must be {} finite values",
                self.target.len()
            )));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input("h", format!("must be > 0, got {h}")));
        }
        self.angles.copy_from_slice(&self.alpha);
        self.target.copy_from_slice(target);
        self.t0 = self.t;
        self.h = h;
        Ok(())
    }

    /// Integrates `dt` s of the interval begun last (the joints hold their
    /// target past its end).
    pub fn run(&mut self, dt: f64) -> Result<()> {
        let steps = (dt / self.dt).ceil().max(1.0) as usize;
        let t = self.t;
        let mut sys = Smoothstep {
            swimmer: &mut self.swimmer,
            from: &self.angles,
            to: &self.target,
            t0: self.t0,
            h: self.h,
            alpha: &mut self.alpha,
            alphadot: &mut self.alphadot,
            alphaddot: &mut self.alphaddot,
        };
        self.rk4
            .integrate(&mut sys, t, &mut self.body, dt / steps as f64, steps)?;
        self.t = t + dt;
        sys.shape(self.t);
        if self.body.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite body state at t = {}",
                self.t
            )));
        }
        Ok(())
    }
}

/// Joint torques on the torque-driven dynamics, with spring stops at the joint limits.
#[derive(Debug, Clone)]
pub struct TorqueDrive {
    swimmer: Swimmer,
    state: Vec<f64>,
    deriv: Vec<f64>,
    rk4: Rk4,
    dt: f64,
    t: f64,
    torque: Vec<f64>,
    total: Vec<f64>,
    limit: f64,
    stiffness: f64,
}

impl TorqueDrive {
    /// The robot of `cfg` (built `swimmer`); joint stops at +-`limit` rad with
    /// stiffness `stiffness` N m/rad.
    pub fn new(swimmer: Swimmer, cfg: &RobotConfig, limit: f64, stiffness: f64) -> TorqueDrive {
        let dim = swimmer.state_dim();
        let nj = swimmer.n_joints();
        TorqueDrive {
            rk4: Rk4::new(dim),
            state: vec![0.0; dim],
            deriv: vec![0.0; dim],
            swimmer,
            dt: cfg.sim.dt,
            t: 0.0,
            torque: vec![0.0; nj],
            total: vec![0.0; nj],
            limit,
            stiffness,
        }
    }

    /// Starts over straight and at rest, head pose (theta_head, q), time `t0`.
    pub fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        let alpha = vec![0.0; self.swimmer.n_joints()];
        let z = self.swimmer.initial_state(theta_head, q, &alpha)?;
        self.state.copy_from_slice(&z);
        self.torque.fill(0.0);
        self.t = t0;
        Ok(())
    }

    fn system(&mut self) -> LimitedTorque<'_> {
        LimitedTorque {
            swimmer: &mut self.swimmer,
            action_torque: &self.torque,
            total: &mut self.total,
            limit: self.limit,
            stiffness: self.stiffness,
        }
    }

    /// Holds the joint torques `torque` (N m) for `h` s.
    pub fn advance(&mut self, torque: &[f64], h: f64) -> Result<()> {
        self.torque.copy_from_slice(torque);
        let steps = (h / self.dt).ceil().max(1.0) as usize;
        let (t, step) = (self.t, h / steps as f64);
        let mut state = std::mem::take(&mut self.state);
        let mut rk4 = std::mem::replace(&mut self.rk4, Rk4::new(0));
        let res = rk4.integrate(&mut self.system(), t, &mut state, step, steps);
        self.state = state;
        self.rk4 = rk4;
        res?;
        self.t = t + h;
        if self.state.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite state at t = {}",
                self.t
            )));
        }
        Ok(())
    }

    /// zdot now (low Re: from the balance under the acting torques); also
    /// leaves the acting torques (action plus stops) in `total`.
    fn velocities(&mut self) -> Result<Vec<f64>> {
        let m = self.swimmer.n_links() + 2;
        let (t, state) = (self.t, self.state.clone());
        let mut d = std::mem::take(&mut self.deriv);
        let res = self.system().rhs(t, &state, &mut d);
        self.deriv = d;
        res?;
        Ok(match self.swimmer.model() {
            Model::LowRe => self.deriv[..m].to_vec(),
            Model::MediumRe => self.state[m..].to_vec(),
        })
    }
}

/// The joint level of one path-task environment.
#[derive(Debug, Clone)]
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
            Drive::Joint(j) => &j.swimmer,
            Drive::Torque(d) => &d.swimmer,
        }
    }

    /// Time now (s).
    pub fn time(&self) -> f64 {
        match self {
            Drive::Gait(g) => g.time(),
            Drive::Joint(j) => j.t,
            Drive::Torque(d) => d.t,
        }
    }

    /// Head pose (theta_N rad, q_x m, q_y m) now.
    pub fn head_pose(&self) -> [f64; 3] {
        match self {
            Drive::Gait(g) => g.head_pose(),
            Drive::Joint(j) => [j.body[0], j.body[1], j.body[2]],
            Drive::Torque(d) => {
                let n = d.swimmer.n_links();
                [d.state[n - 1], d.state[n], d.state[n + 1]]
            }
        }
    }

    /// Starts over at time `t0` with the head in pose (theta_head, q).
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
                alpha.copy_from_slice(&j.alpha);
                rate.copy_from_slice(&j.alphadot);
            }
            Drive::Torque(d) => {
                let zdot = d.velocities()?;
                for k in 0..alpha.len() {
                    alpha[k] = d.state[k + 1] - d.state[k];
                    rate[k] = zdot[k + 1] - zdot[k];
                }
            }
        }
        Ok(())
    }

    /// Every link's (theta_i, x_i, y_i) (rad, m), index 0 the tail tip, flat.
    pub fn link_poses(&mut self) -> Result<Vec<f64>> {
        let z = match self {
            Drive::Gait(g) => g.coordinates()?,
            Drive::Joint(j) => j
                .swimmer
                .pose_to_z(j.body[0], [j.body[1], j.body[2]], &j.alpha)?,
            Drive::Torque(d) => d.state[..d.swimmer.n_links() + 2].to_vec(),
        };
        let sw = self.swimmer();
        let p = sw.link_positions(&z)?;
        Ok((0..sw.n_links())
            .flat_map(|i| [z[i], p[i][0], p[i][1]])
            .collect())
    }

    /// (Total joint power, fluid dissipation) now (W).
    pub fn power(&mut self) -> Result<(f64, f64)> {
        match self {
            Drive::Gait(g) => g.power(),
            Drive::Joint(j) => prescribed_power(
                &mut j.swimmer,
                j.t,
                &j.body,
                &j.alpha,
                &j.alphadot,
                &j.alphaddot,
            ),
            Drive::Torque(d) => {
                let m = d.swimmer.n_links() + 2;
                let zdot = d.velocities()?;
                let (t, z) = (d.t, d.state[..m].to_vec());
                let u = d.total.clone();
                let p = d.swimmer.power(t, &z, &zdot, &u)?;
                Ok((p.joint.iter().sum(), p.dissipated))
            }
        }
    }
}
