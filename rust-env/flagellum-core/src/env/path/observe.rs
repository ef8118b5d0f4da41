//! The path tasks' observation (ENVS.md, "Observation"): its layout, bounds
//! and names, and how a [`PathEnv`] writes it.

use nalgebra::Vector2;

use super::PathEnv;
use crate::error::{Error, Result};
use crate::guidance::los::los_heading;
use crate::guidance::{GaitCommand, wrap_angle};

/// Observation values shared by every robot and task (before the joints).
pub const PATH_BASE_OBS: usize = 16;
/// Bound of the length-like observations (body lengths) and speeds (L/s).
pub(crate) const LENGTH_BOUND: f32 = 100.0;
/// Bound of the angular rate observations (rad/s).
pub(crate) const RATE_BOUND: f32 = 100.0;
/// Bound of the joint angle observations (rad).
pub(crate) const ANGLE_BOUND: f32 = std::f32::consts::PI;

/// Names of the observation values of a robot with `n_joints` joints (with
/// the vessel entries if `vessel`), in order; the docstrings' tables follow them.
pub fn path_obs_names(n_joints: usize, vessel: bool) -> Vec<String> {
    let mut names: Vec<String> = [
        "cross_track",
        "along_track_left",
        "sin_heading_error",
        "cos_heading_error",
        "sin_los_error",
        "cos_los_error",
        "forward_speed",
        "lateral_speed",
        "turn_rate",
        "alpha_w",
        "phi_t",
        "sin_next_turn",
        "cos_next_turn",
        "waypoint_distance",
        "flow_forward",
        "flow_lateral",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    names.extend((0..n_joints).map(|k| format!("joint_angle_{k}")));
    names.extend((0..n_joints).map(|k| format!("joint_rate_{k}")));
    if vessel {
        names
            .extend(["sin_cardiac_phase", "cos_cardiac_phase", "wall_clearance"].map(String::from));
    }
    names
}

/// Lower and upper observation bounds of a [`PathEnv`] with `n_joints`
/// joints, with the vessel entries if `vessel`.
pub fn path_obs_bounds(n_joints: usize, vessel: bool) -> (Vec<f32>, Vec<f32>) {
    let (lb, rb, ab) = (LENGTH_BOUND, RATE_BOUND, ANGLE_BOUND);
    let mut hi = vec![
        lb, lb, 1.0, 1.0, 1.0, 1.0, lb, lb, rb, 1.0, 1.0, 1.0, 1.0, lb, lb, lb,
    ];
    hi.extend(std::iter::repeat_n(ab, n_joints));
    hi.extend(std::iter::repeat_n(rb, n_joints));
    if vessel {
        hi.extend([1.0, 1.0, lb]);
    }
    let mut lo: Vec<f32> = hi.iter().map(|v| -v).collect();
    lo[9] = 0.0; // alpha_w
    lo[13] = 0.0; // a distance
    (lo, hi)
}

impl PathEnv {
    /// The body's wall clearance now (m; +inf without a vessel), from the link
    /// poses written into the preallocated buffers.
    pub(super) fn wall_clearance(&mut self) -> Result<f64> {
        match &self.vessel {
            Some(v) => {
                self.drive.write_link_poses(&mut self.z, &mut self.poses)?;
                Ok(v.chain_clearance(&self.poses, &self.lengths, &self.radii))
            }
            None => Ok(f64::INFINITY),
        }
    }

    /// Writes the observation; returns the wall clearance (m; +inf without a vessel).
    pub(super) fn observe(&mut self, obs: &mut [f32]) -> Result<f64> {
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        self.drive.joint_state(&mut self.alpha, &mut self.rate)?;
        let clearance = self.wall_clearance()?;
        let phase = self.cardiac_phase();
        let Some(ep) = &self.ep else {
            return Ok(clearance);
        };
        let p = self.drive.head_pose();
        let q = [p[1], p[2]];
        let frame = ep.wm.frame(q);
        let (_, w1) = ep.wm.segment();
        let theta = ep.mean_angle;
        let los = los_heading(frame.beta, frame.cross, self.cfg.lookahead);
        let (e1s, e1c) = wrap_angle(theta - frame.beta).sin_cos();
        let (e2s, e2c) = wrap_angle(theta - los).sin_cos();
        let (dx, dy) = (p[1] - ep.prev_pose[1], p[2] - ep.prev_pose[2]);
        let (ts, tc) = theta.sin_cos();
        let pts = ep.wm.path().points();
        let k = ep.wm.target();
        let turn = if k + 1 < pts.len() {
            let b1 = (pts[k + 1][1] - pts[k][1]).atan2(pts[k + 1][0] - pts[k][0]);
            wrap_angle(b1 - frame.beta)
        } else {
            0.0
        };
        let cmd = self.drive.command().unwrap_or(GaitCommand {
            phi_t: 0.0,
            alpha_w: 0.0,
        });
        let v = self
            .drive
            .swimmer()
            .flow()
            .sample(&Vector2::new(q[0], q[1]), self.drive.time());
        let (hs, hc) = p[0].sin_cos();
        let (lb, rb, ab) = (
            f64::from(LENGTH_BOUND),
            f64::from(RATE_BOUND),
            f64::from(ANGLE_BOUND),
        );
        let (vx, vy) = (v.velocity.x, v.velocity.y);
        let base = [
            (frame.cross / l).clamp(-lb, lb),
            ((frame.length - frame.along) / l).clamp(-lb, lb),
            e1s,
            e1c,
            e2s,
            e2c,
            ((dx * tc + dy * ts) / (dt * l)).clamp(-lb, lb),
            ((-dx * ts + dy * tc) / (dt * l)).clamp(-lb, lb),
            ((theta - ep.prev_mean) / dt).clamp(-rb, rb),
            cmd.alpha_w,
            (cmd.phi_t / self.cfg.phi_max).clamp(-1.0, 1.0),
            turn.sin(),
            turn.cos(),
            ((q[0] - w1[0]).hypot(q[1] - w1[1]) / l).clamp(0.0, lb),
            ((vx * hc + vy * hs) / l).clamp(-lb, lb),
            ((-vx * hs + vy * hc) / l).clamp(-lb, lb),
        ];
        let nj = self.n_joints;
        for (o, v) in obs.iter_mut().zip(base) {
            *o = v as f32;
        }
        for k in 0..nj {
            obs[PATH_BASE_OBS + k] = self.alpha[k].clamp(-ab, ab) as f32;
            obs[PATH_BASE_OBS + nj + k] = self.rate[k].clamp(-rb, rb) as f32;
        }
        if self.vessel.is_some() {
            let (s, c) = (2.0 * std::f64::consts::PI * phase).sin_cos();
            let i = PATH_BASE_OBS + 2 * nj;
            obs[i] = s as f32;
            obs[i + 1] = c as f32;
            obs[i + 2] = (clearance / l).clamp(-lb, lb) as f32;
        }
        if let Some(i) = obs.iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!("observation {i} is not finite")));
        }
        Ok(clearance)
    }
}
