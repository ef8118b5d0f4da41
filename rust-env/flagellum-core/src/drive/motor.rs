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
//!   angles' fourth difference, so shorter through fast transients) and
//!   extrapolated linearly over the next step (its change over 25 ms is
//!   (body_dt pi / T)^2 / 2 ~ 1e-3 of it beyond linear);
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

use super::motor_block::{LiftedSamples, MAX_BLOCK, SampleModel, ZETA};
use std::sync::Arc;

/// Largest fourth difference of the joint angles over a body step's quarter
/// points (rad) before the step is halved ([`MotorJoints::run`]); it is about
/// the error of the rates the body sees times the quarter step.
const BODY_TOL: f64 = 1e-6;

/// The share of [`BODY_TOL`] the next body step aims at.
const BODY_SAFETY: f64 = 0.8;

/// Longest first body step of an interval whose source changed its command
/// at the start, in samples (3.2 ms): the load is extrapolated linearly from
/// the last step, which the change makes wrong. Over 40 random decisions of the heading mode
/// against 0.4 ms body steps: 1.9e-4 rad without this bound, 1.5e-5 rad with
/// it (`tests/env_motor.rs`).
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

/// Exact-step constants for a piece of length `tau` of the joint ODE
/// `w' = -beta w + f0 + f1 s`: w(tau) = e w0 + p1 f0 + p2 f1,
/// alpha(tau) = alpha0 + p1 w0 + p2 f0 + p3 f1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(super) struct ExpStep {
    pub(super) tau: f64,
    pub(super) e: f64,
    pub(super) p1: f64,
    pub(super) p2: f64,
    pub(super) p3: f64,
}

impl ExpStep {
    pub(super) fn new(beta: f64, tau: f64) -> ExpStep {
        let x = beta * tau;
        // p1 = (1 - e^-x) / beta, p2 = (tau - p1) / beta, p3 = (tau^2 / 2 - p2) / beta,
        // by series for small x (cancellation).
        let (p1, p2, p3) = if x < 1e-3 {
            let t2 = tau * tau;
            (
                tau * (1.0 - x / 2.0 + x * x / 6.0),
                t2 * (0.5 - x / 6.0 + x * x / 24.0),
                t2 * tau * (1.0 / 6.0 - x / 24.0 + x * x / 120.0),
            )
        } else {
            let p1 = -(-x).exp_m1() / beta;
            let p2 = (tau - p1) / beta;
            (p1, p2, (0.5 * tau * tau - p2) / beta)
        };
        ExpStep {
            tau,
            e: (-x).exp(),
            p1,
            p2,
            p3,
        }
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
    /// The next body step (s): from 2 ts after a restart, doubled up to
    /// `body_dt` while the joint rates are smooth on its scale, halved when not.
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
        // load there, which the load's linear extrapolation from the last step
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

    /// The fast loop over `[t, t + dt]`, quarter `i` of the body step: a
    /// controller sample at every sample instant, the exact joint step
    /// between them.
    fn track(&mut self, t: f64, dt: f64, i: usize) {
        let ts = self.cfg.ts;
        let eps = 1e-9 * ts;
        let mut left = dt;
        let mut now = t;
        while left > eps {
            if self.into == 0.0 {
                let tk = self.t_origin + self.samples as f64 * ts;
                // The whole samples strictly inside what is left (n ts < left - eps)
                // as blocks, once the PIDs have a last error.
                let n = (((left - eps) / ts).ceil() as usize).saturating_sub(1);
                if n >= 2 && self.pids[0].linear_state().is_some() {
                    let n = n.min(MAX_BLOCK);
                    self.block(tk, n, t, dt, i);
                    now += n as f64 * ts;
                    left -= n as f64 * ts;
                    self.samples += n as u64;
                    continue;
                }
                self.sample(tk, t, dt, i);
            }
            let mut piece = ts - self.into;
            if piece >= left - eps {
                piece = left;
            }
            let step = if piece == ts {
                self.full
            } else {
                ExpStep::new(self.beta, piece)
            };
            self.step_joints(&step, now);
            now += piece;
            left -= piece;
            self.into += piece;
            if self.into >= ts - eps {
                self.into = 0.0;
                self.samples += 1;
            }
        }
    }

    /// The model of one joint's sample ([`LiftedSamples`]).
    fn sample_model(&self) -> SampleModel {
        let (m, p) = (&self.cfg.dc_motor, &self.pids[0]);
        SampleModel {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
            ts: self.cfg.ts,
            c: self.c,
            j: self.j,
            back_emf: m.k_em * m.gear_ratio,
            resistance: m.resistance,
            rotor_damping: m.damping * m.gear_ratio * m.gear_ratio,
            step: self.full,
        }
    }

    /// `n` whole samples from the sample instant `tk` in the quarter (t0, d,
    /// i): each joint in one linear map where its PID stays inside the
    /// supply, sample by sample where it does not.
    fn block(&mut self, tk: f64, n: usize, t0: f64, d: f64, i: usize) {
        // Taken out for the loop and put back (no reference count traffic on
        // the maps a batch shares).
        let lifted = match self.lifted.take() {
            Some(maps) => maps,
            None => LiftedSamples::shared(&self.sample_model()),
        };
        let (ts, vmax) = (self.cfg.ts, self.cfg.dc_motor.v_max);
        // The reference as a cubic in s = (t - t0) / d, then in the sample index.
        let (s0, delta) = ((tk - t0) / d, ts / d);
        for k in 0..self.alpha.len() {
            let (a, b) = (&self.reference[i], &self.reference[i + 1]);
            let (ya, yb, ma, mb) = (a.alpha[k], b.alpha[k], d * a.alphadot[k], d * b.alphadot[k]);
            let p = [
                ya,
                ma,
                -3.0 * ya - 2.0 * ma + 3.0 * yb - mb,
                2.0 * ya + ma - 2.0 * yb + mb,
            ];
            let value = p[0] + s0 * (p[1] + s0 * (p[2] + s0 * p[3]));
            let slope = p[1] + s0 * (2.0 * p[2] + 3.0 * s0 * p[3]);
            let curve = p[2] + 3.0 * s0 * p[3];
            let [integral, deriv, e_prev] = self.pids[k].linear_state().expect("started");
            let l0 = self.load[k] + self.load_rate[k] * (tk - self.load_t);
            let zeta: [f64; ZETA] = [
                self.alpha[k],
                self.w[k],
                integral,
                deriv,
                e_prev,
                value,
                slope * delta,
                curve * delta * delta,
                p[3] * delta * delta * delta,
                l0,
                self.load_rate[k] * ts,
            ];
            if let Some(out) = lifted.apply(n, &zeta, vmax) {
                let [alpha, w, integral, deriv, e_prev] = out.state;
                self.alpha[k] = alpha;
                self.w[k] = w;
                self.pids[k].set_linear_state([integral, deriv, e_prev], out.last_voltage);
                self.volts[k] = out.last_voltage;
                self.report.electrical_energy += out.energy;
                self.report.losses += out.losses;
                self.report.max_voltage = self.report.max_voltage.max(out.max_voltage);
                continue;
            }
            for j in 0..n {
                let t = tk + j as f64 * ts;
                let basis = hermite_basis(((t - t0) / d).clamp(0.0, 1.0));
                self.sample_joint(k, &basis, d, i);
                let step = self.full;
                let (energy, losses) = self.step_joint(k, &step, t - self.load_t);
                self.report.electrical_energy += energy;
                self.report.losses += losses;
            }
        }
        self.lifted = Some(lifted);
    }

    /// One controller sample at `tk` in the quarter (t0, d, i):
    /// e = alpha_ref - alpha, V = PID(e), held.
    fn sample(&mut self, tk: f64, t0: f64, d: f64, i: usize) {
        let basis = hermite_basis(((tk - t0) / d).clamp(0.0, 1.0));
        for k in 0..self.alpha.len() {
            self.sample_joint(k, &basis, d, i);
        }
    }

    /// Joint `k`'s controller sample with the quarter's Hermite `basis`.
    fn sample_joint(&mut self, k: usize, basis: &[f64; 4], d: f64, i: usize) {
        let (a, b) = (&self.reference[i], &self.reference[i + 1]);
        let r = basis[0] * a.alpha[k]
            + basis[1] * d * a.alphadot[k]
            + basis[2] * b.alpha[k]
            + basis[3] * d * b.alphadot[k];
        let vmax = self.cfg.dc_motor.v_max;
        let pid = &mut self.pids[k];
        let v = pid.step(r - self.alpha[k]);
        self.report.max_voltage = self.report.max_voltage.max(pid.demand().abs());
        self.volts[k] = v.clamp(-vmax, vmax);
    }

    /// Advances the joints by `step.tau` from time `t` under the held voltages.
    fn step_joints(&mut self, step: &ExpStep, t: f64) {
        let dt_load = t - self.load_t;
        for k in 0..self.alpha.len() {
            let (energy, losses) = self.step_joint(k, step, dt_load);
            self.report.electrical_energy += energy;
            self.report.losses += losses;
        }
    }

    /// Joint `k` by `step.tau` under its held voltage, `dt_load` s after the
    /// load's node: (electrical energy, losses) of the piece (J).
    fn step_joint(&mut self, k: usize, step: &ExpStep, dt_load: f64) -> (f64, f64) {
        let m = &self.cfg.dc_motor;
        let back_emf = m.k_em * m.gear_ratio;
        let (r, b_m) = (m.resistance, m.damping * m.gear_ratio * m.gear_ratio);
        // Copper and damping loss rate R I^2 + B w^2 with I = (V - K w) / R.
        let loss = |v: f64, w: f64| {
            let di = v - back_emf * w;
            di * di / r + b_m * w * w
        };
        let v = self.volts[k];
        let rate = self.load_rate[k];
        let u0 = self.load[k] + rate * dt_load;
        let f0 = (self.c * v - u0) / self.j;
        let f1 = -rate / self.j;
        let w0 = self.w[k];
        let da = step.p1 * w0 + step.p2 * f0 + step.p3 * f1;
        let w1 = step.e * w0 + step.p1 * f0 + step.p2 * f1;
        self.w[k] = w1;
        self.alpha[k] += da;
        let energy = v * (v * step.tau - back_emf * da) / r;
        (energy, 0.5 * step.tau * (loss(v, w0) + loss(v, w1)))
    }
}

/// Whether two values of the reference differ beyond round-off.
fn differ(a: f64, b: f64) -> bool {
    (a - b).abs() > 1e-12 + 1e-9 * b.abs()
}

/// The cubic Hermite basis (h00, h10, h01, h11) at `s` in [0, 1]: the joint
/// reference over a quarter of a body step is the cubic through the source's
/// angles and rates at its ends.
fn hermite_basis(s: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Actuator;
    use crate::config::builtin;
    use crate::joint_control::{ClosedLoop, ControllerSpec};
    use crate::waveform::{Discretization, WaveformReference};

    /// The split integration against the thesis loop (the same PID and motor
    /// model, every 0.1 ms sample integrated by 10 RK4 steps of the full
    /// dynamics with the rotor rates as states): 2 s of the 6-link robot's
    /// harmonic beat from rest on the reference, head and joints.
    #[test]
    fn split_integration_matches_the_thesis_loop() {
        let mut cfg = builtin("six_link").unwrap();
        cfg.waveform.discretization = Discretization::Projection;
        cfg.waveform.phi_t = 0.1;
        let mut sw = Swimmer::from_config(&cfg).unwrap();
        let reference = WaveformReference::new(&cfg.waveform, &sw.links().length).unwrap();
        let mut mc = MotorConfig::default();
        if let Ok(v) = std::env::var("BODY_DT") {
            mc.body_dt = v.parse().unwrap();
        }
        let spec: ControllerSpec = mc.pid.into();
        let (theta0, q) = (0.3, [0.1, -0.2]);
        let ts = mc.ts;
        let mut cl = ClosedLoop::new(
            &sw,
            &reference,
            &spec,
            Actuator::DcMotor(mc.dc_motor),
            ts,
            1e-5,
            true,
            theta0,
            q,
        )
        .unwrap();
        let mut fast_sw = Swimmer::from_config(&cfg).unwrap();
        let mut mj = MotorJoints::new(&fast_sw, &mc).unwrap();
        let mut shape = ShapeBuffers::new(sw.n_joints());
        shape.eval(&reference, 0.0);
        mj.restart(&shape.alpha, 0.0);
        let mut state = vec![theta0, q[0], q[1], 0.0, 0.0];
        let mut last = cl.sample(&mut sw, &reference, 0.0).unwrap();
        let (mut electrical, mut worst_pos, mut worst_ang, mut worst_joint) =
            (0.0, 0.0f64, 0.0f64, 0.0f64);
        let (h, per) = (0.05, 500);
        let mut src = &reference;
        for i in 0..40 {
            let t0 = i as f64 * h;
            for k in 0..per {
                electrical += last.electrical_power * ts;
                let t = t0 + k as f64 * ts;
                cl.step(&mut sw, t).unwrap();
                last = cl.sample(&mut sw, &reference, t + ts).unwrap();
            }
            mj.run(&mut fast_sw, &mut src, &mut state, t0, h).unwrap();
            let p = last.head_pose;
            if i % 8 == 0 || i == 39 {
                println!(
                    "t {:.2}: head {:.2e} m {:.2e} rad",
                    t0 + h,
                    (p[1] - state[1]).hypot(p[2] - state[2]),
                    p[0] - state[0]
                );
            }
            worst_ang = worst_ang.max((p[0] - state[0]).abs());
            worst_pos = worst_pos.max((p[1] - state[1]).hypot(p[2] - state[2]));
            for (a, b) in last.alpha.iter().zip(mj.joints().0) {
                worst_joint = worst_joint.max((a - b).abs());
            }
        }
        let tracking = last.error.iter().fold(0.0f64, |a, e| a.max(e.abs()));
        let report = mj.report();
        println!("body steps {}", mj.body_steps());
        println!(
            "split vs thesis loop over 2 s: head {worst_pos:.2e} m, {worst_ang:.2e} rad, joints {worst_joint:.2e} rad \
             (tracking error {tracking:.2e} rad); electrical {:.6} vs {electrical:.6} J",
            report.electrical_energy
        );
        assert!(
            tracking > 1e-4,
            "the loops must track imperfectly to be compared: {tracking}"
        );
        assert!(worst_pos < 1e-5, "head position {worst_pos:e} m");
        assert!(worst_ang < 1e-5, "head angle {worst_ang:e} rad");
        assert!(worst_joint < 1e-5, "joint angles {worst_joint:e} rad");
        // The thesis loop's rectangle rule at the samples against the exact integral.
        assert!((report.electrical_energy / electrical - 1.0).abs() < 1e-2);
    }

    #[test]
    fn exponential_step_constants_match_their_integrals() {
        // w' = -beta w + f0 + f1 s from w0, by fine RK4, against the closed form.
        for &(beta, tau) in &[(440.0, 1e-4), (440.0, 3e-5), (1e-2, 1e-4), (5e3, 2e-3)] {
            let st = ExpStep::new(beta, tau);
            let (w0, f0, f1) = (0.7, -3.0, 250.0);
            let f = |s: f64, y: [f64; 2]| [-beta * y[0] + f0 + f1 * s, y[0]];
            let (mut y, n) = ([w0, 0.0], 20_000);
            let dh = tau / n as f64;
            for i in 0..n {
                let s = i as f64 * dh;
                let k1 = f(s, y);
                let k2 = f(
                    s + dh / 2.0,
                    [y[0] + dh / 2.0 * k1[0], y[1] + dh / 2.0 * k1[1]],
                );
                let k3 = f(
                    s + dh / 2.0,
                    [y[0] + dh / 2.0 * k2[0], y[1] + dh / 2.0 * k2[1]],
                );
                let k4 = f(s + dh, [y[0] + dh * k3[0], y[1] + dh * k3[1]]);
                for j in 0..2 {
                    y[j] += dh / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
                }
            }
            let w = st.e * w0 + st.p1 * f0 + st.p2 * f1;
            let a = st.p1 * w0 + st.p2 * f0 + st.p3 * f1;
            assert!(
                (w - y[0]).abs() < 1e-10 * (1.0 + y[0].abs()),
                "beta {beta}: w {w} vs {}",
                y[0]
            );
            assert!(
                (a - y[1]).abs() < 1e-12 + 1e-9 * y[1].abs(),
                "beta {beta}: alpha {a} vs {}",
                y[1]
            );
        }
    }

    #[test]
    fn bad_motor_config_names_the_field() {
        let field = |c: MotorConfig| match c.validate("motor") {
            Err(Error::InvalidConfig { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let c = MotorConfig {
            ts: 0.0,
            ..MotorConfig::default()
        };
        assert_eq!(field(c), "motor.ts");
        let mut c = MotorConfig::default();
        c.dc_motor.v_max = -1.0;
        assert_eq!(field(c), "motor.dc_motor.v_max");
        let mut c = MotorConfig::default();
        c.pid.kp = -1.0;
        assert_eq!(field(c), "motor.pid.kp");
        let c = MotorConfig {
            body_dt: 1e-5,
            ..MotorConfig::default()
        };
        assert_eq!(field(c), "motor.body_dt");
        let mut c = MotorConfig::default();
        c.dc_motor.rotor_inertia = 0.0;
        c.dc_motor.gear_inertia = 0.0;
        assert_eq!(field(c), "motor.dc_motor.rotor_inertia");
    }
}
