//! Waypoint paths (from a config, built in or generated) and the waypoint
//! manager of Algorithm 1 with the acceptance circle and the half-plane rule.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::los::{PathFrame, path_frame};
use crate::error::{Error, Result, require_in_range, require_positive};

/// The thesis's test path (Figure 6.7), m.
pub const THESIS_PATH: [[f64; 2]; 7] = [
    [0.0, 0.0],
    [0.2, 0.0],
    [0.2, 1.0],
    [1.0, 1.0],
    [1.5, 0.0],
    [2.0, -0.5],
    [2.5, -1.0],
];

/// Largest number of waypoints accepted.
pub const MAX_WAYPOINTS: usize = 10_000;

/// Largest |x| or |y| of a waypoint (m): 1e6 m, where f64 positions still
/// resolve 1e-10 m (at 1e15 m a 6-link robot's motion is lost in rounding).
pub const MAX_COORDINATE: f64 = 1e6;

/// A polyline of at least two waypoints (m), consecutive ones distinct.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Path {
    points: Vec<[f64; 2]>,
}

impl Path {
    /// Validates the waypoints: 2..=MAX_WAYPOINTS finite points, consecutive
    /// ones at least 1 mm apart. Errors name `{field}[i]`.
    pub fn new(points: Vec<[f64; 2]>, field: &str) -> Result<Path> {
        if points.len() < 2 || points.len() > MAX_WAYPOINTS {
            return Err(Error::config(
                field,
                format!(
                    "need 2 to {MAX_WAYPOINTS} waypoints (a start and at least one target), got {}",
                    points.len()
                ),
            ));
        }
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(Error::config(
                    format!("{field}[{i}]"),
                    format!("must be finite, got {p:?}"),
                ));
            }
            if p[0].abs() > MAX_COORDINATE || p[1].abs() > MAX_COORDINATE {
                return Err(Error::config(
                    format!("{field}[{i}]"),
                    format!(
                        "coordinates must be within +-{} m (beyond, the physics loses precision), got [{}, {}]",
                        crate::error::fmt_num(MAX_COORDINATE),
                        crate::error::fmt_num(p[0]),
                        crate::error::fmt_num(p[1])
                    ),
                ));
            }
            if i > 0 {
                let q = points[i - 1];
                if (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-3 {
                    return Err(Error::config(
                        format!("{field}[{i}]"),
                        "must be at least 1 mm from the previous waypoint",
                    ));
                }
            }
        }
        Ok(Path { points })
    }

    /// The thesis's Figure 6.7 path.
    pub fn thesis() -> Path {
        Path {
            points: THESIS_PATH.to_vec(),
        }
    }

    /// The waypoints (m).
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Total length of the polyline (m).
    pub fn length(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }

    /// A seeded random path from the origin heading along +x: each segment's
    /// length is uniform in [min_length, max_length] and its direction turns
    /// from the previous one by a uniform angle in [-max_turn, max_turn], or,
    /// with min_turn > 0, by a magnitude uniform in [min_turn, max_turn] either way.
    /// The same config and seed always give the same path (xoshiro256++).
    pub fn random(cfg: &RandomPathConfig) -> Result<Path> {
        cfg.validate("path.random")?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed);
        let mut points = Vec::with_capacity(cfg.n_segments + 1);
        let (mut x, mut y, mut heading) = (0.0f64, 0.0f64, 0.0f64);
        points.push([x, y]);
        for i in 0..cfg.n_segments {
            let l = if cfg.max_length > cfg.min_length {
                rng.random_range(cfg.min_length..=cfg.max_length)
            } else {
                cfg.min_length
            };
            if i > 0 && cfg.max_turn > 0.0 {
                heading += if cfg.min_turn > 0.0 {
                    // |turn| in [min_turn, max_turn], either way.
                    let m = if cfg.max_turn > cfg.min_turn {
                        rng.random_range(cfg.min_turn..=cfg.max_turn)
                    } else {
                        cfg.min_turn
                    };
                    if rng.random::<bool>() { m } else { -m }
                } else {
                    rng.random_range(-cfg.max_turn..=cfg.max_turn)
                };
            }
            x += l * heading.cos();
            y += l * heading.sin();
            points.push([x, y]);
        }
        Path::new(points, "path.random")
    }
}

/// A seeded path along a straight vessel's axis (the x axis): `n_segments`
/// segments whose lengths along x are uniform in [min_length, max_length],
/// travelling toward +x (`sign` 1) or -x (-1), each waypoint offset across the
/// axis by a uniform amount in [-lateral, lateral] (m), drawn from `rng`.
pub fn axis_path(
    rng: &mut Xoshiro256PlusPlus,
    n_segments: usize,
    min_length: f64,
    max_length: f64,
    sign: f64,
    lateral: f64,
) -> Result<Path> {
    let mut pts = Vec::with_capacity(n_segments + 1);
    pts.push([0.0, 0.0]);
    let mut x = 0.0;
    for _ in 0..n_segments {
        let l = if max_length > min_length {
            rng.random_range(min_length..=max_length)
        } else {
            min_length
        };
        x += sign * l;
        let y = if lateral > 0.0 {
            rng.random_range(-lateral..=lateral)
        } else {
            0.0
        };
        pts.push([x, y]);
    }
    Path::new(pts, "path")
}

/// Parameters of a generated path. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomPathConfig {
    /// Seed of the generator. Default 0.
    pub seed: u64,
    /// Number of segments, 1..=1000. Default 4.
    pub n_segments: usize,
    /// Shortest segment (m), > 0. Default 0.5.
    pub min_length: f64,
    /// Longest segment (m), >= min_length. Default 1.0.
    pub max_length: f64,
    /// Largest turn between segments (rad), in [0, pi]. Default pi/4.
    pub max_turn: f64,
    /// Smallest turn between segments (rad), in [0, max_turn]. Default 0.
    pub min_turn: f64,
}

impl Default for RandomPathConfig {
    fn default() -> Self {
        RandomPathConfig {
            seed: 0,
            n_segments: 4,
            min_length: 0.5,
            max_length: 1.0,
            max_turn: std::f64::consts::FRAC_PI_4,
            min_turn: 0.0,
        }
    }
}

impl RandomPathConfig {
    /// Checks every field, naming it as `{prefix}.{field}`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let f = |n: &str| format!("{prefix}.{n}");
        if !(1..=1000).contains(&self.n_segments) {
            return Err(Error::config(
                f("n_segments"),
                format!("must be in [1, 1000], got {}", self.n_segments),
            ));
        }
        require_positive(&f("min_length"), self.min_length)?;
        require_positive(&f("max_length"), self.max_length)?;
        if self.max_length < self.min_length {
            return Err(Error::config(
                f("max_length"),
                format!(
                    "must be >= min_length = {}, got {}",
                    self.min_length, self.max_length
                ),
            ));
        }
        require_in_range(&f("max_turn"), self.max_turn, 0.0, std::f64::consts::PI)?;
        require_in_range(&f("min_turn"), self.min_turn, 0.0, self.max_turn)
    }
}

/// Where a path comes from in a config (TOML): `[path] builtin = "thesis"`,
/// `[path] waypoints = [[x, y], ...]` or `[path.random] seed = ...`
/// (JSON: `{"builtin": "thesis"}`, `{"waypoints": [...]}`, `{"random": {...}}`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathSpec {
    /// A built-in path by name: `thesis` (Figure 6.7).
    Builtin(String),
    /// Explicit waypoints (m); the first is the start.
    Waypoints(Vec<[f64; 2]>),
    /// A seeded random path.
    Random(RandomPathConfig),
}

impl Default for PathSpec {
    fn default() -> Self {
        PathSpec::Builtin("thesis".into())
    }
}

/// Names of the built-in paths.
pub const BUILTIN_PATHS: [&str; 1] = ["thesis"];

impl PathSpec {
    /// Builds and validates the path (errors name `path...`).
    pub fn build(&self) -> Result<Path> {
        match self {
            PathSpec::Builtin(name) if name == "thesis" => Ok(Path::thesis()),
            PathSpec::Builtin(other) => Err(Error::config(
                "path",
                format!(
                    "unknown built-in path `{other}`; known: {}",
                    BUILTIN_PATHS.join(", ")
                ),
            )),
            PathSpec::Waypoints(p) => Path::new(p.clone(), "path.waypoints"),
            PathSpec::Random(cfg) => Path::random(cfg),
        }
    }
}

/// Algorithm 1: follows the segments of a path in turn. The target starts at
/// waypoint 1 (waypoint 0 is the start); it is reached when the head enters its
/// acceptance region, the circle of radius r_a about it or (optionally) the
/// half-plane past it (along-track s_w >= segment length), and the next
/// segment becomes current. At most one switch happens per update.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WaypointManager {
    path: Path,
    target: usize,
    r_a: f64,
    half_plane: bool,
}

impl WaypointManager {
    /// A manager on `path` with acceptance radius `r_a` (m, > 0) and the half-plane rule on or off.
    pub fn new(path: Path, r_a: f64, half_plane: bool) -> Result<WaypointManager> {
        require_positive("acceptance_radius", r_a)?;
        Ok(WaypointManager {
            path,
            target: 1,
            r_a,
            half_plane,
        })
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Index of the current target waypoint (== number of waypoints when done).
    pub fn target(&self) -> usize {
        self.target
    }

    /// Waypoints reached so far (the start does not count).
    pub fn reached(&self) -> usize {
        self.target - 1
    }

    /// Waypoints to reach (all but the start).
    pub fn total(&self) -> usize {
        self.path.points.len() - 1
    }

    /// True once the last waypoint has been reached.
    pub fn done(&self) -> bool {
        self.target >= self.path.points.len()
    }

    /// The current segment (w_{k-1}, w_k); the last one once done.
    pub fn segment(&self) -> ([f64; 2], [f64; 2]) {
        let k = self.target.min(self.path.points.len() - 1);
        (self.path.points[k - 1], self.path.points[k])
    }

    /// Path-frame coordinates of `q` on the current segment.
    pub fn frame(&self, q: [f64; 2]) -> PathFrame {
        let (w0, w1) = self.segment();
        path_frame(w0, w1, q)
    }

    /// True if `q` is in the acceptance region of the current target.
    pub fn accepts(&self, q: [f64; 2]) -> bool {
        if self.done() {
            return false;
        }
        let (_, w1) = self.segment();
        if (q[0] - w1[0]).hypot(q[1] - w1[1]) <= self.r_a {
            return true;
        }
        if self.half_plane {
            let f = self.frame(q);
            return f.along >= f.length;
        }
        false
    }

    /// Checks the acceptance region at head position `q` and switches to the
    /// next segment if it is entered; returns true on a switch.
    pub fn update(&mut self, q: [f64; 2]) -> bool {
        if self.accepts(q) {
            self.target += 1;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Path {
        Path::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], "path").unwrap()
    }

    #[test]
    fn circle_switches_exactly_on_entering() {
        let mut m = WaypointManager::new(square(), 0.1, false).unwrap();
        // Walk along y = 0.05 toward (1, 0): distance to the waypoint is
        // hypot(1 - x, 0.05), <= 0.1 first at x = 1 - sqrt(0.0075) = 0.91340.
        let x_enter = 1.0 - 0.0075f64.sqrt();
        let mut switched_at = None;
        for i in 0..=2000 {
            let x = i as f64 * 0.5e-3;
            if m.update([x, 0.05]) {
                switched_at = Some(x);
                break;
            }
        }
        let x = switched_at.expect("no switch");
        assert!(x >= x_enter && x < x_enter + 0.5e-3, "switched at {x}");
        assert_eq!(m.target(), 2);
        assert_eq!(m.segment(), ([1.0, 0.0], [1.0, 1.0]));
        assert_eq!(m.reached(), 1);
    }

    #[test]
    fn half_plane_catches_an_overshoot_the_circle_misses() {
        // Pass 0.3 m beside (1, 0), outside the 0.1 m circle.
        let mut circle_only = WaypointManager::new(square(), 0.1, false).unwrap();
        let mut both = WaypointManager::new(square(), 0.1, true).unwrap();
        let mut switched_at = None;
        for i in 0..=3000 {
            let x = i as f64 * 1e-3;
            assert!(!circle_only.update([x, -0.3]));
            if switched_at.is_none() && both.update([x, -0.3]) {
                switched_at = Some(x);
            }
        }
        // The half-plane s_w >= 1 is entered at x = 1 exactly.
        let x = switched_at.expect("half-plane did not switch");
        assert!((x - 1.0).abs() < 1e-12, "{x}");
        assert_eq!(circle_only.target(), 1);
        // The half-plane of a tilted segment: (0, 0) -> (1, 1); the boundary is
        // the line x + y = 2 through the waypoint, perpendicular to the segment.
        let p = Path::new(vec![[0.0, 0.0], [1.0, 1.0], [2.0, 1.0]], "p").unwrap();
        let m = WaypointManager::new(p, 0.05, true).unwrap();
        assert!(!m.accepts([1.5, 0.49]));
        assert!(m.accepts([1.5, 0.51]));
        assert!(m.accepts([3.0, -0.9]));
    }

    #[test]
    fn completes_and_stays_done() {
        let mut m = WaypointManager::new(square(), 0.1, true).unwrap();
        for q in [[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            assert!(m.update(q));
        }
        assert!(m.done());
        assert_eq!((m.reached(), m.total()), (3, 3));
        assert!(!m.update([0.0, 1.0]));
        assert_eq!(m.segment(), ([1.0, 1.0], [0.0, 1.0]));
    }

    #[test]
    fn paths_from_specs_and_errors() {
        let t: PathSpec = serde_json::from_str(r#"{"builtin": "thesis"}"#).unwrap();
        let p = t.build().unwrap();
        assert_eq!(p.points().len(), 7);
        let expect = 0.2 + 1.0 + 0.8 + 1.25f64.sqrt() + 2.0 * 0.5f64.sqrt();
        assert!((p.length() - expect).abs() < 1e-12);
        let w: PathSpec = toml::from_str("waypoints = [[0, 0], [1, 0.5]]").unwrap();
        assert_eq!(w.build().unwrap().points(), &[[0.0, 0.0], [1.0, 0.5]]);
        let field = |s: PathSpec| match s.build() {
            Err(Error::InvalidConfig { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(PathSpec::Waypoints(vec![])), "path.waypoints");
        assert_eq!(
            field(PathSpec::Waypoints(vec![[0.0, 0.0]])),
            "path.waypoints"
        );
        assert_eq!(
            field(PathSpec::Waypoints(vec![[0.0, 0.0], [f64::NAN, 1.0]])),
            "path.waypoints[1]"
        );
        assert_eq!(
            field(PathSpec::Waypoints(vec![[0.0, 0.0], [0.0, 0.0]])),
            "path.waypoints[1]"
        );
        assert_eq!(field(PathSpec::Builtin("nope".into())), "path");
        let bad = RandomPathConfig {
            max_length: 0.1,
            ..Default::default()
        };
        assert_eq!(field(PathSpec::Random(bad)), "path.random.max_length");
        assert!(WaypointManager::new(square(), 0.0, true).is_err());
    }

    #[test]
    fn random_paths_are_seeded_and_respect_bounds() {
        let cfg = RandomPathConfig {
            seed: 7,
            n_segments: 6,
            min_length: 0.4,
            max_length: 0.8,
            max_turn: 0.5,
            min_turn: 0.0,
        };
        let a = Path::random(&cfg).unwrap();
        let b = Path::random(&cfg).unwrap();
        assert_eq!(a, b);
        let c = Path::random(&RandomPathConfig {
            seed: 8,
            ..cfg.clone()
        })
        .unwrap();
        assert_ne!(a, c);
        let pts = a.points();
        assert_eq!(pts.len(), 7);
        assert_eq!(pts[0], [0.0, 0.0]);
        let mut prev_heading = 0.0f64;
        for i in 1..pts.len() {
            let (dx, dy) = (pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]);
            let l = dx.hypot(dy);
            assert!((0.4 - 1e-12..=0.8 + 1e-12).contains(&l));
            let h = dy.atan2(dx);
            if i == 1 {
                assert!(h.abs() < 1e-12);
            } else {
                assert!(super::super::wrap_angle(h - prev_heading).abs() <= 0.5 + 1e-12);
            }
            prev_heading = h;
        }
    }

    #[test]
    fn min_turn_bounds_every_turn_from_below() {
        let cfg = RandomPathConfig {
            seed: 3,
            n_segments: 40,
            min_length: 0.5,
            max_length: 0.5,
            max_turn: 1.5,
            min_turn: 0.8,
        };
        let p = Path::random(&cfg).unwrap();
        let dirs: Vec<f64> = p
            .points()
            .windows(2)
            .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
            .collect();
        let (mut left, mut right) = (0, 0);
        for d in dirs.windows(2) {
            let turn = crate::guidance::wrap_angle(d[1] - d[0]);
            assert!(
                (0.8 - 1e-9..=1.5 + 1e-9).contains(&turn.abs()),
                "turn {turn}"
            );
            if turn > 0.0 { left += 1 } else { right += 1 }
        }
        assert!(left > 5 && right > 5, "both ways: {left} {right}");
    }

    #[test]
    fn axis_paths_run_along_x_with_bounded_offsets() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let p = axis_path(&mut rng, 5, 0.3, 0.6, -1.0, 0.05).unwrap();
        let pts = p.points();
        assert_eq!(pts.len(), 6);
        for w in pts.windows(2) {
            let dx = w[1][0] - w[0][0];
            assert!((-0.6..=-0.3).contains(&dx), "{dx}");
        }
        assert!(pts[1..].iter().all(|q| q[1].abs() <= 0.05));
    }
}
