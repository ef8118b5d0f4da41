//! The typed `info` records of the environments: each value travels as an
//! f64 (so a batch writes one flat buffer), and its name and type come from
//! here, which the Python side reads once to build its dicts (one converter
//! for every env).

/// How an info value is read back.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum InfoKind {
    /// A real number (SI units).
    Float,
    /// A count or index.
    Int,
    /// A flag (0 or 1).
    Bool,
    /// A [`super::Failure`] code (0 none, 1 numerical).
    Failure,
}

impl InfoKind {
    /// The type's name as the bindings report it.
    pub fn name(self) -> &'static str {
        match self {
            InfoKind::Float => "float",
            InfoKind::Int => "int",
            InfoKind::Bool => "bool",
            InfoKind::Failure => "failure",
        }
    }
}

/// One named, typed info value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InfoField {
    /// Key in the Python `info` dict.
    pub name: &'static str,
    /// How the value is read back.
    pub kind: InfoKind,
    /// Unit and meaning.
    pub doc: &'static str,
}

const fn field(name: &'static str, kind: InfoKind, doc: &'static str) -> InfoField {
    InfoField { name, kind, doc }
}

use InfoKind::{Bool, Failure, Float, Int};

/// The path tasks' info record, in order (the values of [`super::PathEnv::info`]).
pub const PATH_INFO: [InfoField; PATH_N_INFO] = [
    field("x_position", Float, "head x (m)"),
    field("y_position", Float, "head y (m)"),
    field("theta_head", Float, "head angle (rad)"),
    field("waypoint", Int, "index of the target waypoint"),
    field(
        "waypoints_reached",
        Int,
        "waypoints reached (the start not counted)",
    ),
    field(
        "cross_track",
        Float,
        "cross-track error e_w, positive left of the path (m)",
    ),
    field(
        "along_track",
        Float,
        "along-track position on the current segment (m)",
    ),
    field(
        "joint_power",
        Float,
        "joint power sum u_k alphadot_k now (W)",
    ),
    field(
        "dissipated_power",
        Float,
        "power dissipated in the fluid now (W)",
    ),
    field(
        "energy",
        Float,
        "energy dissipated in the fluid over the decision, integrated over every physics step (J)",
    ),
    field("joint_energy", Float, "joint work over the decision (J)"),
    field(
        "electrical_energy",
        Float,
        "motor actuation: electrical energy int sum V I dt the motors drew over the decision (J); 0 with ideal actuation",
    ),
    field(
        "max_joint_torque",
        Float,
        "motor actuation: largest |joint torque| a motor delivered during the decision (N m); 0 with ideal actuation",
    ),
    field(
        "max_voltage",
        Float,
        "motor actuation: largest |voltage| a joint PID demanded during the decision, before the supply's saturation at v_max (V); 0 with ideal actuation",
    ),
    field("reward_progress", Float, "progress term of the reward"),
    field(
        "reward_cross_track",
        Float,
        "cross-track term of the reward",
    ),
    field("reward_energy", Float, "energy term of the reward"),
    field("reward_waypoint", Float, "waypoint bonus of the reward"),
    field("reward_corridor", Float, "corridor penalty of the reward"),
    field("reward_wall", Float, "wall penalty of the reward"),
    field("success", Bool, "every waypoint reached"),
    field("left_corridor", Bool, "|e_w| beyond the corridor"),
    field("wall_hit", Bool, "the body touched the vessel wall"),
    field(
        "wall_clearance",
        Float,
        "wall clearance of the body (m; inf without a vessel)",
    ),
    field(
        "flow_speed",
        Float,
        "vessel centre-line speed (m/s, + downstream); without a vessel the fluid speed at the head",
    ),
    field(
        "cardiac_phase",
        Float,
        "cardiac phase in [0, 1) (0 without a pulsatile flow)",
    ),
    field("time", Float, "time since the episode's start (s)"),
    field("elapsed_steps", Int, "decisions since the reset"),
    field(
        "failure",
        Failure,
        "why the episode failed numerically, if it did",
    ),
];

/// Number of path-task info values.
pub const PATH_N_INFO: usize = 29;

/// Names of [`PATH_INFO`], in order.
pub const PATH_INFO_KEYS: [&str; PATH_N_INFO] = {
    let mut out = [""; PATH_N_INFO];
    let mut i = 0;
    while i < PATH_N_INFO {
        out[i] = PATH_INFO[i].name;
        i += 1;
    }
    out
};

/// Index of a path-task info value by name (panics on an unknown name; for
/// constants and tests).
pub const fn path_info_index(name: &str) -> usize {
    let mut i = 0;
    while i < PATH_N_INFO {
        if const_eq(PATH_INFO[i].name, name) {
            return i;
        }
        i += 1;
    }
    panic!("unknown path info key")
}

const fn const_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The `Swim` task's info record, in order (the values of [`super::SwimEnv::info`]).
pub const SWIM_INFO: [InfoField; 10] = [
    field("x_position", Float, "head x (m)"),
    field("y_position", Float, "head y (m)"),
    field(
        "distance_from_origin",
        Float,
        "head distance from the origin (m)",
    ),
    field(
        "x_velocity",
        Float,
        "head x velocity over the decision (body lengths/s)",
    ),
    field(
        "y_velocity",
        Float,
        "head y velocity over the decision (body lengths/s)",
    ),
    field("reward_forward", Float, "forward term of the reward"),
    field("reward_ctrl", Float, "control cost term of the reward"),
    field("elapsed_steps", Int, "decisions since the reset"),
    field(
        "obs_clipped",
        Bool,
        "an observation value was clipped to its bound",
    ),
    field(
        "failure",
        Failure,
        "why the episode failed numerically, if it did",
    ),
];

#[cfg(test)]
mod tests {
    //! The records against what the envs actually write: each named slot is
    //! compared, after real decisions, with the quantity its doc names,
    //! computed here from the env's public state (link poses, waypoints,
    //! config, step count), not read back through the record.

    use super::*;
    use crate::env::{
        ActionMode, Actuation, INFO_KEYS, PathConfig, PathEnv, PathFollowingConfig, SwimConfig,
        SwimEnv,
    };
    use std::collections::HashSet;

    /// Every key once, every key documented, the kinds the readers rely on.
    #[test]
    fn every_key_is_unique_and_documented() {
        for table in [&PATH_INFO[..], &SWIM_INFO[..]] {
            let mut seen = HashSet::new();
            for f in table {
                assert!(seen.insert(f.name), "duplicate info key {}", f.name);
                assert!(
                    f.doc.len() > 8 && !f.name.is_empty(),
                    "{}: undocumented",
                    f.name
                );
            }
            let failure: Vec<_> = table.iter().filter(|f| f.kind == Failure).collect();
            assert_eq!(failure.len(), 1);
            assert_eq!(failure[0].name, "failure");
        }
        // path_info_index finds each key at its own row (a duplicate would
        // resolve to the first one).
        for (i, f) in PATH_INFO.iter().enumerate() {
            assert_eq!(path_info_index(f.name), i, "{}", f.name);
        }
        // The Swim env's own key list (what its batch and docs use) is the record's.
        let swim: Vec<&str> = SWIM_INFO.iter().map(|f| f.name).collect();
        assert_eq!(swim, INFO_KEYS);
    }

    /// Int, bool and failure slots hold what their kind says: a value written
    /// into the wrong slot would be caught here by its type alone.
    fn check_kinds(table: &[InfoField], values: &[f64]) {
        assert_eq!(table.len(), values.len());
        for (f, &v) in table.iter().zip(values) {
            match f.kind {
                Int => assert!(v >= 0.0 && v.fract() == 0.0, "{} = {v}", f.name),
                Bool => assert!(v == 0.0 || v == 1.0, "{} = {v}", f.name),
                Failure => assert_eq!(v, 0.0, "{}", f.name),
                Float => assert!(!v.is_nan(), "{} = {v}", f.name),
            }
        }
    }

    fn close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol * (1.0 + b.abs()),
            "{what}: info {a} vs expected {b}"
        );
    }

    /// One seeded episode of up to `n` constant decisions, each slot checked
    /// against its independent expectation after every decision; the last
    /// info record.
    fn check_path_env(cfg: PathFollowingConfig, action: &[f32], n: u64) -> [f64; PATH_N_INFO] {
        let idx = path_info_index;
        let (dt, inner_dt, corridor) = (cfg.control_dt, cfg.inner_dt, cfg.corridor);
        let (weight, bonus, penalty) =
            (cfg.energy_weight, cfg.waypoint_bonus, cfg.corridor_penalty);
        let vessel = cfg.vessel.is_some();
        let motor = cfg.actuation == Actuation::Motor;
        let mut env = PathEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(11), &mut obs).unwrap();
        let wps = env.waypoints();
        let mut reached = 0.0;
        let mut phases = vec![];
        let mut info = *env.info();
        for k in 1..=n {
            let out = env.step(action, &mut obs).unwrap();
            info = *env.info();
            check_kinds(&PATH_INFO, &info);
            let get = |key: &str| info[idx(key)];
            // The head pose: the head link's (theta, centre of mass) (MODEL.md:
            // q is the head link's centre), from the chain geometry.
            let poses = env.link_poses().unwrap();
            let head = *poses.last().unwrap();
            close(get("theta_head"), head[0], 1e-12, "theta_head");
            close(get("x_position"), head[1], 1e-12, "x_position");
            close(get("y_position"), head[2], 1e-12, "y_position");
            // The clocks.
            assert_eq!(get("elapsed_steps"), k as f64);
            // (an episode that ends stops at the sub-step where it ended)
            let time = get("time");
            if out.terminated {
                let sub = time / inner_dt;
                assert!((sub - sub.round()).abs() < 1e-9, "time {time}");
                assert!((k - 1) as f64 * dt < time && time <= k as f64 * dt + 1e-12);
            } else {
                close(time, k as f64 * dt, 1e-12, "time");
            }
            // The waypoints: target = reached + 1, and the path frame of the
            // head on the segment (w_{target-1}, w_target), the last once done.
            let target = get("waypoint") as usize;
            assert_eq!(get("waypoints_reached"), target as f64 - 1.0);
            let seg = target.min(wps.len() - 1);
            let (w0, w1) = (wps[seg - 1], wps[seg]);
            let (sx, sy) = (w1[0] - w0[0], w1[1] - w0[1]);
            let len = sx.hypot(sy);
            let (rx, ry) = (head[1] - w0[0], head[2] - w0[1]);
            let cross = (sx * ry - sy * rx) / len; // > 0 left of the path
            close(get("cross_track"), cross, 1e-9, "cross_track");
            close(
                get("along_track"),
                (sx * rx + sy * ry) / len,
                1e-9,
                "along_track",
            );
            // The flags, from what they state.
            let success = get("waypoints_reached") as usize == wps.len() - 1;
            assert_eq!(get("success"), f64::from(u8::from(success)));
            assert_eq!(
                get("left_corridor"),
                f64::from(u8::from(cross.abs() > corridor))
            );
            // The reward terms add up to the reward and each is its own term.
            let terms: f64 = PATH_INFO
                .iter()
                .filter(|f| f.name.starts_with("reward_"))
                .map(|f| get(f.name))
                .sum();
            close(terms, out.reward, 1e-12, "reward terms");
            close(
                get("reward_energy"),
                -weight * get("energy"),
                1e-12,
                "reward_energy",
            );
            let new = get("waypoints_reached") - reached;
            close(
                get("reward_waypoint"),
                bonus * new,
                1e-12,
                "reward_waypoint",
            );
            reached = get("waypoints_reached");
            let off = get("left_corridor") == 1.0;
            close(
                get("reward_corridor"),
                if off { -penalty } else { 0.0 },
                0.0,
                "reward_corridor",
            );
            // Energies and powers: dissipation in Stokes flow is >= 0, and > 0
            // over the first decision, where every case changes its shape (later
            // the joint mode's constant reference holds the robot at rest, and
            // its servo ends every decision at rest: the power now may be 0).
            let (energy, power) = (get("energy"), get("dissipated_power"));
            // (rounding: -1e-14 J seen on a decision at rest)
            assert!(
                energy >= -1e-12 && power >= -1e-12,
                "decision {k}: {energy} J, {power} W"
            );
            assert!(k > 1 || energy > 0.0, "decision {k}: no energy dissipated");
            if motor {
                // The motors draw more than the joint work (losses).
                assert!(get("electrical_energy") > get("joint_energy").abs());
                assert!(get("max_joint_torque") > 0.0 && get("max_voltage") > 0.0);
            } else {
                for key in ["electrical_energy", "max_joint_torque", "max_voltage"] {
                    assert_eq!(get(key), 0.0, "{key} with ideal actuation");
                }
            }
            // The vessel: clearance of the head link at most its centre's
            // distance to the wall; phase in [0, 1), 0 without a beat.
            let phase = get("cardiac_phase");
            if vessel {
                let r = env.vessel().unwrap().radius();
                let clear = get("wall_clearance");
                assert!(clear <= r - head[2].abs(), "clearance {clear}");
                let far = poses.iter().map(|p| p[2].abs()).fold(0.0, f64::max);
                assert!(clear >= r - far - env.body_length(), "clearance {clear}");
                assert!((0.0..1.0).contains(&phase));
                // (the peak is sampled at 500 instants of the beat: 1 % margin)
                assert!(get("flow_speed").abs() <= env.peak_flow_speed() * 1.01);
                phases.push(phase);
            } else {
                assert_eq!(get("wall_clearance"), f64::INFINITY);
                assert_eq!(get("wall_hit"), 0.0);
                assert_eq!(phase, 0.0);
                assert_eq!(get("flow_speed"), 0.0, "fluid at rest");
            }
            if out.terminated {
                break;
            }
        }
        // The beat advances by control_dt / period every decision: equal steps (mod 1).
        assert!(!vessel || phases.len() >= 3, "phases {phases:?}");
        let steps: Vec<f64> = phases
            .windows(2)
            .map(|w| (w[1] - w[0]).rem_euclid(1.0))
            .collect();
        for s in &steps {
            assert!(
                *s > 0.0 && (s - steps[0]).abs() < 1e-9,
                "phase steps {steps:?}"
            );
        }
        info
    }

    #[test]
    fn path_info_is_what_the_env_swims() {
        let get = |info: &[f64; PATH_N_INFO], key: &str| info[path_info_index(key)];
        let straight = [0.0, 0.0];
        check_path_env(PathFollowingConfig::default(), &straight, 6);
        // A short straight path the straight gait finishes: waypoint bonus and success.
        let short = PathFollowingConfig {
            path: PathConfig {
                waypoints: Some(vec![[0.0, 0.0], [0.15, 0.0], [0.3, 0.0]]),
                ..PathConfig::default()
            },
            ..PathFollowingConfig::default()
        };
        let last = check_path_env(short, &straight, 60);
        assert_eq!(get(&last, "success"), 1.0, "{last:?}");
        check_path_env(
            PathFollowingConfig {
                actuation: Actuation::Motor,
                ..PathFollowingConfig::default()
            },
            &[0.5, 0.3],
            3,
        );
        check_path_env(
            PathFollowingConfig {
                action_mode: ActionMode::Heading,
                energy_weight: 0.5,
                ..PathFollowingConfig::vessel_navigation()
            },
            &[0.2],
            6,
        );
        check_path_env(
            PathFollowingConfig {
                action_mode: ActionMode::Joint,
                control_dt: 0.1,
                ..PathFollowingConfig::default()
            },
            &[0.5, -0.5, 0.5, -0.5, 0.5, -0.5],
            4,
        );
        // A full turning offset in a corridor of 5 cm: left, with its penalty.
        let last = check_path_env(
            PathFollowingConfig {
                corridor: 0.05,
                ..PathFollowingConfig::default()
            },
            &[0.0, 1.0],
            60,
        );
        assert_eq!(get(&last, "left_corridor"), 1.0, "{last:?}");
        check_path_env(
            PathFollowingConfig {
                action_mode: ActionMode::Torque,
                control_dt: 0.1,
                ..PathFollowingConfig::default()
            },
            &[1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
            4,
        );
    }

    /// Swim: the head's position and velocity in body lengths per second,
    /// the reward terms from the action and the weights.
    #[test]
    fn swim_info_is_what_the_env_swims() {
        let cfg = SwimConfig {
            ctrl_cost_weight: 0.3,
            ..SwimConfig::default()
        };
        let (dt, fw, cw) = (
            cfg.control_dt,
            cfg.forward_reward_weight,
            cfg.ctrl_cost_weight,
        );
        let mut env = SwimEnv::new(cfg).unwrap();
        let length = env.swimmer().body_length();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(2), &mut obs).unwrap();
        let key = |k: &str| SWIM_INFO.iter().position(|f| f.name == k).unwrap();
        let mut prev = *env.link_poses().unwrap().last().unwrap();
        for k in 1..=25u64 {
            let t = k as f64 * dt;
            // A travelling torque wave (it swims), clipped at +-1 by the env.
            let a = [
                (1.5 * (6.0 * t).sin()) as f32,
                (1.5 * (6.0 * t - 1.2).sin()) as f32,
            ];
            let out = env.step(&a, &mut obs).unwrap();
            let info = *env.info();
            check_kinds(&SWIM_INFO, &info);
            let head = *env.link_poses().unwrap().last().unwrap();
            close(info[key("x_position")], head[1], 1e-12, "x_position");
            close(info[key("y_position")], head[2], 1e-12, "y_position");
            close(
                info[key("distance_from_origin")],
                head[1].hypot(head[2]),
                1e-12,
                "distance",
            );
            let (vx, vy) = (
                (head[1] - prev[1]) / (dt * length),
                (head[2] - prev[2]) / (dt * length),
            );
            close(info[key("x_velocity")], vx, 1e-9, "x_velocity");
            close(info[key("y_velocity")], vy, 1e-9, "y_velocity");
            close(info[key("reward_forward")], fw * vx, 1e-9, "reward_forward");
            let ctrl: f64 = a
                .iter()
                .map(|&u| f64::from(u.clamp(-1.0, 1.0)).powi(2))
                .sum();
            close(info[key("reward_ctrl")], -cw * ctrl, 1e-12, "reward_ctrl");
            close(
                info[key("reward_forward")] + info[key("reward_ctrl")],
                out.reward,
                1e-12,
                "reward",
            );
            assert_eq!(info[key("elapsed_steps")], k as f64);
            assert_eq!(info[key("obs_clipped")], 0.0);
            prev = head;
        }
        assert!(prev[1].abs() > 1e-4, "the wave did not swim: {prev:?}");
    }
}
