//! Config parsing and the built-in configs.

use flagellum_core::config::{self, RobotConfig};
use pyo3::prelude::*;

use crate::ToPyResult;

/// Names of the built-in robot configs.
#[pyfunction]
fn builtin_names() -> Vec<&'static str> {
    config::BUILTIN_NAMES.to_vec()
}

/// TOML text of a built-in robot config.
#[pyfunction]
fn builtin_toml(name: &str) -> PyResult<&'static str> {
    config::builtin_toml(name).py()
}

/// Validates a robot config given as JSON text and returns
/// `(config_json, links_json, joints_json)`: the config with every default
/// filled in, and the resolved per-link and per-joint parameters.
#[pyfunction]
fn resolve_config(config_json: &str) -> PyResult<(String, String, String)> {
    let cfg = RobotConfig::from_json(config_json).py()?;
    let (links, joints) = cfg.resolve().py()?;
    let c = serde_json::to_string(&cfg).expect("config serializes");
    let l = serde_json::json!({
        "length": links.length, "radius": links.radius, "mass": links.mass,
        "inertia": links.inertia, "c_par": links.c_par, "c_perp": links.c_perp,
        "c_rot": links.c_rot, "ca_par": links.ca_par, "ca_perp": links.ca_perp,
        "ca_rot": links.ca_rot,
    });
    let j = serde_json::json!({
        "actuated": joints.actuated, "stiffness": joints.stiffness, "damping": joints.damping,
    });
    Ok((c, l.to_string(), j.to_string()))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_toml, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    Ok(())
}
