//! Closed-loop runs: path following with the nested controller
//! ([`run_follow`]) and the thesis's open-loop turning and heading trials
//! ([`run_trial`]), with their time series and metrics. They compose the
//! guidance ([`crate::guidance`]) with a joint level ([`crate::drive`]), so
//! they sit above both.

use serde::{Deserialize, Serialize};

use crate::actuator::Actuator;
use crate::config::RobotConfig;
use crate::drive::{PrescribedLoop, TorqueLoop};
use crate::error::{Error, Result, require_in_range};
use crate::guidance::{
    ControllerConfig, ControllerOutput, GaitCommand, InnerLoop, NestedController, PathSpec,
};
use crate::joint_control::ControllerSpec;
use crate::waveform::WaveShape;

/// Longest run accepted (s).
pub const MAX_DURATION: f64 = 1.0e5;

/// A path-following run. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FollowConfig {
    /// The waypoints. Default the thesis's Figure 6.7 path.
    pub path: PathSpec,
    /// The controller.
    pub guidance: ControllerConfig,
    /// Give up after this time (s), in (0, 1e5]. Default 600.
    pub t_max: f64,
    /// Initial head position (m); default the first waypoint.
    pub start: Option<[f64; 2]>,
    /// Initial head angle (rad); default the direction of the first segment.
    pub start_heading: Option<f64>,
}

impl Default for FollowConfig {
    fn default() -> Self {
        FollowConfig {
            path: PathSpec::default(),
            guidance: ControllerConfig::default(),
            t_max: 600.0,
            start: None,
            start_heading: None,
        }
    }
}

/// Which signal a trial's schedule sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TrialKind {
    /// Open loop: the schedule is phi_t (rad) (Figure 6.5).
    #[default]
    PhiT,
    /// Heading control: the schedule is theta_ref (rad), phi_t from [4.54] (Figure 6.6).
    ThetaRef,
}

/// A piecewise-constant signal: `[t_start, t_end, value]` rows; the value of
/// the first row with t_start <= t < t_end, 0 elsewhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(transparent)]
pub struct StepSchedule(pub Vec<[f64; 3]>);

impl StepSchedule {
    /// The value at time t.
    pub fn value(&self, t: f64) -> f64 {
        self.0
            .iter()
            .find(|r| r[0] <= t && t < r[1])
            .map_or(0.0, |r| r[2])
    }

    fn validate(&self, field: &str) -> Result<()> {
        for (i, r) in self.0.iter().enumerate() {
            if !(r.iter().all(|v| v.is_finite()) && r[1] > r[0]) {
                return Err(Error::config(
                    format!("{field}[{i}]"),
                    format!(
                        "must be [t_start, t_end, value] with finite values and t_end > t_start, got {r:?}"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A turning or heading trial. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialConfig {
    /// What the schedule sets.
    pub kind: TrialKind,
    /// The schedule (s, s, rad). Default: empty (0 throughout).
    pub schedule: StepSchedule,
    /// Duration (s), in (0, 1e5]. Default 100.
    pub duration: f64,
    /// Heading gain, saturation, control sample time, speed loop (the path
    /// fields are unused).
    pub guidance: ControllerConfig,
    /// Initial head angle (rad). Default 0.
    pub start_heading: f64,
}

impl Default for TrialConfig {
    fn default() -> Self {
        TrialConfig {
            kind: TrialKind::PhiT,
            schedule: StepSchedule::default(),
            duration: 100.0,
            guidance: ControllerConfig::default(),
            start_heading: 0.0,
        }
    }
}

/// Time series of a guided run, one entry per control sample.
#[derive(Debug, Clone, Default, Serialize, serde::Deserialize)]
pub struct GuidedRecord {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Head pose (theta_N rad, q_x m, q_y m).
    pub head_pose: Vec<[f64; 3]>,
    /// Beat-averaged head angle (rad, unwrapped so the curve is continuous).
    pub mean_theta: Vec<f64>,
    /// Beat-averaged head position (m).
    pub mean_position: Vec<[f64; 2]>,
    /// Beat-averaged forward speed (m/s).
    pub forward_speed: Vec<f64>,
    /// Commanded phi_t for the next interval (rad).
    pub phi_t: Vec<f64>,
    /// Commanded alpha_w for the next interval.
    pub alpha_w: Vec<f64>,
    /// Heading reference (rad; NaN in open-loop trials).
    pub theta_ref: Vec<f64>,
    /// Cross-track error of the head on the current segment (m; NaN in trials).
    pub cross_track: Vec<f64>,
    /// Index of the target waypoint (0 in trials).
    pub target: Vec<usize>,
    /// False during the first beat, while the averages are partial and the
    /// loops wait (Algorithm 1's "waiting for speed").
    pub active: Vec<bool>,
    /// Total joint power sum_k u_k alphadot_k (W).
    pub joint_power: Vec<f64>,
    /// Power dissipated in the fluid (W).
    pub dissipated_power: Vec<f64>,
}

impl GuidedRecord {
    fn push(
        &mut self,
        t: f64,
        pose: [f64; 3],
        out: &ControllerOutput,
        mean_theta: f64,
        power: (f64, f64),
    ) {
        self.time.push(t);
        self.head_pose.push(pose);
        self.mean_theta.push(mean_theta);
        self.mean_position.push(out.mean_position);
        self.forward_speed.push(out.forward_speed);
        self.phi_t.push(out.command.phi_t);
        self.alpha_w.push(out.command.alpha_w);
        self.theta_ref.push(out.theta_ref);
        self.cross_track.push(out.cross_track);
        self.target.push(out.target);
        self.active.push(out.active);
        self.joint_power.push(power.0);
        self.dissipated_power.push(power.1);
    }

    /// Trapezoidal integral of a sampled signal over the record (unit x s).
    fn integral(&self, v: &[f64]) -> f64 {
        self.time
            .windows(2)
            .zip(v.windows(2))
            .map(|(t, p)| 0.5 * (t[1] - t[0]) * (p[0] + p[1]))
            .sum()
    }

    /// Length of the beat-averaged head path (m).
    fn averaged_path_length(&self) -> f64 {
        self.mean_position
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }
}

/// What a path-following run achieved.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct FollowMetrics {
    /// Waypoints reached (the start does not count).
    pub reached: usize,
    /// Waypoints to reach (all but the start).
    pub total: usize,
    /// True if every waypoint was reached before `t_max`.
    pub completed: bool,
    /// Time of the last waypoint, or the run's length if not completed (s).
    pub time: f64,
    /// Time average of |e_w| of the head on its current segment (m).
    pub mean_abs_cross_track: f64,
    /// Largest |e_w| (m).
    pub max_abs_cross_track: f64,
    /// Integral of the total joint power sum_k u_k alphadot_k (J).
    pub energy: f64,
    /// Integral of the fluid dissipation (J); equals `energy` at low Re.
    pub dissipated_energy: f64,
    /// Electrical energy drawn by the joint motors (J, rectangle rule at the
    /// controller samples); None without motors (ideal servos, torque sources).
    pub electrical_energy: Option<f64>,
    /// Length of the beat-averaged head path (m; the head's own path also
    /// contains its sideways recoil at the beat frequency).
    pub path_length_swum: f64,
    /// Length of the waypoint polyline (m).
    pub path_length: f64,
    /// path_length_swum / time (m/s).
    pub mean_speed: f64,
}

/// A path-following run: the waypoints, the time series and the metrics.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct FollowResult {
    /// The waypoints followed (m).
    pub waypoints: Vec<[f64; 2]>,
    /// Time series at the control sample time.
    pub record: GuidedRecord,
    /// The metrics.
    pub metrics: FollowMetrics,
    /// K_ph used.
    pub k_ph: f64,
}

fn check_robot(robot: &RobotConfig, cfg: &ControllerConfig) -> Result<()> {
    if cfg.speed.enabled && robot.waveform.shape != WaveShape::Fractional {
        return Err(Error::config(
            "guidance.speed.enabled",
            format!(
                "the speed loop sets alpha_w of the fractional waveform; the robot's waveform.shape is {:?}",
                robot.waveform.shape
            ),
        ));
    }
    Ok(())
}

/// Simulates path following of `robot` (prescribed shape, its waveform and
/// `sim.dt`) with the nested controller: at every control sample the
/// controller sees the head pose and sets (phi_t, alpha_w) for the next
/// interval. Stops when the last waypoint is reached or at `t_max`. The robot
/// starts at rest at `cfg.start` (default the first waypoint) with head angle
/// `cfg.start_heading` (default along the first segment).
pub fn run_follow(robot: &RobotConfig, cfg: &FollowConfig) -> Result<FollowResult> {
    check_robot(robot, &cfg.guidance)?;
    let (theta0, start) = start_pose(cfg)?;
    let mut inner = PrescribedLoop::new(robot, theta0, start)?;
    follow_with(&mut inner, cfg, robot.waveform.alpha_w)
}

/// [`run_follow`] with the full nested controller (Figure 4.11): the joints
/// track the commanded waveform through the joint controller `spec` and
/// `actuator`, sampled every `ts` s (`guidance.control_dt` must be a whole
/// number of samples), instead of following it exactly.
pub fn run_follow_torque(
    robot: &RobotConfig,
    cfg: &FollowConfig,
    spec: &ControllerSpec,
    actuator: Actuator,
    ts: f64,
) -> Result<FollowResult> {
    check_robot(robot, &cfg.guidance)?;
    let (theta0, start) = start_pose(cfg)?;
    let mut inner = TorqueLoop::new(robot, spec, actuator, ts, theta0, start)?;
    follow_with(&mut inner, cfg, robot.waveform.alpha_w)
}

/// The start pose (head angle, head position) of a follow run.
fn start_pose(cfg: &FollowConfig) -> Result<(f64, [f64; 2])> {
    let path = cfg.path.build()?;
    let pts = path.points();
    let start = cfg.start.unwrap_or(pts[0]);
    let theta0 = cfg
        .start_heading
        .unwrap_or_else(|| (pts[1][1] - pts[0][1]).atan2(pts[1][0] - pts[0][0]));
    Ok((theta0, start))
}

/// Path following with any joint level `inner` (already in its start pose):
/// the loop of [`run_follow`]. `alpha_w_hold` is the alpha_w commanded when
/// the speed loop is off. `cfg.start`/`start_heading` are not used here.
pub fn follow_with(
    inner: &mut dyn InnerLoop,
    cfg: &FollowConfig,
    alpha_w_hold: f64,
) -> Result<FollowResult> {
    require_in_range("t_max", cfg.t_max, 1e-9, MAX_DURATION)?;
    let path = cfg.path.build()?;
    let pts = path.points().to_vec();
    let mut ctrl = NestedController::new(
        &cfg.guidance,
        Some(path.clone()),
        inner.period(),
        inner.body_length(),
        alpha_w_hold,
    )?;
    let h = ctrl.control_dt();
    let t_start = inner.time();
    let n_max = (cfg.t_max / h).ceil() as usize;
    let e0 = inner.electrical_energy();
    let mut rec = GuidedRecord::default();
    let mut unwrap = Unwrapper::default();
    for k in 0..=n_max {
        let t = t_start + k as f64 * h;
        let pose = inner.head_pose();
        let out = ctrl.step(pose)?;
        let power = inner.power()?;
        rec.push(t, pose, &out, unwrap.next(out.mean_theta), power);
        if ctrl.done() || k == n_max {
            break;
        }
        inner.advance(out.command, h)?;
    }
    let wp = ctrl.waypoints().expect("path controller");
    let abs_e: Vec<f64> = rec.cross_track.iter().map(|e| e.abs()).collect();
    let time = rec.time.last().map_or(0.0, |t| t - t_start);
    let swum = rec.averaged_path_length();
    let metrics = FollowMetrics {
        reached: wp.reached(),
        total: wp.total(),
        completed: wp.done(),
        time,
        mean_abs_cross_track: abs_e.iter().sum::<f64>() / abs_e.len() as f64,
        max_abs_cross_track: abs_e.iter().cloned().fold(0.0, f64::max),
        energy: rec.integral(&rec.joint_power),
        dissipated_energy: rec.integral(&rec.dissipated_power),
        electrical_energy: inner.electrical_energy().map(|e| e - e0.unwrap_or(0.0)),
        path_length_swum: swum,
        path_length: path.length(),
        mean_speed: if time > 0.0 { swum / time } else { 0.0 },
    };
    Ok(FollowResult {
        waypoints: pts,
        record: rec,
        metrics,
        k_ph: ctrl.k_ph(),
    })
}

/// Simulates a trial (Figures 6.5, 6.6): `phi_t` trials apply the schedule
/// open loop; `theta_ref` trials close the heading loop [4.54] on it. The
/// robot starts at the origin with head angle `start_heading`.
pub fn run_trial(robot: &RobotConfig, cfg: &TrialConfig) -> Result<GuidedRecord> {
    require_in_range("duration", cfg.duration, 1e-9, MAX_DURATION)?;
    cfg.schedule.validate("schedule")?;
    check_robot(robot, &cfg.guidance)?;
    let mut inner = PrescribedLoop::new(robot, cfg.start_heading, [0.0, 0.0])?;
    let mut ctrl = NestedController::new(
        &cfg.guidance,
        None,
        inner.period(),
        inner.body_length(),
        robot.waveform.alpha_w,
    )?;
    let h = ctrl.control_dt();
    let n = (cfg.duration / h).round() as usize;
    let mut rec = GuidedRecord::default();
    let mut unwrap = Unwrapper::default();
    for k in 0..=n {
        let t = k as f64 * h;
        let pose = inner.head_pose();
        let s = cfg.schedule.value(t);
        let mut out = match cfg.kind {
            TrialKind::ThetaRef => ctrl.step_heading(pose, cfg.start_heading + s)?,
            TrialKind::PhiT => {
                let mut o = ctrl.step_heading(pose, 0.0)?;
                o.command.phi_t = s;
                o.theta_ref = f64::NAN;
                o
            }
        };
        if cfg.kind == TrialKind::ThetaRef && !out.active {
            out.command = GaitCommand {
                phi_t: 0.0,
                ..out.command
            };
        }
        let power = inner.power()?;
        rec.push(t, pose, &out, unwrap.next(out.mean_theta), power);
        if k < n {
            inner.advance(out.command, h)?;
        }
    }
    Ok(rec)
}

/// Makes a sequence of wrapped angles continuous.
#[derive(Default)]
struct Unwrapper {
    last: Option<f64>,
}

impl Unwrapper {
    fn next(&mut self, a: f64) -> f64 {
        let v = match self.last {
            None => a,
            Some(p) => p + crate::guidance::wrap_angle(a - p),
        };
        self.last = Some(v);
        v
    }
}

/// Parses a guidance config ([`FollowConfig`], [`TrialConfig`],
/// [`ControllerConfig`]) from JSON; unknown fields are rejected and errors
/// name the field's dotted path.
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T> {
    crate::config::from_json_text(text)
}
