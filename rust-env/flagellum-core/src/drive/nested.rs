//! The torque-driven joint level under the guidance loops (MODEL.md section 6,
//! thesis Figure 4.11): the joints track the waveform reference, with the
//! commanded phi_t and alpha_w, through sampled joint controllers (PID, PD^mu,
//! PFL) and actuators (torque source, servo, DC motor) — the closed loop of
//! [`crate::joint_control::run_tracking`], advanced one control interval at a time.

use crate::actuator::Actuator;
use crate::config::RobotConfig;
use crate::error::{Error, Result};
use crate::guidance::{GaitCommand, InnerLoop};
use crate::joint_control::{ClosedLoop, ControllerSpec, Sample};
use crate::swimmer::Swimmer;
use crate::waveform::{JointReference, WaveformReference};

/// The waveform reference with a turning offset ramping from `phi0` (rad) at
/// `rate` (rad/s) from `t0` on the joint next to the head, its rate included.
struct Steered<'a> {
    wave: &'a WaveformReference,
    phi0: f64,
    rate: f64,
    t0: f64,
}

impl JointReference for Steered<'_> {
    fn n_joints(&self) -> usize {
        self.wave.n_joints()
    }

    fn period(&self) -> f64 {
        self.wave.period()
    }

    fn eval(&self, t: f64, alpha: &mut [f64], alpha_dot: &mut [f64], alpha_ddot: &mut [f64]) {
        self.wave.eval(t, alpha, alpha_dot, alpha_ddot);
        let last = alpha.len() - 1;
        alpha[last] += self.phi0 + self.rate * (t - self.t0);
        alpha_dot[last] += self.rate;
    }
}

/// Torque-driven joint level: the robot's full dynamics (z or (z, zdot), plus
/// the motor rates where they are state) under a joint controller and an
/// actuator on every actuated joint, sampled at `ts` with zero-order hold.
///
/// Within a control interval phi_t ramps linearly from its previous to its
/// new value (its rate enters the head joint's reference rate, as in
/// [`super::PrescribedLoop`]); a new alpha_w takes effect at the start of the
/// interval (a step of the reference the joint loop then tracks: the plant is
/// physical, so no blending is needed to keep the energy honest).
pub struct TorqueLoop {
    swimmer: Swimmer,
    reference: WaveformReference,
    cl: ClosedLoop,
    t: f64,
    phi: f64,
    last: Sample,
    electrical: f64,
}

impl TorqueLoop {
    /// Builds the robot and its waveform from `cfg` (validated), the joints at
    /// the reference and at rest, the head at (theta_head, q) at t = 0 with
    /// phi_t = `cfg.waveform.phi_t`; `ts` is the controller sample time (s),
    /// the physics step min(ts, `cfg.sim.dt`).
    pub fn new(
        cfg: &RobotConfig,
        spec: &ControllerSpec,
        actuator: Actuator,
        ts: f64,
        theta_head: f64,
        q: [f64; 2],
    ) -> Result<TorqueLoop> {
        let mut swimmer = Swimmer::from_config(cfg)?;
        if !(theta_head.is_finite() && q[0].is_finite() && q[1].is_finite()) {
            return Err(Error::input("start", "initial pose must be finite"));
        }
        let mut wave = cfg.waveform.clone();
        let phi = wave.phi_t;
        wave.phi_t = 0.0;
        let reference = WaveformReference::new(&wave, &swimmer.links().length)?;
        let steered = Steered {
            wave: &reference,
            phi0: phi,
            rate: 0.0,
            t0: 0.0,
        };
        let mut cl = ClosedLoop::new(
            &swimmer, &steered, spec, actuator, ts, cfg.sim.dt, true, theta_head, q,
        )?;
        let last = cl.sample(&mut swimmer, &steered, 0.0)?;
        Ok(TorqueLoop {
            swimmer,
            reference,
            cl,
            t: 0.0,
            phi,
            last,
            electrical: 0.0,
        })
    }

    /// Joint tracking errors alpha_ref - alpha at the latest sample (rad),
    /// index 0 the joint nearest the tail tip.
    pub fn tracking_error(&self) -> &[f64] {
        &self.last.error
    }
}

impl InnerLoop for TorqueLoop {
    fn time(&self) -> f64 {
        self.t
    }

    fn head_pose(&self) -> [f64; 3] {
        self.last.head_pose
    }

    fn period(&self) -> f64 {
        self.reference.period()
    }

    fn n_joints(&self) -> usize {
        self.swimmer.n_joints()
    }

    fn body_length(&self) -> f64 {
        self.swimmer.body_length()
    }

    /// `h` must be a whole number of controller samples.
    fn advance(&mut self, cmd: GaitCommand, h: f64) -> Result<()> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input("h", format!("must be > 0, got {h}")));
        }
        if !(cmd.phi_t.is_finite() && cmd.alpha_w.is_finite()) {
            return Err(Error::Numerical(format!("non-finite gait command {cmd:?}")));
        }
        let ts = self.cl.ts();
        let steps = (h / ts).round().max(1.0);
        if (steps * ts - h).abs() > 1e-9 * h {
            return Err(Error::input(
                "control_dt",
                format!("must be a whole number of joint-controller samples ts = {ts} s, got {h}"),
            ));
        }
        let phi1 = cmd
            .phi_t
            .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        self.reference.set_alpha_w(cmd.alpha_w);
        let t0 = self.t;
        let steered = Steered {
            wave: &self.reference,
            phi0: self.phi,
            rate: (phi1 - self.phi) / h,
            t0,
        };
        let steps = steps as usize;
        for i in 0..steps {
            // Rectangle rule at the samples, as run_tracking's averages.
            self.electrical += self.last.electrical_power * ts;
            self.cl.step(&mut self.swimmer, t0 + i as f64 * ts)?;
            let t = if i + 1 == steps {
                t0 + h
            } else {
                t0 + (i + 1) as f64 * ts
            };
            self.last = self.cl.sample(&mut self.swimmer, &steered, t)?;
        }
        self.t = t0 + h;
        self.phi = phi1;
        Ok(())
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        Ok((self.last.joint_power, self.last.dissipated_power))
    }

    fn electrical_energy(&self) -> Option<f64> {
        self.cl.has_motor().then_some(self.electrical)
    }
}
