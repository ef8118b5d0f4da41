//! The simulated robot: torque-driven stepping, prescribed-shape runs,
//! kinematics and power.

use flagellum_core::config::{Model, RobotConfig};
use flagellum_core::sim::{Integrator, RunOptions, run_prescribed, run_torque, step_torque};
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::JointReference;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ToPyResult;
use crate::waveform::{PyGait, PyWaveform};

/// A reference argument: a discretized waveform or a gait table.
#[derive(FromPyObject)]
enum RefArg<'py> {
    Wave(PyRef<'py, PyWaveform>),
    Gait(PyRef<'py, PyGait>),
}

fn finite_slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    let s = a.as_slice()?;
    if let Some(i) = s.iter().position(|v| !v.is_finite()) {
        return Err(crate::invalid_input(
            name,
            format!("element {i} is not finite ({})", s[i]),
        ));
    }
    Ok(s)
}

/// A count argument (Python or numpy integer) >= `min`, as a ValueError naming it otherwise.
fn count_arg(name: &str, v: &Bound<'_, PyAny>, min: i64) -> PyResult<u64> {
    match v.extract::<i64>() {
        Ok(n) if n >= min && !v.is_instance_of::<pyo3::types::PyBool>() => Ok(n as u64),
        _ => Err(crate::invalid_input(
            name,
            format!(
                "must be an integer >= {min}, got {}",
                v.repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "?".into())
            ),
        )),
    }
}

fn finite_arg(name: &str, v: f64) -> PyResult<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(crate::invalid_input(
            name,
            format!("must be a finite number, got {v}"),
        ))
    }
}

/// A torque-driven step size: the range of `sim.dt`, [1e-9, 1] s.
fn step_size(h: f64) -> PyResult<f64> {
    flagellum_core::error::require_in_range("dt", h, 1e-9, 1.0)
        .map_err(|_| {
            crate::invalid_input(
                "dt",
                format!(
                    "must be a finite number in [1e-9, 1] s (the range of sim.dt), got {}",
                    flagellum_core::error::fmt_num(h)
                ),
            )
        })
        .map(|()| h)
}

fn array2<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    v.into_pyarray(py).reshape([rows, cols])
}

/// One simulated robot built from a config (JSON text of the robot config).
#[pyclass(name = "Swimmer", module = "flagellum._core")]
pub struct PySwimmer {
    inner: Swimmer,
    dt: f64,
    name: String,
}

#[pymethods]
impl PySwimmer {
    /// Builds the robot; raises ValueError naming the bad field.
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg = RobotConfig::from_json(config_json).py()?;
        let inner = Swimmer::from_config(&cfg).py()?;
        Ok(PySwimmer {
            inner,
            dt: cfg.sim.dt,
            name: cfg.name,
        })
    }

    /// The config's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Number of links N (head included).
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.n_links()
    }

    /// Number of joints N-1.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    /// Length of the torque-driven state (N+2 low Re, 2N+4 medium Re).
    #[getter]
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }

    /// Total chain length (m).
    #[getter]
    fn body_length(&self) -> f64 {
        self.inner.body_length()
    }

    /// "low_re" or "medium_re".
    #[getter]
    fn model(&self) -> &'static str {
        match self.inner.model() {
            Model::LowRe => "low_re",
            Model::MediumRe => "medium_re",
        }
    }

    /// The config's physics step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// Torque-driven state at rest in a pose: head angle (rad), head centre
    /// (m), joint angles (rad, default straight).
    #[pyo3(signature = (theta_head=0.0, q=(0.0, 0.0), alpha=None))]
    fn initial_state<'py>(
        &self,
        py: Python<'py>,
        theta_head: f64,
        q: (f64, f64),
        alpha: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let zeros = vec![0.0; self.inner.n_joints()];
        let a = match &alpha {
            Some(a) => finite_slice("alpha", a)?,
            None => &zeros,
        };
        if !(theta_head.is_finite() && q.0.is_finite() && q.1.is_finite()) {
            return Err(crate::invalid_input("theta_head/q", "must be finite"));
        }
        Ok(self
            .inner
            .initial_state(theta_head, [q.0, q.1], a)
            .py()?
            .into_pyarray(py))
    }

    /// Time derivative of the torque-driven state under joint torques (N m).
    fn rhs<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        state: PyReadonlyArray1<'_, f64>,
        torque: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = finite_slice("state", &state)?;
        let u = finite_slice("torque", &torque)?;
        let mut d = vec![0.0; s.len()];
        self.inner.torque_rhs(t, s, u, &mut d).py()?;
        Ok(d.into_pyarray(py))
    }

    /// Advances the torque-driven state by `n_steps` RK4 steps of `dt`
    /// (default: the config's) with the torques held; returns the new state.
    /// Releases the GIL.
    #[pyo3(signature = (state, torque, n_steps=None, dt=None, t=0.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'_, f64>,
        torque: PyReadonlyArray1<'_, f64>,
        n_steps: Option<&Bound<'py, PyAny>>,
        dt: Option<f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut y = finite_slice("state", &state)?.to_vec();
        let u = finite_slice("torque", &torque)?.to_vec();
        let n_steps = n_steps.map_or(Ok(1), |n| count_arg("n_steps", n, 0))?;
        let h = step_size(dt.unwrap_or(self.dt))?;
        finite_arg("t", t)?;
        let inner = &mut self.inner;
        crate::interrupt::detach(py, || {
            step_torque(inner, &mut y, &u, t, h, n_steps as usize)
        })?;
        Ok(y.into_pyarray(py))
    }

    /// Torque-driven rollout under a schedule `torques` (K, N-1) in N m, each
    /// row held for `substeps` RK4 steps of `dt` (default: the config's).
    /// Returns a dict: `time` (K+1,), `state` (K+1, state_dim), `joint_power`
    /// (K, N-1) and `dissipated_power` (K,) at each interval's start. Releases the GIL.
    #[pyo3(signature = (state, torques, substeps=None, dt=None))]
    fn rollout<'py>(
        &mut self,
        py: Python<'py>,
        state: PyReadonlyArray1<'_, f64>,
        torques: PyReadonlyArray2<'_, f64>,
        substeps: Option<&Bound<'py, PyAny>>,
        dt: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let y0 = finite_slice("state", &state)?.to_vec();
        let nj = self.inner.n_joints();
        if torques.shape()[1] != nj {
            return Err(crate::invalid_input(
                "torques",
                format!("expected shape (K, {nj}), got {:?}", torques.shape()),
            ));
        }
        let substeps = substeps.map_or(Ok(1), |n| count_arg("substeps", n, 1))? as usize;
        let u: Vec<f64> = torques.as_array().iter().copied().collect();
        let h = step_size(dt.unwrap_or(self.dt))?;
        let inner = &mut self.inner;
        let tr = crate::interrupt::detach(py, || run_torque(inner, &y0, &u, substeps, h))?;
        let k = tr.dissipated_power.len();
        let dim = self.inner.state_dim();
        let d = PyDict::new(py);
        d.set_item("time", tr.time.into_pyarray(py))?;
        d.set_item("state", array2(py, tr.state, k + 1, dim)?)?;
        d.set_item("joint_power", array2(py, tr.joint_power, k, nj)?)?;
        d.set_item("dissipated_power", tr.dissipated_power.into_pyarray(py))?;
        d.set_item("wall_clearance", tr.wall_clearance.into_pyarray(py))?;
        d.set_item("wall_contact_time", tr.wall_contact_time)?;
        Ok(d)
    }

    /// Generalized coordinates z of a torque-driven state (the first N+2 entries).
    fn link_positions<'py>(
        &self,
        py: Python<'py>,
        z: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let z = finite_slice("z", &z)?;
        let n = self.inner.n_links();
        if z.len() < n + 2 {
            return Err(crate::invalid_input(
                "z",
                format!("needs at least {} values", n + 2),
            ));
        }
        let p = self.inner.link_positions(&z[..n + 2]).py()?;
        array2(py, p.into_iter().flatten().collect(), n, 2)
    }

    /// Power budget at (z, zdot) under torques: dict with `joint` (W per
    /// joint), `dissipated` (W, viscous fluid) and `damper` (W).
    fn power<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        z: PyReadonlyArray1<'_, f64>,
        zdot: PyReadonlyArray1<'_, f64>,
        torque: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = self
            .inner
            .power(
                t,
                finite_slice("z", &z)?,
                finite_slice("zdot", &zdot)?,
                finite_slice("torque", &torque)?,
            )
            .py()?;
        let d = PyDict::new(py);
        d.set_item("joint", p.joint.into_pyarray(py))?;
        d.set_item("dissipated", p.dissipated)?;
        d.set_item("damper", p.damper)?;
        Ok(d)
    }

    /// Runs the prescribed-shape motion under a Waveform or Gait and returns
    /// `(trajectory, summary)` dicts. Releases the GIL.
    #[pyo3(signature = (reference, periods=6.0, transient_periods=1.0, samples_per_period=50, integrator="rk4", dt=None, rtol=1e-8, atol=1e-10, theta0=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn run_prescribed<'py>(
        &mut self,
        py: Python<'py>,
        reference: RefArg<'py>,
        periods: f64,
        transient_periods: f64,
        samples_per_period: usize,
        integrator: &str,
        dt: Option<f64>,
        rtol: f64,
        atol: f64,
        theta0: f64,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let integrator = match integrator {
            "rk4" => Integrator::Rk4 {
                dt: dt.unwrap_or(self.dt),
            },
            "adaptive" => Integrator::Adaptive { rtol, atol },
            other => {
                return Err(crate::invalid_input(
                    "integrator",
                    format!("`{other}`, allowed: rk4, adaptive"),
                ));
            }
        };
        let opts = RunOptions {
            periods,
            transient_periods,
            samples_per_period,
            integrator,
            theta0,
        };
        let r: &dyn JointReference = match &reference {
            RefArg::Wave(w) => &w.inner,
            RefArg::Gait(g) => &g.inner,
        };
        let inner = &mut self.inner;
        let (traj, sum) = crate::interrupt::detach(py, || run_prescribed(inner, r, &opts))?;
        let n = self.inner.n_links();
        let nj = n - 1;
        let s = traj.time.len();
        let t = PyDict::new(py);
        t.set_item("time", traj.time.into_pyarray(py))?;
        t.set_item(
            "head_pose",
            array2(py, traj.head_pose.into_iter().flatten().collect(), s, 3)?,
        )?;
        t.set_item(
            "head_velocity",
            array2(py, traj.head_velocity.into_iter().flatten().collect(), s, 3)?,
        )?;
        t.set_item(
            "link_pose",
            traj.link_pose.into_pyarray(py).reshape([s, n, 3])?,
        )?;
        t.set_item("alpha", array2(py, traj.alpha, s, nj)?)?;
        t.set_item("alphadot", array2(py, traj.alphadot, s, nj)?)?;
        t.set_item("torque", array2(py, traj.torque, s, nj)?)?;
        t.set_item("joint_power", array2(py, traj.joint_power, s, nj)?)?;
        t.set_item("dissipated_power", traj.dissipated_power.into_pyarray(py))?;
        t.set_item("wall_clearance", traj.wall_clearance.into_pyarray(py))?;
        let m = PyDict::new(py);
        m.set_item("mean_speed", sum.mean_speed)?;
        m.set_item("forward_speed", sum.forward_speed)?;
        m.set_item("net_displacement", sum.net_displacement.to_vec())?;
        m.set_item("net_rotation", sum.net_rotation)?;
        m.set_item("period", sum.period)?;
        m.set_item("periods_measured", sum.periods_measured)?;
        m.set_item("body_length", sum.body_length)?;
        m.set_item("speed_body_lengths", sum.speed_body_lengths)?;
        m.set_item("mean_joint_power", sum.mean_joint_power)?;
        m.set_item("mean_dissipated_power", sum.mean_dissipated_power)?;
        m.set_item("wall_contact_time", sum.wall_contact_time)?;
        Ok((t, m))
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySwimmer>()?;
    Ok(())
}
