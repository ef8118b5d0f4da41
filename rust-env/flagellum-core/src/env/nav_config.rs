//! Configuration of the path tasks (`PathFollowing`, `VesselNavigation`):
//! one struct for both, the vessel task being the one with a [`VesselTask`].

use serde::{Deserialize, Serialize};

use crate::cardio::{CvsParams, FlowSite};
use crate::config::RobotConfig;
use crate::error::{Error, Result, require_in_range, require_positive};
use crate::fluid::FlowConfig;
use crate::fluid::{FlowRateConfig, PhysiologicalVessel, Profile};
use crate::guidance::{Path, PathSpec, RandomPathConfig, SpeedConfig};
use crate::waveform::{Discretization, WaveShape};

use super::Task;

mod scene;

pub use scene::{CurrentConfig, PathConfig, TravelDirection, VesselTask};

/// Largest `max_torque` of the path tasks' torque mode (N m): 0.1 N m, 46
/// times the largest joint torque of the 6-link robot's harmonic beat
/// (2.17e-3 N m) and 33 times the default. The torque mode integrates
/// adaptively and its cost grows in proportion to the torque (its stops'
/// default stiffness is 10 max_torque per rad): measured on 2026-12-21 on the
/// loaded 2-core machine, a 0.5 s decision of all-ones actions takes 11 ms at
/// the default, 1.1 s at 1 N m and 0.22 s at this bound; max_torque = 100
/// took 10 s. A longer decision at this bound is stopped by the work limit
/// ([`crate::integrate::MAX_STEPS_PER_DECISION`]).
pub const MAX_PATH_TORQUE: f64 = 0.1;

/// Largest `control_dt` of the path tasks (s): 60 s, a fifth of a default
/// episode (and Swim's bound); it was 600 s, a decision of hours in the
/// torque mode.
pub const MAX_PATH_CONTROL_DT: f64 = 60.0;

/// Largest vessel radius (m): 10 m, forty times the default lumen.
pub const MAX_VESSEL_RADIUS: f64 = 10.0;

/// Largest centre-line speed a given vessel flow rate may drive (m/s): 10 m/s,
/// ten times the aorta's systolic peak.
pub const MAX_FLOW_SPEED: f64 = 10.0;

/// Largest acceptance radius, lookahead and corridor half-width (m): 1 km.
pub const MAX_GUIDANCE_LENGTH: f64 = 1e3;

/// Largest reward weight, bonus or penalty: 1e6.
pub const MAX_REWARD_WEIGHT: f64 = 1e6;

/// What the agent sets (ENVS.md, "Actions"); every action value is in [-1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// (alpha_w, phi_t): the fractional order and the turning offset; the
    /// joints follow the waveform exactly.
    #[default]
    Waveform,
    /// A heading offset relative to the current segment's direction; the
    /// heading law [4.54] and the speed PI [4.47] stay classical.
    Heading,
    /// Joint angle references, reached by ideal servos over each decision.
    Joint,
    /// Joint torques.
    Torque,
}

/// How the joints follow their references in the `waveform`, `heading` and
/// `joint` modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// Ideal servos: the joints follow the reference exactly.
    #[default]
    Ideal,
    /// The thesis's PID joint controllers driving geared DC motors
    /// ([`crate::drive::MotorJoints`], parameters under `motor`).
    Motor,
}

/// Configuration of a path-task environment; every field has a default,
/// unknown fields are rejected. `vessel = None` is `PathFollowing`,
/// `Some` is `VesselNavigation` (then `path` is unused).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathFollowingConfig {
    /// The robot. Default: the built-in `six_link` robot with the fractional
    /// waveform and the projection discretization (20x cheaper than fitting).
    pub robot: RobotConfig,
    /// What the agent sets. Default waveform.
    pub action_mode: ActionMode,
    /// How the joints follow the waveform, heading and joint modes'
    /// references: `ideal` servos (default) or the thesis's PID + geared DC
    /// `motor`s (not for the torque mode, whose action is the torque).
    pub actuation: Actuation,
    /// Motor actuation: the motors, PID gains, sample time and body step
    /// (defaults: Table 5.2, Table 6.1, 0.1 ms, at most 25 ms).
    pub motor: crate::drive::MotorConfig,
    /// Duration of one decision (s), in [1e-3, 60]. Default 0.5 (a quarter beat).
    pub control_dt: f64,
    /// Sub-step of a decision (s), in (0, control_dt]: the heading mode's
    /// control sample time and the spacing of waypoint and wall checks; the
    /// decision is split into round(control_dt / inner_dt) equal sub-steps. Default 0.05.
    pub inner_dt: f64,
    /// The episode's path: fixed waypoints, a built-in, or the generator
    /// (default: 4 segments of 0.5-1.0 m turning by up to 45 deg; in the
    /// vessel 4 segments of 0.5 m along the axis).
    pub path: PathConfig,
    /// PathFollowing: a uniform current (default none).
    pub current: CurrentConfig,
    /// A fixed RK4 physics step (s) for every mode, in [1e-6, inner_dt]: the
    /// reference the accuracy-controlled default is checked against. Default
    /// None: each drive's own rule (docs/benchmarks.md, "Integration").
    pub fixed_dt: Option<f64>,
    /// The vessel scene (`VesselNavigation`); None for `PathFollowing`.
    pub vessel: Option<VesselTask>,
    /// Acceptance radius r_a of a waypoint (m), > 0. Default 0.1.
    pub acceptance_radius: f64,
    /// Also accept a waypoint past its half-plane (Algorithm 1). Default true.
    pub half_plane: bool,
    /// LOS lookahead Delta (m) of the observation's LOS heading, > 0. Default 0.3.
    pub lookahead: f64,
    /// Largest turning offset phi_max (rad), in (0, pi/2]. Default 0.8.
    pub phi_max: f64,
    /// Heading mode: largest heading offset (rad), in (0, pi]. Default pi/3.
    pub heading_max: f64,
    /// Heading mode: heading gain K_ph [4.54]; default 2 L (1.4 for the 6-link robot).
    pub k_ph: Option<f64>,
    /// Heading mode: the speed PI [4.47] (enabled by default, set-point 25 mm/s).
    pub speed: SpeedConfig,
    /// Joint mode: joint reference at action +-1 (rad), in (0, 3]. Default 1.
    pub joint_max: f64,
    /// Torque mode: joint torque at action +-1 (N m), in [1e-12, 0.1]
    /// ([`MAX_PATH_TORQUE`]). Default 3e-3
    /// (1.4 times the largest joint torque of the 6-link robot's harmonic
    /// beat, 2.17e-3 N m at its third joint, projection discretization).
    pub max_torque: f64,
    /// Torque mode: joint limit (rad) of the spring stops, in [1e-6, 3]. Default 100 deg.
    pub joint_limit: f64,
    /// Torque mode: stop stiffness (N m/rad), in [0, 1]; default 10 max_torque per rad.
    pub joint_limit_stiffness: Option<f64>,
    /// Half-width of the corridor around the current segment (m), > 0.
    /// Default 0.5 (PathFollowing), 1.0 (VesselNavigation, where the wall bounds first).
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
    /// Penalty for touching the vessel wall. Default 10.
    pub wall_penalty: f64,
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
            action_mode: ActionMode::Waveform,
            actuation: Actuation::Ideal,
            motor: crate::drive::MotorConfig::default(),
            control_dt: 0.5,
            inner_dt: 0.05,
            path: PathConfig::default(),
            current: CurrentConfig::default(),
            fixed_dt: None,
            vessel: None,
            acceptance_radius: 0.1,
            half_plane: true,
            lookahead: 0.3,
            phi_max: 0.8,
            heading_max: std::f64::consts::FRAC_PI_3,
            k_ph: None,
            speed: SpeedConfig {
                enabled: true,
                ..SpeedConfig::default()
            },
            joint_max: 1.0,
            max_torque: 3e-3,
            joint_limit: 100f64.to_radians(),
            joint_limit_stiffness: None,
            corridor: 0.5,
            progress_weight: 1.0,
            cross_track_weight: 0.1,
            energy_weight: 0.0,
            waypoint_bonus: 1.0,
            corridor_penalty: 10.0,
            wall_penalty: 10.0,
            reset_noise_scale: 0.1,
            max_episode_steps: 600,
        }
    }
}

/// Overlays `over` on `base` (objects merged key by key, recursively; an
/// object with a different `kind` tag, or any other value, replaces).
fn overlay(base: &mut serde_json::Value, over: serde_json::Value) {
    use serde_json::Value;
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            let same_kind = match (b.get("kind"), o.get("kind")) {
                (Some(x), Some(y)) => x == y,
                _ => true,
            };
            if !same_kind {
                *b = o;
                return;
            }
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => overlay(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

impl PathFollowingConfig {
    /// The `VesselNavigation` defaults: the `PathFollowing` ones with the
    /// default [`VesselTask`] and a 1 m corridor.
    pub fn vessel_navigation() -> PathFollowingConfig {
        PathFollowingConfig {
            vessel: Some(VesselTask::default()),
            path: PathConfig::vessel(),
            corridor: 1.0,
            ..PathFollowingConfig::default()
        }
    }

    /// The defaults of a path task (`InvalidInput` on `task` for `Swim`).
    pub fn for_task(task: Task) -> Result<PathFollowingConfig> {
        match task {
            Task::PathFollowing => Ok(PathFollowingConfig::default()),
            Task::VesselNavigation => Ok(PathFollowingConfig::vessel_navigation()),
            Task::Swim => Err(Error::input(
                "task",
                "must be \"path_following\" or \"vessel_navigation\", got \"swim\"",
            )),
        }
    }

    /// The task this config sets up: `VesselNavigation` with a vessel,
    /// `PathFollowing` without.
    pub fn task(&self) -> Task {
        if self.vessel.is_some() {
            Task::VesselNavigation
        } else {
            Task::PathFollowing
        }
    }

    /// Parses JSON text over the defaults of `task` (a path task); errors
    /// name the field's dotted path.
    pub fn from_json_for(text: &str, task: Task) -> Result<PathFollowingConfig> {
        Self::from_json_over(text, &Self::for_task(task)?)
    }

    /// Parses JSON text laid over `defaults` (nested tables merge key by key;
    /// a tagged table of another `kind` replaces); errors name the field's path.
    pub fn from_json_over(
        text: &str,
        defaults: &PathFollowingConfig,
    ) -> Result<PathFollowingConfig> {
        let over: serde_json::Value =
            serde_json::from_str(text).map_err(|e| Error::config("config", e.to_string()))?;
        let mut base = serde_json::to_value(defaults).expect("configs serialize");
        if over.get("vessel").is_some_and(|v| v.is_object()) && base["vessel"].is_null() {
            base["vessel"] = serde_json::to_value(VesselTask::default()).expect("serializes");
            base["path"] = serde_json::to_value(PathConfig::vessel()).expect("serializes");
        }
        overlay(&mut base, over);
        crate::config::from_json_value(base)
    }

    /// Checks every field, naming the offender.
    pub fn validate(&self) -> Result<()> {
        let (_, joints) = self.robot.resolve()?;
        match self.action_mode {
            ActionMode::Waveform | ActionMode::Heading => {
                if self.robot.waveform.shape != WaveShape::Fractional {
                    return Err(Error::config(
                        "robot.waveform.shape",
                        "the waveform and heading action modes set alpha_w: the shape must be \"fractional\"",
                    ));
                }
            }
            ActionMode::Joint | ActionMode::Torque => {
                if let Some(k) = joints.actuated.iter().position(|a| !a) {
                    return Err(Error::config(
                        format!("robot.joints.actuated[{k}]"),
                        "the joint and torque action modes need every joint actuated",
                    ));
                }
            }
        }
        require_in_range("control_dt", self.control_dt, 1e-3, MAX_PATH_CONTROL_DT)?;
        if self.actuation == Actuation::Motor {
            if self.action_mode == ActionMode::Torque {
                return Err(Error::config(
                    "actuation",
                    "the torque mode's action is the joint torque: actuation must be \"ideal\" (\"motor\" is for the waveform, heading and joint modes)",
                ));
            }
            if self.fixed_dt.is_some() {
                return Err(Error::config(
                    "fixed_dt",
                    "motor actuation has its own steps (motor.ts, motor.body_dt): leave fixed_dt unset",
                ));
            }
            self.motor.validate("motor")?;
            crate::integrate::check_work(
                "motor.ts",
                self.control_dt / self.motor.ts,
                "one decision (control_dt / motor.ts)",
            )?;
        }
        if self.inner_dt.is_finite() && self.inner_dt > self.control_dt {
            return Err(Error::config(
                "inner_dt",
                format!(
                    "must not exceed control_dt = {} s, got {} (lower inner_dt with control_dt)",
                    crate::error::fmt_num(self.control_dt),
                    crate::error::fmt_num(self.inner_dt)
                ),
            ));
        }
        require_in_range("inner_dt", self.inner_dt, 1e-6, self.control_dt)?;
        crate::integrate::check_work(
            "control_dt",
            self.control_dt / self.fixed_dt.unwrap_or(self.inner_dt),
            "one decision (control_dt / fixed_dt)",
        )?;
        if self.control_dt / self.inner_dt > 100_000.0 {
            return Err(Error::config(
                "inner_dt",
                "control_dt / inner_dt must be at most 100000",
            ));
        }
        self.path.validate(self.vessel.is_some())?;
        self.current.validate()?;
        if let Some(h) = self.fixed_dt {
            require_in_range("fixed_dt", h, 1e-6, self.inner_dt)?;
        }
        match &self.vessel {
            None => {}
            Some(v) => {
                v.validate()?;
                v.check_robot(&self.robot)?;
                if self.current.is_active() {
                    return Err(Error::config(
                        "current",
                        "VesselNavigation's fluid is the vessel flow: a uniform current is for PathFollowing",
                    ));
                }
                if let Some(p) = self.path.fixed()? {
                    check_in_lumen(&p, v.radius, &self.robot, "path.waypoints")?;
                }
                if self.robot.fluid.flow != FlowConfig::Rest {
                    return Err(Error::config(
                        "robot.fluid.flow",
                        "VesselNavigation sets the flow itself: give it under `vessel`",
                    ));
                }
            }
        }
        // Lengths of the guidance at most MAX_GUIDANCE_LENGTH (1e300 was accepted).
        require_in_range(
            "acceptance_radius",
            self.acceptance_radius,
            1e-6,
            MAX_GUIDANCE_LENGTH,
        )?;
        require_in_range("lookahead", self.lookahead, 1e-6, MAX_GUIDANCE_LENGTH)?;
        require_in_range("phi_max", self.phi_max, 1e-6, std::f64::consts::FRAC_PI_2)?;
        require_in_range("heading_max", self.heading_max, 1e-6, std::f64::consts::PI)?;
        if let Some(k) = self.k_ph {
            require_positive("k_ph", k)?;
        }
        self.speed.validate("speed")?;
        require_in_range("joint_max", self.joint_max, 1e-6, 3.0)?;
        // The torque mode's adaptive steps cost in proportion to the stiffness
        // the torques and stops give the joints (issue 24: max_torque = 100
        // took 10 s a decision, 1000 took 97 s).
        require_in_range("max_torque", self.max_torque, 1e-12, MAX_PATH_TORQUE)?;
        require_in_range("joint_limit", self.joint_limit, 1e-6, 3.0)?;
        if let Some(k) = self.joint_limit_stiffness {
            require_in_range("joint_limit_stiffness", k, 0.0, 10.0 * MAX_PATH_TORQUE)?;
        }
        require_in_range("corridor", self.corridor, 1e-6, MAX_GUIDANCE_LENGTH)?;
        // Reward weights in [0, 1e6]: 1e308 overflowed a reward to infinity.
        for (name, w) in [
            ("progress_weight", self.progress_weight),
            ("cross_track_weight", self.cross_track_weight),
            ("energy_weight", self.energy_weight),
            ("waypoint_bonus", self.waypoint_bonus),
            ("corridor_penalty", self.corridor_penalty),
            ("wall_penalty", self.wall_penalty),
        ] {
            require_in_range(name, w, 0.0, MAX_REWARD_WEIGHT)?;
        }
        require_in_range("reset_noise_scale", self.reset_noise_scale, 0.0, 1.0)
    }

    /// Sub-steps per decision, round(control_dt / inner_dt) and at least 1:
    /// the one place the count is decided (the env's loop, the heading
    /// loop's sample time and the step rules use it).
    pub fn sub_steps(&self) -> usize {
        (self.control_dt / self.inner_dt).round().max(1.0) as usize
    }

    /// One sub-step (s), control_dt / [`PathFollowingConfig::sub_steps`].
    pub fn sub_dt(&self) -> f64 {
        self.control_dt / self.sub_steps() as f64
    }

    /// Action values per decision for an `n_joints` robot.
    pub fn action_dim(&self, n_joints: usize) -> usize {
        match self.action_mode {
            ActionMode::Waveform => 2,
            ActionMode::Heading => 1,
            ActionMode::Joint | ActionMode::Torque => n_joints,
        }
    }
}

/// Checks that every waypoint of `path` lies inside a vessel of radius
/// `radius` along the x axis with the robot's clearance (its largest link
/// radius), naming `{field}[i]`.
pub fn check_in_lumen(path: &Path, radius: f64, robot: &RobotConfig, field: &str) -> Result<()> {
    let (links, _) = robot.resolve()?;
    let clearance = links.radius.iter().copied().fold(0.0, f64::max);
    for (i, p) in path.points().iter().enumerate() {
        if p[1].abs() > radius - clearance {
            return Err(Error::config(
                format!("{field}[{i}]"),
                format!(
                    "must lie inside the lumen with the robot's clearance: |y| <= R - r = {:.4} m, got y = {}",
                    radius - clearance,
                    p[1]
                ),
            ));
        }
    }
    Ok(())
}
