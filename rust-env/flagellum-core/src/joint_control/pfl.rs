//! Partial feedback linearization (computed torque) [3.35-3.45, 3.52-3.57].
//!
//! The equations of motion are affine in the joint torques u: the joint
//! accelerations (medium Re) or joint rates (low Re) are
//!
//! ```text
//! x = a0(state) + G(state) u,   x = alphaddot (medium Re) or alphadot (low Re),
//! ```
//!
//! where G restricted to the actuated joints is the inverse of the Schur
//! complement Psi^{alpha,1} - Psi^{gamma,1} (Psi^{gamma,2})^-1 Psi^{alpha,2}
//! of [3.41]/[3.53] and a0 the drift. [`JointResponse`] evaluates a0 and G
//! numerically from the swimmer's own right-hand side (one evaluation per
//! actuated joint plus one), so it is exact for every model and flow.
//! The computed torque u = G_aa^-1 (nu - a0_a) makes x_a = nu, and the outer
//! PD chooses nu = alphaddot_ref + K_d edot + K_p e (medium Re, so
//! e'' + K_d e' + K_p e = 0) or nu = alphadot_ref + K_p e (low Re, e' = -K_p e).

use nalgebra::{DMatrix, DVector};

use crate::config::Model;
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::swimmer::Swimmer;

/// The affine map from joint torques to joint accelerations (medium Re) or
/// rates (low Re) at one state.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct JointResponse {
    /// Drift a0 (N-1): the response to zero torque.
    pub a0: DVector<f64>,
    /// Gain G ((N-1) x (N-1)): column k is the response to a unit torque at joint k
    /// (zero for passive joints).
    pub g: DMatrix<f64>,
}

/// Joint part x of a state derivative: alphadot (low Re, from zdot) or alphaddot (medium Re).
pub(crate) fn joint_part(swimmer: &Swimmer, dstate: &[f64], out: &mut [f64]) {
    let n = swimmer.n_links();
    let off = match swimmer.model() {
        Model::LowRe => 0,
        Model::MediumRe => n + 2,
    };
    for k in 0..n - 1 {
        out[k] = dstate[off + k + 1] - dstate[off + k];
    }
}

impl JointResponse {
    /// Evaluates a0 and G at (`t`, `state`) of the torque-driven dynamics.
    pub fn at(swimmer: &mut Swimmer, t: f64, state: &[f64]) -> Result<JointResponse> {
        let nj = swimmer.n_joints();
        let mut u = vec![0.0; nj];
        let mut d = vec![0.0; swimmer.state_dim()];
        let mut x = vec![0.0; nj];
        swimmer.torque_rhs(t, state, &u, &mut d)?;
        joint_part(swimmer, &d, &mut x);
        let a0 = DVector::from_column_slice(&x);
        let mut g = DMatrix::zeros(nj, nj);
        for k in 0..nj {
            if !swimmer.joints().actuated[k] {
                continue;
            }
            u[k] = 1.0;
            swimmer.torque_rhs(t, state, &u, &mut d)?;
            u[k] = 0.0;
            joint_part(swimmer, &d, &mut x);
            for r in 0..nj {
                g[(r, k)] = x[r] - a0[r];
            }
        }
        Ok(JointResponse { a0, g })
    }
}

/// The PFL joint controller with its outer PD.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pfl {
    /// Outer proportional gain K_p (1/s^2 at medium Re, 1/s at low Re).
    pub kp: f64,
    /// Outer derivative gain K_d (1/s, medium Re only).
    pub kd: f64,
}

impl Pfl {
    /// Outer gains: K_p > 0, K_d >= 0.
    pub fn new(kp: f64, kd: f64) -> Result<Self> {
        require_positive("pfl.kp", kp)?;
        require_non_negative("pfl.kd", kd)?;
        Ok(Pfl { kp, kd })
    }

    /// Computed torques at `state` for the references (alpha, alphadot,
    /// alphaddot) and measured joint angles and rates. Passive joints get 0.
    #[allow(clippy::too_many_arguments)]
    pub fn torques(
        &self,
        swimmer: &mut Swimmer,
        t: f64,
        state: &[f64],
        a_ref: &[f64],
        ad_ref: &[f64],
        add_ref: &[f64],
        alpha: &[f64],
        alphadot: &[f64],
    ) -> Result<Vec<f64>> {
        let nj = swimmer.n_joints();
        let resp = JointResponse::at(swimmer, t, state)?;
        let act: Vec<usize> = (0..nj).filter(|&k| swimmer.joints().actuated[k]).collect();
        let medium = swimmer.model() == Model::MediumRe;
        let na = act.len();
        let mut gaa = DMatrix::zeros(na, na);
        let mut rhs = DVector::zeros(na);
        for (i, &r) in act.iter().enumerate() {
            let e = a_ref[r] - alpha[r];
            let nu = if medium {
                add_ref[r] + self.kd * (ad_ref[r] - alphadot[r]) + self.kp * e
            } else {
                ad_ref[r] + self.kp * e
            };
            rhs[i] = nu - resp.a0[r];
            for (j, &c) in act.iter().enumerate() {
                gaa[(i, j)] = resp.g[(r, c)];
            }
        }
        let sol = gaa
            .lu()
            .solve(&rhs)
            .ok_or_else(|| Error::Numerical("PFL: singular actuated joint response".into()))?;
        let mut u = vec![0.0; nj];
        for (i, &k) in act.iter().enumerate() {
            u[k] = sol[i];
        }
        Ok(u)
    }
}
