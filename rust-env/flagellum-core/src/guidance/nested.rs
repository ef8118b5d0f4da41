//! The nested controller (Figure 4.11 without the joint level): waypoints,
//! line-of-sight heading and speed loops at one control sample time.

use serde::{Deserialize, Serialize};

use super::inner::GaitCommand;
use super::los::{heading_law, los_heading};
use super::path::{Path, WaypointManager};
use super::speed::{SpeedConfig, SpeedPi};
use super::{BeatAverager, wrap_angle};
use crate::error::{Error, Result, require_in_range, require_positive};

/// Heading-loop parameters. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadingConfig {
    /// Lookahead distance Delta (m) of [4.53], > 0. Default 0.3.
    pub lookahead: f64,
    /// Proportional gain K_ph of [4.54] (rad of phi_t per rad of heading
    /// error), > 0; default (None) the thesis's 2 (N_u + 1) l, twice the body
    /// length in m taken as a number (1.4 for the 6-link robot).
    pub k_ph: Option<f64>,
    /// Saturation |phi_t| <= phi_max (rad), in (0, pi/2]. Default 0.8: the
    /// 6-link robot's turning rate grows about linearly with phi_t up to ~0.8 rad
    /// and levels off (~1.5 deg/s) beyond (docs/guidance.md).
    pub phi_max: f64,
}

impl Default for HeadingConfig {
    fn default() -> Self {
        HeadingConfig {
            lookahead: 0.3,
            k_ph: None,
            phi_max: 0.8,
        }
    }
}

/// The whole controller's parameters. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Control sample time h (s), in (0, period / 2]; the beat window is
    /// round(period / h) samples. Default 0.05.
    pub control_dt: f64,
    /// Acceptance circle radius r_a (m), > 0. Default 0.1.
    pub acceptance_radius: f64,
    /// Also accept a waypoint in the half-plane past it (Algorithm 1, Figure 4.14). Default true.
    pub half_plane: bool,
    /// Heading loop.
    pub heading: HeadingConfig,
    /// Speed loop.
    pub speed: SpeedConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            control_dt: 0.05,
            acceptance_radius: 0.1,
            half_plane: true,
            heading: HeadingConfig::default(),
            speed: SpeedConfig::default(),
        }
    }
}

impl ControllerConfig {
    /// Checks every field, naming it as `{prefix}.{field}` (`period` is the
    /// beat period in s, for the control-sample bound).
    pub fn validate(&self, prefix: &str, period: f64) -> Result<()> {
        let f = |n: &str| format!("{prefix}.{n}");
        require_in_range(&f("control_dt"), self.control_dt, 1e-6, period / 2.0)?;
        require_positive(&f("acceptance_radius"), self.acceptance_radius)?;
        require_positive(&f("heading.lookahead"), self.heading.lookahead)?;
        if let Some(k) = self.heading.k_ph {
            require_positive(&f("heading.k_ph"), k)?;
        }
        require_in_range(
            &f("heading.phi_max"),
            self.heading.phi_max,
            1e-9,
            std::f64::consts::FRAC_PI_2,
        )?;
        self.speed.validate(&f("speed"))
    }
}

/// What one control step decided, with the signals behind it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControllerOutput {
    /// The gait command for the joint level.
    pub command: GaitCommand,
    /// Heading reference theta_ref (rad).
    pub theta_ref: f64,
    /// Beat-averaged head angle (rad, wrapped).
    pub mean_theta: f64,
    /// Beat-averaged forward speed (m/s).
    pub forward_speed: f64,
    /// Beat-averaged head position (m).
    pub mean_position: [f64; 2],
    /// Cross-track error e_w of the head on the current segment (m; NaN without a path).
    pub cross_track: f64,
    /// Index of the target waypoint after this step (0 without a path).
    pub target: usize,
    /// True if this step switched to the next waypoint.
    pub switched: bool,
    /// False while waiting for the first full beat (Algorithm 1's "waiting
    /// for speed"): phi_t = 0, alpha_w held.
    pub active: bool,
}

/// Waypoint manager + LOS heading + speed PI on beat averages, at sample time h.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct NestedController {
    h: f64,
    k_ph: f64,
    delta: f64,
    phi_max: f64,
    averager: BeatAverager,
    waypoints: Option<WaypointManager>,
    speed: Option<SpeedPi>,
    alpha_hold: f64,
}

impl NestedController {
    /// A path-following controller on `path` for a waveform of beat `period`
    /// (s) and a robot of `body_length` (m); `alpha_w_hold` is the alpha_w
    /// commanded when the speed loop is off. Validates `cfg` (prefix `guidance`).
    pub fn new(
        cfg: &ControllerConfig,
        path: Option<Path>,
        period: f64,
        body_length: f64,
        alpha_w_hold: f64,
    ) -> Result<NestedController> {
        cfg.validate("guidance", period)?;
        require_positive("body_length", body_length)?;
        require_in_range("alpha_w_hold", alpha_w_hold, 0.0, 1.0)?;
        let waypoints = path
            .map(|p| WaypointManager::new(p, cfg.acceptance_radius, cfg.half_plane))
            .transpose()?;
        Ok(NestedController {
            h: cfg.control_dt,
            k_ph: cfg.heading.k_ph.unwrap_or(2.0 * body_length),
            delta: cfg.heading.lookahead,
            phi_max: cfg.heading.phi_max,
            averager: BeatAverager::new(period, cfg.control_dt)?,
            waypoints,
            speed: if cfg.speed.enabled {
                Some(SpeedPi::new(&cfg.speed)?)
            } else {
                None
            },
            alpha_hold: if cfg.speed.enabled {
                cfg.speed.alpha_w0
            } else {
                alpha_w_hold
            },
        })
    }

    /// Control sample time h (s).
    pub fn control_dt(&self) -> f64 {
        self.h
    }

    /// The heading gain K_ph in use.
    pub fn k_ph(&self) -> f64 {
        self.k_ph
    }

    /// The waypoint manager (None for heading-only use).
    pub fn waypoints(&self) -> Option<&WaypointManager> {
        self.waypoints.as_ref()
    }

    /// True once every waypoint has been reached.
    pub fn done(&self) -> bool {
        self.waypoints.as_ref().is_some_and(|w| w.done())
    }

    /// The beat averager.
    pub fn averager(&self) -> &BeatAverager {
        &self.averager
    }

    /// One control step on the head pose (theta_N, q_x, q_y) sampled now:
    /// Algorithm 1's switch, LOS reference [4.53], heading law [4.54] and the
    /// speed PI [4.47]. Needs a path.
    pub fn step(&mut self, head_pose: [f64; 3]) -> Result<ControllerOutput> {
        let wp = self
            .waypoints
            .as_mut()
            .ok_or_else(|| Error::input("path", "this controller has no path; use step_heading"))?;
        let q = [head_pose[1], head_pose[2]];
        let active = self.averager.is_full();
        let switched = active && wp.update(q);
        let frame = wp.frame(q);
        let theta_ref = los_heading(frame.beta, frame.cross, self.delta);
        let target = wp.target();
        let mut out = self.step_heading(head_pose, theta_ref)?;
        out.cross_track = frame.cross;
        out.target = target;
        out.switched = switched;
        Ok(out)
    }

    /// One control step toward a given heading reference `theta_ref` (rad)
    /// without waypoints (the thesis's heading trial).
    pub fn step_heading(
        &mut self,
        head_pose: [f64; 3],
        theta_ref: f64,
    ) -> Result<ControllerOutput> {
        if head_pose.iter().any(|v| !v.is_finite()) || !theta_ref.is_finite() {
            return Err(Error::Numerical(format!(
                "controller got a non-finite input: pose {head_pose:?}, theta_ref {theta_ref}"
            )));
        }
        self.averager.push(head_pose[0], head_pose[1], head_pose[2]);
        let active = self.averager.is_full();
        let mean_theta = self.averager.mean_theta();
        let forward_speed = self.averager.forward_speed();
        let theta_ref = wrap_angle(theta_ref);
        let (phi_t, alpha_w) = if active {
            let phi = heading_law(theta_ref, mean_theta, self.k_ph, self.phi_max);
            let alpha = match &mut self.speed {
                Some(pi) => pi.update(forward_speed, self.h)?,
                None => self.alpha_hold,
            };
            (phi, alpha)
        } else {
            (0.0, self.alpha_hold)
        };
        Ok(ControllerOutput {
            command: GaitCommand { phi_t, alpha_w },
            theta_ref,
            mean_theta,
            forward_speed,
            mean_position: self.averager.mean_position(),
            cross_track: f64::NAN,
            target: 0,
            switched: false,
            active,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_one_beat_then_steers_toward_the_path() {
        let cfg = ControllerConfig::default();
        let path = Path::new(vec![[0.0, 0.0], [10.0, 0.0]], "p").unwrap();
        let mut c = NestedController::new(&cfg, Some(path), 2.0, 0.7, 0.5).unwrap();
        assert!((c.k_ph() - 1.4).abs() < 1e-15);
        // Standing 0.2 m left of an eastward path, heading east.
        for k in 0..=40 {
            let out = c.step([0.0, 0.01 * k as f64, 0.2]).unwrap();
            if k < 40 {
                assert!(!out.active && out.command.phi_t == 0.0);
            } else {
                assert!(out.active);
                // theta_ref = atan(-0.2 / 0.3) < 0: turn clockwise, phi_t < 0.
                let expect = 1.4 * (-0.2f64 / 0.3).atan();
                assert!((out.theta_ref - (-0.2f64 / 0.3).atan()).abs() < 1e-12);
                assert!((out.command.phi_t - expect.max(-0.8)).abs() < 1e-12);
                assert!((out.cross_track - 0.2).abs() < 1e-12);
                assert_eq!(out.command.alpha_w, 0.5);
            }
        }
    }

    #[test]
    fn config_errors_name_fields() {
        let bad = |c: ControllerConfig| match NestedController::new(&c, None, 2.0, 0.7, 0.5) {
            Err(Error::InvalidConfig { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let mut c = ControllerConfig::default();
        c.heading.lookahead = 0.0;
        assert_eq!(bad(c), "guidance.heading.lookahead");
        let c = ControllerConfig {
            acceptance_radius: -1.0,
            ..Default::default()
        };
        assert_eq!(bad(c), "guidance.acceptance_radius");
        let c = ControllerConfig {
            control_dt: 1.5,
            ..Default::default()
        };
        assert_eq!(bad(c), "guidance.control_dt");
        let mut c = ControllerConfig::default();
        c.heading.phi_max = 2.0;
        assert_eq!(bad(c), "guidance.heading.phi_max");
        let mut c = ControllerConfig::default();
        c.heading.k_ph = Some(0.0);
        assert_eq!(bad(c), "guidance.heading.k_ph");
        let mut c = ControllerConfig::default();
        c.speed.v_ref = -0.1;
        assert_eq!(bad(c), "guidance.speed.v_ref");
        let parsed: std::result::Result<ControllerConfig, _> = toml::from_str("lookahed = 0.3");
        assert!(parsed.is_err());
    }
}
