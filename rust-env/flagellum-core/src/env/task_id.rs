//! The environments' tasks, named once: what the Python classes, the
//! binding's constructors and the config defaults all key on.

use crate::error::{Error, Result};

/// One of the environments' tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// `flagellum/Swim-v0`: joint torques in, speed along +x out ([`super::SwimEnv`]).
    Swim,
    /// `flagellum/PathFollowing-v1`: a waypoint path in fluid at rest or a
    /// uniform current ([`super::PathEnv`]).
    PathFollowing,
    /// `flagellum/VesselNavigation-v1`: waypoints in a vessel's pulsatile
    /// flow ([`super::PathEnv`] with a vessel).
    VesselNavigation,
}

impl Task {
    /// Every task, in the order of their names.
    pub const ALL: [Task; 3] = [Task::Swim, Task::PathFollowing, Task::VesselNavigation];

    /// The task's name: "swim", "path_following" or "vessel_navigation".
    pub fn name(self) -> &'static str {
        match self {
            Task::Swim => "swim",
            Task::PathFollowing => "path_following",
            Task::VesselNavigation => "vessel_navigation",
        }
    }

    /// The Gymnasium id registered for the task.
    pub fn env_id(self) -> &'static str {
        match self {
            Task::Swim => "flagellum/Swim-v0",
            Task::PathFollowing => "flagellum/PathFollowing-v1",
            Task::VesselNavigation => "flagellum/VesselNavigation-v1",
        }
    }

    /// The fields of the task's info record, in order (both path tasks share one).
    pub fn info_fields(self) -> &'static [super::InfoField] {
        match self {
            Task::Swim => &super::SWIM_INFO,
            Task::PathFollowing | Task::VesselNavigation => &super::PATH_INFO,
        }
    }

    /// The task's observation table, one row per entry or per-joint group
    /// (both path tasks share one; the vessel rows are VesselNavigation's).
    pub fn obs_fields(self) -> &'static [super::ObsField] {
        match self {
            Task::Swim => &super::SWIM_OBS,
            Task::PathFollowing | Task::VesselNavigation => &super::PATH_OBS,
        }
    }

    /// The task called `name`; `InvalidInput` on `task` naming the choices otherwise.
    pub fn parse(name: &str) -> Result<Task> {
        Task::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| {
                let names: Vec<String> = Task::ALL
                    .iter()
                    .map(|t| format!("{:?}", t.name()))
                    .collect();
                Error::input(
                    "task",
                    format!("must be one of {}, got {name:?}", names.join(", ")),
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_names_are_refused() {
        for t in Task::ALL {
            assert_eq!(Task::parse(t.name()).unwrap(), t);
            let quoted = serde_json::to_string(&t).unwrap();
            assert_eq!(quoted, format!("\"{}\"", t.name()));
        }
        let err = Task::parse("fly").unwrap_err().to_string();
        assert!(
            err.contains("`task`") && err.contains("\"vessel_navigation\""),
            "{err}"
        );
    }
}
