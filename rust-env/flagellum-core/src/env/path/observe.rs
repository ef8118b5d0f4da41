//! The path tasks' observation (ENVS.md, "Observation"): its layout, bounds
//! and names, and how a [`PathEnv`] writes it.

use nalgebra::Vector2;

use super::PathEnv;
use crate::env::obs_table::{self, ObsField, ObsGroup, entry, non_negative};
use crate::error::{Error, Result};
use crate::guidance::los::los_heading;
use crate::guidance::{GaitCommand, wrap_angle};

/// Observation values shared by every robot and task (before the joints).
pub const PATH_BASE_OBS: usize = 16;
/// Bound of the length-like observations (body lengths) and speeds (L/s).
pub(crate) const LENGTH_BOUND: f32 = 100.0;
/// Bound of the path tasks' angular rate observations (rad/s; `Swim` has its own).
pub(crate) const PATH_RATE_BOUND: f32 = 100.0;
/// Bound of the joint angle observations (rad).
pub(crate) const ANGLE_BOUND: f32 = std::f32::consts::PI;

/// The path tasks' observation vector (docs/envs.md, the env docstrings).
pub const PATH_OBS: [ObsField; 21] = {
    use ObsGroup::{Once, PerJoint, VesselOnly};
    let (l, r, a) = (LENGTH_BOUND, PATH_RATE_BOUND, ANGLE_BOUND);
    [
        entry(
            "cross_track",
            Once,
            "cross-track error e_w, positive left of the path",
            "L",
            l,
        ),
        entry(
            "along_track_left",
            Once,
            "along-track distance left on the segment",
            "L",
            l,
        ),
        entry(
            "sin_heading_error",
            Once,
            "sin of theta_bar - beta",
            "-",
            1.0,
        ),
        entry(
            "cos_heading_error",
            Once,
            "cos of theta_bar - beta",
            "-",
            1.0,
        ),
        entry(
            "sin_los_error",
            Once,
            "sin of theta_bar - theta_LOS",
            "-",
            1.0,
        ),
        entry(
            "cos_los_error",
            Once,
            "cos of theta_bar - theta_LOS",
            "-",
            1.0,
        ),
        entry(
            "forward_speed",
            Once,
            "head displacement over the last decision / control_dt, along theta_bar",
            "L/s",
            l,
        ),
        entry(
            "lateral_speed",
            Once,
            "head displacement over the last decision / control_dt, across theta_bar (to its left)",
            "L/s",
            l,
        ),
        entry(
            "turn_rate",
            Once,
            "rate of theta_bar over the last decision",
            "rad/s",
            r,
        ),
        non_negative(entry(
            "alpha_w",
            Once,
            "current alpha_w (0 in the joint and torque modes)",
            "-",
            1.0,
        )),
        entry(
            "phi_t",
            Once,
            "current phi_t / phi_max (0 in the joint and torque modes)",
            "-",
            1.0,
        ),
        entry(
            "sin_next_turn",
            Once,
            "sin of the next segment's direction relative to the current (0 on the last)",
            "-",
            1.0,
        ),
        entry(
            "cos_next_turn",
            Once,
            "cos of the next segment's direction relative to the current (1 on the last)",
            "-",
            1.0,
        ),
        non_negative(entry(
            "waypoint_distance",
            Once,
            "distance from the head to the current waypoint",
            "L",
            l,
        )),
        entry(
            "flow_forward",
            Once,
            "fluid velocity at the head, along the head's axis",
            "L/s",
            l,
        ),
        entry(
            "flow_lateral",
            Once,
            "fluid velocity at the head, across the head's axis (to its left)",
            "L/s",
            l,
        ),
        entry(
            "joint_angle",
            PerJoint,
            "joint angles, tail joint first",
            "rad",
            a,
        ),
        entry(
            "joint_rate",
            PerJoint,
            "joint rates, tail joint first",
            "rad/s",
            r,
        ),
        entry(
            "sin_cardiac_phase",
            VesselOnly,
            "sin of the cardiac phase",
            "-",
            1.0,
        ),
        entry(
            "cos_cardiac_phase",
            VesselOnly,
            "cos of the cardiac phase",
            "-",
            1.0,
        ),
        entry(
            "wall_clearance",
            VesselOnly,
            "wall clearance of the body (the nearest link's capsule to the wall)",
            "L",
            l,
        ),
    ]
};

/// Names of the observation values of a robot with `n_joints` joints (with
/// the vessel entries if `vessel`), in order ([`PATH_OBS`] expanded).
pub fn path_obs_names(n_joints: usize, vessel: bool) -> Vec<String> {
    obs_table::names(&PATH_OBS, n_joints, vessel)
}

/// Lower and upper observation bounds of a [`PathEnv`] with `n_joints`
/// joints, with the vessel entries if `vessel` ([`PATH_OBS`] expanded).
pub fn path_obs_bounds(n_joints: usize, vessel: bool) -> (Vec<f32>, Vec<f32>) {
    obs_table::bounds(&PATH_OBS, n_joints, vessel)
}

impl PathEnv {
    /// The body's wall clearance now (m; +inf without a vessel), from the link
    /// poses written into the preallocated buffers.
    pub(super) fn wall_clearance(&mut self) -> Result<f64> {
        match &self.vessel {
            Some(v) => {
                self.drive
                    .level_mut()
                    .write_link_poses(&mut self.z, &mut self.poses)?;
                Ok(v.chain_clearance(&self.poses, &self.lengths, &self.radii))
            }
            None => Ok(f64::INFINITY),
        }
    }

    /// Writes the observation; returns the wall clearance (m; +inf without a vessel).
    pub(super) fn observe(&mut self, obs: &mut [f32]) -> Result<f64> {
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        self.drive
            .level_mut()
            .write_joint_state(&mut self.alpha, &mut self.rate)?;
        let clearance = self.wall_clearance()?;
        let phase = self.cardiac_phase();
        let Some(ep) = &self.ep else {
            return Ok(clearance);
        };
        let p = self.drive.level().head_pose();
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
        let cmd = self.drive.level().command().unwrap_or(GaitCommand {
            phi_t: 0.0,
            alpha_w: 0.0,
        });
        let v = self
            .drive
            .level()
            .swimmer()
            .flow()
            .sample(&Vector2::new(q[0], q[1]), self.drive.level().time());
        let (hs, hc) = p[0].sin_cos();
        let (lb, rb, ab) = (
            f64::from(LENGTH_BOUND),
            f64::from(PATH_RATE_BOUND),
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
