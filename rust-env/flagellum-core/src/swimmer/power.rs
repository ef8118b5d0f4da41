//! The power budget of a swimmer (MODEL.md section 3): the power dissipated
//! in the fluid, the joints' mechanical power and the dampers' dissipation.

use nalgebra::Vector2;

use super::{Swimmer, check_len};
use crate::error::Result;

/// Instantaneous power budget of a swimmer (W).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PowerReport {
    /// Mechanical power per joint, u_k alphadot_k (W).
    pub joint: Vec<f64>,
    /// Power dissipated by the viscous (resistive) fluid forces, >= 0 (W).
    pub dissipated: f64,
    /// Power dissipated in the joint dampers, sum B_k alphadot_k^2 (W).
    pub damper: f64,
}

impl Swimmer {
    /// (Power dissipated in the fluid, total joint power sum_k u_k alphadot_k)
    /// in W at (z, zdot) under actuator torques `u`, as [`Swimmer::power`]
    /// without allocating (the per-joint split and the dampers are not reported).
    pub fn power_totals(&mut self, t: f64, z: &[f64], zdot: &[f64], u: &[f64]) -> (f64, f64) {
        let n = self.n_links();
        let dissipated = self.fluid_dissipation(t, z, zdot);
        let joint = (0..n - 1).map(|k| u[k] * (zdot[k + 1] - zdot[k])).sum();
        (dissipated, joint)
    }

    /// Power budget at (z, zdot) under actuator torques `u`: joint power
    /// u_k alphadot_k, viscous dissipation `sum w^T R w + c_rot (thetadot -
    /// Omega_f)^2` and damper dissipation.
    pub fn power(&mut self, t: f64, z: &[f64], zdot: &[f64], u: &[f64]) -> Result<PowerReport> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        check_len("zdot", zdot, n + 2)?;
        check_len("u", u, n - 1)?;
        let dissipated = self.fluid_dissipation(t, z, zdot);
        let mut joint = vec![0.0; n - 1];
        let mut damper = 0.0;
        for k in 0..n - 1 {
            let ad = zdot[k + 1] - zdot[k];
            joint[k] = u[k] * ad;
            damper += self.joints.damping[k] * ad * ad;
        }
        Ok(PowerReport {
            joint,
            dissipated,
            damper,
        })
    }

    /// Power dissipated by the resistive fluid forces at (z, zdot) (W):
    /// `sum_i w_i^T R_i w_i + c_rot,i (thetadot_i - Omega_f,i)^2` with
    /// w_i = v_i - v_f,i [3.13-3.17].
    fn fluid_dissipation(&mut self, t: f64, z: &[f64], zdot: &[f64]) -> f64 {
        let n = self.n_links();
        self.prepare(t, &z[..n], Vector2::new(z[n], z[n + 1]));
        let ws = &mut self.ws;
        self.geometry.velocities(
            &zdot[..n],
            Vector2::new(zdot[n], zdot[n + 1]),
            &ws.normal,
            &mut ws.vel,
        );
        let l = &self.links;
        let mut dissipated = 0.0;
        for (i, thd) in zdot[..n].iter().enumerate() {
            let s = &ws.flow[i];
            let w = ws.vel[i] - s.velocity;
            let (t, nr) = (ws.tangent[i], ws.normal[i]);
            let omega_f = nr.dot(&(s.gradient * t));
            dissipated += l.c_par[i] * w.dot(&t).powi(2)
                + l.c_perp[i] * w.dot(&nr).powi(2)
                + l.c_rot[i] * (thd - omega_f).powi(2);
        }
        dissipated
    }
}
