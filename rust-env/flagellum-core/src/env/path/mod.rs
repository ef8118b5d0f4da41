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
//! * `waveform` (2): alpha_w = (a0 + 1) / 2, phi_t = a1 phi_max; the gait
//!   moves to them along one smoothstep over the decision ([`PrescribedLoop`]).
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
//! - energy_weight E + waypoint_bonus (waypoints reached)
//! - corridor_penalty (left the corridor) - wall_penalty (touched the wall)`,
//! ds the along-track progress on the segment current at the decision's
//! start, E the energy dissipated in the fluid during the decision (J,
//! integrated over every physics step). Every term is in `info`
//! ([`PATH_INFO`]).
//!
//! **Paths**: the config's fixed waypoints or built-in path, else the seeded
//! generator (PathFollowing: random turns; VesselNavigation: along the axis,
//! downstream or upstream); [`PathEnv::reset_with`] replaces the path for one
//! episode. The files: `observe.rs` (the observation), `integration.rs` (how a
//! decision is integrated per drive); the path generators live in
//! [`crate::guidance`], the joint level in [`crate::drive`].
//!
//! **Episode end**: terminated when every waypoint is reached (success), when
//! |e_w| exceeds `corridor` or the body touches the vessel wall (failure), or
//! on a numerical failure (never a NaN); truncated after `max_episode_steps`.

mod decision;
mod integration;
mod observe;

use decision::{build_drive, heading_controller};

pub use observe::{PATH_BASE_OBS, PATH_OBS, path_obs_bounds, path_obs_names};

use std::sync::Arc;

use nalgebra::Vector2;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::info::{PATH_INFO, PATH_N_INFO, path_info_index};
use super::nav_config::{
    ActionMode, Actuation, PathFollowingConfig, TravelDirection, check_in_lumen,
};
use super::swim::{Failure, check_obs_len};
use crate::drive::{Drive, JointServo, MotorJoints, PrescribedLoop, TorqueDrive};
use crate::error::{Error, Result};
use crate::fluid::{Flow, Vessel};
use crate::guidance::los::path_frame;
use crate::guidance::{
    ControllerConfig, HeadingConfig, InnerLoop, NestedController, Path, WaypointManager, axis_path,
    wrap_angle,
};
use crate::swimmer::Swimmer;

const I_STEPS: usize = path_info_index("elapsed_steps");
const I_FAILURE: usize = path_info_index("failure");

/// What one decision of a [`PathEnv`] produced.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PathOutcome {
    /// Reward of the decision.
    pub reward: f64,
    /// Success, corridor exit, wall contact or numerical failure.
    pub terminated: bool,
    /// The time limit ended the episode.
    pub truncated: bool,
}

/// The running episode's guidance state.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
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
    /// Sub-steps swum this episode: the clock is `t_start + sub_steps h`,
    /// counted rather than summed so it does not drift (`info["time"]`).
    sub_steps: u64,
}

impl Episode {
    /// Adds the head angle at a decision time to the beat ring and updates
    /// the circular mean (unwrapped next to the previous mean, so its rate is
    /// continuous).
    fn push_angle(&mut self, theta: f64) {
        let window = self.angles.len();
        self.prev_mean = self.mean_angle;
        self.angles[self.next] = theta;
        self.next = (self.next + 1) % window;
        self.filled = (self.filled + 1).min(window);
        let (s, c) = self.angles[..self.filled]
            .iter()
            .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
        self.mean_angle = self.prev_mean + wrap_angle(s.atan2(c) - self.prev_mean);
    }
}

/// One `PathFollowing` or `VesselNavigation` environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PathEnv {
    cfg: PathFollowingConfig,
    rng: Xoshiro256PlusPlus,
    drive: Drive,
    /// The vessel (the swimmer's flow field's own `Arc`), stored once per snapshot.
    #[serde(
        serialize_with = "crate::shared_table::serialize_opt",
        deserialize_with = "crate::shared_table::deserialize_opt"
    )]
    vessel: Option<Arc<Vessel>>,
    /// Period of the flow's beat (s), vessel task with a pulsatile flow.
    cardiac_period: Option<f64>,
    /// The config's fixed path (waypoints or a built-in), if any.
    fixed_path: Option<Path>,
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
    /// Scratch: generalized coordinates (N+2) and link poses (3 N).
    z: Vec<f64>,
    poses: Vec<f64>,
    /// (Dissipated energy, joint work) at the decision's start (J).
    energy_mark: (f64, f64),
    steps: u64,
    done: bool,
    info: [f64; PATH_N_INFO],
    error: Option<String>,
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
        let n_links = swimmer.n_links();
        let period = cfg.robot.waveform.period();
        let drive = build_drive(&cfg, swimmer)?;
        if cfg.action_mode == ActionMode::Heading {
            // Validates the heading loop (its sample time against the beat).
            NestedController::new(&heading_controller(&cfg), None, period, 1.0, 0.5)?;
        }
        let body_length = links.length.iter().sum();
        let window = ((period / cfg.control_dt).round() as usize).max(1);
        let obs_dim = PATH_BASE_OBS + 2 * n_joints + if vessel.is_some() { 3 } else { 0 };
        Ok(PathEnv {
            action_dim: cfg.action_dim(n_joints),
            n_sub: cfg.sub_steps(),
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            drive,
            vessel,
            cardiac_period,
            fixed_path: cfg.path.fixed()?,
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
            z: vec![0.0; n_links + 2],
            poses: vec![0.0; 3 * n_links],
            energy_mark: (0.0, 0.0),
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

    /// The vessel's shared handle: one allocation for the env and its
    /// swimmer's flow field, and for every env of a batch (also after loading
    /// a snapshot, which stores the vessel's flow table once).
    pub fn vessel_handle(&self) -> Option<&Arc<Vessel>> {
        self.vessel.as_ref()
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
        self.drive
            .level_mut()
            .write_link_poses(&mut self.z, &mut self.poses)?;
        Ok(self
            .poses
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect())
    }

    /// The last step's (or reset's) info values, named and typed by [`PATH_INFO`].
    pub fn info(&self) -> &[f64; PATH_N_INFO] {
        &self.info
    }

    /// The error message of the last numerical failure, if the episode ended by one.
    pub fn failure_message(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The episode's generated path: PathFollowing's random path, or
    /// VesselNavigation's waypoints along the axis (downstream +x or upstream
    /// -x) with random lateral offsets.
    fn draw_path(&mut self) -> Result<Path> {
        let p = &self.cfg.path;
        match &self.cfg.vessel {
            None => {
                let generator = crate::guidance::RandomPathConfig {
                    seed: self.rng.random::<u64>(),
                    ..p.generator()
                };
                Path::random(&generator)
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
                let lateral = task.lateral * task.radius;
                let (n, lo, hi) = (p.n_segments, p.min_length, p.max_length);
                axis_path(&mut self.rng, n, lo, hi, sign, lateral)
            }
        }
    }

    /// Starts an episode: a new path, start heading (and cardiac phase).
    /// `Some(seed)` reseeds the generator, `None` continues it.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        self.reset_with(seed, None, obs)
    }

    /// [`PathEnv::reset`] on the given waypoints (m; the first is the start,
    /// where the head starts, heading along the first segment plus the start
    /// noise) instead of the config's path, for this episode only; the seed
    /// still draws everything else. Errors name `options.waypoints`.
    pub fn reset_with(
        &mut self,
        seed: Option<u64>,
        waypoints: Option<Vec<[f64; 2]>>,
        obs: &mut [f32],
    ) -> Result<()> {
        check_obs_len(obs, self.obs_dim)?;
        let given = match waypoints {
            Some(w) => {
                let path = Path::new(w, "options.waypoints")?;
                if let Some(v) = &self.cfg.vessel {
                    check_in_lumen(&path, v.radius, &self.cfg.robot, "options.waypoints")?;
                }
                Some(path)
            }
            None => None,
        };
        if let Some(s) = seed {
            self.rng = Xoshiro256PlusPlus::seed_from_u64(s);
        }
        let path = match (given, &self.fixed_path) {
            (Some(p), _) => p,
            (None, Some(p)) => p.clone(),
            (None, None) => self.draw_path()?,
        };
        let pts = path.points();
        let start = pts[0];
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
        if self.cfg.current.is_active() {
            let cur = &self.cfg.current;
            let speed = if cur.max_speed > cur.min_speed {
                self.rng.random_range(cur.min_speed..=cur.max_speed)
            } else {
                cur.min_speed
            };
            let dir = match cur.direction_deg {
                Some(d) => d.to_radians(),
                None => self.rng.random_range(0.0..std::f64::consts::TAU),
            };
            let (s, c) = dir.sin_cos();
            self.drive
                .level_mut()
                .set_flow(Flow::Uniform(Vector2::new(speed * c, speed * s)));
        }
        self.drive.level_mut().restart(theta0, start, t_start)?;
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
        let pose = self.drive.level().head_pose();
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
            sub_steps: 0,
        });
        self.steps = 0;
        self.done = false;
        self.error = None;
        self.energy_mark = self.drive.level().energy();
        let outcome = self
            .drive
            .level_mut()
            .power()
            .and_then(|p| self.observe(obs).map(|c| (p, c)));
        let (power, clearance) = outcome.map_err(|e| Error::Numerical(format!("reset: {e}")))?;
        self.write_info([0.0; 6], [false; 3], power, (0.0, 0.0), clearance);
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
        self.energy_mark = self.drive.level().energy();
        self.drive.mark_motor();
        match self.decide(action) {
            Ok((ds, switched, wall)) => self.finish(ds, switched, wall, obs),
            Err(e) => Ok(self.fail(e, obs)),
        }
    }

    fn finish(
        &mut self,
        ds: f64,
        switched: usize,
        wall: bool,
        obs: &mut [f32],
    ) -> Result<PathOutcome> {
        let l = self.body_length;
        let power = match self.drive.level_mut().power() {
            Ok(p) => p,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let clearance = match self.observe(obs) {
            Ok(c) => c,
            Err(e) => return Ok(self.fail(e, obs)),
        };
        let (e1, j1) = self.drive.level().energy();
        let energy = (e1 - self.energy_mark.0, j1 - self.energy_mark.1);
        let ep = self.ep.as_ref().expect("checked by step");
        let p = self.drive.level().head_pose();
        let frame = ep.wm.frame([p[1], p[2]]);
        let success = ep.wm.done();
        let off = frame.cross.abs() > self.cfg.corridor;
        let c = &self.cfg;
        let terms = [
            c.progress_weight * ds / l,
            -c.cross_track_weight * frame.cross.abs() / l,
            -c.energy_weight * energy.0,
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
        self.write_info(terms, [success, off, wall], power, energy, clearance);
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
        self.info[path_info_index("x_position")] = pose[1];
        self.info[path_info_index("y_position")] = pose[2];
        self.info[path_info_index("theta_head")] = pose[0];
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
                let t = self.drive.level().time() + self.vessel.as_ref().map_or(0.0, |v| v.phase());
                (t / period).rem_euclid(1.0)
            }
            None => 0.0,
        }
    }

    /// Writes the info record ([`PATH_INFO`]): reward `terms`, flags
    /// (success, left corridor, wall), (joint power, dissipation) now (W), the
    /// decision's (dissipated energy, joint work) (J) and the wall clearance (m).
    fn write_info(
        &mut self,
        terms: [f64; 6],
        flags: [bool; 3],
        power: (f64, f64),
        energy: (f64, f64),
        clear: f64,
    ) {
        let Some(ep) = &self.ep else { return };
        let p = self.drive.level().head_pose();
        let frame = ep.wm.frame([p[1], p[2]]);
        let t = self.drive.level().time();
        let flow_speed = match &self.vessel {
            Some(v) => v.axial_velocity(0.0, t),
            None => {
                let f = self
                    .drive
                    .level()
                    .swimmer()
                    .flow()
                    .sample(&Vector2::new(p[1], p[2]), t);
                f.velocity.norm()
            }
        };
        let b = |f: bool| f64::from(u8::from(f));
        let motor = self
            .drive
            .level()
            .motor()
            .map(MotorJoints::report)
            .unwrap_or_default();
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
            energy.0,
            energy.1,
            motor.electrical_energy,
            motor.max_torque,
            motor.max_voltage,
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
            ep.sub_steps as f64 * (self.cfg.control_dt / self.n_sub as f64),
            self.steps as f64,
            f64::from(Failure::None as u8),
        ];
        debug_assert_eq!(PATH_INFO[9].name, "energy");
        debug_assert_eq!(PATH_INFO[13].name, "max_voltage");
    }
}

#[cfg(test)]
mod tests;
