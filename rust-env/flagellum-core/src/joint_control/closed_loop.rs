//! The sampled closed loop as a steppable state ([`ClosedLoop`]): controller
//! (zero-order hold, sample time `ts`), actuator and plant state, advanced
//! one sample at a time by RK4 with the physics step `dt`. The runner in
//! `tracking.rs` and the nested guidance loop drive it.

use super::plant::{Plant, ServoPlant, has_rotor_state};
use super::spec::{ControllerSpec, Law, build_law};
use crate::actuator::{Actuator, DcMotor, Servo};
use crate::config::Model;
use crate::error::{Error, Result, require_positive};
use crate::integrate::Rk4;
use crate::swimmer::Swimmer;
use crate::waveform::JointReference;

/// Everything one controller sample produces: the measurement, the new
/// (held) command and the instant's torques and powers under it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Sample {
    /// Measured joint angles (rad).
    pub alpha: Vec<f64>,
    /// Reference joint angles (rad).
    pub alpha_ref: Vec<f64>,
    /// Tracking errors alpha_ref - alpha (rad).
    pub error: Vec<f64>,
    /// The command held until the next sample.
    pub command: Vec<f64>,
    /// Joint torques (N m).
    pub torque: Vec<f64>,
    /// Motor currents (A; zero without a motor).
    pub current: Vec<f64>,
    /// Total electrical power V I (W; zero without a motor).
    pub electrical_power: f64,
    /// Total mechanical joint power sum u alphadot (W).
    pub joint_power: f64,
    /// Copper plus rotor damping losses (W).
    pub motor_losses: f64,
    /// Rotor kinetic power, joint side (W).
    pub rotor_power: f64,
    /// Fluid dissipation (W).
    pub dissipated_power: f64,
    /// Joint damper dissipation (W).
    pub damper_power: f64,
    /// Head pose (theta, x, y).
    pub head_pose: [f64; 3],
}

/// The sampled closed loop as a steppable state: controller, actuator and
/// plant state. [`ClosedLoop::sample`] measures and sets the command (ZOH),
/// [`ClosedLoop::step`] integrates one sample time under it. The swimmer and
/// the reference are passed in, so the caller may change the reference
/// between samples (the guidance loops do).
pub(crate) struct ClosedLoop {
    actuator: Actuator,
    servo: Option<Servo>,
    motor: Option<DcMotor>,
    rotor: bool,
    medium: bool,
    law: Law,
    y: Vec<f64>,
    cmd: Vec<f64>,
    act: Vec<bool>,
    ts: f64,
    sub: usize,
    h: f64,
    rk: Rk4,
}

impl ClosedLoop {
    /// Checks the combination and builds the loop at t = 0 with the head at
    /// (theta0, q), the joints at the reference (or straight) and at rest.
    /// PFL needs the torque actuator; the servo needs every joint actuated.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        swimmer: &Swimmer,
        reference: &dyn JointReference,
        spec: &ControllerSpec,
        actuator: Actuator,
        ts: f64,
        dt: f64,
        start_at_reference: bool,
        theta0: f64,
        q: [f64; 2],
    ) -> Result<ClosedLoop> {
        require_positive("ts", ts)?;
        require_positive("dt", dt)?;
        actuator.validate()?;
        let nj = swimmer.n_links() - 1;
        if reference.n_joints() != nj {
            return Err(Error::input(
                "reference",
                format!("has {} joints, the robot has {nj}", reference.n_joints()),
            ));
        }
        if matches!(spec, ControllerSpec::Pfl { .. }) && actuator != Actuator::Torque {
            return Err(Error::input(
                "actuator",
                "the PFL controller computes joint torques: use the torque actuator",
            ));
        }
        let servo = match actuator {
            Actuator::Servo(s) => {
                if swimmer.joints().actuated.iter().any(|a| !a) {
                    return Err(Error::input(
                        "actuator",
                        "the servo actuator needs every joint actuated",
                    ));
                }
                Some(s)
            }
            _ => None,
        };
        let law = build_law(spec, nj, ts, actuator.command_limit())?;
        let (mut a, mut ad, mut add) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
        reference.eval(0.0, &mut a, &mut ad, &mut add);
        let alpha0 = if start_at_reference { a } else { vec![0.0; nj] };
        let rotor = has_rotor_state(swimmer, &actuator);
        let y = match servo {
            Some(_) => {
                let mut y = vec![0.0; swimmer.body_state_dim()];
                y[0] = theta0;
                y[1] = q[0];
                y[2] = q[1];
                y.extend_from_slice(&alpha0);
                y.extend(std::iter::repeat_n(0.0, nj));
                y
            }
            None => {
                let mut y = swimmer.initial_state(theta0, q, &alpha0)?;
                if rotor {
                    y.extend(std::iter::repeat_n(0.0, nj));
                }
                y
            }
        };
        let sub = (ts / dt).ceil().max(1.0) as usize;
        Ok(ClosedLoop {
            actuator,
            servo,
            motor: match actuator {
                Actuator::DcMotor(m) => Some(m),
                _ => None,
            },
            rotor,
            medium: swimmer.model() == Model::MediumRe,
            law,
            rk: Rk4::new(y.len()),
            y,
            cmd: vec![0.0; nj],
            act: swimmer.joints().actuated.clone(),
            ts,
            sub,
            h: ts / sub as f64,
        })
    }

    /// Whether the actuator is a DC motor (electrical power is meaningful).
    pub fn has_motor(&self) -> bool {
        self.motor.is_some()
    }

    /// Measures at time t, runs the controller (new held command) and
    /// evaluates the instant under that command.
    pub fn sample(
        &mut self,
        swimmer: &mut Swimmer,
        reference: &dyn JointReference,
        t: f64,
    ) -> Result<Sample> {
        let n = swimmer.n_links();
        let nj = n - 1;
        let medium = self.medium;
        let (mut a, mut ad, mut add) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
        reference.eval(t, &mut a, &mut ad, &mut add);
        let y = &self.y;
        let act = &self.act;
        let cmd = &mut self.cmd;
        // Measured joint angles (and rates where they are state).
        let (alpha, alphadot_state): (Vec<f64>, Option<Vec<f64>>) = match self.servo {
            Some(_) => {
                let nb = swimmer.body_state_dim();
                (y[nb..nb + nj].to_vec(), Some(y[nb + nj..].to_vec()))
            }
            None => {
                let al: Vec<f64> = (0..nj).map(|k| y[k + 1] - y[k]).collect();
                let rates =
                    medium.then(|| (0..nj).map(|k| y[n + 2 + k + 1] - y[n + 2 + k]).collect());
                (al, rates)
            }
        };
        let e: Vec<f64> = (0..nj).map(|k| a[k] - alpha[k]).collect();
        match &mut self.law {
            Law::Channels(c) => {
                (0..nj).for_each(|k| cmd[k] = if act[k] { c[k].step(e[k]) } else { 0.0 })
            }
            Law::Pfl(p) => {
                let rates = alphadot_state.clone().unwrap_or_else(|| vec![0.0; nj]);
                *cmd = p.torques(swimmer, t, y, &a, &ad, &add, &alpha, &rates)?;
            }
        }
        // The instant (torques, power) under the new command.
        let mut alphaddot = vec![0.0; nj];
        let (torque, alphadot, z, zdot) = match self.servo {
            Some(sv) => {
                let nb = swimmer.body_state_dim();
                let rates = alphadot_state.clone().unwrap();
                let accel: Vec<f64> = (0..nj)
                    .map(|k| sv.rate_derivative(cmd[k], rates[k]))
                    .collect();
                let (z, zdot, u) =
                    crate::sim::prescribed_motion(swimmer, t, &y[..nb], &alpha, &rates, &accel)?;
                alphaddot = accel;
                (u, rates, z, zdot)
            }
            None => {
                let mut plant = Plant {
                    swimmer,
                    actuator: self.actuator,
                    cmd: cmd.clone(),
                    rotor: self.rotor,
                };
                let i = plant.instant(t, y)?;
                let z = y[..n + 2].to_vec();
                let zdot = if medium {
                    y[n + 2..2 * (n + 2)].to_vec()
                } else {
                    i.dstate[..n + 2].to_vec()
                };
                alphaddot = i.alphaddot;
                (i.torque, i.alphadot, z, zdot)
            }
        };
        let pw = swimmer.power(t, &z, &zdot, &torque)?;
        let (mut pe, mut losses, mut rotor_power) = (0.0, 0.0, 0.0);
        let mut currents = vec![0.0; nj];
        if let Some(m) = self.motor {
            for k in (0..nj).filter(|&k| act[k]) {
                let st = m.state(m.saturate(cmd[k]), alphadot[k], 0.0);
                currents[k] = st.current;
                pe += st.electrical_power;
                losses += st.copper_loss + st.damping_loss;
                rotor_power += m.joint_inertia() * alphadot[k] * alphaddot[k];
            }
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!("non-finite state at t = {t}")));
        }
        Ok(Sample {
            alpha,
            alpha_ref: a,
            error: e,
            command: cmd.clone(),
            torque,
            current: currents,
            electrical_power: pe,
            joint_power: pw.joint.iter().sum(),
            motor_losses: losses,
            rotor_power,
            dissipated_power: pw.dissipated,
            damper_power: pw.damper,
            head_pose: [z[n - 1], z[n], z[n + 1]],
        })
    }

    /// Integrates from t over one sample time under the held command.
    pub fn step(&mut self, swimmer: &mut Swimmer, t: f64) -> Result<()> {
        let cmd = self.cmd.clone();
        match self.servo {
            Some(sv) => {
                let mut p = ServoPlant {
                    swimmer,
                    servo: sv,
                    cmd,
                };
                self.rk
                    .integrate(&mut p, t, &mut self.y, self.h, self.sub)?;
                Ok(())
            }
            None => {
                let mut p = Plant {
                    swimmer,
                    actuator: self.actuator,
                    cmd,
                    rotor: self.rotor,
                };
                self.rk
                    .integrate(&mut p, t, &mut self.y, self.h, self.sub)?;
                Ok(())
            }
        }
    }

    /// The controller sample time (s).
    pub fn ts(&self) -> f64 {
        self.ts
    }
}
