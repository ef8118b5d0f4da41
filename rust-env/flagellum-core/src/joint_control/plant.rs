//! The controlled plants the closed loop integrates: the swimmer with a
//! torque or DC-motor actuator ([`Plant`], optionally with the motors' rotor
//! rates as states), and the swimmer behind velocity servos ([`ServoPlant`]).

use nalgebra::{DMatrix, DVector};

use super::pfl::{JointResponse, joint_part};
use crate::actuator::{Actuator, DcMotor, Servo};
use crate::config::Model;
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::swimmer::Swimmer;

/// The controlled plant: swimmer plus actuator, command held.
pub(super) struct Plant<'a> {
    pub(super) swimmer: &'a mut Swimmer,
    pub(super) actuator: Actuator,
    pub(super) cmd: Vec<f64>,
    /// Low Re with a DC motor of nonzero inertia: the joint (motor) rates are
    /// extra states appended to z.
    pub(super) rotor: bool,
}

/// Per-joint quantities at one instant.
pub(super) struct Instant {
    /// Joint torques (N m).
    pub(super) torque: Vec<f64>,
    /// Joint rates (rad/s).
    pub(super) alphadot: Vec<f64>,
    /// Joint accelerations (rad/s^2; zero where not known at low Re).
    pub(super) alphaddot: Vec<f64>,
    /// Derivative of the plant state.
    pub(super) dstate: Vec<f64>,
}

/// Whether a DC-motor plant at low Re carries the motor rates as states.
pub(super) fn has_rotor_state(swimmer: &Swimmer, actuator: &Actuator) -> bool {
    matches!(actuator, Actuator::DcMotor(m) if m.joint_inertia() > 0.0)
        && swimmer.model() == Model::LowRe
}

impl Plant<'_> {
    fn nj(&self) -> usize {
        self.swimmer.n_joints()
    }

    fn medium(&self) -> bool {
        self.swimmer.model() == Model::MediumRe
    }

    /// DC motor without rotor states: joint torques u = c V - b alphadot - J alphaddot
    /// solved with the affine joint response (medium Re; at low Re only when the
    /// motor has no inertia).
    fn dc_torques(&mut self, m: &DcMotor, t: f64, y: &[f64]) -> Result<Vec<f64>> {
        let nj = self.nj();
        let resp = JointResponse::at(self.swimmer, t, y)?;
        let act = &self.swimmer.joints().actuated;
        let c = m.torque_per_volt();
        let source = DVector::from_iterator(
            nj,
            (0..nj).map(|k| {
                if act[k] {
                    c * m.saturate(self.cmd[k])
                } else {
                    0.0
                }
            }),
        );
        let (coef, base) = if self.medium() {
            let n = self.swimmer.n_links();
            let ad: Vec<f64> = (0..nj).map(|k| y[n + 2 + k + 1] - y[n + 2 + k]).collect();
            let mut base = source.clone();
            for k in 0..nj {
                if act[k] {
                    base[k] -= m.joint_damping() * ad[k];
                }
            }
            (m.joint_inertia(), base)
        } else {
            (m.joint_damping(), source)
        };
        // (I + G coef) x = a0 + G base, x the joint part; then u = base - coef x.
        let mut a = DMatrix::identity(nj, nj);
        for k in 0..nj {
            if act[k] {
                for r in 0..nj {
                    a[(r, k)] += resp.g[(r, k)] * coef;
                }
            }
        }
        let rhs = &resp.a0 + &resp.g * &base;
        let x = a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Numerical("DC motor coupling: singular joint system".into()))?;
        Ok((0..nj)
            .map(|k| if act[k] { base[k] - coef * x[k] } else { 0.0 })
            .collect())
    }

    /// Low Re with rotor inertia: state (z, w), w the joint rates the motors
    /// impose. The torque that makes the fluid-loaded chain move at w solves
    /// G_aa u_a = w_a - a0_a; the rotors obey J_ref wdot = c V - b w - u.
    fn rotor_instant(&mut self, m: &DcMotor, t: f64, y: &[f64]) -> Result<Instant> {
        let nj = self.nj();
        let ns = self.swimmer.state_dim();
        let (z, w) = y.split_at(ns);
        let resp = JointResponse::at(self.swimmer, t, z)?;
        let act = self.swimmer.joints().actuated.clone();
        let idx: Vec<usize> = (0..nj).filter(|&k| act[k]).collect();
        let na = idx.len();
        let mut gaa = DMatrix::zeros(na, na);
        let mut rhs = DVector::zeros(na);
        for (i, &r) in idx.iter().enumerate() {
            rhs[i] = w[r] - resp.a0[r];
            for (j, &c) in idx.iter().enumerate() {
                gaa[(i, j)] = resp.g[(r, c)];
            }
        }
        let ua = gaa
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Numerical("DC motor coupling: singular joint response".into()))?;
        let mut torque = vec![0.0; nj];
        for (i, &k) in idx.iter().enumerate() {
            torque[k] = ua[i];
        }
        let mut dstate = vec![0.0; y.len()];
        self.swimmer.torque_rhs(t, z, &torque, &mut dstate[..ns])?;
        let mut alphadot = vec![0.0; nj];
        joint_part(self.swimmer, &dstate[..ns], &mut alphadot);
        let mut alphaddot = vec![0.0; nj];
        for &k in &idx {
            let v = m.saturate(self.cmd[k]);
            alphaddot[k] = (m.torque_per_volt() * v - m.joint_damping() * w[k] - torque[k])
                / m.joint_inertia();
            dstate[ns + k] = alphaddot[k];
            alphadot[k] = w[k];
        }
        Ok(Instant {
            torque,
            alphadot,
            alphaddot,
            dstate,
        })
    }

    /// Torques, joint rates and state derivative at (t, y) under the held command.
    pub(super) fn instant(&mut self, t: f64, y: &[f64]) -> Result<Instant> {
        let nj = self.nj();
        if self.rotor {
            let Actuator::DcMotor(m) = self.actuator else {
                unreachable!("rotor states belong to the DC motor")
            };
            return self.rotor_instant(&m, t, y);
        }
        let torque = match self.actuator {
            Actuator::Torque => self.cmd.clone(),
            Actuator::DcMotor(m) => self.dc_torques(&m, t, y)?,
            Actuator::Servo(_) => unreachable!("servo plants use ServoPlant"),
        };
        let mut dstate = vec![0.0; y.len()];
        self.swimmer.torque_rhs(t, y, &torque, &mut dstate)?;
        let mut alphadot = vec![0.0; nj];
        let mut alphaddot = vec![0.0; nj];
        if self.medium() {
            let n = self.swimmer.n_links();
            for k in 0..nj {
                alphadot[k] = y[n + 2 + k + 1] - y[n + 2 + k];
            }
            joint_part(self.swimmer, &dstate, &mut alphaddot);
        } else {
            joint_part(self.swimmer, &dstate, &mut alphadot);
        }
        Ok(Instant {
            torque,
            alphadot,
            alphaddot,
            dstate,
        })
    }
}

impl OdeSystem for Plant<'_> {
    fn dim(&self) -> usize {
        self.swimmer.state_dim() + if self.rotor { self.nj() } else { 0 }
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        match self.actuator {
            Actuator::Torque => {
                let Plant { swimmer, cmd, .. } = self;
                swimmer.torque_rhs(t, y, cmd, dydt)
            }
            _ => {
                let i = self.instant(t, y)?;
                dydt.copy_from_slice(&i.dstate);
                Ok(())
            }
        }
    }
}

/// Servo plant: state (body y, alpha, w = alphadot); the joints move as the
/// servos dictate and the body follows (prescribed-shape dynamics).
pub(super) struct ServoPlant<'a> {
    pub(super) swimmer: &'a mut Swimmer,
    pub(super) servo: Servo,
    pub(super) cmd: Vec<f64>,
}

impl OdeSystem for ServoPlant<'_> {
    fn dim(&self) -> usize {
        self.swimmer.body_state_dim() + 2 * self.swimmer.n_joints()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let nb = self.swimmer.body_state_dim();
        let nj = self.swimmer.n_joints();
        let (body, rest) = y.split_at(nb);
        let (alpha, w) = rest.split_at(nj);
        let (dbody, drest) = dydt.split_at_mut(nb);
        let (dalpha, dw) = drest.split_at_mut(nj);
        for k in 0..nj {
            dalpha[k] = w[k];
            dw[k] = self.servo.rate_derivative(self.cmd[k], w[k]);
        }
        self.swimmer.prescribed_rhs(t, body, alpha, w, dw, dbody)
    }
}
