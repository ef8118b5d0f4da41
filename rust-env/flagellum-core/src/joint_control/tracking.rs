//! Closed-loop joint tracking: the robot's actuated joints follow a
//! [`JointReference`] through a sampled joint controller (zero-order hold,
//! sample time `ts`) and an [`Actuator`]; the plant is integrated by RK4 with
//! the physics step `dt`. Measures ITAE and IAE per joint [4.36-4.37], the
//! mechanical, electrical and propulsive power and the efficiency [6.1].

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::pfl::{JointResponse, joint_part};
use super::{PdMu, Pfl, Pid};
use crate::actuator::{Actuator, DcMotor, Servo};
use crate::config::Model;
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::integrate::{OdeSystem, Rk4};
use crate::swimmer::Swimmer;
use crate::waveform::JointReference;

/// Which joint controller, with its parameters (the same on every joint).
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// PID [4.35] with derivative filter T_f (s).
    Pid {
        /// K_p.
        kp: f64,
        /// K_i.
        ki: f64,
        /// K_d.
        kd: f64,
        /// Derivative filter time constant (s).
        tf: f64,
    },
    /// PD^mu [4.38] by Grunwald-Letnikov with a memory window of `window` samples.
    PdMuGl {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Memory window (samples).
        window: usize,
    },
    /// PD^mu [4.38] by an `n`-pair Oustaloup filter on [w_b, w_h] (Tustin).
    PdMuOustaloup {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Lower band edge (rad/s).
        w_b: f64,
        /// Upper band edge (rad/s).
        w_h: f64,
        /// Pole/zero pairs.
        n: usize,
    },
    /// Partial feedback linearization with an outer PD (torque actuator only).
    Pfl {
        /// Outer K_p.
        kp: f64,
        /// Outer K_d (medium Re).
        kd: f64,
    },
}

impl ControllerSpec {
    /// The thesis's PID tuned by ITAE (Table 6.1): K_p 466.69, K_i 25.56, K_d 3.43.
    pub fn thesis_pid() -> Self {
        ControllerSpec::Pid {
            kp: 466.69,
            ki: 25.56,
            kd: 3.43,
            tf: 1e-3,
        }
    }

    /// The thesis's PD^mu tuned by ITAE (Table 6.1): K_p 499.68, K_d 30.31, mu 0.78,
    /// realized by a 4-pair Oustaloup filter on [0.01, 100] rad/s as in Section 6.2's setup.
    pub fn thesis_pdmu() -> Self {
        ControllerSpec::PdMuOustaloup {
            kp: 499.68,
            kd: 30.31,
            mu: 0.78,
            w_b: 0.01,
            w_h: 100.0,
            n: 4,
        }
    }

    /// Short name (`pid`, `pdmu`, `pfl`).
    pub fn name(&self) -> &'static str {
        match self {
            ControllerSpec::Pid { .. } => "pid",
            ControllerSpec::PdMuGl { .. } | ControllerSpec::PdMuOustaloup { .. } => "pdmu",
            ControllerSpec::Pfl { .. } => "pfl",
        }
    }
}

/// Options of a tracking run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingOptions {
    /// Simulated time (s), > 0.
    pub duration: f64,
    /// Controller sample time (s), > 0. The default 0.1 ms resolves the DC motor's
    /// mechanical time constant (reflected inertia over damping, ~0.3-2 ms): at 1 ms
    /// the thesis's gains make the sampled loop chatter between the voltage limits.
    pub ts: f64,
    /// Physics step (s), > 0; each sample takes ceil(ts / dt) RK4 steps.
    pub dt: f64,
    /// Leading time excluded from the power and speed averages (s), in [0, duration).
    pub transient: f64,
    /// Start with the joints at the reference (true) or straight (false).
    pub start_at_reference: bool,
    /// Initial head angle (rad).
    pub theta0: f64,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            duration: 10.0,
            ts: 1e-4,
            dt: 1e-4,
            transient: 2.0,
            start_at_reference: true,
            theta0: 0.0,
        }
    }
}

/// Sampled signals of a tracking run (row-major, samples x joints).
#[derive(Debug, Clone, Default, Serialize)]
pub struct TrackingTrace {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Joint angles (rad).
    pub alpha: Vec<f64>,
    /// Reference joint angles (rad).
    pub alpha_ref: Vec<f64>,
    /// Controller command per joint (N m, V or servo input).
    pub command: Vec<f64>,
    /// Joint torque per joint (N m).
    pub torque: Vec<f64>,
    /// Motor current per joint (A; zero without a motor).
    pub current: Vec<f64>,
    /// Total electrical power V I (W; zero without a motor).
    pub electrical_power: Vec<f64>,
    /// Total mechanical joint power sum u alphadot (W).
    pub joint_power: Vec<f64>,
    /// Copper plus rotor damping losses of the motors (W).
    pub motor_losses: Vec<f64>,
    /// Rate of change of the motors' kinetic energy, joint side, sum J_ref alphadot alphaddot (W).
    pub rotor_power: Vec<f64>,
    /// Power dissipated in the fluid (W).
    pub dissipated_power: Vec<f64>,
    /// Power dissipated in the joint dampers (W).
    pub damper_power: Vec<f64>,
    /// Head pose (theta, x, y).
    pub head_pose: Vec<[f64; 3]>,
}

/// What a tracking run measured.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrackingSummary {
    /// Controller name.
    pub controller: String,
    /// Actuator name.
    pub actuator: String,
    /// ITAE = int t |e| dt per joint (rad s^2), index 0 the joint nearest the tail tip.
    pub itae: Vec<f64>,
    /// IAE = int |e| dt per joint (rad s).
    pub iae: Vec<f64>,
    /// Largest |e| per joint after the transient (rad).
    pub max_abs_error: Vec<f64>,
    /// Mean electrical power sum V I after the transient (W; 0 without motors).
    pub mean_electrical_power: f64,
    /// Mean mechanical joint power sum u alphadot after the transient (W).
    pub mean_joint_power: f64,
    /// Propulsive power c_par,head U^2: towing the head at the mean forward speed U (W).
    pub propulsive_power: f64,
    /// Efficiency [6.1]: propulsive power / mean electrical power (0 without motors).
    pub efficiency: f64,
    /// Net head speed after the transient (m/s).
    pub mean_speed: f64,
    /// Speed along the mean heading, head first positive (m/s).
    pub forward_speed: f64,
}

enum Law {
    Pid(Vec<Pid>),
    PdMu(Vec<PdMu>),
    Pfl(Pfl),
}

/// The controlled plant: swimmer plus actuator, command held.
struct Plant<'a> {
    swimmer: &'a mut Swimmer,
    actuator: Actuator,
    cmd: Vec<f64>,
    /// Low Re with a DC motor of nonzero inertia: the joint (motor) rates are
    /// extra states appended to z.
    rotor: bool,
}

/// Per-joint quantities at one instant.
struct Instant {
    torque: Vec<f64>,
    alphadot: Vec<f64>,
    alphaddot: Vec<f64>,
    dstate: Vec<f64>,
}

/// Whether a DC-motor plant at low Re carries the motor rates as states.
fn has_rotor_state(swimmer: &Swimmer, actuator: &Actuator) -> bool {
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
    fn instant(&mut self, t: f64, y: &[f64]) -> Result<Instant> {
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
struct ServoPlant<'a> {
    swimmer: &'a mut Swimmer,
    servo: Servo,
    cmd: Vec<f64>,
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

fn validate(opts: &TrackingOptions) -> Result<()> {
    require_positive("duration", opts.duration)?;
    require_positive("ts", opts.ts)?;
    require_positive("dt", opts.dt)?;
    require_non_negative("transient", opts.transient)?;
    if opts.transient >= opts.duration {
        return Err(Error::config(
            "transient",
            format!(
                "must be below duration = {}, got {}",
                opts.duration, opts.transient
            ),
        ));
    }
    if opts.duration / opts.ts > 1e8 {
        return Err(Error::config("ts", "more than 1e8 controller samples"));
    }
    if !opts.theta0.is_finite() {
        return Err(Error::config("theta0", "must be finite"));
    }
    Ok(())
}

fn build_law(spec: &ControllerSpec, nj: usize, ts: f64, limit: Option<f64>) -> Result<Law> {
    Ok(match *spec {
        ControllerSpec::Pid { kp, ki, kd, tf } => Law::Pid(
            (0..nj)
                .map(|_| Pid::new(kp, ki, kd, tf, ts, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::PdMuGl { kp, kd, mu, window } => Law::PdMu(
            (0..nj)
                .map(|_| PdMu::with_gl(kp, kd, mu, ts, window, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::PdMuOustaloup {
            kp,
            kd,
            mu,
            w_b,
            w_h,
            n,
        } => Law::PdMu(
            (0..nj)
                .map(|_| PdMu::with_oustaloup(kp, kd, mu, ts, w_b, w_h, n, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::Pfl { kp, kd } => Law::Pfl(Pfl::new(kp, kd)?),
    })
}

fn actuator_name(a: &Actuator) -> &'static str {
    match a {
        Actuator::Torque => "torque",
        Actuator::Servo(_) => "servo",
        Actuator::DcMotor(_) => "dc",
    }
}

/// Everything one controller sample produces: the measurement, the new
/// (held) command and the instant's torques and powers under it.
#[derive(Debug, Clone)]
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
            Law::Pid(c) => {
                (0..nj).for_each(|k| cmd[k] = if act[k] { c[k].step(e[k]) } else { 0.0 })
            }
            Law::PdMu(c) => {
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
                let (z, zdot) =
                    swimmer.prescribed_full_state(t, &y[..nb], &alpha, &rates, &accel)?;
                let zddot = if medium {
                    let mut db = vec![0.0; nb];
                    swimmer.prescribed_rhs(t, &y[..nb], &alpha, &rates, &accel, &mut db)?;
                    let mut zdd = vec![0.0; n + 2];
                    let mut acc = 0.0;
                    for i in (0..n).rev() {
                        zdd[i] = db[3] + acc;
                        if i > 0 {
                            acc -= accel[i - 1];
                        }
                    }
                    zdd[n] = db[4];
                    zdd[n + 1] = db[5];
                    Some(zdd)
                } else {
                    None
                };
                let u = swimmer.joint_torques_for_motion(t, &z, &zdot, zddot.as_deref())?;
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

/// Runs the closed loop and measures it. PFL needs the torque actuator; the
/// servo needs every joint actuated.
pub fn run_tracking(
    swimmer: &mut Swimmer,
    reference: &dyn JointReference,
    spec: &ControllerSpec,
    actuator: Actuator,
    opts: &TrackingOptions,
) -> Result<(TrackingTrace, TrackingSummary)> {
    validate(opts)?;
    let n = swimmer.n_links();
    let nj = n - 1;
    let mut cl = ClosedLoop::new(
        swimmer,
        reference,
        spec,
        actuator,
        opts.ts,
        opts.dt,
        opts.start_at_reference,
        opts.theta0,
        [0.0, 0.0],
    )?;
    let samples = (opts.duration / opts.ts).round() as usize;
    let mut trace = TrackingTrace::default();
    let (mut itae, mut iae, mut emax) = (vec![0.0; nj], vec![0.0; nj], vec![0.0f64; nj]);
    for s in 0..=samples {
        let t = s as f64 * opts.ts;
        let smp = cl.sample(swimmer, reference, t)?;
        let e = &smp.error;
        // Errors are integrated over the whole run (rectangle rule at the samples).
        if s < samples {
            for k in 0..nj {
                itae[k] += t * e[k].abs() * opts.ts;
                iae[k] += e[k].abs() * opts.ts;
            }
        }
        if t >= opts.transient {
            for k in 0..nj {
                emax[k] = emax[k].max(e[k].abs());
            }
        }
        trace.time.push(t);
        trace.alpha.extend_from_slice(&smp.alpha);
        trace.alpha_ref.extend_from_slice(&smp.alpha_ref);
        trace.command.extend_from_slice(&smp.command);
        trace.torque.extend_from_slice(&smp.torque);
        trace.current.extend_from_slice(&smp.current);
        trace.electrical_power.push(smp.electrical_power);
        trace.joint_power.push(smp.joint_power);
        trace.motor_losses.push(smp.motor_losses);
        trace.rotor_power.push(smp.rotor_power);
        trace.dissipated_power.push(smp.dissipated_power);
        trace.damper_power.push(smp.damper_power);
        trace.head_pose.push(smp.head_pose);
        if s == samples {
            break;
        }
        cl.step(swimmer, t)?;
    }
    let summary = summarize(
        &trace,
        opts,
        swimmer.links().c_par[n - 1],
        spec.name(),
        actuator_name(&actuator),
        (itae, iae, emax),
        cl.has_motor(),
    );
    Ok((trace, summary))
}

fn summarize(
    trace: &TrackingTrace,
    opts: &TrackingOptions,
    c_par_head: f64,
    controller: &str,
    actuator: &str,
    (itae, iae, max_abs_error): (Vec<f64>, Vec<f64>, Vec<f64>),
    has_motor: bool,
) -> TrackingSummary {
    let first = trace
        .time
        .iter()
        .position(|&t| t >= opts.transient)
        .unwrap_or(0);
    let last = trace.time.len() - 1;
    let m = (last - first).max(1) as f64;
    let mean = |v: &[f64]| v[first..last].iter().sum::<f64>() / m;
    let duration = trace.time[last] - trace.time[first];
    let (h0, h1) = (trace.head_pose[first], trace.head_pose[last]);
    let (dx, dy) = (h1[1] - h0[1], h1[2] - h0[2]);
    let (mut sc, mut ss) = (0.0, 0.0);
    for hp in &trace.head_pose[first..last] {
        sc += hp[0].cos();
        ss += hp[0].sin();
    }
    let heading = ss.atan2(sc);
    let forward_speed = (dx * heading.cos() + dy * heading.sin()) / duration;
    let mean_electrical_power = if has_motor {
        mean(&trace.electrical_power)
    } else {
        0.0
    };
    let propulsive_power = c_par_head * forward_speed * forward_speed;
    TrackingSummary {
        controller: controller.to_string(),
        actuator: actuator.to_string(),
        itae,
        iae,
        max_abs_error,
        mean_electrical_power,
        mean_joint_power: mean(&trace.joint_power),
        propulsive_power,
        efficiency: if has_motor && mean_electrical_power > 0.0 {
            propulsive_power / mean_electrical_power
        } else {
            0.0
        },
        mean_speed: (dx * dx + dy * dy).sqrt() / duration,
        forward_speed,
    }
}
