//! What a path task's episodes are drawn from: the path ([`PathConfig`]),
//! the current of PathFollowing ([`CurrentConfig`]) and the vessel of
//! VesselNavigation ([`VesselTask`], [`TravelDirection`]).

use serde::{Deserialize, Serialize};

use super::*;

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
