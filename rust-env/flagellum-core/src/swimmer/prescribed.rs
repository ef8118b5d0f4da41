//! The prescribed-shape motion ("ideal discretized motion", MODEL.md section
//! 3), shared by every drive whose joints are ideal servos: the smoothstep
//! ramp, the one ODE adapter of the body coordinates (with the dissipated and
//! joint energies integrated alongside), and the reconstruction of the full
//! motion and its joint torques.

use super::Swimmer;
use crate::config::Model;
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::waveform::JointReference;

/// The smoothstep S(tau) = 3 tau^2 - 2 tau^3, tau = clamp(dt / h, 0, 1), and
/// its first and second time derivatives: 0 -> 1 over h with zero rate at both
/// ends (angles and rates continuous, so a ramped command never moves the tail
/// without its reaction on the body).
pub fn smoothstep(dt: f64, h: f64) -> (f64, f64, f64) {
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

/// Joint angles, rates and accelerations of one evaluation (N-1 each),
/// allocated once by the drive that owns them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShapeBuffers {
    /// Joint angles alpha (rad).
    pub alpha: Vec<f64>,
    /// Joint rates alphadot (rad/s).
    pub alphadot: Vec<f64>,
    /// Joint accelerations alphaddot (rad/s^2).
    pub alphaddot: Vec<f64>,
}

impl ShapeBuffers {
    /// Zeroed buffers for `n_joints` joints.
    pub fn new(n_joints: usize) -> ShapeBuffers {
        ShapeBuffers {
            alpha: vec![0.0; n_joints],
            alphadot: vec![0.0; n_joints],
            alphaddot: vec![0.0; n_joints],
        }
    }

    /// Writes the shape of `reference` at time `t`.
    pub fn eval<R: JointReference + ?Sized>(&mut self, reference: &R, t: f64) {
        reference.eval(t, &mut self.alpha, &mut self.alphadot, &mut self.alphaddot);
    }
}

/// What prescribes the joints: the shape (angles, rates, accelerations) at any
/// time. Any [`JointReference`] is one (by reference); the drives' ramps
/// between commands are others (they may use scratch storage, hence `&mut`).
pub trait ShapeSource {
    /// Writes the shape at time `t` (s) into `out`.
    fn shape(&mut self, t: f64, out: &mut ShapeBuffers);
}

impl<R: JointReference + ?Sized> ShapeSource for &R {
    fn shape(&mut self, t: f64, out: &mut ShapeBuffers) {
        out.eval(*self, t);
    }
}

/// Number of energy entries [`PrescribedOde`] appends to the body state when
/// it integrates energies: dissipated energy, joint work (J).
pub const ENERGY_SLOTS: usize = 2;

/// The body ODE of a prescribed shape: the joint angles follow `reference`
/// exactly and the body coordinates y = (theta_head, q) (low Re) or (y, ydot)
/// (medium Re) obey the unactuated balances ([`Swimmer::prescribed_rhs`]).
///
/// With `energy` the state has [`ENERGY_SLOTS`] more entries, the energy
/// dissipated in the fluid and the joint work sum_k u_k alphadot_k integrated
/// by the same steps as the motion (J), so an integrator's quadrature gives
/// them at its own order, at every physics step, not from one sample per decision.
pub struct PrescribedOde<'a, S: ShapeSource> {
    /// The robot.
    pub swimmer: &'a mut Swimmer,
    /// What prescribes the joints.
    pub source: S,
    /// Evaluation buffers (the last evaluated shape is left in them).
    pub shape: &'a mut ShapeBuffers,
    /// Integrate the energies in the trailing [`ENERGY_SLOTS`] entries.
    pub energy: bool,
}

impl<S: ShapeSource> OdeSystem for PrescribedOde<'_, S> {
    fn dim(&self) -> usize {
        self.swimmer.body_state_dim() + if self.energy { ENERGY_SLOTS } else { 0 }
    }

    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let m = self.swimmer.body_state_dim();
        self.source.shape(t, self.shape);
        let s = &self.shape;
        let (p_diss, p_joint) = self.swimmer.prescribed_rhs_power(
            t,
            &y[..m],
            &s.alpha,
            &s.alphadot,
            &s.alphaddot,
            &mut dydt[..m],
            self.energy,
        )?;
        if self.energy {
            dydt[m] = p_diss;
            dydt[m + 1] = p_joint;
        }
        Ok(())
    }
}

/// Checks that `reference` drives as many joints as `swimmer` has.
pub fn check_reference<R: JointReference + ?Sized>(swimmer: &Swimmer, reference: &R) -> Result<()> {
    let nj = swimmer.n_joints();
    if reference.n_joints() == nj {
        Ok(())
    } else {
        Err(Error::input(
            "reference",
            format!(
                "gait has {} joint columns, the robot has {nj} joints",
                reference.n_joints()
            ),
        ))
    }
}

/// The full motion of a prescribed-shape state and the joint torques that make
/// it: (z, zdot, u) from the body state `body` and the shape (alpha, alphadot,
/// alphaddot) at time `t`. At medium Re the body accelerations come from the
/// dynamics and the joint accelerations from the shape. Allocates (for
/// reports, not the hot step).
pub fn prescribed_motion(
    sw: &mut Swimmer,
    t: f64,
    body: &[f64],
    a: &[f64],
    ad: &[f64],
    add: &[f64],
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (z, zdot) = sw.prescribed_full_state(t, body, a, ad, add)?;
    let zddot = if sw.model() == Model::MediumRe {
        let n = sw.n_links();
        let mut dbody = vec![0.0; body.len()];
        sw.prescribed_rhs(t, body, a, ad, add, &mut dbody)?;
        let mut zdd = vec![0.0; n + 2];
        let mut acc = 0.0;
        for i in (0..n).rev() {
            zdd[i] = dbody[3] + acc;
            if i > 0 {
                acc -= add[i - 1];
            }
        }
        zdd[n] = dbody[4];
        zdd[n + 1] = dbody[5];
        Some(zdd)
    } else {
        None
    };
    let u = sw.joint_torques_for_motion(t, &z, &zdot, zddot.as_deref())?;
    Ok((z, zdot, u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_is_c1_with_the_right_integrals() {
        let h = 0.4;
        assert_eq!(smoothstep(-0.1, h), (0.0, 0.0, 0.0));
        assert_eq!(smoothstep(0.5, h).0, 1.0);
        // The rate integrates to the step, the acceleration to the rate.
        let n = 4000;
        let (mut s, mut ds) = (0.0, 0.0);
        for i in 0..n {
            let t = (i as f64 + 0.5) * h / n as f64;
            let (_, d, dd) = smoothstep(t, h);
            s += d * h / n as f64;
            ds += dd * h / n as f64;
        }
        assert!((s - 1.0).abs() < 1e-7 && ds.abs() < 1e-9, "{s} {ds}");
        assert_eq!(smoothstep(0.0, h).1, 0.0);
        assert!(smoothstep(h, h).1.abs() < 1e-15);
    }
}
