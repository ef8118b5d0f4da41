//! The `PathFollowing` task (ENVS.md): follow a seeded random waypoint path in
//! the test-platform fluid at rest, in the `waveform` action mode.
//!
//! The agent sets the fractional waveform's alpha_w in [0, 1] and the turning
//! offset phi_t in [-phi_max, phi_max] once per decision (default 0.5 s, a
//! quarter of the 6-link robot's 2 s beat); the joints follow the discretized
//! waveform exactly (prescribed shape, [`PrescribedLoop`] of the guidance
//! module, phi_t ramping over the decision), so the action is what the LOS
//! baseline outputs. Waypoints switch by Algorithm 1 ([`WaypointManager`]).
//!
//! **Observation** (float32, 14 values, L the body length, theta_bar the
//! circular mean of the head angle at the decision times of the last beat,
//! beta the current segment's direction, theta_LOS the LOS heading [4.53]):
//!
//! | index | value | unit |
//! | --- | --- | --- |
//! | 0 | cross-track error e_w (positive left of the path) | L |
//! | 1 | along-track distance left on the segment, length - s_w | L |
//! | 2, 3 | sin, cos of theta_bar - beta | - |
//! | 4, 5 | sin, cos of theta_bar - theta_LOS | - |
//! | 6, 7 | head displacement over the last decision / control_dt, along and across theta_bar | L/s |
//! | 8 | change of theta_bar over the last decision / control_dt | rad/s |
//! | 9 | current alpha_w | - |
//! | 10 | current phi_t / phi_max | - |
//! | 11, 12 | sin, cos of the next segment's direction minus beta (0, 1 on the last) | - |
//! | 13 | distance from the head to the current waypoint | L |
//!
//! **Reward** per decision: `progress_weight * ds / L - cross_track_weight *
//! |e_w| / L - energy_weight * |P_joint| control_dt + waypoint_bonus * (waypoint
//! reached) - corridor_penalty * (left the corridor)`, ds the along-track
//! progress on the segment that was current at the decision's start and
//! P_joint the joint power at its end. Every term is reported in `info`.
//!
//! **Episode end**: terminated when every waypoint is reached (success), when
//! |e_w| exceeds `corridor` (failure) or on a numerical failure (never a NaN);
//! truncated after `max_episode_steps` decisions.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::swim::{Failure, check_obs_len};
use crate::config::RobotConfig;
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::guidance::los::{los_heading, path_frame};
use crate::guidance::{
    GaitCommand, InnerLoop, Path, PrescribedLoop, RandomPathConfig, WaypointManager, wrap_angle,
};
use crate::waveform::{Discretization, WaveShape};

/// Number of observation values.
pub const PATH_OBS_DIM: usize = 14;
/// Bound of the length-like observations (body lengths) and speeds (L/s).
const LENGTH_BOUND: f32 = 100.0;
/// Bound of the angular rate observation (rad/s).
const RATE_BOUND: f32 = 100.0;

/// Names of the `info` values of [`PathEnv::info`], in order.
pub const PATH_INFO_KEYS: [&str; PATH_N_INFO] = [
    "x_position",
    "y_position",
    "theta_head",
    "waypoint",
    "waypoints_reached",
    "cross_track",
    "along_track",
    "joint_power",
    "dissipated_power",
    "reward_progress",
    "reward_cross_track",
    "reward_energy",
    "reward_waypoint",
    "reward_corridor",
    "success",
    "elapsed_steps",
    "failure",
];
/// Number of `info` values.
pub const PATH_N_INFO: usize = 17;

/// Configuration of a [`PathEnv`]; every field has a default, unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathFollowingConfig {
    /// The robot. Default: the built-in `six_link` robot with the fractional
    /// waveform and the projection discretization (20x cheaper than fitting).
    pub robot: RobotConfig,
    /// Duration of one decision (s), > 0. Default 0.5.
    pub control_dt: f64,
    /// The random path generator; its `seed` is drawn per episode. Default:
    /// 4 segments of 0.5-1.0 m turning by up to 45 deg.
    pub path: RandomPathConfig,
    /// Acceptance radius r_a of a waypoint (m), > 0. Default 0.1.
    pub acceptance_radius: f64,
    /// Also accept a waypoint past its half-plane (Algorithm 1). Default true.
    pub half_plane: bool,
    /// LOS lookahead Delta (m) of the observation's LOS heading, > 0. Default 0.3.
    pub lookahead: f64,
    /// Largest turning offset phi_max (rad), in (0, pi/2]. Default 0.8.
    pub phi_max: f64,
    /// Half-width of the corridor around the current segment (m), > 0. Default 0.5.
    pub corridor: f64,
    /// Weight of the progress term (per body length). Default 1.
    pub progress_weight: f64,
    /// Weight of the cross-track term (per body length per decision). Default 0.1.
    pub cross_track_weight: f64,
    /// Weight of the energy term (per J). Default 0.
    pub energy_weight: f64,
    /// Bonus per waypoint reached. Default 1.
    pub waypoint_bonus: f64,
    /// Penalty for leaving the corridor. Default 10.
    pub corridor_penalty: f64,
    /// Half-width of the uniform noise on the start heading (rad), in [0, 1]. Default 0.1.
    pub reset_noise_scale: f64,
    /// Decisions before truncation; 0 disables it. Default 600 (300 s).
    pub max_episode_steps: u64,
}

impl Default for PathFollowingConfig {
    fn default() -> Self {
        let mut robot = crate::config::builtin("six_link").expect("the built-in six_link parses");
        robot.waveform.shape = WaveShape::Fractional;
        robot.waveform.discretization = Discretization::Projection;
        PathFollowingConfig {
            robot,
            control_dt: 0.5,
            path: RandomPathConfig::default(),
            acceptance_radius: 0.1,
            half_plane: true,
            lookahead: 0.3,
            phi_max: 0.8,
            corridor: 0.5,
            progress_weight: 1.0,
            cross_track_weight: 0.1,
            energy_weight: 0.0,
            waypoint_bonus: 1.0,
            corridor_penalty: 10.0,
            reset_noise_scale: 0.1,
            max_episode_steps: 600,
        }
    }
}

impl PathFollowingConfig {
    /// Parses a config from JSON text; errors name the field's dotted path.
    pub fn from_json(text: &str) -> Result<PathFollowingConfig> {
        let mut de = serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let msg = e.into_inner().to_string();
            let msg = msg.split(" at line ").next().unwrap_or(&msg).to_string();
            Error::config(path, msg)
        })
    }

    /// Checks every field, naming the offender.
    pub fn validate(&self) -> Result<()> {
        self.robot.resolve()?;
        if self.robot.waveform.shape != WaveShape::Fractional {
            return Err(Error::config(
                "robot.waveform.shape",
                "the waveform action mode sets alpha_w: the shape must be \"fractional\"",
            ));
        }
        require_positive("control_dt", self.control_dt)?;
        self.path.validate("path")?;
        require_positive("acceptance_radius", self.acceptance_radius)?;
        require_positive("lookahead", self.lookahead)?;
        crate::error::require_in_range("phi_max", self.phi_max, 1e-6, std::f64::consts::FRAC_PI_2)?;
        require_positive("corridor", self.corridor)?;
        require_non_negative("progress_weight", self.progress_weight)?;
        require_non_negative("cross_track_weight", self.cross_track_weight)?;
        require_non_negative("energy_weight", self.energy_weight)?;
        require_non_negative("waypoint_bonus", self.waypoint_bonus)?;
        require_non_negative("corridor_penalty", self.corridor_penalty)?;
        crate::error::require_in_range("reset_noise_scale", self.reset_noise_scale, 0.0, 1.0)
    }
}

/// What one decision of a [`PathEnv`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathOutcome {
    /// Reward of the decision.
    pub reward: f64,
    /// Success, corridor exit or numerical failure.
    pub terminated: bool,
    /// The time limit ended the episode.
    pub truncated: bool,
}

/// The running episode.
#[derive(Clone)]
struct Episode {
    inner: PrescribedLoop,
    wm: WaypointManager,
    /// Head angles at the decision times of the last beat (a ring).
    angles: Vec<f64>,
    next: usize,
    filled: usize,
    mean_angle: f64,
    prev_mean: f64,
    prev_pose: [f64; 3],
}

/// One `PathFollowing` environment.
#[derive(Clone)]
pub struct PathEnv {
    cfg: PathFollowingConfig,
    rng: Xoshiro256PlusPlus,
    ep: Option<Episode>,
    window: usize,
    body_length: f64,
    steps: u64,
    done: bool,
    info: [f64; PATH_N_INFO],
    error: Option<String>,
}

impl PathEnv {
    /// Builds the environment (validated config); call [`PathEnv::reset`] first.
    pub fn new(cfg: PathFollowingConfig) -> Result<PathEnv> {
        cfg.validate()?;
        let probe = PrescribedLoop::new(&cfg.robot, 0.0, [0.0, 0.0])?;
        let window = ((probe.period() / cfg.control_dt).round() as usize).max(1);
        Ok(PathEnv {
            body_length: probe.body_length(),
            cfg,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            ep: None,
            window,
            steps: 0,
            done: true,
            info: [0.0; PATH_N_INFO],
            error: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PathFollowingConfig {
        &self.cfg
    }

    /// Total chain length L (m).
    pub fn body_length(&self) -> f64 {
        self.body_length
    }

    /// The current episode's waypoints (m), the start first.
    pub fn waypoints(&self) -> Vec<[f64; 2]> {
        self.ep
            .as_ref()
            .map(|e| e.wm.path().points().to_vec())
            .unwrap_or_default()
    }

    /// The last step's (or reset's) info values, named by [`PATH_INFO_KEYS`].
    pub fn info(&self) -> &[f64; PATH_N_INFO] {
        &self.info
    }

    /// The error message of the last numerical failure, if the episode ended by one.
    pub fn failure_message(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Starts an episode: a new random path and start heading. `Some(seed)`
    /// reseeds the generator, `None` continues it.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        check_obs_len(obs, PATH_OBS_DIM)?;
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        let path_cfg = RandomPathConfig {
            seed: self.rng.random::<u64>(),
            ..self.cfg.path.clone()
        };
        let path = Path::random(&path_cfg)?;
        let wm = WaypointManager::new(path, self.cfg.acceptance_radius, self.cfg.half_plane)?;
        let c = self.cfg.reset_noise_scale;
        let theta0 = if c > 0.0 {
            self.rng.random_range(-c..=c)
        } else {
            0.0
        };
        let inner = PrescribedLoop::new(&self.cfg.robot, theta0, [0.0, 0.0])?;
        let pose = inner.head_pose();
        let mut angles = vec![0.0; self.window];
        angles[0] = pose[0];
        self.ep = Some(Episode {
            inner,
            wm,
            angles,
            next: 1 % self.window,
            filled: 1,
            mean_angle: pose[0],
            prev_mean: pose[0],
            prev_pose: pose,
        });
        self.steps = 0;
        self.done = false;
        self.error = None;
        let power = self.power()?;
        self.write_info([0.0; 5], false, power, Failure::None);
        self.observe(obs);
        Ok(())
    }

    fn power(&mut self) -> Result<(f64, f64)> {
        match &mut self.ep {
            Some(ep) => ep.inner.power(),
            None => Ok((0.0, 0.0)),
        }
    }

    /// One decision: `action` = (a_alpha, a_phi) in [-1, 1] (clipped, finite),
    /// alpha_w = (a_alpha + 1) / 2, phi_t = a_phi phi_max.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<PathOutcome> {
        if action.len() != 2 {
            return Err(Error::input(
                "action",
                format!("expected 2 values (alpha_w, phi_t), got {}", action.len()),
            ));
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(Error::input("action", format!("element {i} is not finite")));
        }
        check_obs_len(obs, PATH_OBS_DIM)?;
        if self.done || self.ep.is_none() {
            return Err(Error::input(
                "step",
                "the episode has ended (or never started): call reset first",
            ));
        }
        let cmd = GaitCommand {
            alpha_w: 0.5 * (f64::from(action[0].clamp(-1.0, 1.0)) + 1.0),
            phi_t: f64::from(action[1].clamp(-1.0, 1.0)) * self.cfg.phi_max,
        };
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        let ep = self.ep.as_mut().expect("checked above");
        let p0 = ep.inner.head_pose();
        let (w0, w1) = ep.wm.segment();
        let f0 = path_frame(w0, w1, [p0[1], p0[2]]);
        self.steps += 1;
        if let Err(e) = ep.inner.advance(cmd, dt) {
            return Ok(self.fail(e, obs));
        }
        let p1 = ep.inner.head_pose();
        let f1 = path_frame(w0, w1, [p1[1], p1[2]]);
        ep.prev_pose = p0;
        ep.prev_mean = ep.mean_angle;
        ep.angles[ep.next] = p1[0];
        ep.next = (ep.next + 1) % self.window;
        ep.filled = (ep.filled + 1).min(self.window);
        let (s, c) = ep.angles[..ep.filled]
            .iter()
            .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
        // Unwrap the mean next to the previous one so its rate is continuous.
        ep.mean_angle = ep.prev_mean + wrap_angle(s.atan2(c) - ep.prev_mean);
        let switched = ep.wm.update([p1[1], p1[2]]);
        let success = ep.wm.done();
        let frame = ep.wm.frame([p1[1], p1[2]]);
        let off = !success && frame.cross.abs() > self.cfg.corridor;
        let power = match self.power() {
            Ok(p) => p,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let terms = [
            self.cfg.progress_weight * (f1.along - f0.along) / l,
            -self.cfg.cross_track_weight * f1.cross.abs() / l,
            -self.cfg.energy_weight * power.0.abs() * dt,
            if switched {
                self.cfg.waypoint_bonus
            } else {
                0.0
            },
            if off { -self.cfg.corridor_penalty } else { 0.0 },
        ];
        let reward: f64 = terms.iter().sum();
        if !reward.is_finite() {
            return Ok(self.fail(Error::Numerical("non-finite reward".into()), obs));
        }
        let terminated = success || off;
        let truncated = !terminated
            && self.cfg.max_episode_steps > 0
            && self.steps >= self.cfg.max_episode_steps;
        self.done = terminated || truncated;
        self.write_info(terms, success, power, Failure::None);
        self.observe(obs);
        Ok(PathOutcome {
            reward,
            terminated,
            truncated,
        })
    }

    fn fail(&mut self, e: Error, obs: &mut [f32]) -> PathOutcome {
        self.error = Some(e.to_string());
        self.done = true;
        let pose = self.ep.as_ref().map(|ep| ep.prev_pose).unwrap_or_default();
        obs.fill(0.0);
        self.info = [0.0; PATH_N_INFO];
        self.info[0] = pose[1];
        self.info[1] = pose[2];
        self.info[2] = pose[0];
        self.info[15] = self.steps as f64;
        self.info[16] = f64::from(Failure::Numerical as u8);
        PathOutcome {
            reward: 0.0,
            terminated: true,
            truncated: false,
        }
    }

    fn write_info(&mut self, terms: [f64; 5], success: bool, power: (f64, f64), f: Failure) {
        let Some(ep) = &self.ep else { return };
        let p = ep.inner.head_pose();
        let frame = ep.wm.frame([p[1], p[2]]);
        self.info = [
            p[1],
            p[2],
            p[0],
            ep.wm.target() as f64,
            ep.wm.reached() as f64,
            frame.cross,
            frame.along,
            power.0,
            power.1,
            terms[0],
            terms[1],
            terms[2],
            terms[3],
            terms[4],
            f64::from(u8::from(success)),
            self.steps as f64,
            f64::from(f as u8),
        ];
    }

    fn observe(&self, obs: &mut [f32]) {
        let Some(ep) = &self.ep else { return };
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        let p = ep.inner.head_pose();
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
        let cmd = ep.inner.command();
        let lb = f64::from(LENGTH_BOUND);
        let vals = [
            (frame.cross / l).clamp(-lb, lb),
            ((frame.length - frame.along) / l).clamp(-lb, lb),
            e1s,
            e1c,
            e2s,
            e2c,
            ((dx * tc + dy * ts) / (dt * l)).clamp(-lb, lb),
            ((-dx * ts + dy * tc) / (dt * l)).clamp(-lb, lb),
            ((theta - ep.prev_mean) / dt).clamp(-f64::from(RATE_BOUND), f64::from(RATE_BOUND)),
            cmd.alpha_w,
            (cmd.phi_t / self.cfg.phi_max).clamp(-1.0, 1.0),
            turn.sin(),
            turn.cos(),
            ((q[0] - w1[0]).hypot(q[1] - w1[1]) / l).clamp(0.0, lb),
        ];
        for (o, v) in obs.iter_mut().zip(vals) {
            *o = v as f32;
        }
    }

    /// Observation values per step.
    pub fn obs_dim(&self) -> usize {
        PATH_OBS_DIM
    }

    /// Action values per step.
    pub fn action_dim(&self) -> usize {
        2
    }
}

/// Lower and upper observation bounds of [`PathEnv`].
pub fn path_obs_bounds() -> ([f32; PATH_OBS_DIM], [f32; PATH_OBS_DIM]) {
    let (lb, rb) = (LENGTH_BOUND, RATE_BOUND);
    let hi = [
        lb, lb, 1.0, 1.0, 1.0, 1.0, lb, lb, rb, 1.0, 1.0, 1.0, 1.0, lb,
    ];
    let mut lo = hi.map(|v| -v);
    lo[9] = 0.0; // alpha_w
    lo[13] = 0.0; // a distance
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn env_is_send() {
        assert_send::<PathEnv>();
    }
}
