//! The prescribed waveform drive: the joints follow the discretized waveform
//! exactly (ideal servos) under a gait command (phi_t, alpha_w) that moves
//! along a smoothstep from one command to the next.

use crate::config::RobotConfig;
use crate::error::{Error, Result};
use crate::guidance::{GaitCommand, InnerLoop};
use crate::integrate::OdeSystem;
use crate::swimmer::{PrescribedOde, ShapeBuffers, ShapeSource, Swimmer, smoothstep};
use crate::waveform::{JointReference, WaveShape, WaveformReference};

use super::level::{ActionScale, JointLevel, component, copy_joints};
use super::motor::Held;
use super::ode::DriveOde;
use crate::fluid::Flow;

/// A command ramp: from (phi0, the previous wave) at `t0` to (phi1, the
/// current wave) at `t0 + h`, along the smoothstep.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Ramp {
    t0: f64,
    h: f64,
    phi0: f64,
    phi1: f64,
    /// The wave changed (alpha_w): blend the previous one into the current.
    blend: bool,
}

/// The shape under a [`Ramp`]: phi_t = phi0 + s (phi1 - phi0) with its rate
/// and acceleration on the joint next to the head, and for a change of
/// alpha_w alpha = (1 - s) A(t; alpha_w0) + s A(t; alpha_w1), whose rate
/// includes s' (A1 - A0) and whose acceleration 2 s' (A1' - A0') + s'' (A1 - A0).
///
/// `out` is always the loop's `shape` buffer, which holds the shape at
/// `shape_t` (NaN if none): a stage at that time (RK4's two middle stages,
/// the step's end and the next step's start, Dormand-Prince's last two)
/// reuses it.
struct Ramped<'a> {
    reference: &'a WaveformReference,
    previous: &'a WaveformReference,
    scratch: &'a mut ShapeBuffers,
    ramp: Ramp,
    shape_t: &'a mut f64,
}

impl ShapeSource for Ramped<'_> {
    fn shape(&mut self, t: f64, out: &mut ShapeBuffers) {
        if t == *self.shape_t {
            return;
        }
        *self.shape_t = t;
        let r = self.ramp;
        let (s, ds, dds) = smoothstep(t - r.t0, r.h);
        if r.blend && s < 1.0 {
            // Both waves at once (they share the phase's trig).
            let b = &mut *self.scratch;
            self.reference.eval_pair(
                self.previous,
                t,
                [&mut out.alpha, &mut out.alphadot, &mut out.alphaddot],
                [&mut b.alpha, &mut b.alphadot, &mut b.alphaddot],
            );
            for k in 0..out.alpha.len() {
                let (a1, ad1, add1) = (out.alpha[k], out.alphadot[k], out.alphaddot[k]);
                let (a0, ad0, add0) = (b.alpha[k], b.alphadot[k], b.alphaddot[k]);
                out.alpha[k] = (1.0 - s) * a0 + s * a1;
                out.alphadot[k] = (1.0 - s) * ad0 + s * ad1 + ds * (a1 - a0);
                out.alphaddot[k] =
                    (1.0 - s) * add0 + s * add1 + 2.0 * ds * (ad1 - ad0) + dds * (a1 - a0);
            }
        } else {
            out.eval(self.reference, t);
        }
        let last = out.alpha.len() - 1;
        let dphi = r.phi1 - r.phi0;
        out.alpha[last] += r.phi0 + dphi * s;
        out.alphadot[last] += dphi * ds;
        out.alphaddot[last] += dphi * dds;
    }
}

/// Prescribed-shape joint level: the joints follow the discretized waveform
/// exactly [4.13/4.16] with phi_t added to the joint next to the head; the
/// body coordinates obey the unactuated balances ([`PrescribedOde`]), with the
/// dissipated energy and the joint work integrated alongside.
///
/// A command is reached along a smoothstep s = S((t - t0) / h), S = 3 tau^2 -
/// 2 tau^3, over its ramp ([`PrescribedLoop::begin`]): phi_t and the wave
/// (blended from the old alpha_w to the new) with consistent joint rates and
/// accelerations. A jump of the shape without its rate would move the tail
/// without any reaction on the body and could propel the robot for free; a
/// linear ramp would still make the joint rates jump at the ramp's ends, an
/// impulse the medium-Re body dynamics (velocities as states) would miss.
///
/// Integration: fixed RK4 with step `sim.dt` by default; the path tasks set
/// their accuracy-controlled rule ([`DriveOde::set_stepper`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PrescribedLoop {
    ode: DriveOde,
    /// phi_t and alpha_w of the config, restored by [`PrescribedLoop::restart`].
    initial: GaitCommand,
    reference: WaveformReference,
    /// The wave at the ramp's starting alpha_w.
    previous: WaveformReference,
    ramp: Ramp,
    shape: ShapeBuffers,
    scratch: ShapeBuffers,
    /// The body ODE's derivative now is the one the last run ended on (no
    /// restart, flow change or discontinuous command since), so an adaptive
    /// step may reuse it.
    continuous: bool,
    /// The time (s) of the shape in `shape` under the current ramp (NaN if
    /// none; see [`Ramped`]). A run's last stage is at its end, so the poses
    /// and the observation after it need no evaluation of their own.
    shape_t: f64,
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
        let dim = swimmer.body_state_dim();
        let nj = swimmer.n_joints();
        Ok(PrescribedLoop {
            initial: GaitCommand {
                phi_t: phi,
                alpha_w: reference.alpha_w(),
            },
            ode: DriveOde::new(swimmer, dim, 0, cfg.sim.dt)?,
            reference,
            previous,
            ramp: Ramp {
                t0: 0.0,
                h: 1.0,
                phi0: phi,
                phi1: phi,
                blend: false,
            },
            shape: ShapeBuffers::new(nj),
            scratch: ShapeBuffers::new(nj),
            continuous: false,
            shape_t: f64::NAN,
        })
    }

    /// Evaluates the fitting discretization from a table over one beat
    /// ([`WaveformReference::tabulated`]); no change for projection.
    pub fn tabulate(&mut self) {
        self.reference = self.reference.clone().tabulated();
        self.previous = self.reference.clone();
        self.shape_t = f64::NAN;
    }

    /// Starts over at time `t0` (s) with the head in pose (theta_head, q), the
    /// body at rest (medium Re), the energies at zero and the config's phi_t
    /// and alpha_w; the shape is the waveform's at `t0`, so a nonzero `t0`
    /// starts mid-beat.
    pub fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        if !(theta_head.is_finite() && q[0].is_finite() && q[1].is_finite() && t0.is_finite()) {
            return Err(Error::input(
                "start",
                "initial pose and time must be finite",
            ));
        }
        self.ode.state.fill(0.0);
        self.ode.state[0] = theta_head;
        self.ode.state[1] = q[0];
        self.ode.state[2] = q[1];
        self.ode.t = t0;
        let phi = self.initial.phi_t;
        self.ramp = Ramp {
            t0,
            h: 1.0,
            phi0: phi,
            phi1: phi,
            blend: false,
        };
        self.reference.set_alpha_w(self.initial.alpha_w);
        self.previous.set_alpha_w(self.initial.alpha_w);
        self.ode.stepper.reset();
        self.continuous = false;
        self.shape_t = f64::NAN;
        if self.ode.motor.is_some() {
            self.update_shape();
            let alpha0 = self.shape.alpha.clone();
            if let Some(m) = self.ode.motor.as_mut() {
                m.restart(&alpha0, t0);
            }
        }
        Ok(())
    }

    /// Starts a ramp from the command in force now to `cmd` over `h` s (phi_t
    /// clamped to +-pi/2, alpha_w to [0, 1]); [`PrescribedLoop::run`] then
    /// integrates it (past its end the command holds). Call it when the
    /// previous ramp has ended.
    pub fn begin(&mut self, cmd: GaitCommand, h: f64) -> Result<()> {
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
        // A ramp begun where the last one has ended starts on its shape and
        // rates (the smoothstep's rate is zero at both ends); its second
        // derivative jumps, which only the medium-Re dynamics sees.
        let r = self.ramp;
        let settled = self.ode.t - r.t0 >= r.h * (1.0 - 1e-9);
        self.continuous &= settled && self.ode.swimmer.model() == crate::config::Model::LowRe;
        self.shape_t = f64::NAN;
        self.ramp = Ramp {
            t0: self.ode.t,
            h,
            phi0: self.ramp.phi1,
            phi1,
            blend,
        };
        Ok(())
    }

    /// Integrates `dt` s of the ramp begun last.
    pub fn run(&mut self, dt: f64) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input("dt", format!("must be > 0, got {dt}")));
        }
        let t0 = self.ode.t;
        if let Some(motor) = self.ode.motor.as_mut() {
            // The source writes into the motors' own buffer: a cache of its own.
            let mut cached = f64::NAN;
            let mut source = Ramped {
                reference: &self.reference,
                previous: &self.previous,
                scratch: &mut self.scratch,
                ramp: self.ramp,
                shape_t: &mut cached,
            };
            motor.run(
                &mut self.ode.swimmer,
                &mut source,
                &mut self.ode.state,
                t0,
                dt,
            )?;
            self.ode.t = t0 + dt;
            self.shape_t = f64::NAN;
            return Ok(());
        }
        let mut sys = PrescribedOde {
            swimmer: &mut self.ode.swimmer,
            source: Ramped {
                reference: &self.reference,
                previous: &self.previous,
                scratch: &mut self.scratch,
                ramp: self.ramp,
                shape_t: &mut self.shape_t,
            },
            shape: &mut self.shape,
            energy: true,
        };
        let res = if self.continuous {
            self.ode
                .stepper
                .advance_continued(&mut sys, t0, &mut self.ode.state, dt)
        } else {
            self.ode
                .stepper
                .advance(&mut sys, t0, &mut self.ode.state, dt)
        };
        self.continuous = res.is_ok();
        res?;
        self.ode.t = t0 + dt;
        if self.ode.state.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite body state at t = {}",
                self.ode.t
            )));
        }
        Ok(())
    }

    fn source(&mut self) -> (Ramped<'_>, &mut ShapeBuffers, &mut Swimmer) {
        (
            Ramped {
                reference: &self.reference,
                previous: &self.previous,
                scratch: &mut self.scratch,
                ramp: self.ramp,
                shape_t: &mut self.shape_t,
            },
            &mut self.shape,
            &mut self.ode.swimmer,
        )
    }

    /// Evaluates the shape now into `shape` (unless it holds it already).
    fn update_shape(&mut self) {
        let t = self.ode.t;
        let (mut src, shape, _) = self.source();
        src.shape(t, shape);
    }

    /// Joint angles and rates (rad, rad/s) now, tail joint first (the
    /// motors' with motor actuation, else the reference's).
    pub fn joint_state(&mut self) -> (&[f64], &[f64]) {
        if self.ode.motor.is_some() {
            return self.ode.motor.as_deref().expect("checked").joints();
        }
        self.update_shape();
        (&self.shape.alpha, &self.shape.alphadot)
    }

    /// Generalized coordinates z (link angles, head position) now.
    pub fn coordinates(&mut self) -> Result<Vec<f64>> {
        let (a, _) = self.joint_state();
        let a = a.to_vec();
        let s = &self.ode.state;
        self.ode.swimmer.pose_to_z(s[0], [s[1], s[2]], &a)
    }

    /// The waveform's shape.
    pub fn shape(&self) -> WaveShape {
        self.reference.wave().shape()
    }

    /// phi_t (rad) now and the alpha_w of the current command.
    pub fn command(&self) -> GaitCommand {
        let r = self.ramp;
        let (s, _, _) = smoothstep(self.ode.t - r.t0, r.h);
        GaitCommand {
            phi_t: if s >= 1.0 {
                r.phi1
            } else {
                r.phi0 + s * (r.phi1 - r.phi0)
            },
            alpha_w: self.reference.alpha_w(),
        }
    }
}

impl InnerLoop for PrescribedLoop {
    fn time(&self) -> f64 {
        self.ode.t
    }

    fn head_pose(&self) -> [f64; 3] {
        [self.ode.state[0], self.ode.state[1], self.ode.state[2]]
    }

    fn period(&self) -> f64 {
        self.reference.period()
    }

    fn n_joints(&self) -> usize {
        self.ode.swimmer.n_joints()
    }

    fn body_length(&self) -> f64 {
        self.ode.swimmer.body_length()
    }

    fn advance(&mut self, cmd: GaitCommand, h: f64) -> Result<()> {
        self.begin(cmd, h)?;
        self.run(h)
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        let t = self.ode.t;
        if let Some(m) = self.ode.motor.as_deref() {
            let (alpha, w) = m.joints();
            let res = PrescribedOde {
                swimmer: &mut self.ode.swimmer,
                source: Held { alpha, w },
                shape: &mut self.scratch,
                energy: true,
            }
            .rhs(t, &self.ode.state, &mut self.ode.deriv);
            self.shape_t = f64::NAN;
            let k = self.ode.swimmer.body_state_dim();
            return res.map(|_| (self.ode.deriv[k + 1], self.ode.deriv[k]));
        }
        let state = std::mem::take(&mut self.ode.state);
        let mut deriv = std::mem::take(&mut self.ode.deriv);
        let (src, shape, swimmer) = self.source();
        let res = PrescribedOde {
            swimmer,
            source: src,
            shape,
            energy: true,
        }
        .rhs(t, &state, &mut deriv);
        let m = self.ode.swimmer.body_state_dim();
        let out = (deriv[m + 1], deriv[m]);
        self.ode.state = state;
        self.ode.deriv = deriv;
        res.map(|_| out)
    }
}

impl JointLevel for PrescribedLoop {
    fn ode(&self) -> &DriveOde {
        &self.ode
    }

    fn ode_mut(&mut self) -> &mut DriveOde {
        &mut self.ode
    }

    fn set_flow(&mut self, flow: Flow) {
        self.ode.swimmer.set_flow(flow);
        self.continuous = false;
    }

    fn snap_time(&mut self, t: f64) {
        if self.shape_t == self.ode.t && (t - self.ode.t).abs() <= 1e-12 * t.abs().max(1.0) {
            // A snap by round-off: the shape held is the one now, to the same round-off.
            self.shape_t = t;
        }
        self.ode.t = t;
    }

    fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        PrescribedLoop::restart(self, theta_head, q, t0)
    }

    /// The waveform mode's action: alpha_w = (a_0 + 1) / 2, phi_t = a_1 phi_max.
    fn begin_decision(&mut self, action: &[f32], scale: &ActionScale, dt: f64) -> Result<()> {
        let cmd = GaitCommand {
            alpha_w: 0.5 * (component(action, 0) + 1.0),
            phi_t: component(action, 1) * scale.phi_max,
        };
        self.begin(cmd, dt)
    }

    fn sub_step(&mut self, h: f64) -> Result<()> {
        self.run(h)
    }

    fn write_joint_state(&mut self, alpha: &mut [f64], rate: &mut [f64]) -> Result<()> {
        copy_joints(self.joint_state(), alpha, rate);
        Ok(())
    }

    fn write_link_poses(&mut self, z: &mut [f64], out: &mut [f64]) -> Result<()> {
        self.update_shape();
        let (theta, q) = (self.ode.state[0], [self.ode.state[1], self.ode.state[2]]);
        let alpha = match self.ode.motor.as_deref() {
            Some(m) => m.joints().0,
            None => &self.shape.alpha,
        };
        let sw = &mut self.ode.swimmer;
        sw.write_z(theta, q, alpha, z);
        sw.write_link_poses(z, out)
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        InnerLoop::power(self)
    }

    fn command(&self) -> Option<GaitCommand> {
        Some(PrescribedLoop::command(self))
    }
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
        assert!((InnerLoop::time(&lp) - 4.0).abs() < 1e-12);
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
        let p = InnerLoop::head_pose(&lp);
        assert!((p[0] - end[0]).abs() < 1e-10, "{p:?} {end:?}");
        // run_prescribed starts the head at the origin.
        assert!((p[1] - 0.1 - end[1]).abs() < 1e-10 && (p[2] + 0.2 - end[2]).abs() < 1e-10);
        // Low Re: joint power equals fluid dissipation at any instant.
        let (pj, pd) = InnerLoop::power(&mut lp).unwrap();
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

    /// The shape the loop holds (reused from its last stage) is the one a
    /// fresh evaluation gives, through ramps that change alpha_w and phi_t,
    /// clock snaps and a restart.
    #[test]
    fn the_shape_held_is_the_one_now() {
        let mut cfg = robot();
        cfg.waveform.shape = WaveShape::Fractional;
        let mut lp = PrescribedLoop::new(&cfg, 0.0, [0.0, 0.0]).unwrap();
        let mut fresh = ShapeBuffers::new(lp.n_joints());
        let mut check = |lp: &mut PrescribedLoop| {
            let t = InnerLoop::time(&*lp);
            let mut none = f64::NAN;
            let mut scratch = ShapeBuffers::new(lp.n_joints());
            Ramped {
                reference: &lp.reference,
                previous: &lp.previous,
                scratch: &mut scratch,
                ramp: lp.ramp,
                shape_t: &mut none,
            }
            .shape(t, &mut fresh);
            let (a, ad) = lp.joint_state();
            assert_eq!((a, ad), (&fresh.alpha[..], &fresh.alphadot[..]), "t = {t}");
        };
        for k in 0..6 {
            let cmd = GaitCommand {
                phi_t: 0.1 * k as f64 - 0.2,
                alpha_w: 0.2 + 0.1 * k as f64,
            };
            lp.begin(cmd, 0.1).unwrap();
            check(&mut lp);
            lp.run(0.05).unwrap();
            check(&mut lp);
            lp.snap_time(InnerLoop::time(&lp) + 1e-3);
            check(&mut lp);
            lp.run(0.01).unwrap();
            let t = InnerLoop::time(&lp);
            lp.snap_time(t * (1.0 + f64::EPSILON));
            let (a, _) = lp.joint_state();
            let a0 = a.to_vec();
            lp.snap_time(t);
            let (a, _) = lp.joint_state();
            assert!(a0.iter().zip(a).all(|(x, y)| (x - y).abs() < 1e-12));
            lp.run(0.05).unwrap();
            check(&mut lp);
        }
        lp.restart(0.0, [0.0, 0.0], 0.3).unwrap();
        check(&mut lp);
    }
}
