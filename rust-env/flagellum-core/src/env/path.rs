//! The path tasks (ENVS.md): `PathFollowing`, a seeded random waypoint path in
//! the test-platform fluid at rest, and `VesselNavigation`, waypoints along a
//! straight vessel with pulsatile cardiovascular flow whose wall ends the
//! episode. Both are one [`PathEnv`], in any [`ActionMode`].
//!
//! One decision lasts `control_dt` (default 0.5 s, a quarter of the 6-link
//! robot's 2 s beat), split into sub-steps of `inner_dt` (0.05 s): the heading
//! mode's control samples, the waypoint switches (Algorithm 1) and the wall
//! checks happen at every sub-step.
//!
//! **Actions** (float32 in [-1, 1], clipped):
//!
//! * `waveform` (2): alpha_w = (a0 + 1) / 2, phi_t = a1 phi_max; both move
//!   linearly over the decision ([`PrescribedLoop`]).
//! * `heading` (1): heading offset delta = a0 heading_max relative to the
//!   current segment's direction beta; every sub-step the heading law
//!   [4.54] steers the beat-averaged head angle to beta + delta and the speed
//!   PI [4.47] sets alpha_w ([`NestedController::step_heading`]).
//! * `joint` (J): joint references a_k joint_max, reached by ideal servos along a
//!   smoothstep over the decision ([`JointServo`]).
//! * `torque` (J): joint torques a_k max_torque on the torque-driven dynamics
//!   with spring stops at +-joint_limit ([`TorqueDrive`]).
//!
//! **Observation** (float32; L the body length, J the joints, theta_bar the
//! circular mean of the head angle at the decision times of the last beat,
//! beta the current segment's direction, theta_LOS = beta + atan(-e_w / Delta)):
//!
//! | index | value | unit |
//! | --- | --- | --- |
//! | 0 | cross-track error e_w (positive left of the path) | L |
//! | 1 | along-track distance left on the segment | L |
//! | 2, 3 | sin, cos of theta_bar - beta | - |
//! | 4, 5 | sin, cos of theta_bar - theta_LOS | - |
//! | 6, 7 | head displacement over the last decision / control_dt, along and across theta_bar | L/s |
//! | 8 | change of theta_bar over the last decision / control_dt | rad/s |
//! | 9 | current alpha_w (0 in the joint and torque modes) | - |
//! | 10 | current phi_t / phi_max (0 in the joint and torque modes) | - |
//! | 11, 12 | sin, cos of the next segment's direction minus beta (0, 1 on the last) | - |
//! | 13 | distance from the head to the current waypoint | L |
//! | 14, 15 | fluid velocity at the head, along and across the head's axis | L/s |
//! | 16 .. 16+J | joint angles, tail joint first | rad |
//! | 16+J .. 16+2J | joint rates | rad/s |
//! | 16+2J, 17+2J | vessel only: sin, cos of the cardiac phase 2 pi (t + t_phase) / T | - |
//! | 18+2J | vessel only: wall clearance of the body (capsules) | L |
//!
//! **Reward** per decision: `progress_weight ds / L - cross_track_weight |e_w| / L
//! - energy_weight |P_joint| control_dt + waypoint_bonus (waypoints reached)
//! - corridor_penalty (left the corridor) - wall_penalty (touched the wall)`,
//! ds the along-track progress on the segment current at the decision's
//! start, P_joint the joint power at its end. Every term is in `info`.
//!
//! **Episode end**: terminated when every waypoint is reached (success), when
//! |e_w| exceeds `corridor` or the body touches the vessel wall (failure), or
//! on a numerical failure (never a NaN); truncated after `max_episode_steps`.

use std::sync::Arc;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::drive::{Drive, JointServo, TorqueDrive};
use super::nav_config::{ActionMode, PathFollowingConfig, TravelDirection};
use super::swim::{Failure, check_obs_len};
use crate::error::{Error, Result};
use crate::fluid::{Flow, Vessel};
use crate::guidance::los::{los_heading, path_frame};
use crate::guidance::{
    ControllerConfig, GaitCommand, HeadingConfig, InnerLoop, NestedController, Path,
    PrescribedLoop, RandomPathConfig, WaypointManager, wrap_angle,
};
use crate::swimmer::Swimmer;
use nalgebra::Vector2;

/// Observation values shared by every robot and task (before the joints).
pub const PATH_BASE_OBS: usize = 16;
/// Bound of the length-like observations (body lengths) and speeds (L/s).
const LENGTH_BOUND: f32 = 100.0;
/// Bound of the angular rate observations (rad/s).
const RATE_BOUND: f32 = 100.0;
/// Bound of the joint angle observations (rad).
const ANGLE_BOUND: f32 = std::f32::consts::PI;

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
    "reward_wall",
    "success",
    "left_corridor",
    "wall_hit",
    "wall_clearance",
    "flow_speed",
    "cardiac_phase",
    "time",
    "elapsed_steps",
    "failure",
];
/// Number of `info` values.
pub const PATH_N_INFO: usize = 24;
const I_STEPS: usize = 22;
const I_FAILURE: usize = 23;

/// What one decision of a [`PathEnv`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathOutcome {
    /// Reward of the decision.
    pub reward: f64,
    /// Success, corridor exit, wall contact or numerical failure.
    pub terminated: bool,
    /// The time limit ended the episode.
    pub truncated: bool,
}

/// The running episode's guidance state.
#[derive(Debug, Clone)]
struct Episode {
    wm: WaypointManager,
    /// Heading mode: heading and speed loops.
    controller: Option<NestedController>,
    /// Head angles at the decision times of the last beat (a ring).
    angles: Vec<f64>,
    next: usize,
    filled: usize,
    mean_angle: f64,
    prev_mean: f64,
    prev_pose: [f64; 3],
    /// Time into the cardiac beat at t = 0 of the flow table (s).
    t_start: f64,
}

/// One `PathFollowing` or `VesselNavigation` environment.
#[derive(Debug, Clone)]
pub struct PathEnv {
    cfg: PathFollowingConfig,
    rng: Xoshiro256PlusPlus,
    drive: Drive,
    vessel: Option<Arc<Vessel>>,
    /// Period of the flow's beat (s), vessel task with a pulsatile flow.
    cardiac_period: Option<f64>,
    ep: Option<Episode>,
    window: usize,
    period: f64,
    n_sub: usize,
    body_length: f64,
    n_joints: usize,
    obs_dim: usize,
    action_dim: usize,
    lengths: Vec<f64>,
    radii: Vec<f64>,
    alpha: Vec<f64>,
    rate: Vec<f64>,
    /// Joint references (joint mode) or torques (torque mode) of the decision.
    targets: Vec<f64>,
    steps: u64,
    done: bool,
    info: [f64; PATH_N_INFO],
    error: Option<String>,
}

/// The heading loop's config in the heading mode.
fn heading_controller(cfg: &PathFollowingConfig) -> ControllerConfig {
    ControllerConfig {
        control_dt: cfg.control_dt / (cfg.control_dt / cfg.inner_dt).round().max(1.0),
        acceptance_radius: cfg.acceptance_radius,
        half_plane: cfg.half_plane,
        heading: HeadingConfig {
            lookahead: cfg.lookahead,
            k_ph: cfg.k_ph,
            phi_max: cfg.phi_max,
        },
        speed: cfg.speed.clone(),
    }
}

impl PathEnv {
    /// Builds the environment (validated config; a vessel's flow table is
    /// computed here, once); call [`PathEnv::reset`] first.
    pub fn new(cfg: PathFollowingConfig) -> Result<PathEnv> {
        cfg.validate()?;
        let mut swimmer = Swimmer::from_config(&cfg.robot)?;
        let (vessel, cardiac_period) = match &cfg.vessel {
            Some(task) => {
                let flow = task
                    .flow()
                    .build_in(cfg.robot.fluid.viscosity, cfg.robot.fluid.density);
                let flow = flow.map_err(|e| match e {
                    Error::InvalidConfig { field, reason } => {
                        Error::config(field.replacen("fluid.flow", "vessel", 1), reason)
                    }
                    other => other,
                })?;
                let Flow::Vessel(v) = flow else {
                    unreachable!("a vessel config builds a vessel")
                };
                let v = Arc::new((*v).clone().with_flow_scale(task.flow_scale)?);
                swimmer.set_flow(Flow::Vessel(v.clone()));
                let period = v.beat_period();
                (Some(v), period)
            }
            None => (None, None),
        };
        let links = swimmer.links().clone();
        let n_joints = swimmer.n_joints();
        let period = cfg.robot.waveform.period();
        let drive = match cfg.action_mode {
            ActionMode::Waveform | ActionMode::Heading => {
                Drive::Gait(Box::new(PrescribedLoop::with_swimmer(swimmer, &cfg.robot)?))
            }
            ActionMode::Joint => Drive::Joint(JointServo::new(swimmer, &cfg.robot)),
            ActionMode::Torque => {
                let k = cfg.joint_limit_stiffness.unwrap_or(10.0 * cfg.max_torque);
                Drive::Torque(TorqueDrive::new(swimmer, &cfg.robot, cfg.joint_limit, k))
            }
        };
        if cfg.action_mode == ActionMode::Heading {
            // Validates the heading loop (its sample time against the beat).
            NestedController::new(&heading_controller(&cfg), None, period, 1.0, 0.5)?;
        }
        let body_length = links.length.iter().sum();
        let window = ((period / cfg.control_dt).round() as usize).max(1);
        let obs_dim = PATH_BASE_OBS + 2 * n_joints + if vessel.is_some() { 3 } else { 0 };
        Ok(PathEnv {
            action_dim: cfg.action_dim(n_joints),
            n_sub: (cfg.control_dt / cfg.inner_dt).round().max(1.0) as usize,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            drive,
            vessel,
            cardiac_period,
            ep: None,
            window,
            period,
            body_length,
            n_joints,
            obs_dim,
            lengths: links.length.clone(),
            radii: links.radius.clone(),
            alpha: vec![0.0; n_joints],
            rate: vec![0.0; n_joints],
            targets: vec![0.0; n_joints],
            steps: 0,
            done: true,
            info: [0.0; PATH_N_INFO],
            error: None,
            cfg,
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

    /// Observation values per decision.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action values per decision.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Number of info values.
    pub fn n_info(&self) -> usize {
        PATH_N_INFO
    }

    /// The vessel (VesselNavigation), with its scaled flow.
    pub fn vessel(&self) -> Option<&Vessel> {
        self.vessel.as_deref()
    }

    /// Largest |centre-line speed| of the (scaled) flow over a beat (m/s),
    /// sampled at 500 instants; 0 without a vessel.
    pub fn peak_flow_speed(&self) -> f64 {
        let Some(v) = &self.vessel else { return 0.0 };
        let period = self.cardiac_period.unwrap_or(1.0);
        (0..500)
            .map(|i| v.axial_velocity(0.0, period * f64::from(i) / 500.0).abs())
            .fold(0.0, f64::max)
    }

    /// The current episode's waypoints (m), the start first.
    pub fn waypoints(&self) -> Vec<[f64; 2]> {
        self.ep
            .as_ref()
            .map(|e| e.wm.path().points().to_vec())
            .unwrap_or_default()
    }

    /// Every link's (theta_i, x_i, y_i) (rad, m), index 0 the tail tip.
    pub fn link_poses(&mut self) -> Result<Vec<[f64; 3]>> {
        let flat = self.drive.link_poses()?;
        Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    /// The last step's (or reset's) info values, named by [`PATH_INFO_KEYS`].
    pub fn info(&self) -> &[f64; PATH_N_INFO] {
        &self.info
    }

    /// The error message of the last numerical failure, if the episode ended by one.
    pub fn failure_message(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The episode's path: PathFollowing's random path, or VesselNavigation's
    /// waypoints along the axis (downstream +x or upstream -x) with random
    /// lateral offsets.
    fn draw_path(&mut self) -> Result<Path> {
        match &self.cfg.vessel {
            None => {
                let path_cfg = RandomPathConfig {
                    seed: self.rng.random::<u64>(),
                    ..self.cfg.path.clone()
                };
                Path::random(&path_cfg)
            }
            Some(task) => {
                let sign = match task.direction {
                    TravelDirection::Downstream => 1.0,
                    TravelDirection::Upstream => -1.0,
                    TravelDirection::Random => {
                        if self.rng.random::<bool>() {
                            1.0
                        } else {
                            -1.0
                        }
                    }
                };
                let step = task.length / task.n_segments as f64;
                let lat = task.lateral * task.radius;
                let mut pts = vec![[0.0, 0.0]];
                for k in 1..=task.n_segments {
                    let y = if lat > 0.0 {
                        self.rng.random_range(-lat..=lat)
                    } else {
                        0.0
                    };
                    pts.push([sign * step * k as f64, y]);
                }
                Path::new(pts, "vessel")
            }
        }
    }

    /// Starts an episode: a new path, start heading (and cardiac phase).
    /// `Some(seed)` reseeds the generator, `None` continues it.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        check_obs_len(obs, self.obs_dim)?;
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        let path = self.draw_path()?;
        let pts = path.points();
        let beta0 = (pts[1][1] - pts[0][1]).atan2(pts[1][0] - pts[0][0]);
        let wm = WaypointManager::new(path, self.cfg.acceptance_radius, self.cfg.half_plane)?;
        let c = self.cfg.reset_noise_scale;
        let theta0 = beta0
            + if c > 0.0 {
                self.rng.random_range(-c..=c)
            } else {
                0.0
            };
        let random_phase = self.cfg.vessel.as_ref().is_some_and(|v| v.random_phase);
        let t_start = match self.cardiac_period {
            Some(period) if random_phase => self.rng.random_range(0.0..period),
            _ => 0.0,
        };
        self.drive.restart(theta0, [0.0, 0.0], t_start)?;
        let controller = if self.cfg.action_mode == ActionMode::Heading {
            Some(NestedController::new(
                &heading_controller(&self.cfg),
                None,
                self.period,
                self.body_length,
                self.cfg.speed.alpha_w0,
            )?)
        } else {
            None
        };
        let pose = self.drive.head_pose();
        let mut angles = vec![0.0; self.window];
        angles[0] = pose[0];
        self.ep = Some(Episode {
            wm,
            controller,
            angles,
            next: 1 % self.window,
            filled: 1,
            mean_angle: pose[0],
            prev_mean: pose[0],
            prev_pose: pose,
            t_start,
        });
        self.steps = 0;
        self.done = false;
        self.error = None;
        let outcome = self
            .drive
            .power()
            .and_then(|p| self.observe(obs).map(|c| (p, c)));
        let (power, clearance) = outcome.map_err(|e| Error::Numerical(format!("reset: {e}")))?;
        self.write_info([0.0; 6], [false; 3], power, clearance);
        Ok(())
    }

    /// One decision: `action` (action_dim values in [-1, 1], clipped, finite).
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<PathOutcome> {
        if action.len() != self.action_dim {
            return Err(Error::input(
                "action",
                format!(
                    "expected {} values ({:?} mode), got {}",
                    self.action_dim,
                    self.cfg.action_mode,
                    action.len()
                ),
            ));
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(Error::input("action", format!("element {i} is not finite")));
        }
        check_obs_len(obs, self.obs_dim)?;
        if self.done || self.ep.is_none() {
            return Err(Error::input(
                "step",
                "the episode has ended (or never started): call reset first",
            ));
        }
        self.steps += 1;
        match self.decide(action) {
            Ok((ds, switched, wall)) => self.finish(ds, switched, wall, obs),
            Err(e) => Ok(self.fail(e, obs)),
        }
    }

    /// Runs one decision's sub-steps; returns (along-track progress on the
    /// starting segment (m), waypoints reached, wall touched).
    fn decide(&mut self, action: &[f32]) -> Result<(f64, usize, bool)> {
        let a = |k: usize| f64::from(action[k].clamp(-1.0, 1.0));
        let (dt, n) = (self.cfg.control_dt, self.n_sub);
        let h = dt / n as f64;
        let ep = self.ep.as_mut().expect("checked by step");
        let p0 = self.drive.head_pose();
        let (w0, w1) = ep.wm.segment();
        let f0 = path_frame(w0, w1, [p0[1], p0[2]]);
        let mut switched = 0;
        let mut wall = false;
        let targets = &mut self.targets;
        let from = self.drive.command();
        match self.cfg.action_mode {
            ActionMode::Joint => {
                for (k, t) in targets.iter_mut().take(self.n_joints).enumerate() {
                    *t = a(k) * self.cfg.joint_max;
                }
                if let Drive::Joint(j) = &mut self.drive {
                    j.begin(targets, dt)?;
                }
            }
            ActionMode::Torque => {
                for (k, t) in targets.iter_mut().take(self.n_joints).enumerate() {
                    *t = a(k) * self.cfg.max_torque;
                }
            }
            _ => {}
        }
        for j in 0..n {
            match (&mut self.drive, self.cfg.action_mode) {
                (Drive::Gait(g), ActionMode::Waveform) => {
                    let from = from.expect("a gait drive has a command");
                    let s = (j + 1) as f64 / n as f64;
                    let alpha_w = 0.5 * (a(0) + 1.0);
                    let phi_t = a(1) * self.cfg.phi_max;
                    let cmd = GaitCommand {
                        alpha_w: from.alpha_w + s * (alpha_w - from.alpha_w),
                        phi_t: from.phi_t + s * (phi_t - from.phi_t),
                    };
                    g.advance(cmd, h)?;
                }
                (Drive::Gait(g), ActionMode::Heading) => {
                    let pose = g.head_pose();
                    let beta = ep.wm.frame([pose[1], pose[2]]).beta;
                    let ctrl = ep
                        .controller
                        .as_mut()
                        .expect("heading mode has a controller");
                    let out = ctrl.step_heading(pose, beta + a(0) * self.cfg.heading_max)?;
                    g.advance(out.command, h)?;
                }
                (Drive::Joint(s), _) => s.run(h)?,
                (Drive::Torque(d), _) => d.advance(targets, h)?,
                _ => unreachable!("the drive matches the action mode"),
            }
            let p = self.drive.head_pose();
            if ep.wm.update([p[1], p[2]]) {
                switched += 1;
            }
            if let Some(v) = &self.vessel {
                let poses = self.drive.link_poses()?;
                if v.chain_clearance(&poses, &self.lengths, &self.radii) < 0.0 {
                    wall = true;
                }
            }
            if wall || ep.wm.done() {
                break;
            }
        }
        let p1 = self.drive.head_pose();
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
        Ok((f1.along - f0.along, switched, wall))
    }

    fn finish(
        &mut self,
        ds: f64,
        switched: usize,
        wall: bool,
        obs: &mut [f32],
    ) -> Result<PathOutcome> {
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        let power = match self.drive.power() {
            Ok(p) => p,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let clearance = match self.observe(obs) {
            Ok(c) => c,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let ep = self.ep.as_ref().expect("checked by step");
        let p = self.drive.head_pose();
        let frame = ep.wm.frame([p[1], p[2]]);
        let success = ep.wm.done();
        let off = frame.cross.abs() > self.cfg.corridor;
        let c = &self.cfg;
        let terms = [
            c.progress_weight * ds / l,
            -c.cross_track_weight * frame.cross.abs() / l,
            -c.energy_weight * power.0.abs() * dt,
            c.waypoint_bonus * switched as f64,
            if off { -c.corridor_penalty } else { 0.0 },
            if wall { -c.wall_penalty } else { 0.0 },
        ];
        let reward: f64 = terms.iter().sum();
        if !reward.is_finite() {
            return Ok(self.fail(Error::Numerical("non-finite reward".into()), obs));
        }
        let terminated = success || off || wall;
        let truncated = !terminated
            && self.cfg.max_episode_steps > 0
            && self.steps >= self.cfg.max_episode_steps;
        self.done = terminated || truncated;
        self.write_info(terms, [success, off, wall], power, clearance);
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
        self.info[I_STEPS] = self.steps as f64;
        self.info[I_FAILURE] = f64::from(Failure::Numerical as u8);
        PathOutcome {
            reward: 0.0,
            terminated: true,
            truncated: false,
        }
    }

    /// Cardiac phase in [0, 1) now (0 without a pulsatile flow).
    fn cardiac_phase(&self) -> f64 {
        match self.cardiac_period {
            Some(period) => {
                let t = self.drive.time() + self.vessel.as_ref().map_or(0.0, |v| v.phase());
                (t / period).rem_euclid(1.0)
            }
            None => 0.0,
        }
    }

    fn write_info(&mut self, terms: [f64; 6], flags: [bool; 3], power: (f64, f64), clear: f64) {
        let Some(ep) = &self.ep else { return };
        let p = self.drive.head_pose();
        let frame = ep.wm.frame([p[1], p[2]]);
        let t = self.drive.time();
        let flow_speed = match &self.vessel {
            Some(v) => v.axial_velocity(0.0, t),
            None => {
                let f = self
                    .drive
                    .swimmer()
                    .flow()
                    .sample(&Vector2::new(p[1], p[2]), t);
                f.velocity.norm()
            }
        };
        let b = |f: bool| f64::from(u8::from(f));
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
            terms[5],
            b(flags[0]),
            b(flags[1]),
            b(flags[2]),
            clear,
            flow_speed,
            self.cardiac_phase(),
            t - ep.t_start,
            self.steps as f64,
            f64::from(Failure::None as u8),
        ];
    }

    /// Writes the observation; returns the wall clearance (m; +inf without a vessel).
    fn observe(&mut self, obs: &mut [f32]) -> Result<f64> {
        let (l, dt) = (self.body_length, self.cfg.control_dt);
        self.drive.joint_state(&mut self.alpha, &mut self.rate)?;
        let clearance = match &self.vessel {
            Some(v) => {
                let poses = self.drive.link_poses()?;
                v.chain_clearance(&poses, &self.lengths, &self.radii)
            }
            None => f64::INFINITY,
        };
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
        let vx = v.velocity.x;
        let vy = v.velocity.y;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn env_is_send() {
        assert_send::<PathEnv>();
    }

    #[test]
    fn bounds_match_the_observation_length() {
        for vessel in [false, true] {
            let mut cfg = if vessel {
                PathFollowingConfig::vessel_navigation()
            } else {
                PathFollowingConfig::default()
            };
            cfg.vessel
                .iter_mut()
                .for_each(|v| v.flow_rate = crate::fluid::FlowRateConfig::Constant { value: 1e-4 });
            let mut env = PathEnv::new(cfg).unwrap();
            let (lo, hi) = path_obs_bounds(6, vessel);
            assert_eq!(lo.len(), env.obs_dim());
            let mut obs = vec![0.0; env.obs_dim()];
            env.reset(Some(3), &mut obs).unwrap();
            for _ in 0..4 {
                env.step(&[0.0, 0.3], &mut obs).unwrap();
                for (k, v) in obs.iter().enumerate() {
                    assert!(lo[k] <= *v && *v <= hi[k], "obs {k} = {v}");
                }
            }
        }
    }
}
