//! Closed-loop joint tracking through a controller and an actuator. The
//! controller and actuator specs (names, parameters, defaults) are the core's
//! ([`ControllerSpec::from_params`], [`Actuator::from_params`]); this file
//! only converts.

use flagellum_core::Error;
use flagellum_core::actuator::Actuator;
use flagellum_core::config::{Model, RobotConfig};
use flagellum_core::joint_control::{
    ControllerSpec, JointController, TrackingOptions, run_tracking,
};
use flagellum_core::swimmer::Swimmer;
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::ToPyResult;
use crate::waveform::PyWaveform;

/// A parameter object (JSON text) as a JSON value; the core checks and reads it.
fn params(json: &str, what: &str) -> PyResult<Value> {
    serde_json::from_str(json)
        .map_err(|e| Error::input(what, e.to_string()))
        .py()
}

/// The controller `name` with its parameters (JSON text; missing ones take the
/// core's defaults, [`ControllerSpec::from_params`]).
pub(crate) fn controller(name: &str, json: &str, model: Model) -> PyResult<ControllerSpec> {
    ControllerSpec::from_params(name, &params(json, "controller")?, model).py()
}

/// The actuator `name` with its parameters (JSON text; [`Actuator::from_params`]).
pub(crate) fn actuator(name: &str, json: &str) -> PyResult<Actuator> {
    Actuator::from_params(name, &params(json, "actuator")?).py()
}

/// Runs the closed-loop joint tracking of a robot (config JSON) on a waveform
/// with a controller (`pid`, `pdmu`, `pfl`) and an actuator (`torque`, `servo`,
/// `dc`); parameters as JSON objects (empty: thesis defaults). Returns
/// (trace, summary) dicts.
#[pyfunction]
#[pyo3(signature = (config_json, reference, controller_name, controller_json="{}", actuator_name="dc", actuator_json="{}", duration=10.0, ts=1e-4, dt=1e-4, transient=2.0, start_at_reference=true, theta0=0.0))]
#[allow(clippy::too_many_arguments)]
fn run_joint_tracking<'py>(
    py: Python<'py>,
    config_json: &str,
    reference: PyRef<'py, PyWaveform>,
    controller_name: &str,
    controller_json: &str,
    actuator_name: &str,
    actuator_json: &str,
    duration: f64,
    ts: f64,
    dt: f64,
    transient: f64,
    start_at_reference: bool,
    theta0: f64,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let cfg = RobotConfig::from_json(config_json).py()?;
    let mut swimmer = Swimmer::from_config(&cfg).py()?;
    let spec = controller(controller_name, controller_json, cfg.model)?;
    let act = actuator(actuator_name, actuator_json)?;
    let opts = TrackingOptions {
        duration,
        ts,
        dt,
        transient,
        start_at_reference,
        theta0,
    };
    let wave = reference.inner.clone();
    let (trace, summary) =
        crate::interrupt::detach(py, || run_tracking(&mut swimmer, &wave, &spec, act, &opts))?;
    let nj = swimmer.n_joints();
    let s = trace.time.len();
    let tr = PyDict::new(py);
    tr.set_item("time", trace.time.into_pyarray(py))?;
    for (key, v) in [
        ("alpha", trace.alpha),
        ("alpha_ref", trace.alpha_ref),
        ("command", trace.command),
        ("torque", trace.torque),
        ("current", trace.current),
    ] {
        tr.set_item(key, v.into_pyarray(py).reshape([s, nj])?)?;
    }
    for (key, v) in [
        ("electrical_power", trace.electrical_power),
        ("joint_power", trace.joint_power),
        ("motor_losses", trace.motor_losses),
        ("dissipated_power", trace.dissipated_power),
        ("damper_power", trace.damper_power),
        ("rotor_power", trace.rotor_power),
    ] {
        tr.set_item(key, v.into_pyarray(py))?;
    }
    let hp: Vec<f64> = trace.head_pose.iter().flatten().copied().collect();
    tr.set_item("head_pose", hp.into_pyarray(py).reshape([s, 3])?)?;
    let sm = PyDict::new(py);
    sm.set_item("controller", summary.controller)?;
    sm.set_item("actuator", summary.actuator)?;
    sm.set_item("itae", summary.itae)?;
    sm.set_item("iae", summary.iae)?;
    sm.set_item("max_abs_error", summary.max_abs_error)?;
    sm.set_item("mean_electrical_power", summary.mean_electrical_power)?;
    sm.set_item("mean_joint_power", summary.mean_joint_power)?;
    sm.set_item("propulsive_power", summary.propulsive_power)?;
    sm.set_item("efficiency", summary.efficiency)?;
    sm.set_item("mean_speed", summary.mean_speed)?;
    sm.set_item("forward_speed", summary.forward_speed)?;
    Ok((tr, sm))
}

/// One sampled joint controller channel (`pid` or `pdmu`, parameters as in
/// [`run_joint_tracking`]): error in, command out, for offline tuning on
/// identified actuator models.
#[pyclass(name = "JointController", module = "flagellum._core")]
pub struct PyJointController {
    inner: JointController,
}

#[pymethods]
impl PyJointController {
    #[new]
    #[pyo3(signature = (controller_name, controller_json="{}", ts=1e-4, limit=None))]
    fn new(
        controller_name: &str,
        controller_json: &str,
        ts: f64,
        limit: Option<f64>,
    ) -> PyResult<Self> {
        let spec = controller(controller_name, controller_json, Model::LowRe)?;
        let inner = JointController::new(&spec, ts, limit).py()?;
        Ok(PyJointController { inner })
    }

    /// One sample: error in, command out.
    fn step(&mut self, e: f64) -> f64 {
        self.inner.step(e)
    }

    /// Clears the controller's memory.
    fn reset(&mut self) {
        self.inner.reset()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_joint_tracking, m)?)?;
    m.add_class::<PyJointController>()?;
    Ok(())
}
