//! The simulated robot: a planar chain of N rigid links in a fluid
//! (MODEL.md sections 1-3).
//!
//! [`Swimmer`] owns its parameters, its fluid field and a preallocated
//! workspace, so evaluating the dynamics allocates nothing and a batch of
//! swimmers can step in parallel (`Swimmer: Send`).
//!
//! State layouts (links 0..N-1 from the tail tip to the head):
//! - low Re, torque-driven: `z = (theta_0..theta_{N-1}, q_x, q_y)` (N+2);
//! - medium Re, torque-driven: `(z, zdot)` (2N+4);
//! - prescribed shape: the body coordinates `y = (theta_head, q_x, q_y)` (low
//!   Re) or `(y, ydot)` (medium Re), the joint angles coming from a reference.

mod chain;
mod cholesky;
mod dynamics;
pub mod params;
mod power;
mod prescribed;

pub use chain::{ChainGeometry, add_joint_damping, add_joint_torques, joint_angles, mirror_lower};
pub use power::PowerReport;
pub use prescribed::{
    ENERGY_SLOTS, PrescribedOde, ShapeBuffers, ShapeSource, check_reference, prescribed_motion,
    smoothstep,
};

use nalgebra::{DMatrix, Matrix2, Vector2};

use crate::config::{JointParams, LinkParams, Model, RobotConfig};
use crate::error::{Error, Result};
use crate::fluid::{Flow, FlowSample};

/// Preallocated scratch storage for one swimmer's dynamics.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Workspace {
    theta: Vec<f64>,
    thetadot: Vec<f64>,
    tangent: Vec<Vector2<f64>>,
    normal: Vec<Vector2<f64>>,
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    bias: Vec<Vector2<f64>>,
    flow: Vec<FlowSample>,
    mats: Vec<Matrix2<f64>>,
    rot: Vec<f64>,
    force: Vec<Vector2<f64>>,
    torque: Vec<f64>,
    joint: Vec<f64>,
    alpha: Vec<f64>,
    alphadot: Vec<f64>,
    gforce: Vec<f64>,
    shape: Vec<f64>,
    k: DMatrix<f64>,
    solver: chain::ChainSolver,
}

impl Workspace {
    fn new(n: usize) -> Workspace {
        let v2 = vec![Vector2::zeros(); n];
        Workspace {
            theta: vec![0.0; n],
            thetadot: vec![0.0; n],
            tangent: v2.clone(),
            normal: v2.clone(),
            pos: v2.clone(),
            vel: v2.clone(),
            bias: v2.clone(),
            flow: vec![FlowSample::REST; n],
            mats: vec![Matrix2::zeros(); n],
            rot: vec![0.0; n],
            force: v2,
            torque: vec![0.0; n],
            joint: vec![0.0; n - 1],
            alpha: vec![0.0; n - 1],
            alphadot: vec![0.0; n - 1],
            gforce: vec![0.0; n + 2],
            shape: vec![0.0; n + 2],
            k: DMatrix::zeros(n + 2, n + 2),
            solver: chain::ChainSolver::new(n),
        }
    }
}

/// One simulated robot.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Swimmer {
    geometry: ChainGeometry,
    links: LinkParams,
    joints: JointParams,
    model: Model,
    flow: Flow,
    /// Some joint has damping (the chain solve is then dense).
    damped: bool,
    ws: Workspace,
}

impl Swimmer {
    /// Builds a swimmer from a validated config.
    pub fn from_config(cfg: &RobotConfig) -> Result<Swimmer> {
        let (links, joints) = cfg.resolve()?;
        Ok(Swimmer::new(
            links,
            joints,
            cfg.model,
            cfg.fluid
                .flow
                .build_in(cfg.fluid.viscosity, cfg.fluid.density)?,
        ))
    }

    /// Builds a swimmer from resolved parameters (lengths must be positive).
    pub fn new(links: LinkParams, joints: JointParams, model: Model, flow: Flow) -> Swimmer {
        let n = links.length.len();
        let damped = joints.damping.iter().any(|&b| b != 0.0);
        Swimmer {
            geometry: ChainGeometry::new(&links.length),
            damped,
            links,
            joints,
            model,
            flow,
            ws: Workspace::new(n),
        }
    }

    /// Number of links N (head included).
    pub fn n_links(&self) -> usize {
        self.links.length.len()
    }

    /// Number of joints N-1.
    pub fn n_joints(&self) -> usize {
        self.n_links() - 1
    }

    /// Total length of the chain (m).
    pub fn body_length(&self) -> f64 {
        self.links.length.iter().sum()
    }

    /// The dynamics model.
    pub fn model(&self) -> Model {
        self.model
    }

    /// Per-link parameters.
    pub fn links(&self) -> &LinkParams {
        &self.links
    }

    /// Per-joint parameters.
    pub fn joints(&self) -> &JointParams {
        &self.joints
    }

    /// Chain geometry (Jacobian coefficients).
    pub fn geometry(&self) -> &ChainGeometry {
        &self.geometry
    }

    /// The fluid field.
    pub fn flow(&self) -> &Flow {
        &self.flow
    }

    /// Replaces the fluid field.
    pub fn set_flow(&mut self, flow: Flow) {
        self.flow = flow;
        // The dynamics sample a moving fluid on every evaluation and leave
        // these rest samples untouched otherwise.
        self.ws.flow.fill(FlowSample::REST);
    }

    /// Length of the torque-driven state: N+2 (low Re) or 2N+4 (medium Re).
    pub fn state_dim(&self) -> usize {
        match self.model {
            Model::LowRe => self.n_links() + 2,
            Model::MediumRe => 2 * (self.n_links() + 2),
        }
    }

    /// Length of the prescribed-shape body state: 3 (low Re) or 6 (medium Re).
    pub fn body_state_dim(&self) -> usize {
        match self.model {
            Model::LowRe => 3,
            Model::MediumRe => 6,
        }
    }

    /// Generalized coordinates z of a pose: head angle `theta_head` (rad), head
    /// centre `q` (m) and joint angles `alpha` (rad, N-1).
    pub fn pose_to_z(&self, theta_head: f64, q: [f64; 2], alpha: &[f64]) -> Result<Vec<f64>> {
        let n = self.n_links();
        check_len("alpha", alpha, n - 1)?;
        let mut z = vec![0.0; n + 2];
        z[n - 1] = theta_head;
        for i in (0..n - 1).rev() {
            z[i] = z[i + 1] - alpha[i];
        }
        z[n] = q[0];
        z[n + 1] = q[1];
        Ok(z)
    }

    /// Torque-driven state at rest in a pose (zero velocities for medium Re).
    pub fn initial_state(&self, theta_head: f64, q: [f64; 2], alpha: &[f64]) -> Result<Vec<f64>> {
        let mut z = self.pose_to_z(theta_head, q, alpha)?;
        if self.model == Model::MediumRe {
            z.resize(2 * (self.n_links() + 2), 0.0);
        }
        Ok(z)
    }

    /// Centres of mass of every link for generalized coordinates `z` (m).
    pub fn link_positions(&self, z: &[f64]) -> Result<Vec<[f64; 2]>> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        let mut t = vec![Vector2::zeros(); n];
        let mut nrm = vec![Vector2::zeros(); n];
        let mut p = vec![Vector2::zeros(); n];
        self.geometry.frames(&z[..n], &mut t, &mut nrm);
        self.geometry
            .positions(Vector2::new(z[n], z[n + 1]), &t, &mut p);
        Ok(p.iter().map(|v| [v.x, v.y]).collect())
    }

    /// Writes every link's (theta_i, x_i, y_i) (rad, m; 3 N values, index 0
    /// the tail tip) for generalized coordinates `z` into `out`, without
    /// allocating.
    pub fn write_link_poses(&mut self, z: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.n_links();
        check_len("z", z, n + 2)?;
        if out.len() != 3 * n {
            return Err(Error::input(
                "poses",
                format!("expected {} values, got {}", 3 * n, out.len()),
            ));
        }
        let ws = &mut self.ws;
        self.geometry
            .frames(&z[..n], &mut ws.tangent, &mut ws.normal);
        self.geometry
            .positions(Vector2::new(z[n], z[n + 1]), &ws.tangent, &mut ws.pos);
        for (i, o) in out.chunks_exact_mut(3).enumerate() {
            o[0] = z[i];
            o[1] = ws.pos[i].x;
            o[2] = ws.pos[i].y;
        }
        Ok(())
    }

    /// Writes the generalized coordinates z (N+2) of the pose (head angle
    /// `theta_head`, head centre `q`, joint angles `alpha`) into `z`, without allocating.
    pub fn write_z(&self, theta_head: f64, q: [f64; 2], alpha: &[f64], z: &mut [f64]) {
        let n = self.n_links();
        z[n - 1] = theta_head;
        for i in (0..n - 1).rev() {
            z[i] = z[i + 1] - alpha[i];
        }
        z[n] = q[0];
        z[n + 1] = q[1];
    }

    /// The drag-weighted centroid `(sum_i c_i)^-1 sum_i c_i p_i` of an isotropic
    /// swimmer (c_i the drag coefficient of link i); useful for invariance checks.
    pub fn drag_weighted_centroid(&self, z: &[f64]) -> Result<[f64; 2]> {
        let p = self.link_positions(z)?;
        let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
        for (i, pi) in p.iter().enumerate() {
            let w = self.links.c_par[i];
            sx += w * pi[0];
            sy += w * pi[1];
            sw += w;
        }
        Ok([sx / sw, sy / sw])
    }
}

pub(crate) fn check_len(field: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() == n {
        Ok(())
    } else {
        Err(Error::input(
            field,
            format!("expected {n} values, got {}", v.len()),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn swimmer_is_send() {
        assert_send::<Swimmer>();
    }
}
