//! The environments' tables and defaults as data: observation bounds and
//! names, the info record's schema, the observation table, the default
//! configs (the docs and the Gymnasium spaces are built from these).

use flagellum_core::env::{SwimConfig, Task, obs_bounds, path_obs_bounds};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::ToPyResult;

/// Lower and upper bounds.
type Bounds<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);

/// The task whose tables `name` asks for: "swim", "path" (both path tasks
/// share theirs) or a task's name ([`Task::parse`], naming the choices otherwise).
fn schema_task(name: &str) -> PyResult<Task> {
    match name {
        "path" => Ok(Task::PathFollowing),
        other => Task::parse(other).py(),
    }
}

/// Lower and upper observation bounds of a `Swim` robot of `n_links` links (float32 arrays).
#[pyfunction]
fn swim_obs_bounds(py: Python<'_>, n_links: usize) -> PyResult<Bounds<'_>> {
    if n_links < 2 {
        return Err(crate::invalid_input(
            "n_links",
            format!("must be >= 2, got {n_links}"),
        ));
    }
    let (lo, hi) = obs_bounds(n_links);
    Ok((PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi)))
}

/// The default `SwimConfig` as JSON text (every field filled in).
#[pyfunction]
fn swim_default_config() -> String {
    serde_json::to_string(&SwimConfig::default()).expect("config serializes")
}

/// The info record of `task` ("swim", "path" or a task name): (name, type, doc) in order,
/// the type one of "float", "int", "bool", "failure", the doc its unit and meaning.
#[pyfunction]
fn info_schema(task: &str) -> PyResult<Vec<(&'static str, &'static str, &'static str)>> {
    Ok(schema_task(task)?
        .info_fields()
        .iter()
        .map(|f| (f.name, f.kind.name(), f.doc))
        .collect())
}

/// One row of an observation table: (name, group, doc, unit, low, high).
type ObsRow = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    f32,
    f32,
);

/// The observation table of `task` ("swim", "path" or a task name), one row per entry or
/// per-joint group: (name, group, doc, unit, low, high), the group "once",
/// "per_joint" (named `{name}_{k}`, tail joint first) or "vessel"
/// (VesselNavigation only).
#[pyfunction]
fn obs_table(task: &str) -> PyResult<Vec<ObsRow>> {
    let table = schema_task(task)?.obs_fields();
    Ok(table
        .iter()
        .map(|f| {
            let low = if f.non_negative { 0.0 } else { -f.bound };
            (f.name, f.group.name(), f.doc, f.unit, low, f.bound)
        })
        .collect())
}

/// Names of a path task's observation values for an `n_joints` robot, in order.
#[pyfunction]
#[pyo3(signature = (n_joints, vessel=false))]
fn path_obs_names(n_joints: usize, vessel: bool) -> Vec<String> {
    flagellum_core::env::path_obs_names(n_joints, vessel)
}

/// Lower and upper observation bounds of a path task for an `n_joints`
/// robot, with the vessel entries if `vessel` (float32 arrays).
#[pyfunction]
#[pyo3(name = "path_obs_bounds", signature = (n_joints, vessel=false))]
fn path_obs_bounds_py(py: Python<'_>, n_joints: usize, vessel: bool) -> Bounds<'_> {
    let (lo, hi) = path_obs_bounds(n_joints, vessel);
    (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
}

/// The default config of `task` ("path_following" or "vessel_navigation") as JSON text.
#[pyfunction]
#[pyo3(signature = (task="path_following"))]
fn path_default_config(task: &str) -> PyResult<String> {
    let cfg = crate::env::parse_path("{}", task)?;
    Ok(serde_json::to_string(&cfg).expect("config serializes"))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(swim_obs_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(swim_default_config, m)?)?;
    m.add_function(wrap_pyfunction!(info_schema, m)?)?;
    m.add_function(wrap_pyfunction!(obs_table, m)?)?;
    m.add_function(wrap_pyfunction!(path_obs_names, m)?)?;
    m.add_function(wrap_pyfunction!(path_obs_bounds_py, m)?)?;
    m.add_function(wrap_pyfunction!(path_default_config, m)?)?;
    Ok(())
}
