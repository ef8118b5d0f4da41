//! The `Swim`, `PathFollowing` and `VesselNavigation` environments and their native batches
//! (`flagellum.envs` builds the Gymnasium and Stable-Baselines3 layers on these).

use flagellum_core::env::{
    AutoresetMode, BatchBuffers, BatchEnv, BatchTask, INFO_KEYS, InfoField, N_INFO, PATH_INFO,
    PATH_INFO_KEYS, PathEnv, PathFollowingConfig, SWIM_INFO, SwimConfig, SwimEnv, obs_bounds,
    obs_names, path_obs_bounds,
};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1,
    PyReadwriteArray2,
};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;

use crate::ToPyResult;

/// An observation and its info values.
type ObsInfo<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f64>>);
/// Lower and upper bounds.
type Bounds<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);

fn parse(config_json: &str) -> PyResult<SwimConfig> {
    SwimConfig::from_json(config_json).py()
}

fn poses<'py>(py: Python<'py>, env: &SwimEnv) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = env.link_poses().py()?;
    let rows: Vec<Vec<f64>> = p.iter().map(|r| r.to_vec()).collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

/// One `Swim` environment (JSON text of a `SwimConfig`).
#[pyclass(name = "SwimEnv", module = "flagellum._core")]
pub struct PySwimEnv {
    inner: SwimEnv,
}

#[pymethods]
impl PySwimEnv {
    /// Builds the environment; raises ValueError naming the bad field.
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        Ok(PySwimEnv {
            inner: SwimEnv::new(parse(config_json)?).py()?,
        })
    }

    /// Observation values, 2 N + 3.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// Action values (one per joint).
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    /// Number of links N.
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.swimmer().n_links()
    }

    /// Link lengths (m), index 0 the tail tip.
    #[getter]
    fn link_lengths(&self) -> Vec<f64> {
        self.inner.swimmer().links().length.clone()
    }

    /// Decisions taken in the current episode.
    #[getter]
    fn elapsed_steps(&self) -> u64 {
        self.inner.elapsed_steps()
    }

    /// Simulated time of the episode (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// The torque-driven state (see `Swimmer.state_dim`).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.state())
    }

    /// Every link's (theta, x, y) (rad, m), shape (N, 3).
    fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        poses(py, &self.inner)
    }

    /// Starts an episode (`seed=None` continues the random stream); returns
    /// `(obs, info_values)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<ObsInfo<'py>> {
        let obs = PyArray1::<f32>::zeros(py, self.inner.obs_dim(), false);
        {
            let mut w = obs.readwrite();
            self.inner.reset(seed, w.as_slice_mut()?).py()?;
        }
        Ok((obs, PyArray1::from_slice(py, self.inner.info())))
    }

    /// One decision: returns `(obs, reward, terminated, truncated,
    /// info_values, failure_message)`, a fresh observation array each call.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'_, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyArray1<f64>>,
        Option<String>,
    )> {
        let obs = PyArray1::<f32>::zeros(py, self.inner.obs_dim(), false);
        let out = {
            let mut w = obs.readwrite();
            self.inner
                .step(action.as_slice()?, w.as_slice_mut()?)
                .py()?
        };
        let msg = self.inner.failure_message().map(str::to_string);
        Ok((
            obs,
            out.reward,
            out.terminated,
            out.truncated,
            PyArray1::from_slice(py, self.inner.info()),
            msg,
        ))
    }
}

/// The caller's numpy buffers, a tuple `(obs, reward, terminated, truncated,
/// info, final_obs, final_info, final_mask)` borrowed for one call; every one
/// must be C-contiguous.
#[derive(FromPyObject)]
struct Buffers<'py>(
    PyReadwriteArray2<'py, f32>,
    PyReadwriteArray1<'py, f64>,
    PyReadwriteArray1<'py, bool>,
    PyReadwriteArray1<'py, bool>,
    PyReadwriteArray2<'py, f64>,
    PyReadwriteArray2<'py, f32>,
    PyReadwriteArray2<'py, f64>,
    PyReadwriteArray1<'py, bool>,
);

/// Binds `$b` to a [`BatchBuffers`] over the numpy buffers `$bufs` for `$body`.
macro_rules! with_buffers {
    ($bufs:ident, $b:ident, $body:expr) => {{
        let mut bb = $bufs;
        let mut $b = BatchBuffers {
            obs: bb.0.as_slice_mut()?,
            reward: bb.1.as_slice_mut()?,
            terminated: bb.2.as_slice_mut()?,
            truncated: bb.3.as_slice_mut()?,
            info: bb.4.as_slice_mut()?,
            final_obs: bb.5.as_slice_mut()?,
            final_info: bb.6.as_slice_mut()?,
            final_mask: bb.7.as_slice_mut()?,
        };
        $body
    }};
}

/// A batch of `num_envs` clones of `env` on `threads` threads; `autoreset`
/// is "next_step" or "same_step".
fn new_batch<E: BatchTask>(
    env: E,
    num_envs: usize,
    threads: usize,
    autoreset: &str,
) -> PyResult<BatchEnv<E>> {
    let mode = match autoreset {
        "next_step" => AutoresetMode::NextStep,
        "same_step" => AutoresetMode::SameStep,
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid input `autoreset`: must be \"next_step\" or \"same_step\", got {other:?}"
            )));
        }
    };
    BatchEnv::from_env(env, num_envs, threads, mode).py()
}

/// Environment `i` of a batch, or IndexError.
fn batch_env<E: BatchTask>(batch: &BatchEnv<E>, i: usize) -> PyResult<&E> {
    batch
        .env(i)
        .ok_or_else(|| PyIndexError::new_err(format!("env index {i} out of range")))
}

/// A native batch pyclass `$py` (Python name `$name`) over `BatchEnv<$env>`:
/// a constructor from the JSON text of the task's config (`$build` turns it
/// into one environment), the dimensions, `reset` and `step` writing into
/// the caller's buffers with the GIL released, and the task's `$extra` methods.
macro_rules! batch_class {
    ($(#[$doc:meta])* $py:ident, $name:literal, $env:ty, $build:expr, { $($extra:tt)* }) => {
        $(#[$doc])*
        #[pyclass(name = $name, module = "flagellum._core")]
        pub struct $py {
            inner: BatchEnv<$env>,
        }

        #[pymethods]
        impl $py {
            /// `num_envs` environments of one config (JSON text) on `threads`
            /// threads; `autoreset` is "next_step" or "same_step".
            #[new]
            #[pyo3(signature = (config_json, num_envs, threads=1, autoreset="next_step"))]
            fn new(
                config_json: &str,
                num_envs: usize,
                threads: usize,
                autoreset: &str,
            ) -> PyResult<Self> {
                let build: fn(&str) -> PyResult<$env> = $build;
                Ok($py {
                    inner: new_batch(build(config_json)?, num_envs, threads, autoreset)?,
                })
            }

            /// Number of environments M.
            #[getter]
            fn num_envs(&self) -> usize {
                self.inner.num_envs()
            }

            /// Observation values per environment.
            #[getter]
            fn obs_dim(&self) -> usize {
                self.inner.obs_dim()
            }

            /// Action values per environment.
            #[getter]
            fn action_dim(&self) -> usize {
                self.inner.action_dim()
            }

            /// Info values per environment (columns of the info buffers).
            #[getter]
            fn n_info(&self) -> usize {
                self.inner.n_info()
            }

            /// Resets every environment (`seeds`: one uint64 per env, or None to
            /// continue each stream), writing into the buffers
            /// `(obs, reward, terminated, truncated, info, final_obs, final_info,
            /// final_mask)`; releases the GIL.
            #[pyo3(signature = (buffers, seeds=None))]
            fn reset(
                &mut self,
                py: Python<'_>,
                buffers: Buffers<'_>,
                seeds: Option<PyReadonlyArray1<'_, u64>>,
            ) -> PyResult<()> {
                let seeds = seeds.as_ref().map(|s| s.as_slice()).transpose()?;
                let inner = &mut self.inner;
                with_buffers!(buffers, b, crate::interrupt::detach(py, || inner.reset(seeds, &mut b)))
            }

            /// Steps every environment with `actions` (M, action_dim) float32,
            /// with autoreset, writing into the buffers; releases the GIL.
            fn step(
                &mut self,
                py: Python<'_>,
                actions: PyReadonlyArray2<'_, f32>,
                buffers: Buffers<'_>,
            ) -> PyResult<()> {
                let a = actions.as_slice()?;
                let inner = &mut self.inner;
                with_buffers!(buffers, b, crate::interrupt::detach(py, || inner.step(a, &mut b)))
            }

            $($extra)*
        }
    };
}

batch_class!(
    /// M `Swim` environments stepped in parallel in Rust, writing into numpy
    /// buffers in place with the GIL released.
    PySwimBatch,
    "SwimBatch",
    SwimEnv,
    |json| SwimEnv::new(parse(json)?).py(),
    {
        /// Link poses (N, 3) of environment `i`.
        fn link_poses<'py>(
            &self,
            py: Python<'py>,
            i: usize,
        ) -> PyResult<Bound<'py, PyArray2<f64>>> {
            poses(py, batch_env(&self.inner, i)?)
        }

        /// Fewest environments a parallel task steps: a batch of at most this many
        /// steps in the calling thread whatever `threads` says.
        #[getter]
        fn min_chunk(&self) -> usize {
            self.inner.min_chunk()
        }
    }
);

batch_class!(
    /// M `PathFollowing` or `VesselNavigation` environments (a config with a
    /// `vessel` table is the latter) stepped in parallel in Rust, writing into
    /// numpy buffers in place with the GIL released.
    PyPathBatch,
    "PathBatch",
    PathEnv,
    |json| PathEnv::new(PathFollowingConfig::from_json(json).py()?).py(),
    {
        /// Total chain length L (m), shared by every environment.
        #[getter]
        fn body_length(&self) -> PyResult<f64> {
            Ok(batch_env(&self.inner, 0)?.body_length())
        }

        /// The current episode's waypoints (m) of environment `i`, the start first.
        fn waypoints(&self, i: usize) -> PyResult<Vec<[f64; 2]>> {
            Ok(batch_env(&self.inner, i)?.waypoints())
        }

        /// Link poses (N, 3) (theta rad, x m, y m) of environment `i`, the tail tip first.
        fn link_poses<'py>(
            &mut self,
            py: Python<'py>,
            i: usize,
        ) -> PyResult<Bound<'py, PyArray2<f64>>> {
            let env = self
                .inner
                .env_mut(i)
                .ok_or_else(|| PyIndexError::new_err(format!("env index {i} out of range")))?;
            let rows: Vec<Vec<f64>> = env.link_poses().py()?.iter().map(|r| r.to_vec()).collect();
            Ok(PyArray2::from_vec2(py, &rows)?)
        }

        /// Fewest environments a parallel task steps: a batch of at most this many
        /// steps in the calling thread whatever `threads` says.
        #[getter]
        fn min_chunk(&self) -> usize {
            self.inner.min_chunk()
        }
    }
);

/// Names of the info values returned by the environments, in order.
#[pyfunction]
fn swim_info_keys() -> Vec<&'static str> {
    INFO_KEYS.to_vec()
}

/// Names of the observation values of an `n_links` robot.
#[pyfunction]
fn swim_obs_names(n_links: usize) -> PyResult<Vec<String>> {
    if n_links < 2 {
        return Err(PyValueError::new_err(
            "invalid input `n_links`: must be >= 2",
        ));
    }
    Ok(obs_names(n_links))
}

/// Lower and upper observation bounds of an `n_links` robot (float32 arrays).
#[pyfunction]
fn swim_obs_bounds(py: Python<'_>, n_links: usize) -> PyResult<Bounds<'_>> {
    if n_links < 2 {
        return Err(PyValueError::new_err(
            "invalid input `n_links`: must be >= 2",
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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySwimEnv>()?;
    m.add_class::<PySwimBatch>()?;
    m.add_function(wrap_pyfunction!(swim_info_keys, m)?)?;
    m.add_function(wrap_pyfunction!(swim_obs_names, m)?)?;
    m.add_function(wrap_pyfunction!(swim_obs_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(swim_default_config, m)?)?;
    m.add("SWIM_N_INFO", N_INFO)?;
    register_path(m)
}

/// A path-task config from JSON laid over the defaults of `task`
/// ("path_following" or "vessel_navigation").
pub(crate) fn parse_path(config_json: &str, task: &str) -> PyResult<PathFollowingConfig> {
    let defaults = match task {
        "path_following" => PathFollowingConfig::default(),
        "vessel_navigation" => PathFollowingConfig::vessel_navigation(),
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid input `task`: must be \"path_following\" or \"vessel_navigation\", got {other:?}"
            )));
        }
    };
    PathFollowingConfig::from_json_over(config_json, &defaults).py()
}

/// One `PathFollowing` or `VesselNavigation` environment (JSON text of a
/// `PathFollowingConfig` laid over the task's defaults).
#[pyclass(name = "PathEnv", module = "flagellum._core")]
pub struct PyPathEnv {
    inner: PathEnv,
}

#[pymethods]
impl PyPathEnv {
    /// Builds the environment; raises ValueError naming the bad field.
    #[new]
    #[pyo3(signature = (config_json, task="path_following"))]
    fn new(config_json: &str, task: &str) -> PyResult<Self> {
        let cfg = parse_path(config_json, task)?;
        Ok(PyPathEnv {
            inner: PathEnv::new(cfg).py()?,
        })
    }

    /// The full config in use, as JSON text.
    fn config_json(&self) -> String {
        serde_json::to_string(self.inner.config()).expect("config serializes")
    }

    /// Total chain length L (m).
    #[getter]
    fn body_length(&self) -> f64 {
        self.inner.body_length()
    }

    /// Observation values.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    /// Action values.
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }

    /// Largest centre-line flow speed over a beat (m/s); 0 without a vessel.
    #[getter]
    fn peak_flow_speed(&self) -> f64 {
        self.inner.peak_flow_speed()
    }

    /// The vessel as (axis_point, axis_direction, radius), or None.
    fn vessel(&self) -> Option<([f64; 2], [f64; 2], f64)> {
        self.inner.vessel().map(|v| {
            let e = v.direction();
            let a = v.axis_point();
            ([a.x, a.y], [e.x, e.y], v.radius())
        })
    }

    /// The current episode's waypoints (m), the start first.
    fn waypoints(&self) -> Vec<[f64; 2]> {
        self.inner.waypoints()
    }

    /// Every link's (theta, x, y) (rad, m), shape (N, 3).
    fn link_poses<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.inner.link_poses().py()?;
        let rows: Vec<Vec<f64>> = p.iter().map(|r| r.to_vec()).collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Starts an episode (`seed=None` continues the random stream), on
    /// `waypoints` (m, the first the start) for this episode if given;
    /// returns `(obs, info_values)`.
    #[pyo3(signature = (seed=None, waypoints=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        waypoints: Option<Vec<[f64; 2]>>,
    ) -> PyResult<ObsInfo<'py>> {
        let obs = PyArray1::<f32>::zeros(py, self.inner.obs_dim(), false);
        {
            let mut w = obs.readwrite();
            self.inner
                .reset_with(seed, waypoints, w.as_slice_mut()?)
                .py()?;
        }
        Ok((obs, PyArray1::from_slice(py, self.inner.info())))
    }

    /// One decision: `(obs, reward, terminated, truncated, info_values, failure_message)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'_, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyArray1<f64>>,
        Option<String>,
    )> {
        let a = action.as_slice()?.to_vec();
        let mut buf = vec![0f32; self.inner.obs_dim()];
        let inner = &mut self.inner;
        let out = crate::interrupt::detach(py, || inner.step(&a, &mut buf))?;
        let msg = self.inner.failure_message().map(str::to_string);
        Ok((
            PyArray1::from_vec(py, buf),
            out.reward,
            out.terminated,
            out.truncated,
            PyArray1::from_slice(py, self.inner.info()),
            msg,
        ))
    }
}

/// Names of the PathFollowing info values, in order.
#[pyfunction]
fn path_info_keys() -> Vec<&'static str> {
    PATH_INFO_KEYS.to_vec()
}

/// The info record of `task` ("swim" or "path"): (name, type) pairs in order,
/// the type one of "float", "int", "bool", "failure".
#[pyfunction]
fn info_schema(task: &str) -> PyResult<Vec<(&'static str, &'static str)>> {
    let fields: &[InfoField] = match task {
        "swim" => &SWIM_INFO,
        "path" => &PATH_INFO,
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid input `task`: must be \"swim\" or \"path\", got {other:?}"
            )));
        }
    };
    Ok(fields.iter().map(|f| (f.name, f.kind.name())).collect())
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
    let cfg = parse_path("{}", task)?;
    Ok(serde_json::to_string(&cfg).expect("config serializes"))
}

pub(crate) fn register_path(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPathEnv>()?;
    m.add_class::<PyPathBatch>()?;
    m.add_function(wrap_pyfunction!(path_info_keys, m)?)?;
    m.add_function(wrap_pyfunction!(info_schema, m)?)?;
    m.add_function(wrap_pyfunction!(path_obs_names, m)?)?;
    m.add_function(wrap_pyfunction!(path_obs_bounds_py, m)?)?;
    m.add_function(wrap_pyfunction!(path_default_config, m)?)?;
    Ok(())
}
