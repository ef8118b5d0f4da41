//! The IPMC robot's per-link tracking (Table 6.6) and its swimming speed.

use flagellum_core::joint_control::ipmc::{IpmcController, IpmcTrackingOptions, robot_run};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ToPyResult;
use flagellum_core::Error;

/// Tracks Table 6.5's references on the three IPMC links under `controller`
/// (`pid`, `fi` = C_I*, or `ideal` = no tracking error) and swims `ipmc_3link`
/// with the achieved angles. Returns a dict: `iae` (m s) and `itae` (m s^2)
/// per link (empty for `ideal`), `ref_peak` (m) per link, `forward_speed` (m/s).
#[pyfunction]
#[pyo3(signature = (controller, ts=1e-3, duration=200.0, swim_periods=3.0, swim_dt=0.01))]
fn ipmc_robot_run<'py>(
    py: Python<'py>,
    controller: &str,
    ts: f64,
    duration: f64,
    swim_periods: f64,
    swim_dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = IpmcTrackingOptions {
        ts,
        duration,
        ..Default::default()
    };
    let c = match controller {
        "pid" => Some(IpmcController::thesis_pid()),
        "fi" => Some(IpmcController::thesis_fractional()),
        "ideal" => None,
        other => {
            return Err(Error::input(
                "controller",
                format!("expected pid, fi or ideal, got `{other}`"),
            ))
            .py();
        }
    };
    let (tr, s) = crate::interrupt::detach(py, || robot_run(c, &opts, swim_periods, swim_dt))?;
    let d = PyDict::new(py);
    let (iae, itae): (Vec<f64>, Vec<f64>) = if c.is_some() {
        tr.iter().map(|t| (t.iae, t.itae)).unzip()
    } else {
        (vec![], vec![])
    };
    let peak: Vec<f64> = tr
        .iter()
        .map(|t| t.reference.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .collect();
    d.set_item("iae", iae)?;
    d.set_item("itae", itae)?;
    d.set_item("ref_peak", peak)?;
    d.set_item("forward_speed", s.forward_speed)?;
    Ok(d)
}

/// Registers the function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ipmc_robot_run, m)?)
}
