//! The `Swim`, `PathFollowing` and `VesselNavigation` environments and their native batches
//! (`flagellum.envs` builds the Gymnasium and Stable-Baselines3 layers on these).
//!
//! Every class comes from one of two macros, so the single environments share one
//! calling convention (`step` and `reset` release the GIL and return fresh arrays) and
//! the batches another (they write into the caller's buffers); every class pickles,
//! deep-copies and saves its whole state ([`Snapshot`]) the same way.

use flagellum_core::env::{
    AutoresetMode, BatchBuffers, BatchEnv, BatchTask, PathEnv, PathFollowingConfig, Snapshot,
    SwimConfig, SwimEnv, Task,
};
use numpy::{
    PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray2,
};
use std::sync::{Mutex, MutexGuard, TryLockError};

use pyo3::exceptions::{PyIndexError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple, PyType};

use crate::ToPyResult;

/// An observation and its info values.
type ObsInfo<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f64>>);
/// A vessel's axis point, axis direction (unit) and radius (m).
type VesselAxis = ([f64; 2], [f64; 2], f64);
/// What a single environment's `step` returns.
type StepResult<'py> = (
    Bound<'py, PyArray1<f32>>,
    f64,
    bool,
    bool,
    Bound<'py, PyArray1<f64>>,
    Option<String>,
);

/// Link poses as an (N, 3) array.
fn poses_array<'py>(py: Python<'py>, p: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = p.iter().map(|r| r.to_vec()).collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

/// The task called `name` (ValueError naming `task` otherwise).
fn task(name: &str) -> PyResult<Task> {
    Task::parse(name).py()
}

/// A path-task config from JSON laid over the defaults of the task `name`.
pub(crate) fn parse_path(config_json: &str, name: &str) -> PyResult<PathFollowingConfig> {
    PathFollowingConfig::from_json_for(config_json, task(name)?).py()
}

/// What a second thread calling an object that another thread is using (inside a
/// `step` or `reset` with the GIL released) gets.
const IN_USE: &str = "this flagellum environment is in use by another thread (a call of it is \
     running with the GIL released); flagellum environments are not thread-safe: use one \
     environment per thread, or a vector environment (gymnasium.make_vec) for many";

/// The object behind `m`, or RuntimeError [`IN_USE`] if another thread holds it (a
/// panic inside a call leaves the object as the call left it, as PyO3's own borrow did).
fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    match m.try_lock() {
        Ok(g) => Ok(g),
        Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
        Err(TryLockError::WouldBlock) => Err(PyRuntimeError::new_err(IN_USE)),
    }
}

/// What the classes wrap: saves, loads and restores its whole state
/// ([`Snapshot`] for the environments, the batch's own for batches).
trait Saved: Sized {
    fn save(&self) -> flagellum_core::Result<Vec<u8>>;
    fn load(bytes: &[u8]) -> flagellum_core::Result<Self>;
    fn restore(&mut self, bytes: &[u8]) -> flagellum_core::Result<()>;
}

/// [`Saved`] through [`Snapshot`] for the single environments.
macro_rules! saved_by_snapshot {
    ($($env:ty),*) => {$(
        impl Saved for $env {
            fn save(&self) -> flagellum_core::Result<Vec<u8>> {
                self.save_state()
            }
            fn load(bytes: &[u8]) -> flagellum_core::Result<Self> {
                <$env>::load_state(bytes)
            }
            fn restore(&mut self, bytes: &[u8]) -> flagellum_core::Result<()> {
                self.restore_state(bytes)
            }
        }
    )*};
}

saved_by_snapshot!(SwimEnv, PathEnv);

impl<E: BatchTask + Snapshot> Saved for BatchEnv<E> {
    fn save(&self) -> flagellum_core::Result<Vec<u8>> {
        self.save_state()
    }
    fn load(bytes: &[u8]) -> flagellum_core::Result<Self> {
        BatchEnv::load_state(bytes)
    }
    fn restore(&mut self, bytes: &[u8]) -> flagellum_core::Result<()> {
        self.restore_state(bytes)
    }
}

/// `get_state`: the whole state as Python bytes.
fn get_state<'py, S: Saved>(py: Python<'py>, inner: &S) -> PyResult<Bound<'py, PyBytes>> {
    Ok(PyBytes::new(py, &inner.save().py()?))
}

/// `__reduce__`: `(type(obj).from_state, (state,))`, how pickle rebuilds `obj`.
fn reduce<'py, S: Saved>(obj: &Bound<'py, PyAny>, inner: &S) -> PyResult<Bound<'py, PyTuple>> {
    let py = obj.py();
    let rebuild = obj.get_type().getattr("from_state")?;
    let args = PyTuple::new(py, [PyBytes::new(py, &inner.save().py()?)])?;
    PyTuple::new(py, [rebuild.into_any(), args.into_any()])
}

/// A pyclass `$py` (Python name `$name`) wrapping `$inner` (an environment
/// or a batch): the dimensions, the snapshot methods (`get_state`,
/// `set_state`, `from_state`, pickling through `__reduce__`) and the
/// `$methods` of [`env_class!`] or [`batch_class!`]. One macro so every class
/// saves, restores and pickles the same way (`#[pymethods]` takes no macro
/// call inside, so the methods come in as tokens). The class is frozen and
/// holds its object behind a mutex: a call from a second thread while a first
/// one runs with the GIL released raises [`IN_USE`] (PyO3's own borrow check
/// said only "Already borrowed").
macro_rules! native_class {
    ($(#[$doc:meta])* $py:ident, $name:literal, $inner:ty, { $($methods:tt)* }) => {
        $(#[$doc])*
        #[pyclass(name = $name, module = "flagellum._core", frozen)]
        pub struct $py {
            inner: Mutex<$inner>,
        }

        impl $py {
            /// A class object around `inner`.
            fn wrap(inner: $inner) -> Self {
                Self { inner: Mutex::new(inner) }
            }

            /// The wrapped object, or RuntimeError if another thread is using it.
            fn env(&self) -> PyResult<MutexGuard<'_, $inner>> {
                lock(&self.inner)
            }
        }

        #[pymethods]
        impl $py {
            /// Observation values (per environment).
            #[getter]
            fn obs_dim(&self) -> PyResult<usize> {
                Ok(self.env()?.obs_dim())
            }

            /// Action values (per environment).
            #[getter]
            fn action_dim(&self) -> PyResult<usize> {
                Ok(self.env()?.action_dim())
            }

            /// The whole state as bytes (config, robot, integrator, episode and the
            /// random generator of every environment; a batch's pending autoresets and
            /// thread count): `set_state` or `from_state` continue from it bit for bit.
            fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
                get_state(py, &*self.env()?)
            }

            /// Restores `get_state`'s bytes, which must come from an object of the same
            /// config (and, for a batch, size); ValueError naming `state` otherwise, and
            /// nothing changes then.
            fn set_state(&self, state: &[u8]) -> PyResult<()> {
                self.env()?.restore(state).py()
            }

            /// A new object from `get_state`'s bytes (a batch's thread pool started anew).
            #[classmethod]
            fn from_state(_cls: &Bound<'_, PyType>, state: &[u8]) -> PyResult<Self> {
                Ok(Self::wrap(<$inner>::load(state).py()?))
            }

            /// Pickling: rebuilt by `from_state` from the saved state.
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
                reduce(slf.as_any(), &*slf.get().env()?)
            }

            $($methods)*
        }
    };
}

/// A single-environment pyclass `$py` (Python name `$name`) over `$env`
/// ([`native_class!`] plus `link_poses`, `step` with the GIL released and
/// fresh arrays back, copying, and the task's `$extra` methods: its
/// constructor and `reset` among them).
macro_rules! env_class {
    ($(#[$doc:meta])* $py:ident, $name:literal, $env:ty, { $($extra:tt)* }) => {
        native_class!($(#[$doc])* $py, $name, $env, {
            /// Every link's (theta, x, y) (rad, m), shape (N, 3), index 0 the tail tip.
            fn link_poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
                poses_array(py, &self.env()?.link_poses().py()?)
            }

            /// One decision, the GIL released: `(obs, reward, terminated, truncated,
            /// info_values, failure_message)`.
            fn step<'py>(
                &self,
                py: Python<'py>,
                action: PyReadonlyArray1<'_, f32>,
            ) -> PyResult<StepResult<'py>> {
                // A copy: the caller's array may change while the GIL is released.
                let a = action.as_slice()?.to_vec();
                let mut env = self.env()?;
                let mut obs = vec![0f32; env.obs_dim()];
                let inner = &mut *env;
                let out = crate::interrupt::detach(py, || inner.step(&a, &mut obs))?;
                let msg = env.failure_message().map(str::to_string);
                Ok((
                    PyArray1::from_vec(py, obs),
                    out.reward,
                    out.terminated,
                    out.truncated,
                    PyArray1::from_slice(py, env.info()),
                    msg,
                ))
            }

            /// An independent copy, state and random generator included.
            fn __copy__(&self) -> PyResult<Self> {
                Ok(Self::wrap(self.env()?.clone()))
            }

            /// As `__copy__` (the environment holds no Python objects).
            fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
                self.__copy__()
            }

            $($extra)*
        });
    };
}

/// Starts an episode of `env` (see the classes' `reset`), a fresh observation back.
fn start<'py, E>(
    py: Python<'py>,
    env: &mut E,
    reset: impl FnOnce(&mut E, &mut [f32]) -> flagellum_core::Result<()> + Send,
) -> PyResult<ObsInfo<'py>>
where
    E: BatchTask,
{
    let mut obs = vec![0f32; env.obs_dim()];
    crate::interrupt::detach(py, || reset(env, &mut obs))?;
    Ok((
        PyArray1::from_vec(py, obs),
        PyArray1::from_slice(py, env.info()),
    ))
}

env_class!(
    /// One `Swim` environment (JSON text of a `SwimConfig`).
    PySwimEnv,
    "SwimEnv",
    SwimEnv,
    {
        /// Builds the environment; raises ValueError naming the bad field.
        #[new]
        fn new(config_json: &str) -> PyResult<Self> {
            Ok(PySwimEnv::wrap(SwimEnv::new(SwimConfig::from_json(config_json).py()?).py()?))
        }

        /// Number of links N.
        #[getter]
        fn n_links(&self) -> PyResult<usize> {
            Ok(self.env()?.swimmer().n_links())
        }

        /// Link lengths (m), index 0 the tail tip.
        #[getter]
        fn link_lengths(&self) -> PyResult<Vec<f64>> {
            Ok(self.env()?.swimmer().links().length.clone())
        }

        /// Decisions taken in the current episode.
        #[getter]
        fn elapsed_steps(&self) -> PyResult<u64> {
            Ok(self.env()?.elapsed_steps())
        }

        /// Simulated time of the episode (s).
        #[getter]
        fn time(&self) -> PyResult<f64> {
            Ok(self.env()?.time())
        }

        /// The torque-driven state (see `Swimmer.state_dim`).
        fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
            Ok(PyArray1::from_slice(py, self.env()?.state()))
        }

        /// Starts an episode (`seed=None` continues the random stream); returns
        /// `(obs, info_values)`.
        #[pyo3(signature = (seed=None))]
        fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<ObsInfo<'py>> {
            start(py, &mut *self.env()?, |e, obs| e.reset(seed, obs))
        }
    }
);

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
    BatchEnv::from_env(
        env,
        num_envs,
        threads,
        AutoresetMode::parse(autoreset).py()?,
    )
    .py()
}

/// Environment `i` of a batch, or IndexError.
fn batch_env<E: BatchTask>(batch: &BatchEnv<E>, i: usize) -> PyResult<&E> {
    batch
        .env(i)
        .ok_or_else(|| PyIndexError::new_err(format!("env index {i} out of range")))
}

/// A native batch pyclass `$py` (Python name `$name`) over `BatchEnv<$env>`
/// ([`native_class!`] plus a constructor from the JSON text of the task's
/// config, `$build` turning it into one environment, `reset` and `step`
/// writing into the caller's buffers with the GIL released, and the task's
/// `$extra` methods).
macro_rules! batch_class {
    ($(#[$doc:meta])* $py:ident, $name:literal, $env:ty, $task:literal, $build:expr, { $($extra:tt)* }) => {
        native_class!($(#[$doc])* $py, $name, BatchEnv<$env>, {
            /// `num_envs` environments of one config (JSON text; `task` picks the
            /// defaults where a class serves two) on `threads` threads; `autoreset`
            /// is "next_step" or "same_step".
            #[new]
            #[pyo3(signature = (config_json, num_envs, threads=1, autoreset="next_step", task=$task))]
            fn new(
                config_json: &str,
                num_envs: usize,
                threads: usize,
                autoreset: &str,
                task: &str,
            ) -> PyResult<Self> {
                let build: fn(&str, &str) -> PyResult<$env> = $build;
                Ok($py {
                    inner: Mutex::new(new_batch(build(config_json, task)?, num_envs, threads, autoreset)?),
                })
            }

            /// Number of environments M.
            #[getter]
            fn num_envs(&self) -> PyResult<usize> {
                Ok(self.env()?.num_envs())
            }

            /// Info values per environment (columns of the info buffers).
            #[getter]
            fn n_info(&self) -> PyResult<usize> {
                Ok(self.env()?.n_info())
            }

            /// Resets every environment (`seeds`: one uint64 per env, or None to
            /// continue each stream), writing into the buffers
            /// `(obs, reward, terminated, truncated, info, final_obs, final_info,
            /// final_mask)`; releases the GIL.
            #[pyo3(signature = (buffers, seeds=None))]
            fn reset(
                &self,
                py: Python<'_>,
                buffers: Buffers<'_>,
                seeds: Option<PyReadonlyArray1<'_, u64>>,
            ) -> PyResult<()> {
                let seeds = seeds.as_ref().map(|s| s.as_slice()).transpose()?;
                let mut env = self.env()?;
                let inner = &mut *env;
                with_buffers!(buffers, b, crate::interrupt::detach(py, || inner.reset(seeds, &mut b)))
            }

            /// Steps every environment with `actions` (M, action_dim) float32,
            /// with autoreset, writing into the buffers; releases the GIL.
            fn step(
                &self,
                py: Python<'_>,
                actions: PyReadonlyArray2<'_, f32>,
                buffers: Buffers<'_>,
            ) -> PyResult<()> {
                let a = actions.as_slice()?;
                let mut env = self.env()?;
                let inner = &mut *env;
                with_buffers!(buffers, b, crate::interrupt::detach(py, || inner.step(a, &mut b)))
            }

            /// Worker threads (1: the calling thread).
            #[getter]
            fn threads(&self) -> PyResult<usize> {
                Ok(self.env()?.threads())
            }

            /// Fewest environments a parallel task steps: a batch of at most this many
            /// steps in the calling thread whatever `threads` says.
            #[getter]
            fn min_chunk(&self) -> PyResult<usize> {
                Ok(self.env()?.min_chunk())
            }

            $($extra)*
        });
    };
}

batch_class!(
    /// M `Swim` environments stepped in parallel in Rust, writing into numpy
    /// buffers in place with the GIL released.
    PySwimBatch,
    "SwimBatch",
    SwimEnv,
    "swim",
    |json, task| {
        if Task::parse(task).py()? != Task::Swim {
            return Err(crate::invalid_input(
                "task",
                format!("must be \"swim\" for a SwimBatch, got {task:?}"),
            ));
        }
        SwimEnv::new(SwimConfig::from_json(json).py()?).py()
    },
    {
        /// Link poses (N, 3) of environment `i`.
        fn link_poses<'py>(
            &self,
            py: Python<'py>,
            i: usize,
        ) -> PyResult<Bound<'py, PyArray2<f64>>> {
            poses_array(py, &batch_env(&*self.env()?, i)?.link_poses().py()?)
        }
    }
);

batch_class!(
    /// M `PathFollowing` or `VesselNavigation` environments (`task`; the config JSON
    /// is laid over the task's defaults) stepped in parallel in Rust, writing into
    /// numpy buffers in place with the GIL released.
    PyPathBatch,
    "PathBatch",
    PathEnv,
    "path_following",
    |json, task| PathEnv::new(parse_path(json, task)?).py(),
    {
        /// Total chain length L (m), shared by every environment.
        #[getter]
        fn body_length(&self) -> PyResult<f64> {
            Ok(batch_env(&*self.env()?, 0)?.body_length())
        }

        /// The current episode's waypoints (m) of environment `i`, the start first.
        fn waypoints(&self, i: usize) -> PyResult<Vec<[f64; 2]>> {
            Ok(batch_env(&*self.env()?, i)?.waypoints())
        }

        /// Link poses (N, 3) (theta rad, x m, y m) of environment `i`, the tail tip first.
        fn link_poses<'py>(
            &self,
            py: Python<'py>,
            i: usize,
        ) -> PyResult<Bound<'py, PyArray2<f64>>> {
            let mut batch = self.env()?;
            let env = batch
                .env_mut(i)
                .ok_or_else(|| PyIndexError::new_err(format!("env index {i} out of range")))?;
            poses_array(py, &env.link_poses().py()?)
        }
    }
);

env_class!(
    /// One `PathFollowing` or `VesselNavigation` environment (JSON text of a
    /// `PathFollowingConfig` laid over the defaults of `task`).
    PyPathEnv,
    "PathEnv",
    PathEnv,
    {
        /// Builds the environment; raises ValueError naming the bad field.
        #[new]
        #[pyo3(signature = (config_json, task="path_following"))]
        fn new(config_json: &str, task: &str) -> PyResult<Self> {
            Ok(PyPathEnv::wrap(PathEnv::new(parse_path(config_json, task)?).py()?))
        }

        /// The task: "path_following" or "vessel_navigation".
        #[getter]
        fn task(&self) -> PyResult<&'static str> {
            Ok(self.env()?.config().task().name())
        }

        /// The full config in use, as JSON text.
        fn config_json(&self) -> PyResult<String> {
            Ok(serde_json::to_string(self.env()?.config()).expect("config serializes"))
        }

        /// Total chain length L (m).
        #[getter]
        fn body_length(&self) -> PyResult<f64> {
            Ok(self.env()?.body_length())
        }

        /// Largest centre-line flow speed over a beat (m/s); 0 without a vessel.
        #[getter]
        fn peak_flow_speed(&self) -> PyResult<f64> {
            Ok(self.env()?.peak_flow_speed())
        }

        /// The vessel as (axis_point, axis_direction, radius), or None.
        fn vessel(&self) -> PyResult<Option<VesselAxis>> {
            Ok(self.env()?.vessel().map(|v| {
                let e = v.direction();
                let a = v.axis_point();
                ([a.x, a.y], [e.x, e.y], v.radius())
            }))
        }

        /// The current episode's waypoints (m), the start first.
        fn waypoints(&self) -> PyResult<Vec<[f64; 2]>> {
            Ok(self.env()?.waypoints())
        }

        /// Starts an episode (`seed=None` continues the random stream), on
        /// `waypoints` (m, the first the start) for this episode if given;
        /// returns `(obs, info_values)`.
        #[pyo3(signature = (seed=None, waypoints=None))]
        fn reset<'py>(
            &self,
            py: Python<'py>,
            seed: Option<u64>,
            waypoints: Option<Vec<[f64; 2]>>,
        ) -> PyResult<ObsInfo<'py>> {
            start(py, &mut *self.env()?, |e, obs| e.reset_with(seed, waypoints, obs))
        }
    }
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySwimEnv>()?;
    m.add_class::<PySwimBatch>()?;
    m.add_class::<PyPathEnv>()?;
    m.add_class::<PyPathBatch>()?;
    crate::env_schema::register(m)?;
    Ok(())
}
