//! The nested path-following controller: closed-loop runs (path following,
//! turning and heading trials) and the controller itself as a stepping object.

use crate::joint_control::{actuator, controller};
use flagellum_core::config::RobotConfig;
use flagellum_core::follow::{
    FollowConfig, GuidedRecord, TrialConfig, from_json, run_follow, run_follow_torque, run_trial,
};
use flagellum_core::guidance::los::los_phi_t;
use flagellum_core::guidance::{
    ControllerConfig, NestedController, Path, PathSpec, SpeedConfig, SpeedPi,
};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ToPyResult;
use flagellum_core::Error;

fn rows<'py, const C: usize>(
    py: Python<'py>,
    v: &[[f64; C]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    flat.into_pyarray(py).reshape([v.len(), C])
}

fn record_dict<'py>(py: Python<'py>, r: GuidedRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("head_pose", rows(py, &r.head_pose)?)?;
    d.set_item("mean_position", rows(py, &r.mean_position)?)?;
    d.set_item("time", r.time.into_pyarray(py))?;
    d.set_item("mean_theta", r.mean_theta.into_pyarray(py))?;
    d.set_item("forward_speed", r.forward_speed.into_pyarray(py))?;
    d.set_item("phi_t", r.phi_t.into_pyarray(py))?;
    d.set_item("alpha_w", r.alpha_w.into_pyarray(py))?;
    d.set_item("theta_ref", r.theta_ref.into_pyarray(py))?;
    d.set_item("cross_track", r.cross_track.into_pyarray(py))?;
    let target: Vec<i64> = r.target.iter().map(|&k| k as i64).collect();
    d.set_item("target", target.into_pyarray(py))?;
    d.set_item("active", r.active.into_pyarray(py))?;
    d.set_item("joint_power", r.joint_power.into_pyarray(py))?;
    d.set_item("dissipated_power", r.dissipated_power.into_pyarray(py))?;
    Ok(d)
}

/// Path following of the robot `robot_json` with the follow config
/// `follow_json` (JSON). Without `controller_name` the joints follow the
/// waveform exactly (prescribed shape); with one (`pid`, `pdmu`, `pfl`) they
/// track it through that controller and the actuator (`torque`, `servo`, `dc`;
/// parameters as JSON objects, empty: thesis defaults), sampled every `ts` s.
/// Returns a dict: `metrics` (dict), `waypoints` (K, 2), `k_ph` and `record`
/// (time series). Releases the GIL.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (robot_json, follow_json, controller_name=None, controller_json="{}", actuator_name="dc", actuator_json="{}", ts=1e-4))]
fn follow<'py>(
    py: Python<'py>,
    robot_json: &str,
    follow_json: &str,
    controller_name: Option<&str>,
    controller_json: &str,
    actuator_name: &str,
    actuator_json: &str,
    ts: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let robot = RobotConfig::from_json(robot_json).py()?;
    let cfg: FollowConfig = from_json(follow_json).py()?;
    let res = match controller_name {
        None => crate::interrupt::detach(py, || run_follow(&robot, &cfg))?,
        Some(name) => {
            let spec = controller(name, controller_json, robot.model)?;
            let act = actuator(actuator_name, actuator_json)?;
            crate::interrupt::detach(py, || run_follow_torque(&robot, &cfg, &spec, act, ts))?
        }
    };
    let d = PyDict::new(py);
    let m = &res.metrics;
    let md = PyDict::new(py);
    md.set_item("reached", m.reached)?;
    md.set_item("total", m.total)?;
    md.set_item("completed", m.completed)?;
    md.set_item("time", m.time)?;
    md.set_item("mean_abs_cross_track", m.mean_abs_cross_track)?;
    md.set_item("max_abs_cross_track", m.max_abs_cross_track)?;
    md.set_item("energy", m.energy)?;
    md.set_item("dissipated_energy", m.dissipated_energy)?;
    md.set_item("electrical_energy", m.electrical_energy)?;
    md.set_item("path_length_swum", m.path_length_swum)?;
    md.set_item("path_length", m.path_length)?;
    md.set_item("mean_speed", m.mean_speed)?;
    d.set_item("metrics", md)?;
    d.set_item("waypoints", rows(py, &res.waypoints)?)?;
    d.set_item("k_ph", res.k_ph)?;
    d.set_item("record", record_dict(py, res.record)?)?;
    Ok(d)
}

/// A turning (`kind = "phi_t"`) or heading (`kind = "theta_ref"`) trial of the
/// robot `robot_json` with the trial config `trial_json`; returns the time
/// series dict. Releases the GIL.
#[pyfunction]
fn trial<'py>(py: Python<'py>, robot_json: &str, trial_json: &str) -> PyResult<Bound<'py, PyDict>> {
    let robot = RobotConfig::from_json(robot_json).py()?;
    let cfg: TrialConfig = from_json(trial_json).py()?;
    let rec = crate::interrupt::detach(py, || run_trial(&robot, &cfg))?;
    record_dict(py, rec)
}

/// The waypoints of a path spec (JSON, e.g. `{"builtin": "thesis"}` or
/// `{"random": {"seed": 3}}`) as a (K, 2) array (m).
#[pyfunction]
fn path_waypoints<'py>(py: Python<'py>, spec_json: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let spec: PathSpec = from_json(spec_json).py()?;
    let p = spec.build().py()?;
    rows(py, p.points())
}

/// The nested controller as a policy: call `step(theta, x, y)` every
/// `control_dt` seconds with the head pose; it returns the gait command.
#[pyclass(name = "NestedController", module = "flagellum._core")]
pub struct PyNestedController {
    inner: NestedController,
}

#[pymethods]
impl PyNestedController {
    /// `config_json`: a ControllerConfig (JSON); `waypoints`: (K, 2) m or
    /// None (heading-only); `period` (s) of the beat; `body_length` (m);
    /// `alpha_w_hold`: alpha_w commanded when the speed loop is off.
    #[new]
    #[pyo3(signature = (config_json, waypoints, period, body_length, alpha_w_hold=0.5))]
    fn new(
        config_json: &str,
        waypoints: Option<PyReadonlyArray2<'_, f64>>,
        period: f64,
        body_length: f64,
        alpha_w_hold: f64,
    ) -> PyResult<Self> {
        let cfg: ControllerConfig = from_json(config_json).py()?;
        let path = match waypoints {
            None => None,
            Some(w) => {
                if w.shape()[1] != 2 {
                    return Err(Error::input(
                        "waypoints",
                        format!("expected shape (K, 2), got {:?}", w.shape()),
                    ))
                    .py();
                }
                let a = w.as_array();
                let pts: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
                Some(Path::new(pts, "waypoints").py()?)
            }
        };
        let inner = NestedController::new(&cfg, path, period, body_length, alpha_w_hold).py()?;
        Ok(PyNestedController { inner })
    }

    /// One control step on the head pose; returns a dict with `phi_t`,
    /// `alpha_w`, `theta_ref`, `mean_theta`, `forward_speed`, `cross_track`,
    /// `target`, `switched`, `active`. With `theta_ref` given, steers to it
    /// instead of following the path.
    #[pyo3(signature = (theta, x, y, theta_ref=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        theta: f64,
        x: f64,
        y: f64,
        theta_ref: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let pose = [theta, x, y];
        let o = match theta_ref {
            Some(r) => self.inner.step_heading(pose, r),
            None => self.inner.step(pose),
        }
        .py()?;
        let d = PyDict::new(py);
        d.set_item("phi_t", o.command.phi_t)?;
        d.set_item("alpha_w", o.command.alpha_w)?;
        d.set_item("theta_ref", o.theta_ref)?;
        d.set_item("mean_theta", o.mean_theta)?;
        d.set_item("forward_speed", o.forward_speed)?;
        d.set_item("cross_track", o.cross_track)?;
        d.set_item("target", o.target)?;
        d.set_item("switched", o.switched)?;
        d.set_item("active", o.active)?;
        Ok(d)
    }

    /// Control sample time (s).
    #[getter]
    fn control_dt(&self) -> f64 {
        self.inner.control_dt()
    }

    /// Heading gain K_ph in use.
    #[getter]
    fn k_ph(&self) -> f64 {
        self.inner.k_ph()
    }

    /// True once every waypoint has been reached.
    #[getter]
    fn done(&self) -> bool {
        self.inner.done()
    }

    /// Waypoints reached so far (0 without a path).
    #[getter]
    fn reached(&self) -> usize {
        self.inner.waypoints().map_or(0, |w| w.reached())
    }

    /// Waypoints to reach (0 without a path).
    #[getter]
    fn total(&self) -> usize {
        self.inner.waypoints().map_or(0, |w| w.total())
    }
}

/// The speed PI [4.47] with its anti-windup: beat-averaged forward speed in, alpha_w out.
#[pyclass(name = "SpeedPi", module = "flagellum._core")]
pub struct PySpeedPi {
    inner: SpeedPi,
}

#[pymethods]
impl PySpeedPi {
    /// `config_json`: a SpeedConfig (JSON; `enabled` is ignored).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg: SpeedConfig = from_json(config_json).py()?;
        Ok(PySpeedPi {
            inner: SpeedPi::new(&cfg).py()?,
        })
    }

    /// One step: measured speed `v` (m/s) over sample time `h` (s); returns alpha_w.
    fn update(&mut self, v: f64, h: f64) -> PyResult<f64> {
        self.inner.update(v, h).py()
    }

    /// The last output alpha_w.
    #[getter]
    fn output(&self) -> f64 {
        self.inner.output()
    }

    /// Integral of the speed error so far (m).
    #[getter]
    fn integral(&self) -> f64 {
        self.inner.integral()
    }
}

/// The LOS heading loop [4.53]-[4.54] over arrays, the core's own law: per element,
/// theta_ref = wrap(beta + atan(-cross / lookahead)) and phi_t = clip(k_ph wrap(theta_ref -
/// mean_theta), -phi_max, phi_max) (rad; cross and lookahead in m). `beta`, `cross` and
/// `mean_theta` have one length; the gains must be finite and > 0.
#[pyfunction]
#[pyo3(name = "los_phi_t")]
fn los_phi_t_py<'py>(
    py: Python<'py>,
    beta: PyReadonlyArray1<'py, f64>,
    cross: PyReadonlyArray1<'py, f64>,
    mean_theta: PyReadonlyArray1<'py, f64>,
    lookahead: f64,
    k_ph: f64,
    phi_max: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (b, c, m) = (beta.as_slice()?, cross.as_slice()?, mean_theta.as_slice()?);
    let phi = los_phi_t(b, c, m, lookahead, k_ph, phi_max).py()?;
    Ok(phi.into_pyarray(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySpeedPi>()?;
    m.add_function(wrap_pyfunction!(los_phi_t_py, m)?)?;
    m.add_function(wrap_pyfunction!(follow, m)?)?;
    m.add_function(wrap_pyfunction!(trial, m)?)?;
    m.add_function(wrap_pyfunction!(path_waypoints, m)?)?;
    m.add_class::<PyNestedController>()?;
    Ok(())
}
