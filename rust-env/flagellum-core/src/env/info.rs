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
        "head x velocity over the decision (m/s)",
    ),
    field(
        "y_velocity",
        Float,
        "head y velocity over the decision (m/s)",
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
    use super::*;

    #[test]
    fn names_are_unique_and_indexed() {
        for (i, f) in PATH_INFO.iter().enumerate() {
            assert_eq!(path_info_index(f.name), i);
            assert_eq!(PATH_INFO_KEYS[i], f.name);
            assert!(!f.doc.is_empty());
        }
        assert_eq!(
            PATH_INFO[path_info_index("failure")].kind,
            InfoKind::Failure
        );
        let swim: Vec<&str> = SWIM_INFO.iter().map(|f| f.name).collect();
        assert_eq!(swim, super::super::INFO_KEYS);
    }
}
