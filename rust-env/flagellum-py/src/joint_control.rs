//! Closed-loop joint tracking through a controller and an actuator.

use flagellum_core::actuator::{Actuator, DcMotor, Servo};
use flagellum_core::config::{Model, RobotConfig};
use flagellum_core::joint_control::{ControllerSpec, PdMu, Pid, TrackingOptions, run_tracking};
use flagellum_core::swimmer::Swimmer;
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::ToPyResult;
use crate::waveform::PyWaveform;

fn num(v: &Value, key: &str, default: f64) -> PyResult<f64> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(default),
        Some(x) => x.as_f64().ok_or_else(|| {
            PyValueError::new_err(format!(
                "invalid input `controller.{key}`: must be a number"
            ))
        }),
    }
}

fn check_keys(v: &Value, allowed: &[&str], what: &str) -> PyResult<()> {
    if let Some(obj) = v.as_object() {
        for k in obj.keys() {
            if !allowed.contains(&k.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "invalid input `{what}.{k}`: unknown parameter; expected one of {}",
                    allowed.join(", ")
                )));
            }
        }
    }
    Ok(())
}

/// Controller spec from a name and a JSON object of parameters (thesis defaults).
pub(crate) fn controller(name: &str, p: &Value, model: Model) -> PyResult<ControllerSpec> {
    match name {
        "pid" => {
            check_keys(p, &["kp", "ki", "kd", "tf"], "controller")?;
            let ControllerSpec::Pid { kp, ki, kd, tf } = ControllerSpec::thesis_pid() else {
                unreachable!()
            };
            Ok(ControllerSpec::Pid {
                kp: num(p, "kp", kp)?,
                ki: num(p, "ki", ki)?,
                kd: num(p, "kd", kd)?,
                tf: num(p, "tf", tf)?,
            })
        }
        "pdmu" => {
            check_keys(
                p,
                &["kp", "kd", "mu", "method", "window", "w_b", "w_h", "n"],
                "controller",
            )?;
            let ControllerSpec::PdMuOustaloup {
                kp,
                kd,
                mu,
                w_b,
                w_h,
                n,
            } = ControllerSpec::thesis_pdmu()
            else {
                unreachable!()
            };
            let (kp, kd, mu) = (num(p, "kp", kp)?, num(p, "kd", kd)?, num(p, "mu", mu)?);
            match p
                .get("method")
                .and_then(Value::as_str)
                .unwrap_or("oustaloup")
            {
                "oustaloup" => Ok(ControllerSpec::PdMuOustaloup {
                    kp,
                    kd,
                    mu,
                    w_b: num(p, "w_b", w_b)?,
                    w_h: num(p, "w_h", w_h)?,
                    n: num(p, "n", n as f64)? as usize,
                }),
                "gl" => Ok(ControllerSpec::PdMuGl {
                    kp,
                    kd,
                    mu,
                    window: num(p, "window", 1000.0)? as usize,
                }),
                other => Err(PyValueError::new_err(format!(
                    "invalid input `controller.method`: `{other}`; expected oustaloup or gl"
                ))),
            }
        }
        "pfl" => {
            check_keys(p, &["kp", "kd"], "controller")?;
            let (kp, kd) = match model {
                Model::LowRe => (20.0, 0.0),
                Model::MediumRe => (400.0, 40.0),
            };
            Ok(ControllerSpec::Pfl {
                kp: num(p, "kp", kp)?,
                kd: num(p, "kd", kd)?,
            })
        }
        other => Err(PyValueError::new_err(format!(
            "invalid input `controller`: unknown controller `{other}`; expected one of pid, pdmu, pfl"
        ))),
    }
}

pub(crate) fn actuator(name: &str, p: &Value) -> PyResult<Actuator> {
    let a = match name {
        "torque" => {
            check_keys(p, &[], "actuator")?;
            Actuator::Torque
        }
        "servo" => {
            check_keys(p, &["gain", "tau"], "actuator")?;
            Actuator::Servo(Servo {
                gain: num(p, "gain", 1.0)?,
                tau: num(p, "tau", 0.05)?,
            })
        }
        "dc" => {
            let m: DcMotor = serde_json::from_value(p.clone())
                .map_err(|e| PyValueError::new_err(format!("invalid input `actuator`: {e}")))?;
            Actuator::DcMotor(m)
        }
        other => return Actuator::from_name(other).py(),
    };
    a.validate().py()?;
    Ok(a)
}

pub(crate) fn parse(json: &str, what: &str) -> PyResult<Value> {
    let v: Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("invalid input `{what}`: {e}")))?;
    if v.is_object() || v.is_null() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "invalid input `{what}`: must be a JSON object"
        )))
    }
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
    let spec = controller(
        controller_name,
        &parse(controller_json, "controller")?,
        cfg.model,
    )?;
    let act = actuator(actuator_name, &parse(actuator_json, "actuator")?)?;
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

enum Channel {
    Pid(Pid),
    PdMu(PdMu),
}

/// One sampled joint controller channel (`pid` or `pdmu`, parameters as in
/// [`run_joint_tracking`]): error in, command out, for offline tuning on
/// identified actuator models.
#[pyclass(name = "JointController", module = "flagellum._core")]
pub struct PyJointController {
    inner: Channel,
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
        let spec = controller(
            controller_name,
            &parse(controller_json, "controller")?,
            Model::LowRe,
        )?;
        let inner = match spec {
            ControllerSpec::Pid { kp, ki, kd, tf } => {
                Channel::Pid(Pid::new(kp, ki, kd, tf, ts, limit).py()?)
            }
            ControllerSpec::PdMuGl { kp, kd, mu, window } => {
                Channel::PdMu(PdMu::with_gl(kp, kd, mu, ts, window, limit).py()?)
            }
            ControllerSpec::PdMuOustaloup {
                kp,
                kd,
                mu,
                w_b,
                w_h,
                n,
            } => Channel::PdMu(PdMu::with_oustaloup(kp, kd, mu, ts, w_b, w_h, n, limit).py()?),
            ControllerSpec::Pfl { .. } => {
                return Err(PyValueError::new_err(
                    "invalid input `controller`: pfl needs the robot model; use run_joint_tracking",
                ));
            }
        };
        Ok(PyJointController { inner })
    }

    /// One sample: error in, command out.
    fn step(&mut self, e: f64) -> f64 {
        match &mut self.inner {
            Channel::Pid(c) => c.step(e),
            Channel::PdMu(c) => c.step(e),
        }
    }

    /// Clears the controller's memory.
    fn reset(&mut self) {
        match &mut self.inner {
            Channel::Pid(c) => c.reset(),
            Channel::PdMu(c) => c.reset(),
        }
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_joint_tracking, m)?)?;
    m.add_class::<PyJointController>()?;
    Ok(())
}
