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

/// Which way the vessel path goes relative to the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TravelDirection {
    /// Downstream or upstream with equal probability, per episode.
    #[default]
    Random,
    /// With the flow.
    Downstream,
    /// Against the flow.
    Upstream,
}

/// The `VesselNavigation` scene: a straight vessel along x through the
/// origin with pulsatile flow toward +x, and waypoints along its lumen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VesselTask {
    /// Lumen radius R (m), > 0. Default 0.25 (holds the 6-link robot's
    /// 0.16 m beat excursion; docs/vessel.md).
    pub radius: f64,
    /// Velocity profile. Default Poiseuille.
    pub profile: Profile,
    /// Q(t). Default: the cardiovascular model's settled beat at the
    /// descending aorta (R_p = 10 mm, blood), mapped to the platform keeping Re and Wo.
    pub flow_rate: FlowRateConfig,
    /// Factor on Q(t), in [0, 1]. Default 0.01: the similar flow's mean
    /// centre-line speed is 0.42 m/s, 11 times the robot's best speed; at 1 %
    /// it is 4.2 mm/s, with a 48 mm/s systolic peak, against the robot's ~28 mm/s.
    pub flow_scale: f64,
    /// Downstream, upstream or random per episode (a path given by its
    /// waypoints travels the way they go). Default random.
    pub direction: TravelDirection,
    /// Largest lateral offset of a waypoint from the axis, as a fraction of R,
    /// in [0, 0.9]. Default 0.2.
    pub lateral: f64,
    /// Start each episode at a uniformly random cardiac phase. Default true.
    pub random_phase: bool,
}

impl Default for VesselTask {
    fn default() -> Self {
        VesselTask {
            radius: 0.25,
            profile: Profile::Poiseuille,
            flow_rate: FlowRateConfig::Cardio {
                model: Box::new(CvsParams::default()),
                site: FlowSite::DescendingAorta,
                vessel: PhysiologicalVessel {
                    radius: 0.01,
                    viscosity: 3.5e-3,
                    density: 1060.0,
                },
            },
            flow_scale: 0.01,
            direction: TravelDirection::Random,
            lateral: 0.2,
            random_phase: true,
        }
    }
}

impl VesselTask {
    /// Checks every field (not the flow rate, checked when built), naming it as `vessel.{field}`.
    pub fn validate(&self) -> Result<()> {
        // Plausibility (issue 24): a lumen of at most 10 m (1e300 failed later naming a
        // flow field); the robot's own clearance is checked with the robot.
        require_in_range("vessel.radius", self.radius, 1e-6, MAX_VESSEL_RADIUS)?;
        require_in_range("vessel.flow_scale", self.flow_scale, 0.0, 1.0)?;
        require_in_range("vessel.lateral", self.lateral, 0.0, 0.9)?;
        // A given flow rate may not drive the centre line (Poiseuille: 2 Q / (pi R^2))
        // faster than MAX_FLOW_SPEED.
        let q_max = MAX_FLOW_SPEED * std::f64::consts::PI * self.radius * self.radius / 2.0;
        match &self.flow_rate {
            FlowRateConfig::Constant { value } => {
                require_in_range("vessel.flow_rate.value", *value, -q_max, q_max)?
            }
            FlowRateConfig::Table { samples, .. } => {
                for (i, q) in samples.iter().enumerate() {
                    require_in_range(&format!("vessel.flow_rate.samples[{i}]"), *q, -q_max, q_max)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Checks that the robot fits in the lumen: R above its largest link radius.
    pub fn check_robot(&self, robot: &RobotConfig) -> Result<()> {
        let (links, _) = robot.resolve()?;
        let r = links.radius.iter().copied().fold(0.0, f64::max);
        if self.radius <= 2.0 * r {
            return Err(Error::config(
                "vessel.radius",
                format!(
                    "must exceed the robot's diameter 2 r = {} m (its thickest link), got {}",
                    crate::error::fmt_num(2.0 * r),
                    crate::error::fmt_num(self.radius)
                ),
            ));
        }
        Ok(())
    }

    /// The flow field config (axis through the origin along +x, phase 0).
    pub fn flow(&self) -> FlowConfig {
        FlowConfig::Vessel {
            radius: self.radius,
            axis_point: [0.0, 0.0],
            axis_direction: [1.0, 0.0],
            profile: self.profile,
            phase: 0.0,
            flow_rate: self.flow_rate.clone(),
        }
    }
}

/// Where an episode's path comes from (`path = {...}` in a config): fixed
/// `waypoints` (m, the first is the start), a built-in path by `name`
/// (`"thesis"`, Figure 6.7), or, with neither, the seeded generator's
/// parameters (a new path every episode, drawn from the episode's seed).
/// Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathConfig {
    /// The same waypoints every episode (m); at least two. Default none.
    pub waypoints: Option<Vec<[f64; 2]>>,
    /// A built-in path ([`crate::guidance::BUILTIN_PATHS`]). Default none.
    pub name: Option<String>,
    /// Generator: number of segments, 1..=1000. Default 4.
    pub n_segments: usize,
    /// Generator: shortest segment (m), > 0. Default 0.5.
    pub min_length: f64,
    /// Generator: longest segment (m), >= min_length. Default 1.0
    /// (PathFollowing), 0.5 (VesselNavigation, lengths along the axis).
    pub max_length: f64,
    /// Generator: largest turn between segments (deg), in [0, 180]. Default 45
    /// (PathFollowing); 0 in VesselNavigation, whose paths run along the axis.
    pub max_turn_deg: f64,
    /// Generator: smallest turn between segments (deg), in [0, max_turn_deg]. Default 0.
    pub min_turn_deg: f64,
}

impl Default for PathConfig {
    fn default() -> Self {
        PathConfig {
            waypoints: None,
            name: None,
            n_segments: 4,
            min_length: 0.5,
            max_length: 1.0,
            max_turn_deg: 45.0,
            min_turn_deg: 0.0,
        }
    }
}

impl PathConfig {
    /// The VesselNavigation default: 4 segments of 0.5 m along the axis.
    pub fn vessel() -> PathConfig {
        PathConfig {
            max_length: 0.5,
            max_turn_deg: 0.0,
            ..PathConfig::default()
        }
    }

    /// The generator's parameters (seed 0) in radians.
    pub fn generator(&self) -> RandomPathConfig {
        RandomPathConfig {
            seed: 0,
            n_segments: self.n_segments,
            min_length: self.min_length,
            max_length: self.max_length,
            max_turn: self.max_turn_deg.to_radians(),
            min_turn: self.min_turn_deg.to_radians(),
        }
    }

    /// The fixed path (waypoints or a built-in), if any.
    pub fn fixed(&self) -> Result<Option<Path>> {
        match (&self.waypoints, &self.name) {
            (Some(_), Some(_)) => Err(Error::config(
                "path",
                "give `waypoints` or `name`, not both",
            )),
            (Some(w), None) => Path::new(w.clone(), "path.waypoints").map(Some),
            (None, Some(n)) => PathSpec::Builtin(n.clone()).build().map(Some),
            (None, None) => Ok(None),
        }
    }

    /// Checks every field, naming it as `path.{field}`; `vessel`: the paths
    /// run along a vessel's axis (no turns).
    pub fn validate(&self, vessel: bool) -> Result<()> {
        self.fixed()?;
        require_in_range("path.max_turn_deg", self.max_turn_deg, 0.0, 180.0)?;
        require_in_range(
            "path.min_turn_deg",
            self.min_turn_deg,
            0.0,
            self.max_turn_deg,
        )?;
        if vessel && self.max_turn_deg > 0.0 {
            return Err(Error::config(
                "path.max_turn_deg",
                "VesselNavigation paths run along the vessel axis: use vessel.lateral for their turns (max_turn_deg must be 0)",
            ));
        }
        self.generator().validate("path")
    }
}

/// A uniform current (PathFollowing): a speed uniform in [min_speed,
/// max_speed] (m/s) per episode, toward `direction_deg` (counter-clockwise
/// from +x), or a uniformly random direction per episode when it is None.
/// Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurrentConfig {
    /// Smallest speed (m/s), in [0, 1]. Default 0 (no current).
    pub min_speed: f64,
    /// Largest speed (m/s), in [min_speed, 1]. Default 0.
    pub max_speed: f64,
    /// Fixed direction (deg), or None for a random one per episode. Default None.
    pub direction_deg: Option<f64>,
}

impl Default for CurrentConfig {
    fn default() -> Self {
        CurrentConfig {
            min_speed: 0.0,
            max_speed: 0.0,
            direction_deg: None,
        }
    }
}

impl CurrentConfig {
    /// True if the current can be nonzero.
    pub fn is_active(&self) -> bool {
        self.max_speed > 0.0
    }

    /// Checks every field, naming it as `current.{field}`.
    pub fn validate(&self) -> Result<()> {
        require_in_range("current.min_speed", self.min_speed, 0.0, 1.0)?;
        require_in_range("current.max_speed", self.max_speed, self.min_speed, 1.0)?;
        if let Some(d) = self.direction_deg {
            require_in_range("current.direction_deg", d, -360.0, 360.0)?;
        }
        Ok(())
    }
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
