//! The observation vectors, described once: each entry's name, meaning, unit
//! and bound. The names, the bounds and the Python docstrings' tables are all
//! expanded from these tables, so they cannot disagree with each other.

/// Which robots and tasks an observation entry appears for, and how often.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObsGroup {
    /// Once.
    Once,
    /// Once per joint, tail joint first (named `{name}_{k}`).
    PerJoint,
    /// Once, in `VesselNavigation` only.
    VesselOnly,
}

impl ObsGroup {
    /// The group's name in the Python tables: "once", "per_joint" or "vessel".
    pub fn name(self) -> &'static str {
        match self {
            ObsGroup::Once => "once",
            ObsGroup::PerJoint => "per_joint",
            ObsGroup::VesselOnly => "vessel",
        }
    }
}

/// One entry (or one per-joint group) of an observation vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsField {
    /// Name (a per-joint entry `k` is `{name}_{k}`).
    pub name: &'static str,
    /// How often it appears.
    pub group: ObsGroup,
    /// What it is.
    pub doc: &'static str,
    /// Its unit ("-" for none; L is the body length).
    pub unit: &'static str,
    /// Values are clipped to [-bound, bound] (to [0, bound] if `non_negative`).
    pub bound: f32,
    /// The lower bound is 0.
    pub non_negative: bool,
}

/// An entry clipped to [-bound, bound].
pub(crate) const fn entry(
    name: &'static str,
    group: ObsGroup,
    doc: &'static str,
    unit: &'static str,
    bound: f32,
) -> ObsField {
    ObsField {
        name,
        group,
        doc,
        unit,
        bound,
        non_negative: false,
    }
}

/// `field` with its lower bound at 0.
pub(crate) const fn non_negative(field: ObsField) -> ObsField {
    ObsField {
        non_negative: true,
        ..field
    }
}

/// The expanded vector for `n_joints` joints (with the vessel entries if
/// `vessel`): each entry's field and name, in order.
pub fn expand(table: &[ObsField], n_joints: usize, vessel: bool) -> Vec<(ObsField, String)> {
    let mut out = vec![];
    for &f in table {
        match f.group {
            ObsGroup::Once => out.push((f, f.name.to_string())),
            ObsGroup::PerJoint => {
                out.extend((0..n_joints).map(|k| (f, format!("{}_{k}", f.name))));
            }
            ObsGroup::VesselOnly if vessel => out.push((f, f.name.to_string())),
            ObsGroup::VesselOnly => {}
        }
    }
    out
}

/// The names of the expanded vector (see [`expand`]).
pub fn names(table: &[ObsField], n_joints: usize, vessel: bool) -> Vec<String> {
    expand(table, n_joints, vessel)
        .into_iter()
        .map(|(_, n)| n)
        .collect()
}

/// The lower and upper bounds of the expanded vector (see [`expand`]).
pub fn bounds(table: &[ObsField], n_joints: usize, vessel: bool) -> (Vec<f32>, Vec<f32>) {
    expand(table, n_joints, vessel)
        .into_iter()
        .map(|(f, _)| (if f.non_negative { 0.0 } else { -f.bound }, f.bound))
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{PATH_BASE_OBS, PATH_OBS, SWIM_OBS};

    #[test]
    fn the_path_table_has_the_base_entries_before_the_joints_and_unique_names() {
        let first_joint = PATH_OBS
            .iter()
            .position(|f| f.group == ObsGroup::PerJoint)
            .unwrap();
        assert_eq!(first_joint, PATH_BASE_OBS);
        for table in [&PATH_OBS[..], &SWIM_OBS[..]] {
            let names = names(table, 6, true);
            let mut unique = names.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), names.len());
            assert!(table.iter().all(|f| f.bound > 0.0 && !f.unit.is_empty()));
        }
        // 16 + 2 J + 3 entries, the vessel's last.
        let e = expand(&PATH_OBS, 6, true);
        assert_eq!(e.len(), 16 + 12 + 3);
        assert_eq!(e[16 + 12].1, "sin_cardiac_phase");
        assert_eq!(names(&PATH_OBS, 6, false).len(), 28);
    }
}
