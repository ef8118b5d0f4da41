//! The `Swim` task: joint-level torque control of an N-link swimmer that
//! should swim as fast as possible along +x, the analogue of MuJoCo's
//! `Swimmer-v5` (ENVS.md, "Tasks").
//!
//! Defaults follow Swimmer-v5: 3 links (the built-in `purcell` robot, low Re),
//! one decision held for `control_dt` = 0.04 s = `frame_skip` = 4 RK4 steps
//! of 0.01 s, joint limits of +-100 deg, reward
//! `forward_reward_weight * x_velocity - ctrl_cost_weight * |a|^2`, reset noise
//! uniform in +-0.1, truncation after 1000 decisions.
//!
//! **Reward point.** `x_velocity` is the head's (link N-1's centre of mass)
//! mean velocity along x over the control interval, in body lengths per
//! second: (x_head(t + dt) - x_head(t)) / (L dt). MuJoCo's Swimmer uses its
//! root body, which is its front segment, so the head is the same choice; over
//! an episode it differs from the centroid's progress only by the bounded
//! shape change, so both rank policies alike, and the path tasks track the
//! head too.
//!
//! **Joint limits.** Our engine has free joints; like MuJoCo's Swimmer
//! (range +-100 deg) the task adds a one-sided spring stop at every joint,
//! `u_lim = -k_lim (|alpha| - alpha_lim)_+ sign(alpha)`, evaluated inside the
//! right-hand side. With the default `k_lim = 10 max_torque / rad` the full
//! torque pushes a joint at most 0.1 rad past its limit.
//!
//! **Observation** (float32, `2 N + 3` values for N links, J = N - 1 joints):
//!
//! | index | value | unit |
//! | --- | --- | --- |
//! | 0 | cos of the head angle theta_head | - |
//! | 1 | sin of the head angle | - |
//! | 2 .. 2+J | joint angles alpha_k = theta_{k+1} - theta_k, k = 0 the tail joint | rad |
//! | 2+J | head velocity along the head's axis (forward, head first) | body lengths/s |
//! | 3+J | head velocity across the head's axis (to its left) | body lengths/s |
//! | 4+J | head angular rate | rad/s |
//! | 5+J .. 5+2J | joint rates alphadot_k | rad/s |
//!
//! Velocities are the instantaneous ones at the end of the interval: the state
//! (medium Re) or, at low Re, z' under the torque that was acting. Values are
//! clipped to [`obs_bounds`]; `info` flags a clip (`obs_clipped`), which the
//! tests show never happens under any action.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::obs_table::{self, ObsField, ObsGroup, entry};
use crate::config::{Model, RobotConfig};
use crate::drive::LimitedTorque;
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::integrate::{OdeSystem, Rk4};
use crate::swimmer::Swimmer;

/// Bound of the joint angles in the observation (rad): links would overlap past it.
const JOINT_ANGLE_BOUND: f64 = std::f64::consts::PI;
/// Bound of the head velocity components in the observation (body lengths/s).
const HEAD_SPEED_BOUND: f64 = 20.0;
/// Bound of the angular rates in the `Swim` observation (rad/s): twice the path
/// tasks' 100 rad/s, as a torque-driven robot's joints may whip faster than a
/// prescribed gait's.
const SWIM_RATE_BOUND: f64 = 200.0;
/// A raw observation beyond this many times its bound is a diverged (failed) integration.
const DIVERGED: f64 = 10.0;

/// Configuration of a [`SwimEnv`] (every field has a default; unknown fields are rejected).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimConfig {
    /// The robot and fluid. Default: the built-in `purcell` 3-link robot (low Re).
    pub robot: RobotConfig,
    /// Duration of one decision (s), > 0. Default 0.04 (Swimmer-v5: 4 x 0.01 s).
    pub control_dt: f64,
    /// RK4 physics steps per decision, in [1, 100000]. Default 4.
    pub frame_skip: usize,
    /// Torque at action +-1 (N m), > 0. Default 1e-3 (sized for `purcell`).
    pub max_torque: f64,
    /// Joint limit alpha_lim (rad), in [1e-6, 3]. Default 100 deg (Swimmer-v5's joint range).
    pub joint_limit: f64,
    /// Stiffness of the joint stops (N m/rad), >= 0; default 10 max_torque per rad.
    pub joint_limit_stiffness: Option<f64>,
    /// Weight of the forward-velocity reward, >= 0. Default 1.
    pub forward_reward_weight: f64,
    /// Weight of the control cost |a|^2, >= 0. Default 1e-4 (Swimmer-v5).
    pub ctrl_cost_weight: f64,
    /// Half-width of the uniform reset noise, >= 0. Default 0.1 (Swimmer-v5).
    pub reset_noise_scale: f64,
    /// Decisions before truncation; 0 disables it. Default 1000.
    pub max_episode_steps: u64,
}

impl Default for SwimConfig {
    fn default() -> Self {
        SwimConfig {
            robot: crate::config::builtin("purcell").expect("the built-in purcell config parses"),
            control_dt: 0.04,
            frame_skip: 4,
            max_torque: 1e-3,
            joint_limit: 100f64.to_radians(),
            joint_limit_stiffness: None,
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 1e-4,
            reset_noise_scale: 0.1,
            max_episode_steps: 1000,
        }
    }
}

impl SwimConfig {
    /// Parses a config from JSON text; errors name the field's dotted path.
    pub fn from_json(text: &str) -> Result<SwimConfig> {
        crate::config::from_json_text(text)
    }

    /// Checks every field (the robot's included), naming the offender.
    pub fn validate(&self) -> Result<()> {
        let (_, joints) = self.robot.resolve()?;
        if let Some(k) = joints.actuated.iter().position(|a| !a) {
            return Err(Error::config(
                format!("robot.joints.actuated[{k}]"),
                "the torque action mode needs every joint actuated",
            ));
        }
        crate::error::require_in_range("control_dt", self.control_dt, 1e-4, 60.0)?;
        crate::error::require_in_range("max_torque", self.max_torque, 1e-12, 1e3)?;
        if self.frame_skip == 0 || self.frame_skip > 100_000 {
            return Err(Error::config(
                "frame_skip",
                format!("must be an integer in [1, 100000], got {}", self.frame_skip),
            ));
        }
        require_positive("max_torque", self.max_torque)?;
        crate::error::require_in_range("joint_limit", self.joint_limit, 1e-6, 3.0)?;
        if let Some(k) = self.joint_limit_stiffness {
            require_non_negative("joint_limit_stiffness", k)?;
        }
        require_non_negative("forward_reward_weight", self.forward_reward_weight)?;
        require_non_negative("ctrl_cost_weight", self.ctrl_cost_weight)?;
        require_non_negative("reset_noise_scale", self.reset_noise_scale)?;
        if self.reset_noise_scale > 1.0 {
            return Err(Error::config(
                "reset_noise_scale",
                format!("must be in [0, 1], got {}", self.reset_noise_scale),
            ));
        }
        Ok(())
    }
}

/// Why an episode ended abnormally.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Failure {
    /// No failure.
    #[default]
    None = 0,
    /// The integration produced a non-finite or non-solvable state, or one
    /// beyond ten times the observation bounds (diverged); the state and
    /// observation are those before the failed step.
    Numerical = 1,
}

/// Names of the `info` values, in the order of [`SwimEnv::info`].
pub const INFO_KEYS: [&str; N_INFO] = [
    "x_position",
    "y_position",
    "distance_from_origin",
    "x_velocity",
    "y_velocity",
    "reward_forward",
    "reward_ctrl",
    "elapsed_steps",
    "obs_clipped",
    "failure",
];
/// Number of `info` values.
pub const N_INFO: usize = 10;

/// What one decision produced.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct StepOutcome {
    /// Reward of the decision.
    pub reward: f64,
    /// The episode ended (numerical failure; Swim has no other terminal state).
    pub terminated: bool,
    /// The time limit ended the episode.
    pub truncated: bool,
}

/// One `Swim` environment: a robot, its state, its episode counters and its
/// random generator. Stepping allocates nothing.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SwimEnv {
    cfg: SwimConfig,
    swimmer: Swimmer,
    rk4: Rk4,
    rng: Xoshiro256PlusPlus,
    limit_stiffness: f64,
    body_length: f64,
    h: f64,
    t: f64,
    state: Vec<f64>,
    saved: Vec<f64>,
    deriv: Vec<f64>,
    torque: Vec<f64>,
    total: Vec<f64>,
    steps: u64,
    done: bool,
    info: [f64; N_INFO],
    error: Option<String>,
}

impl SwimEnv {
    /// Builds the environment (validated config); call [`SwimEnv::reset`] before stepping.
    pub fn new(cfg: SwimConfig) -> Result<SwimEnv> {
        cfg.validate()?;
        let swimmer = Swimmer::from_config(&cfg.robot)?;
        let dim = swimmer.state_dim();
        let nj = swimmer.n_joints();
        let limit_stiffness = cfg.joint_limit_stiffness.unwrap_or(10.0 * cfg.max_torque);
        let body_length = swimmer.body_length();
        let h = cfg.control_dt / cfg.frame_skip as f64;
        let mut env = SwimEnv {
            cfg,
            swimmer,
            rk4: Rk4::new(dim),
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            limit_stiffness,
            body_length,
            h,
            t: 0.0,
            state: vec![0.0; dim],
            saved: vec![0.0; dim],
            deriv: vec![0.0; dim],
            torque: vec![0.0; nj],
            total: vec![0.0; nj],
            steps: 0,
            done: true,
            info: [0.0; N_INFO],
            error: None,
        };
        env.reset_state();
        Ok(env)
    }

    /// The configuration.
    pub fn config(&self) -> &SwimConfig {
        &self.cfg
    }

    /// The robot.
    pub fn swimmer(&self) -> &Swimmer {
        &self.swimmer
    }

    /// Number of action values (one torque per joint).
    pub fn action_dim(&self) -> usize {
        self.swimmer.n_joints()
    }

    /// Number of observation values, 2 N + 3.
    pub fn obs_dim(&self) -> usize {
        2 * self.swimmer.n_links() + 3
    }

    /// Decisions taken in the current episode.
    pub fn elapsed_steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time of the episode (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The torque-driven state (see [`Swimmer::state_dim`]).
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// The last step's (or reset's) info values, named by [`INFO_KEYS`].
    pub fn info(&self) -> &[f64; N_INFO] {
        &self.info
    }

    /// The error message of the last numerical failure, if the episode ended by one.
    pub fn failure_message(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Every link's (theta_i, x_i, y_i) (rad, m), index 0 the tail tip.
    pub fn link_poses(&self) -> Result<Vec<[f64; 3]>> {
        let n = self.swimmer.n_links();
        let z = &self.state[..n + 2];
        let p = self.swimmer.link_positions(z)?;
        Ok((0..n).map(|i| [z[i], p[i][0], p[i][1]]).collect())
    }

    /// Starts an episode. `Some(seed)` reseeds the generator; `None` continues
    /// its stream (what an autoreset does). Writes the first observation into
    /// `obs` (length [`SwimEnv::obs_dim`]).
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        check_obs_len(obs, self.obs_dim())?;
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        self.reset_state();
        let c = self.cfg.reset_noise_scale;
        let n = self.swimmer.n_links();
        if c > 0.0 {
            let theta_head = self.rng.random_range(-c..=c);
            let qx = self.rng.random_range(-c..=c) * self.body_length;
            let qy = self.rng.random_range(-c..=c) * self.body_length;
            // Link angles from the head back: theta_i = theta_{i+1} - alpha_i.
            self.state[n - 1] = theta_head;
            for i in (0..n - 1).rev() {
                let alpha = self.rng.random_range(-c..=c);
                self.state[i] = self.state[i + 1] - alpha;
            }
            self.state[n] = qx;
            self.state[n + 1] = qy;
            if self.swimmer.model() == Model::MediumRe {
                let m = n + 2;
                for i in 0..n {
                    self.state[m + i] = self.rng.random_range(-c..=c);
                }
                self.state[m + n] = self.rng.random_range(-c..=c) * self.body_length;
                self.state[m + n + 1] = self.rng.random_range(-c..=c) * self.body_length;
            }
        }
        let clipped = match self.observe(obs) {
            Ok(c) => c,
            Err(e) => return Err(Error::Numerical(format!("reset state: {e}"))),
        };
        self.done = false;
        self.write_info(0.0, 0.0, 0.0, 0.0, clipped, Failure::None);
        Ok(())
    }

    fn reset_state(&mut self) {
        self.state.fill(0.0);
        self.torque.fill(0.0);
        self.t = 0.0;
        self.steps = 0;
        self.error = None;
        self.done = true;
    }

    /// Applies `action` (J values in [-1, 1]; clipped, must be finite) for one
    /// control interval and writes the next observation into `obs`. A numerical
    /// failure ends the episode (`terminated`, info `failure` = 1, the
    /// observation of the last good state, reward 0); it is not an `Err`.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome> {
        let nj = self.action_dim();
        if action.len() != nj {
            return Err(Error::input(
                "action",
                format!("expected {nj} values, got {}", action.len()),
            ));
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(Error::input(
                "action",
                format!("element {i} is not finite ({})", action[i]),
            ));
        }
        check_obs_len(obs, self.obs_dim())?;
        if self.done {
            return Err(Error::input(
                "step",
                "the episode has ended (or never started): call reset first",
            ));
        }
        let mut ctrl = 0.0;
        for (u, a) in self.torque.iter_mut().zip(action) {
            let a = f64::from(a.clamp(-1.0, 1.0));
            ctrl += a * a;
            *u = a * self.cfg.max_torque;
        }
        let n = self.swimmer.n_links();
        let (x0, y0) = (self.state[n], self.state[n + 1]);
        self.saved.copy_from_slice(&self.state);
        let mut sys = LimitedTorque {
            swimmer: &mut self.swimmer,
            action_torque: &self.torque,
            total: &mut self.total,
            limit: self.cfg.joint_limit,
            stiffness: self.limit_stiffness,
            energy: false,
        };
        let result = self.rk4.integrate(
            &mut sys,
            self.t,
            &mut self.state,
            self.h,
            self.cfg.frame_skip,
        );
        self.steps += 1;
        let observed = match result {
            Ok(t1) => {
                self.t = t1;
                self.observe(obs)
            }
            Err(e) => Err(e),
        };
        let clipped = match observed {
            Ok(c) => c,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let dt = self.cfg.control_dt;
        let vx = (self.state[n] - x0) / (dt * self.body_length);
        let vy = (self.state[n + 1] - y0) / (dt * self.body_length);
        let forward = self.cfg.forward_reward_weight * vx;
        let ctrl_cost = self.cfg.ctrl_cost_weight * ctrl;
        let truncated = self.cfg.max_episode_steps > 0 && self.steps >= self.cfg.max_episode_steps;
        self.done = truncated;
        self.write_info(vx, vy, forward, -ctrl_cost, clipped, Failure::None);
        Ok(StepOutcome {
            reward: forward - ctrl_cost,
            terminated: false,
            truncated,
        })
    }

    /// Ends the episode after a numerical failure: back to the last good state.
    fn fail(&mut self, e: Error, obs: &mut [f32]) -> StepOutcome {
        self.state.copy_from_slice(&self.saved);
        self.torque.fill(0.0);
        let clipped = self.observe(obs).unwrap_or_else(|_| {
            obs.fill(0.0);
            true
        });
        self.error = Some(e.to_string());
        self.done = true;
        self.write_info(0.0, 0.0, 0.0, 0.0, clipped, Failure::Numerical);
        StepOutcome {
            reward: 0.0,
            terminated: true,
            truncated: false,
        }
    }

    fn write_info(&mut self, vx: f64, vy: f64, fwd: f64, ctrl: f64, clipped: bool, f: Failure) {
        let n = self.swimmer.n_links();
        let (x, y) = (self.state[n], self.state[n + 1]);
        self.info = [
            x,
            y,
            x.hypot(y),
            vx,
            vy,
            fwd,
            ctrl,
            self.steps as f64,
            f64::from(u8::from(clipped)),
            f64::from(f as u8),
        ];
    }

    /// Writes the observation of the current state; returns whether a value was clipped.
    fn observe(&mut self, obs: &mut [f32]) -> Result<bool> {
        let n = self.swimmer.n_links();
        let nj = n - 1;
        let m = n + 2;
        let zdot: &[f64] = match self.swimmer.model() {
            Model::LowRe => {
                let mut sys = LimitedTorque {
                    swimmer: &mut self.swimmer,
                    action_torque: &self.torque,
                    total: &mut self.total,
                    limit: self.cfg.joint_limit,
                    stiffness: self.limit_stiffness,
                    energy: false,
                };
                sys.rhs(self.t, &self.state, &mut self.deriv)?;
                &self.deriv
            }
            Model::MediumRe => &self.state[m..],
        };
        let z = &self.state[..m];
        if let Some(i) = z.iter().chain(zdot).position(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "non-finite state component {i} at t = {}",
                self.t
            )));
        }
        let (s, c) = z[n - 1].sin_cos();
        let (vx, vy) = (zdot[n], zdot[n + 1]);
        let l = self.body_length;
        obs[0] = c as f32;
        obs[1] = s as f32;
        let mut clipped = false;
        let mut diverged = false;
        let mut put = |slot: &mut f32, v: f64, bound: f64| {
            let cv = v.clamp(-bound, bound);
            clipped |= cv != v;
            diverged |= v.abs() > DIVERGED * bound;
            *slot = cv as f32;
        };
        for k in 0..nj {
            put(&mut obs[2 + k], z[k + 1] - z[k], JOINT_ANGLE_BOUND);
            put(&mut obs[5 + nj + k], zdot[k + 1] - zdot[k], SWIM_RATE_BOUND);
        }
        put(&mut obs[2 + nj], (vx * c + vy * s) / l, HEAD_SPEED_BOUND);
        put(&mut obs[3 + nj], (-vx * s + vy * c) / l, HEAD_SPEED_BOUND);
        put(&mut obs[4 + nj], zdot[n - 1], SWIM_RATE_BOUND);
        if diverged {
            return Err(Error::Numerical(format!(
                "the state diverged at t = {} (a velocity or joint angle beyond {DIVERGED} times its observation bound)",
                self.t
            )));
        }
        Ok(clipped)
    }
}

/// Checks an output buffer's length.
pub(crate) fn check_obs_len(obs: &[f32], n: usize) -> Result<()> {
    if obs.len() == n {
        Ok(())
    } else {
        Err(Error::input(
            "obs",
            format!("expected a buffer of {n} values, got {}", obs.len()),
        ))
    }
}

/// The `Swim` observation vector (the env docstring's table comes from it).
pub const SWIM_OBS: [ObsField; 7] = {
    use ObsGroup::{Once, PerJoint};
    let (a, v, r) = (
        JOINT_ANGLE_BOUND as f32,
        HEAD_SPEED_BOUND as f32,
        SWIM_RATE_BOUND as f32,
    );
    [
        entry("cos_theta_head", Once, "cos of the head angle", "-", 1.0),
        entry("sin_theta_head", Once, "sin of the head angle", "-", 1.0),
        entry(
            "alpha",
            PerJoint,
            "joint angles alpha_k = theta_{k+1} - theta_k, tail joint first",
            "rad",
            a,
        ),
        entry(
            "head_forward_velocity",
            Once,
            "head velocity along the head's axis (head first)",
            "L/s",
            v,
        ),
        entry(
            "head_lateral_velocity",
            Once,
            "head velocity across the head's axis (to its left)",
            "L/s",
            v,
        ),
        entry("head_angular_rate", Once, "head angular rate", "rad/s", r),
        entry(
            "alphadot",
            PerJoint,
            "joint rates alphadot_k, tail joint first",
            "rad/s",
            r,
        ),
    ]
};

/// Lower and upper bounds of the observation of an `n_links` robot ([`SWIM_OBS`] expanded).
pub fn obs_bounds(n_links: usize) -> (Vec<f32>, Vec<f32>) {
    obs_table::bounds(&SWIM_OBS, n_links - 1, false)
}

/// Names of the observation values of an `n_links` robot, in order ([`SWIM_OBS`] expanded).
pub fn obs_names(n_links: usize) -> Vec<String> {
    obs_table::names(&SWIM_OBS, n_links - 1, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn env_is_send() {
        assert_send::<SwimEnv>();
    }

    #[test]
    fn bounds_and_names_match_obs_dim() {
        let env = SwimEnv::new(SwimConfig::default()).unwrap();
        let (lo, hi) = obs_bounds(3);
        assert_eq!(lo.len(), env.obs_dim());
        assert_eq!(hi.len(), env.obs_dim());
        assert_eq!(obs_names(3).len(), env.obs_dim());
        assert_eq!(env.obs_dim(), 9);
        assert_eq!(env.action_dim(), 2);
    }
}
