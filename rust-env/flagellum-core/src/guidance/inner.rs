//! The joint level under the guidance loops: something that takes the gait
//! command (phi_t, alpha_w) and moves the robot. [`PrescribedLoop`] is the
//! prescribed-shape mode (ideal joint servos); a torque-driven joint loop
//! (actuators and joint controllers) plugs in through the same trait.

use crate::config::RobotConfig;
use crate::error::{Error, Result};
use crate::integrate::{OdeSystem, Rk4};
use crate::swimmer::Swimmer;
use crate::waveform::{JointReference, WaveShape, WaveformReference};

/// What the guidance loops ask of the joint level.
#[derive(Debug, Clone, Copy, PartialEq)]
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
/// actuators inside [`InnerLoop::advance`]; [`super::follow_with`] then drives it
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

/// Prescribed-shape joint level: the joints follow the discretized waveform
/// exactly [4.13/4.16] with phi_t added to the joint next to the head; the
/// body coordinates obey the unactuated balances (RK4, step `sim.dt`).
///
/// Within a control interval the command moves from its previous to its new
/// value along a smoothstep s = S((t - t0) / h), S = 3 tau^2 - 2 tau^3, with
/// consistent joint rates and accelerations: phi_t = phi0 + s (phi1 - phi0)
/// (its rate and acceleration enter the head joint's), and a change of alpha_w
/// blends the joint angles of the old and the new wave,
/// alpha = (1 - s) A(t; alpha_w0) + s A(t; alpha_w1), whose rate includes
/// s' (A1 - A0). A jump of the shape without its rate would move the tail
/// without any reaction on the body and could propel the robot for free; a
/// linear ramp (s' = 1/h) would still make the joint rates jump at the
/// interval's ends, an impulse the medium-Re body dynamics (velocities as
/// states) would miss, so the smoothstep keeps the rates continuous.
#[derive(Debug, Clone)]
pub struct PrescribedLoop {
    swimmer: Swimmer,
    /// phi_t and alpha_w of the config, restored by [`PrescribedLoop::restart`].
    initial: GaitCommand,
    reference: WaveformReference,
    /// The reference at the previous alpha_w (for blending a change).
    previous: WaveformReference,
    body: Vec<f64>,
    rk4: Rk4,
    dt: f64,
    t: f64,
    phi: f64,
    alpha: Vec<f64>,
    alphadot: Vec<f64>,
    alphaddot: Vec<f64>,
    blend: [Vec<f64>; 3],
}

/// The body ODE over one control interval starting at `t0` of length `h`:
/// phi_t moves from `phi0` by `rate * h` along the smoothstep; with `previous` set the shape
/// blends from it into `reference`.
struct RampedSystem<'a> {
    swimmer: &'a mut Swimmer,
    reference: &'a WaveformReference,
    previous: Option<&'a WaveformReference>,
    t0: f64,
    h: f64,
    phi0: f64,
    rate: f64,
    alpha: &'a mut [f64],
    alphadot: &'a mut [f64],
    alphaddot: &'a mut [f64],
    blend: &'a mut [Vec<f64>; 3],
}

impl RampedSystem<'_> {
    fn shape(&mut self, t: f64) {
        self.reference
            .eval(t, self.alpha, self.alphadot, self.alphaddot);
        let (s, ds, dds) = smoothstep(t - self.t0, self.h);
        if let Some(prev) = self.previous {
            let [b, bd, bdd] = self.blend;
            prev.eval(t, b, bd, bdd);
            for k in 0..self.alpha.len() {
                let (a1, ad1, add1) = (self.alpha[k], self.alphadot[k], self.alphaddot[k]);
                self.alpha[k] = (1.0 - s) * b[k] + s * a1;
                self.alphadot[k] = (1.0 - s) * bd[k] + s * ad1 + ds * (a1 - b[k]);
                self.alphaddot[k] =
                    (1.0 - s) * bdd[k] + s * add1 + 2.0 * ds * (ad1 - bd[k]) + dds * (a1 - b[k]);
            }
        }
        let last = self.alpha.len() - 1;
        self.alpha[last] += self.phi0 + self.rate * self.h * s;
        self.alphadot[last] += self.rate * self.h * ds;
        self.alphaddot[last] += self.rate * self.h * dds;
    }
}

/// The smoothstep S(tau) = 3 tau^2 - 2 tau^3, tau = clamp(dt / h, 0, 1), and
/// its first and second time derivatives: 0 -> 1 over h with zero rate at both ends.
pub(crate) fn smoothstep(dt: f64, h: f64) -> (f64, f64, f64) {
    let tau = (dt / h).clamp(0.0, 1.0);
    (
        tau * tau * (3.0 - 2.0 * tau),
        6.0 * tau * (1.0 - tau) / h,
        if dt < 0.0 || dt > h {
            0.0
        } else {
            (6.0 - 12.0 * tau) / (h * h)
        },
    )
}

impl OdeSystem for RampedSystem<'_> {
    fn dim(&self) -> usize {
        self.swimmer.body_state_dim()
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        self.shape(t);
        self.swimmer
            .prescribed_rhs(t, y, self.alpha, self.alphadot, self.alphaddot, dydt)
    }
}

impl PrescribedLoop {
    /// Builds the robot and its waveform from `cfg` (validated), starting at
    /// rest in pose (theta_head, q) at t = 0 with phi_t = `cfg.waveform.phi_t`.
    pub fn new(cfg: &RobotConfig, theta_head: f64, q: [f64; 2]) -> Result<PrescribedLoop> {
        let mut lp = PrescribedLoop::with_swimmer(Swimmer::from_config(cfg)?, cfg)?;
        lp.restart(theta_head, q, 0.0)?;
        Ok(lp)
    }

    /// Builds the loop on an already built `swimmer` (its flow field, e.g. a
    /// cardiovascular flow table, is kept as is) with the waveform and RK4 step
    /// of `cfg`, at rest in the pose (0, [0, 0]) at t = 0; see [`PrescribedLoop::restart`].
    pub fn with_swimmer(swimmer: Swimmer, cfg: &RobotConfig) -> Result<PrescribedLoop> {
        let mut wave = cfg.waveform.clone();
        let phi = wave.phi_t;
        wave.phi_t = 0.0;
        let reference = WaveformReference::new(&wave, &swimmer.links().length)?;
        let previous = reference.clone();
        let body = vec![0.0; swimmer.body_state_dim()];
        let nj = swimmer.n_joints();
        Ok(PrescribedLoop {
            initial: GaitCommand {
                phi_t: phi,
                alpha_w: reference.alpha_w(),
            },
            rk4: Rk4::new(body.len()),
            body,
            swimmer,
            reference,
            previous,
            dt: cfg.sim.dt,
            t: 0.0,
            phi,
            alpha: vec![0.0; nj],
            alphadot: vec![0.0; nj],
            alphaddot: vec![0.0; nj],
            blend: [vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]],
        })
    }

    /// Starts over at time `t0` (s) with the head in pose (theta_head, q), the
    /// body at rest (medium Re) and the config's phi_t and alpha_w; the shape
    /// is the waveform's at `t0`, so a nonzero `t0` starts mid-beat.
    pub fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        if !(theta_head.is_finite() && q[0].is_finite() && q[1].is_finite() && t0.is_finite()) {
            return Err(Error::input(
                "start",
                "initial pose and time must be finite",
            ));
        }
        self.body.fill(0.0);
        self.body[0] = theta_head;
        self.body[1] = q[0];
        self.body[2] = q[1];
        self.t = t0;
        self.phi = self.initial.phi_t;
        self.reference.set_alpha_w(self.initial.alpha_w);
        self.previous.set_alpha_w(self.initial.alpha_w);
        Ok(())
    }

    /// The robot (geometry, fluid, flow).
    pub fn swimmer(&self) -> &Swimmer {
        &self.swimmer
    }

    /// Joint angles and rates (rad, rad/s) now, tail joint first.
    pub fn joint_state(&mut self) -> (&[f64], &[f64]) {
        let t = self.t;
        self.system(0.0, 1.0, false).shape(t);
        (&self.alpha, &self.alphadot)
    }

    /// Generalized coordinates z (link angles, head position) now.
    pub fn coordinates(&mut self) -> Result<Vec<f64>> {
        let t = self.t;
        self.system(0.0, 1.0, false).shape(t);
        self.swimmer
            .pose_to_z(self.body[0], [self.body[1], self.body[2]], &self.alpha)
    }

    /// The waveform's shape.
    pub fn shape(&self) -> WaveShape {
        self.reference.wave().shape()
    }

    /// Current phi_t (rad) and alpha_w.
    pub fn command(&self) -> GaitCommand {
        GaitCommand {
            phi_t: self.phi,
            alpha_w: self.reference.alpha_w(),
        }
    }

    fn system(&mut self, rate: f64, h: f64, blend: bool) -> RampedSystem<'_> {
        RampedSystem {
            swimmer: &mut self.swimmer,
            reference: &self.reference,
            previous: if blend { Some(&self.previous) } else { None },
            t0: self.t,
            h,
            phi0: self.phi,
            rate,
            alpha: &mut self.alpha,
            alphadot: &mut self.alphadot,
            alphaddot: &mut self.alphaddot,
            blend: &mut self.blend,
        }
    }
}

impl InnerLoop for PrescribedLoop {
    fn time(&self) -> f64 {
        self.t
    }

    fn head_pose(&self) -> [f64; 3] {
        [self.body[0], self.body[1], self.body[2]]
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

    fn advance(&mut self, cmd: GaitCommand, h: f64) -> Result<()> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input("h", format!("must be > 0, got {h}")));
        }
        if !(cmd.phi_t.is_finite() && cmd.alpha_w.is_finite()) {
            return Err(Error::Numerical(format!("non-finite gait command {cmd:?}")));
        }
        let phi1 = cmd
            .phi_t
            .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        let alpha0 = self.reference.alpha_w();
        self.previous.set_alpha_w(alpha0);
        self.reference.set_alpha_w(cmd.alpha_w);
        let blend = self.reference.wave().shape() == WaveShape::Fractional
            && self.reference.alpha_w() != alpha0;
        let steps = (h / self.dt).ceil().max(1.0) as usize;
        let step = h / steps as f64;
        let rate = (phi1 - self.phi) / h;
        let mut body = std::mem::take(&mut self.body);
        let mut rk4 = std::mem::replace(&mut self.rk4, Rk4::new(0));
        let t0 = self.t;
        let res = {
            let mut sys = self.system(rate, h, blend);
            rk4.integrate(&mut sys, t0, &mut body, step, steps)
        };
        self.body = body;
        self.rk4 = rk4;
        res?;
        self.t = t0 + h;
        self.phi = phi1;
        if self.body.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite body state at t = {}",
                self.t
            )));
        }
        Ok(())
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        let t = self.t;
        self.system(0.0, 1.0, false).shape(t);
        prescribed_power(
            &mut self.swimmer,
            t,
            &self.body,
            &self.alpha,
            &self.alphadot,
            &self.alphaddot,
        )
    }
}

/// (Total joint power, fluid dissipation) (W) of a prescribed-shape state:
/// body state `body`, shape (alpha, alphadot, alphaddot) at time `t`, with the
/// joint torques that make the motion happen ([`crate::sim`]'s reconstruction).
pub(crate) fn prescribed_power(
    sw: &mut Swimmer,
    t: f64,
    body: &[f64],
    a: &[f64],
    ad: &[f64],
    add: &[f64],
) -> Result<(f64, f64)> {
    let (z, zdot, u) = crate::sim::prescribed_motion(sw, t, body, a, ad, add)?;
    let p = sw.power(t, &z, &zdot, &u)?;
    Ok((p.joint.iter().sum(), p.dissipated))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::builtin;
    use crate::sim::{RunOptions, run_prescribed};
    use crate::waveform::Discretization;

    fn robot() -> RobotConfig {
        let mut r = builtin("six_link").unwrap();
        r.waveform.discretization = Discretization::Projection;
        r.waveform.phi_t = 0.1;
        r
    }

    #[test]
    fn constant_command_matches_the_engines_prescribed_run() {
        // Same RK4 step (1 ms), same reference: the same head pose after 2 periods.
        let cfg = robot();
        let mut lp = PrescribedLoop::new(&cfg, 0.3, [0.1, -0.2]).unwrap();
        assert_eq!(lp.command().phi_t, 0.1);
        for _ in 0..80 {
            lp.advance(lp.command(), 0.05).unwrap();
        }
        assert!((lp.time() - 4.0).abs() < 1e-12);
        let mut sw = Swimmer::from_config(&cfg).unwrap();
        let reference = WaveformReference::new(&cfg.waveform, &sw.links().length).unwrap();
        let opts = RunOptions {
            periods: 2.0,
            transient_periods: 0.0,
            theta0: 0.3,
            ..Default::default()
        };
        let (traj, _) = run_prescribed(&mut sw, &reference, &opts).unwrap();
        let end = traj.head_pose.last().unwrap();
        let p = lp.head_pose();
        assert!((p[0] - end[0]).abs() < 1e-10, "{p:?} {end:?}");
        // run_prescribed starts the head at the origin.
        assert!((p[1] - 0.1 - end[1]).abs() < 1e-10 && (p[2] + 0.2 - end[2]).abs() < 1e-10);
        // Low Re: joint power equals fluid dissipation at any instant.
        let (pj, pd) = lp.power().unwrap();
        assert!(pj > 0.0 && (pj - pd).abs() < 1e-10 * pd);
    }

    #[test]
    fn ramps_phi_t_and_rejects_bad_steps() {
        let mut lp = PrescribedLoop::new(&robot(), 0.0, [0.0, 0.0]).unwrap();
        let cmd = GaitCommand {
            phi_t: -0.2,
            alpha_w: 0.5,
        };
        lp.advance(cmd, 0.05).unwrap();
        assert_eq!(lp.command().phi_t, -0.2);
        assert!(lp.advance(cmd, 0.0).is_err());
        let bad = GaitCommand {
            phi_t: f64::NAN,
            alpha_w: 0.5,
        };
        assert!(matches!(lp.advance(bad, 0.05), Err(Error::Numerical(_))));
        assert!(PrescribedLoop::new(&robot(), f64::INFINITY, [0.0, 0.0]).is_err());
    }
}
