//! Motor actuation of the prescribed drives (the path tasks' `actuation =
//! "motor"`): every joint follows the drive's ideal joint reference through
//! the thesis's sampled PID (Table 6.1, [4.35]) driving the geared DC motor
//! (Table 5.2, MODEL.md section 4), zero-order hold at `ts` (0.1 ms), as in
//! [`crate::joint_control::run_tracking`] and thesis Figure 4.11.
//!
//! **The model** is the one of the thesis loop's DC-motor plant at low Re
//! with rotor inertia (`joint_control/plant.rs`): per joint, with the
//! quasi-steady armature current,
//!
//! ```text
//! alphadot_k = w_k,   J w_k' = c V_k - b w_k - u_k,
//! ```
//!
//! J = eta_g n_g^2 (J_m + J_g) the reflected inertia, b = eta_g n_g^2 (K_em^2 /
//! R_m + B_m) the reflected damping, c = eta_g n_g K_em / R_m, V_k the held
//! (saturated) PID output and u_k the torque the joint delivers to the chain,
//! the load: the torque that makes the fluid-loaded chain move with the joint
//! rates w (`Swimmer::joint_torques_for_motion`; the body then moves as for a
//! prescribed shape with the motors' joint trajectory).
//!
//! **The integration** splits the stiff from the slow part. The stiff part is
//! joint-local and linear: b / J = 440 1/s, and the PID's K_d c / J ~ 3500 1/s
//! (the closed loop's poles at ~4000 1/s), against a sample rate of 10^4 1/s.
//! The chain's reaction is slow: the load's dependence on w is the fluid's
//! rotational drag, ~1e-4 N m s, i.e. (1e-4 / J) ~ 10 1/s, and its dependence
//! on the shape follows the 2 s beat. So:
//!
//! * the joint ODE is stepped **exactly** over each sample (and any part of
//!   one) with V held and the load linear in time (an exponential step:
//!   closed-form w and alpha, constants computed once per sample length);
//!   the whole samples of a quarter of a body step, where a joint's PID stays
//!   inside the supply, as **one linear map** (`drive/motor_block.rs`: the
//!   same samples regrouped, ~1/10 of their cost), sample by sample where it
//!   saturates;
//! * the load is evaluated from the full dynamics at the body steps' nodes
//!   (body steps of at most `body_dt`, 25 ms by default, adaptive on the joint
//!   angles' fourth difference, so shorter through fast transients), its rate
//!   over the next step the secant of the quadratic through the last three
//!   nodes (linear extrapolation biased the electrical energy by 2e-3);
//! * the body (head pose, energies) is integrated by RK4 over each body step
//!   on the quartic through the joint angles the fast loop reaches at the
//!   step's five quarter points.
//!
//! Checked against the thesis loop ([`crate::joint_control`]'s `ClosedLoop`,
//! the same model integrated by RK4 at 1e-5 s) in this file's tests, and for
//! its limits (stiff gains and a high supply converge to the ideal servos;
//! the power balance electrical = mechanical + copper + rotor damping + rotor
//! kinetic) in `tests/env_motor.rs`.
//!
//! Electrical energy: V I integrated exactly over every piece of a sample
//! (I = (V - K_em n_g w) / R_m, so int V I = V (V tau - K_em n_g d alpha) / R_m).

use serde::{Deserialize, Serialize};

use crate::actuator::DcMotor;
use crate::config::Model;
use crate::error::{Error, Result, require_in_range};
use crate::integrate::Rk4;
use crate::joint_control::{Pid, PidParams};
use crate::swimmer::{ENERGY_SLOTS, PrescribedOde, ShapeBuffers, ShapeSource, Swimmer};

use super::motor_block::LiftedSamples;
use std::sync::Arc;

mod fast;
#[cfg(test)]
mod tests;

pub(crate) use fast::ExpStep;

/// Largest fourth difference of the joint angles over a body step's quarter
/// points (rad) the step controller keeps to ([`MotorJoints::run`]); it is
/// about the error of the rates the body sees times the quarter step.
const BODY_TOL: f64 = 1e-6;

/// The share of [`BODY_TOL`] the next body step aims at.
const BODY_SAFETY: f64 = 0.8;

/// Longest first body step of an interval whose source changed its command
/// at the start, in samples (3.2 ms): the load is extrapolated from the last
/// steps, which the change makes wrong. Over 40 random decisions of the heading
/// mode against 0.4 ms body steps (linear load then): 1.9e-4 rad without this
/// bound, 1.5e-5 rad with it (`tests/env_motor.rs`).
const START_SAMPLES: f64 = 32.0;

/// The motors and joint controllers of `actuation = "motor"` (every field
/// optional; the defaults are the thesis's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorConfig {
    /// The geared DC motor of every joint. Default Table 5.2 with a 5 V supply
    /// (`v_max`) and gear ratio 64.
    pub dc_motor: DcMotor,
    /// The PID of every joint [4.35] (output: armature voltage, saturated at
    /// `v_max`). Default Table 6.1's ITAE tuning: K_p 466.69 V/rad, K_i 25.56
    /// V/(rad s), K_d 3.43 V s/rad, T_f 1 ms.
    pub pid: PidParams,
    /// Controller sample time (s), zero-order hold, in [1e-6, 0.01]. Default 1e-4.
    pub ts: f64,
    /// Longest body step (s) of the split integration (module docs), in
    /// [ts, 0.05]; the steps adapt below it. Default 0.025.
    pub body_dt: f64,
}

impl Default for MotorConfig {
    fn default() -> Self {
        MotorConfig {
            dc_motor: DcMotor::default(),
            pid: PidParams::default(),
            ts: 1e-4,
            body_dt: 0.025,
        }
    }
}

impl MotorConfig {
    /// Checks every field, naming it `{field}.…`.
    pub fn validate(&self, field: &str) -> Result<()> {
        self.dc_motor.validate().map_err(|e| rename(e, field))?;
        if self.dc_motor.joint_inertia() <= 0.0 {
            return Err(Error::config(
                format!("{field}.dc_motor.rotor_inertia"),
                "the motor model needs a rotor or gear inertia > 0",
            ));
        }
        require_in_range(&format!("{field}.ts"), self.ts, 1e-6, 0.01)?;
        require_in_range(&format!("{field}.body_dt"), self.body_dt, self.ts, 0.05)?;
        let p = self.pid;
        Pid::new(p.kp, p.ki, p.kd, p.tf, self.ts, Some(self.dc_motor.v_max))
            .map_err(|e| rename(e, field))?;
        Ok(())
    }
}

/// Prefixes a config error's field with `prefix` (`dc_motor.v_max` ->
/// `motor.dc_motor.v_max`, `pid.kp` -> `motor.pid.kp`).
fn rename(e: Error, prefix: &str) -> Error {
    match e {
        Error::InvalidConfig { field, reason } | Error::InvalidInput { field, reason } => {
            Error::config(format!("{prefix}.{field}"), reason)
        }
        other => other,
    }
}

/// The motors' joint trajectory over one body step: the quartic through the
/// joint angles at its five quarter points (their rates from its derivative,
/// not the sampled rates, whose zero-order-hold ripple would bias the body).
struct Tracked<'a> {
    t0: f64,
    h: f64,
    nodes: &'a [Vec<f64>; 5],
}

impl ShapeSource for Tracked<'_> {
    fn shape(&mut self, t: f64, out: &mut ShapeBuffers) {
        // Lagrange basis on x = 4 (t - t0) / h in {0, 1, 2, 3, 4}, and its derivative.
        let x = (4.0 * (t - self.t0) / self.h).clamp(0.0, 4.0);
        let mut l = [0.0; 5];
        let mut dl = [0.0; 5];
        for (i, (li, dli)) in l.iter_mut().zip(dl.iter_mut()).enumerate() {
            let xi = i as f64;
            let den: f64 = (0..5).filter(|&j| j != i).map(|j| xi - j as f64).product();
            *li = (0..5)
                .filter(|&j| j != i)
                .map(|j| x - j as f64)
                .product::<f64>()
                / den;
            *dli = (0..5)
                .filter(|&j| j != i)
                .map(|k| {
                    (0..5)
                        .filter(|&j| j != i && j != k)
                        .map(|j| x - j as f64)
                        .product::<f64>()
                })
                .sum::<f64>()
                / den;
        }
        let scale = 4.0 / self.h;
        for k in 0..out.alpha.len() {
            let (mut a, mut ad) = (0.0, 0.0);
            for i in 0..5 {
                a += l[i] * self.nodes[i][k];
                ad += dl[i] * self.nodes[i][k];
            }
            out.alpha[k] = a;
            out.alphadot[k] = ad * scale;
            out.alphaddot[k] = 0.0;
        }
    }
}

/// The joints' state now, as a shape source (for the power and poses now).
pub(crate) struct Held<'a> {
    pub(crate) alpha: &'a [f64],
    pub(crate) w: &'a [f64],
}

impl ShapeSource for Held<'_> {
    fn shape(&mut self, _t: f64, out: &mut ShapeBuffers) {
        out.alpha.copy_from_slice(self.alpha);
        out.alphadot.copy_from_slice(self.w);
        out.alphaddot.fill(0.0);
    }
}

/// What the motors drew and needed since [`MotorJoints::mark`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotorReport {
    /// Electrical energy int sum_k V_k I_k dt (J).
    pub electrical_energy: f64,
    /// Largest |joint torque| a motor delivered (N m), at the body steps' nodes.
    pub max_torque: f64,
    /// Largest |V| a PID commanded (V), before the supply's saturation at v_max.
    pub max_voltage: f64,
    /// Copper and rotor damping losses int sum_k (R_m I_k^2 + B_m omega_k^2) dt
    /// (J; trapezoid over every piece of a sample).
    pub losses: f64,
}

/// The PID-controlled geared DC motors of every joint (module docs).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MotorJoints {
    cfg: MotorConfig,
    /// c = eta_g n_g K_em / R_m (N m/V), J (kg m^2), beta = b / J (1/s).
    c: f64,
    j: f64,
    beta: f64,
    /// Constants of one whole sample.
    full: ExpStep,
    pids: Vec<Pid>,
    /// Joint angles (rad) and rates (rad/s), tail joint first.
    alpha: Vec<f64>,
    w: Vec<f64>,
    /// Held voltages (V).
    volts: Vec<f64>,
    /// Samples since the restart; the time into the current one (s).
    samples: u64,
    into: f64,
    t_origin: f64,
    /// Load torque at `load_t` (N m) and its extrapolated rate (N m/s); the
    /// load is evaluated at the next run's start when not `load_valid`.
    load: Vec<f64>,
    load_rate: Vec<f64>,
    load_t: f64,
    load_valid: bool,
    /// The load's secant over the last body step (N m/s) and its curvature
    /// from the last two secants (N m/s^2, zero across a command change),
    /// which set the next step's rate; the last step's length (s).
    #[serde(default)]
    load_secant: Vec<f64>,
    #[serde(default)]
    load_curvature: Vec<f64>,
    #[serde(default)]
    last_h: f64,
    /// The next body step (s): 4 ts after a restart, then from the step
    /// controller ([`MotorJoints::adapt`]) up to `body_dt`.
    body_h: f64,
    /// Body steps taken since the restart.
    body_steps: u64,
    report: MotorReport,
    /// The reference at the body step's quarter points, and the joint
    /// angles there.
    reference: [ShapeBuffers; 5],
    nodes: [Vec<f64>; 5],
    shape: ShapeBuffers,
    rk: Rk4,
    /// Whole samples as one linear map (built from the config; rebuilt
    /// after a snapshot is loaded).
    #[serde(skip)]
    lifted: Option<Arc<LiftedSamples>>,
}

impl MotorJoints {
    /// The motors of a low-Re `swimmer` with every joint actuated (`cfg`
    /// checked by [`MotorConfig::validate`]).
    pub fn new(swimmer: &Swimmer, cfg: &MotorConfig) -> Result<MotorJoints> {
        cfg.validate("motor")?;
        if swimmer.model() != Model::LowRe {
            return Err(Error::config(
                "actuation",
                "\"motor\" is implemented for the low-Re model (the thesis's 6-link robot); use \"ideal\"",
            ));
        }
        if let Some(k) = swimmer.joints().actuated.iter().position(|a| !a) {
            return Err(Error::config(
                format!("robot.joints.actuated[{k}]"),
                "actuation \"motor\" needs every joint actuated",
            ));
        }
        let m = &cfg.dc_motor;
        let nj = swimmer.n_joints();
        let p = cfg.pid;
        let pid = Pid::new(p.kp, p.ki, p.kd, p.tf, cfg.ts, Some(m.v_max))?;
        let beta = m.joint_damping() / m.joint_inertia();
        Ok(MotorJoints {
            cfg: *cfg,
            c: m.torque_per_volt(),
            j: m.joint_inertia(),
            beta,
            full: ExpStep::new(beta, cfg.ts),
            pids: vec![pid; nj],
            alpha: vec![0.0; nj],
            w: vec![0.0; nj],
            volts: vec![0.0; nj],
            samples: 0,
            into: 0.0,
            t_origin: 0.0,
            load: vec![0.0; nj],
            load_rate: vec![0.0; nj],
            load_t: 0.0,
            load_valid: false,
            load_secant: vec![0.0; nj],
            load_curvature: vec![0.0; nj],
            last_h: 0.0,
            body_h: (4.0 * cfg.ts).min(cfg.body_dt),
            body_steps: 0,
            report: MotorReport::default(),
            reference: std::array::from_fn(|_| ShapeBuffers::new(nj)),
            nodes: std::array::from_fn(|_| vec![0.0; nj]),
            shape: ShapeBuffers::new(nj),
            rk: Rk4::new(swimmer.body_state_dim() + ENERGY_SLOTS),
            lifted: None,
        })
    }

    /// Starts over at time `t0` with the joints at `alpha0` (rad) and at rest,
    /// the controllers cleared, the first sample at `t0`.
    pub fn restart(&mut self, alpha0: &[f64], t0: f64) {
        self.alpha.copy_from_slice(alpha0);
        self.w.fill(0.0);
        self.volts.fill(0.0);
        self.pids.iter_mut().for_each(Pid::reset);
        self.samples = 0;
        self.into = 0.0;
        self.t_origin = t0;
        self.load_valid = false;
        self.body_h = (4.0 * self.cfg.ts).min(self.cfg.body_dt);
        self.body_steps = 0;
        self.report = MotorReport::default();
    }

    /// Body steps taken since the restart.
    pub fn body_steps(&self) -> u64 {
        self.body_steps
    }

    /// Joint angles (rad) and rates (rad/s) now.
    pub fn joints(&self) -> (&[f64], &[f64]) {
        (&self.alpha, &self.w)
    }

    /// What the motors drew and needed since the last [`MotorJoints::mark`].
    pub fn report(&self) -> MotorReport {
        self.report
    }

    /// Starts a new report (at a decision's start).
    pub fn mark(&mut self) {
        self.report = MotorReport::default();
    }

    /// Kinetic energy of the rotors and gear heads now, sum_k (J_m + J_g)
    /// (n_g w_k)^2 / 2 (J).
    pub fn rotor_kinetic_energy(&self) -> f64 {
        let m = &self.cfg.dc_motor;
        let n2 = m.gear_ratio * m.gear_ratio;
        self.w
            .iter()
            .map(|w| 0.5 * m.motor_inertia() * n2 * w * w)
            .sum()
    }

    /// The parameters.
    pub fn config(&self) -> &MotorConfig {
        &self.cfg
    }

    /// Integrates `dt` s from `t` (the drive's clock): the joints track
    /// `source` through the motors, the body `state` (body coordinates then
    /// [`ENERGY_SLOTS`] energies) follows.
    pub fn run<S: ShapeSource>(
        &mut self,
        swimmer: &mut Swimmer,
        source: &mut S,
        state: &mut [f64],
        t: f64,
        dt: f64,
    ) -> Result<()> {
        let m = swimmer.body_state_dim();
        if !self.load_valid {
            self.load = self.load_at(swimmer, &state[..m], t)?;
            self.load_t = t;
            self.load_valid = true;
            let nj = self.load.len();
            self.load_secant = vec![0.0; nj];
            self.load_curvature = vec![0.0; nj];
        }
        if self.load_secant.len() != self.load.len() {
            // A snapshot from before the secant was kept.
            self.load_secant = self.load_rate.clone();
            self.load_curvature = vec![0.0; self.load.len()];
        }
        let end = t + dt;
        // The reference now. A source that changed its command since the last
        // interval's end (the same instant; a new smoothstep ramp keeps the
        // angles and rates and makes the accelerations jump) bends the joints'
        // load there, which the load's extrapolation from the last steps
        // misses: the first step is then short.
        source.shape(t, &mut self.reference[0]);
        let (now, before) = (&self.reference[0], &self.reference[4]);
        let changed = self.body_steps == 0
            || (0..now.alpha.len()).any(|k| {
                differ(now.alpha[k], before.alpha[k])
                    || differ(now.alphadot[k], before.alphadot[k])
                    || differ(now.alphaddot[k], before.alphaddot[k])
            });
        let mut t0 = t;
        while t0 < end - 1e-9 * self.cfg.ts {
            let mut h = self.body_h.min(end - t0);
            if t0 == t && changed {
                h = h.min(START_SAMPLES * self.cfg.ts);
                // No curvature across the change.
                self.load_curvature.fill(0.0);
            }
            if end - t0 - h < 0.5 * self.cfg.ts {
                h = end - t0;
            }
            // The load over the step: the secant of its quadratic through the
            // last three nodes (the last secant moved on by the curvature).
            for k in 0..self.load.len() {
                self.load_rate[k] =
                    self.load_secant[k] + self.load_curvature[k] * 0.5 * (self.last_h + h);
            }
            let d = 0.25 * h;
            // The last step's end is this one's start: its reference is held
            // (a source may skip re-evaluating a time it has just evaluated).
            if t0 != t {
                self.reference.swap(0, 4);
            }
            for (i, r) in self.reference.iter_mut().enumerate().skip(1) {
                source.shape(t0 + i as f64 * d, r);
            }
            self.nodes[0].copy_from_slice(&self.alpha);
            for i in 0..4 {
                self.track(t0 + i as f64 * d, d, i);
                self.nodes[i + 1].copy_from_slice(&self.alpha);
            }
            let mut sys = PrescribedOde {
                swimmer: &mut *swimmer,
                source: Tracked {
                    t0,
                    h,
                    nodes: &self.nodes,
                },
                shape: &mut self.shape,
                energy: true,
            };
            self.rk.step(&mut sys, t0, state, h)?;
            // The load at the step's end: the secant over the step and the
            // curvature from the last two.
            let u = self.load_at(swimmer, &state[..m], t0 + h)?;
            let first = self.body_steps == 0 || (t0 == t && changed);
            for (k, uk) in u.iter().enumerate() {
                let secant = (uk - self.load[k]) / h;
                self.load_curvature[k] = if first {
                    0.0
                } else {
                    (secant - self.load_secant[k]) / (0.5 * (self.last_h + h))
                };
                self.load_secant[k] = secant;
            }
            self.load.copy_from_slice(&u);
            self.load_t = t0 + h;
            self.last_h = h;
            self.adapt(h);
            self.body_steps += 1;
            t0 = if h == end - t0 { end } else { t0 + h };
        }
        if self.alpha.iter().chain(&self.w).any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite motor joint state at t = {}",
                t + dt
            )));
        }
        Ok(())
    }

    /// The next body step from the joint angles' fourth difference over the
    /// last one (rad; the quartic's departure from a cubic, ~h^4): the body
    /// integrates the rates of that quartic, so a fast transient (a start from
    /// rest off the reference) gets short steps, a smooth beat long ones. The
    /// step that would bring the difference to [`BODY_SAFETY`] of
    /// [`BODY_TOL`], at most twice the last and, after a step over the
    /// tolerance, at most half of it; a step the interval's end cut short
    /// does not shorten the next.
    fn adapt(&mut self, h: f64) {
        let n = &self.nodes;
        let diff = (0..n[0].len())
            .map(|k| (n[0][k] - 4.0 * n[1][k] + 6.0 * n[2][k] - 4.0 * n[3][k] + n[4][k]).abs())
            .fold(0.0f64, f64::max);
        let hi = self.cfg.body_dt;
        let lo = (4.0 * self.cfg.ts).min(hi);
        let factor = if diff > 0.0 {
            BODY_SAFETY * (BODY_TOL / diff).powf(0.25)
        } else {
            2.0
        };
        let next = if diff > BODY_TOL {
            h * factor.min(0.5)
        } else if h < self.body_h * (1.0 - 1e-9) {
            self.body_h.max(h * factor.min(2.0))
        } else {
            h * factor.clamp(0.5, 2.0)
        };
        self.body_h = next.clamp(lo, hi);
    }

    /// The load torque at the body state `body`, time `t`, the joints now.
    fn load_at(&mut self, swimmer: &mut Swimmer, body: &[f64], t: f64) -> Result<Vec<f64>> {
        let zeros = vec![0.0; self.alpha.len()];
        let (z, zdot) = swimmer.prescribed_full_state(t, body, &self.alpha, &self.w, &zeros)?;
        let u = swimmer.joint_torques_for_motion(t, &z, &zdot, None)?;
        let peak = u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.report.max_torque = self.report.max_torque.max(peak);
        Ok(u)
    }
}

/// Whether two values of the reference differ beyond round-off.
fn differ(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 + 1e-9 * b.abs()
}
