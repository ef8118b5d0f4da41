//! Ideal joint servos that move every joint from its angle to a commanded
//! reference along a smoothstep over an interval (prescribed shape).

use crate::config::RobotConfig;
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::swimmer::{PrescribedOde, ShapeBuffers, ShapeSource, Swimmer, smoothstep};

use super::level::{ActionScale, JointLevel, component, copy_joints};
use super::motor::Held;
use super::ode::DriveOde;

/// The joints from `from` at `t0` to `to` at `t0 + h`:
/// `alpha(t) = a0 + (a1 - a0) S(tau)`, `S = 3 tau^2 - 2 tau^3`, `tau = (t - t0) / h`,
/// held at `to` afterwards.
struct Smoothstep<'a> {
    from: &'a [f64],
    to: &'a [f64],
    t0: f64,
    h: f64,
}

impl ShapeSource for Smoothstep<'_> {
    fn shape(&mut self, t: f64, out: &mut ShapeBuffers) {
        let (s, ds, dds) = smoothstep(t - self.t0, self.h);
        for k in 0..out.alpha.len() {
            let d = self.to[k] - self.from[k];
            out.alpha[k] = self.from[k] + d * s;
            out.alphadot[k] = d * ds;
            out.alphaddot[k] = d * dds;
        }
    }
}

/// Ideal joint servos tracking piecewise-smoothstep references: angles, rates
/// and accelerations are continuous except the acceleration at the interval
/// ends, and the rate is zero there, so the reaction on the body is always
/// the one of a consistent motion. The body follows by [`PrescribedOde`],
/// with the dissipated energy and joint work integrated alongside.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct JointServo {
    /// The robot, its state with the energies, the rule and the clock.
    ode: DriveOde,
    /// The current interval: from `angles` at `t0` to `target` at `t0 + h`.
    angles: Vec<f64>,
    target: Vec<f64>,
    t0: f64,
    h: f64,
    shape: ShapeBuffers,
}

impl JointServo {
    /// The robot of `cfg` (built `swimmer`), straight and at rest at t = 0,
    /// integrated by fixed RK4 steps of `sim.dt` (see [`DriveOde::set_stepper`]).
    pub fn new(swimmer: Swimmer, cfg: &RobotConfig) -> Result<JointServo> {
        let nj = swimmer.n_joints();
        let dim = swimmer.body_state_dim();
        Ok(JointServo {
            ode: DriveOde::new(swimmer, dim, 0, cfg.sim.dt)?,
            angles: vec![0.0; nj],
            target: vec![0.0; nj],
            t0: 0.0,
            h: 1.0,
            shape: ShapeBuffers::new(nj),
        })
    }

    /// Starts an interval of `h` s that moves every joint from its angle now to
    /// `target` (rad) along a smoothstep; [`JointServo::run`] then integrates it.
    pub fn begin(&mut self, target: &[f64], h: f64) -> Result<()> {
        if target.len() != self.target.len() {
            return Err(Error::Numerical(format!(
                "joint targets must be {} finite values",
                self.target.len()
            )));
        }
        self.begin_with(h, |k| target[k])
    }

    /// [`JointServo::begin`] with joint k's target `target(k)` (rad).
    fn begin_with(&mut self, h: f64, target: impl Fn(usize) -> f64) -> Result<()> {
        if (0..self.target.len()).any(|k| !target(k).is_finite()) {
            return Err(Error::Numerical(format!(
                "joint targets must be {} finite values",
                self.target.len()
            )));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input("h", format!("must be > 0, got {h}")));
        }
        self.reference_now();
        self.angles.copy_from_slice(&self.shape.alpha);
        for (k, t) in self.target.iter_mut().enumerate() {
            *t = target(k);
        }
        self.t0 = self.ode.t;
        self.h = h;
        Ok(())
    }

    /// Integrates `dt` s of the interval begun last (the joints hold their
    /// target past its end).
    pub fn run(&mut self, dt: f64) -> Result<()> {
        let t = self.ode.t;
        let mut source = Smoothstep {
            from: &self.angles,
            to: &self.target,
            t0: self.t0,
            h: self.h,
        };
        if let Some(motor) = self.ode.motor.as_mut() {
            motor.run(
                &mut self.ode.swimmer,
                &mut source,
                &mut self.ode.state,
                t,
                dt,
            )?;
        } else {
            let mut sys = PrescribedOde {
                swimmer: &mut self.ode.swimmer,
                source,
                shape: &mut self.shape,
                energy: true,
            };
            self.ode
                .stepper
                .advance(&mut sys, t, &mut self.ode.state, dt)?;
        }
        self.ode.t = t + dt;
        if self.ode.state.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite body state at t = {}",
                self.ode.t
            )));
        }
        Ok(())
    }

    /// Joint angles and rates (rad, rad/s) now (the motors' with motor
    /// actuation, else the references').
    pub fn joint_state(&mut self) -> (&[f64], &[f64]) {
        if self.ode.motor.is_some() {
            return self.ode.motor.as_deref().expect("checked").joints();
        }
        self.reference_now()
    }

    /// The references' angles and rates now (into `shape`).
    fn reference_now(&mut self) -> (&[f64], &[f64]) {
        let t = self.ode.t;
        let mut src = Smoothstep {
            from: &self.angles,
            to: &self.target,
            t0: self.t0,
            h: self.h,
        };
        src.shape(t, &mut self.shape);
        (&self.shape.alpha, &self.shape.alphadot)
    }
}

impl JointLevel for JointServo {
    fn ode(&self) -> &DriveOde {
        &self.ode
    }

    fn ode_mut(&mut self) -> &mut DriveOde {
        &mut self.ode
    }

    fn restart(&mut self, theta_head: f64, q: [f64; 2], t0: f64) -> Result<()> {
        self.ode.state.fill(0.0);
        self.ode.state[0] = theta_head;
        self.ode.state[1] = q[0];
        self.ode.state[2] = q[1];
        self.ode.t = t0;
        self.t0 = t0;
        self.angles.fill(0.0);
        self.target.fill(0.0);
        self.shape = ShapeBuffers::new(self.angles.len());
        self.ode.stepper.reset();
        if let Some(m) = self.ode.motor.as_mut() {
            m.restart(&self.angles, t0);
        }
        Ok(())
    }

    /// The joint mode's action: joint k's reference a_k joint_max, reached
    /// along a smoothstep over the decision.
    fn begin_decision(&mut self, action: &[f32], scale: &ActionScale, dt: f64) -> Result<()> {
        self.begin_with(dt, |k| component(action, k) * scale.joint_max)
    }

    fn sub_step(&mut self, h: f64) -> Result<()> {
        self.run(h)
    }

    fn write_joint_state(&mut self, alpha: &mut [f64], rate: &mut [f64]) -> Result<()> {
        copy_joints(self.joint_state(), alpha, rate);
        Ok(())
    }

    fn write_link_poses(&mut self, z: &mut [f64], out: &mut [f64]) -> Result<()> {
        let (theta, q) = (self.ode.state[0], [self.ode.state[1], self.ode.state[2]]);
        self.reference_now();
        let alpha = match self.ode.motor.as_deref() {
            Some(m) => m.joints().0,
            None => &self.shape.alpha,
        };
        self.ode.swimmer.write_z(theta, q, alpha, z);
        self.ode.swimmer.write_link_poses(z, out)
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        let t = self.ode.t;
        let m = self.ode.swimmer.body_state_dim();
        if let Some(motor) = self.ode.motor.as_deref() {
            let (alpha, w) = motor.joints();
            PrescribedOde {
                swimmer: &mut self.ode.swimmer,
                source: Held { alpha, w },
                shape: &mut self.shape,
                energy: true,
            }
            .rhs(t, &self.ode.state, &mut self.ode.deriv)?;
            return Ok((self.ode.deriv[m + 1], self.ode.deriv[m]));
        }
        let mut sys = PrescribedOde {
            swimmer: &mut self.ode.swimmer,
            source: Smoothstep {
                from: &self.angles,
                to: &self.target,
                t0: self.t0,
                h: self.h,
            },
            shape: &mut self.shape,
            energy: true,
        };
        sys.rhs(t, &self.ode.state, &mut self.ode.deriv)?;
        Ok((self.ode.deriv[m + 1], self.ode.deriv[m]))
    }
}
