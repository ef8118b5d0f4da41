"""Typed stub of the compiled core ``flagellum._core`` (PyO3, built by maturin)."""

from typing import Any, TypeAlias, final

import numpy as np
from numpy.typing import NDArray

# Every class is a PyO3 #[pyclass] without `subclass`: @final (stubtest checks it), built by
# __new__ (PyO3's #[new]), not __init__.

__all__ = [
    "FlowField",
    "Gait",
    "GlDerivative",
    "IpmcFilter",
    "IpmcLink",
    "JointController",
    "NestedController",
    "OustaloupFilter",
    "PathBatch",
    "PathEnv",
    "SpeedPi",
    "SwimBatch",
    "SwimEnv",
    "Swimmer",
    "Waveform",
    "__version__",
    "builtin_names",
    "builtin_toml",
    "cvs_normalized_elastance",
    "cvs_platform_beat",
    "cvs_settled_beat",
    "follow",
    "gl_derivative",
    "info_schema",
    "ipmc_robot_run",
    "los_phi_t",
    "mittag_leffler",
    "mittag_leffler_complex",
    "obs_table",
    "oustaloup",
    "path_default_config",
    "path_obs_bounds",
    "path_obs_names",
    "path_waypoints",
    "resolve_config",
    "run_joint_tracking",
    "similarity_scales",
    "swim_default_config",
    "swim_obs_bounds",
    "trial",
]

__version__: str

# The stub's own shorthands (not in the module). rust-numpy does not cast: an argument typed
# _Array32 must be a float32 array (TypeError otherwise), _Array a float64 one.
_Array: TypeAlias = NDArray[np.float64]
_Array32: TypeAlias = NDArray[np.float32]

def builtin_names() -> list[str]:
    """Names of the built-in robot configs."""

def builtin_toml(name: str) -> str:
    """TOML text of a built-in robot config; ValueError for an unknown name."""

def resolve_config(config_json: str) -> tuple[str, str, str]:
    """Validates a robot config (JSON); returns (config, links, joints) as JSON with defaults applied."""

@final
class Waveform:
    """A travelling wave discretized onto a robot's tail links."""

    def __new__(cls, params_json: str, link_lengths: _Array) -> Waveform: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def period(self) -> float: ...
    alpha_w: float
    phi_t: float
    def eval(self, t: float) -> tuple[_Array, _Array, _Array]:
        """Joint angles, rates and accelerations at time t."""
    def relative_angles(self, t: float) -> _Array: ...
    def tabulate(self, samples: int) -> Gait: ...

@final
class Gait:
    """A periodic gait table interpolated by a periodic cubic spline."""

    def __new__(cls, times: _Array, angles: _Array, period: float | None = None) -> Gait: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def period(self) -> float: ...
    def eval(self, t: float) -> tuple[_Array, _Array, _Array]: ...

@final
class Swimmer:
    """One simulated robot."""

    def __new__(cls, config_json: str) -> Swimmer: ...
    @property
    def name(self) -> str: ...
    @property
    def n_links(self) -> int: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def state_dim(self) -> int: ...
    @property
    def body_length(self) -> float: ...
    @property
    def model(self) -> str: ...
    @property
    def dt(self) -> float: ...
    def initial_state(
        self,
        theta_head: float = 0.0,
        q: tuple[float, float] = (0.0, 0.0),
        alpha: _Array | None = None,
    ) -> _Array: ...
    def rhs(self, t: float, state: _Array, torque: _Array) -> _Array: ...
    def step(
        self,
        state: _Array,
        torque: _Array,
        n_steps: int | None = None,
        dt: float | None = None,
        t: float = 0.0,
    ) -> _Array:
        """n_steps RK4 steps (None: 1) of dt (None: the config's) with the torques held."""
    def rollout(
        self,
        state: _Array,
        torques: _Array,
        substeps: int | None = None,
        dt: float | None = None,
    ) -> dict[str, _Array]:
        """Each row of torques (K, N-1) held for substeps RK4 steps (None: 1) of dt."""
    def link_positions(self, z: _Array) -> _Array: ...
    def power(self, t: float, z: _Array, zdot: _Array, torque: _Array) -> dict[str, Any]: ...
    def run_prescribed(
        self,
        reference: Waveform | Gait,
        periods: float = 6.0,
        transient_periods: float = 1.0,
        samples_per_period: int = 50,
        integrator: str = "rk4",
        dt: float | None = None,
        rtol: float = 1e-8,
        atol: float = 1e-10,
        theta0: float = 0.0,
    ) -> tuple[dict[str, _Array], dict[str, Any]]: ...

# --- fractional-order tools (flagellum-core `fractional`) ---

def mittag_leffler(alpha: float, beta: float, z: float) -> float:
    """E_{alpha,beta}(z) for real z; ValueError for alpha outside (0, 10]."""

def mittag_leffler_complex(alpha: float, beta: float, z: complex) -> complex:
    """E_{alpha,beta}(z) for complex z (NaN where it cannot be evaluated)."""

def gl_derivative(mu: float, h: float, samples: _Array, window: int | None = None) -> _Array:
    """Grunwald-Letnikov derivative of order mu of uniform samples, memory `window` samples."""

def oustaloup(gamma: float, w_b: float, w_h: float, n: int) -> dict[str, Any]:
    """Oustaloup approximation of s^gamma: zeros, poles (rad/s), gain, num, den."""

@final
class GlDerivative:
    """Streaming Grunwald-Letnikov derivative with a fixed memory window."""

    def __new__(cls, mu: float, h: float, window: int) -> GlDerivative: ...
    def step(self, x: float) -> float: ...
    def reset(self) -> None: ...

@final
class OustaloupFilter:
    """Oustaloup s^gamma on [w_b, w_h], Tustin-discretized (second-order sections)."""

    def __new__(
        cls, gamma: float, w_b: float, w_h: float, n: int, ts: float
    ) -> OustaloupFilter: ...
    def step(self, u: float) -> float: ...
    def filter(self, u: _Array) -> _Array: ...
    def freq_response(self, w: float) -> complex: ...
    def freq_response_discrete(self, w: float) -> complex: ...
    def reset(self) -> None: ...

# --- guidance (nested LOS path following, MODEL.md section 6) ---

def follow(
    robot_json: str,
    follow_json: str,
    controller_name: str | None = None,
    controller_json: str = "{}",
    actuator_name: str = "dc",
    actuator_json: str = "{}",
    ts: float = 1e-4,
) -> dict[str, Any]: ...
def trial(robot_json: str, trial_json: str) -> dict[str, _Array]: ...
def path_waypoints(spec_json: str) -> _Array: ...

@final
class NestedController:
    def __new__(
        cls,
        config_json: str,
        waypoints: _Array | None,
        period: float,
        body_length: float,
        alpha_w_hold: float = 0.5,
    ) -> NestedController: ...
    def step(
        self, theta: float, x: float, y: float, theta_ref: float | None = None
    ) -> dict[str, Any]: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def k_ph(self) -> float: ...
    @property
    def done(self) -> bool: ...
    @property
    def reached(self) -> int: ...
    @property
    def total(self) -> int: ...

# --- Swim environment (flagellum-py/src/env.rs) ---

def swim_obs_bounds(
    n_links: int,
) -> tuple[_Array32, _Array32]: ...
def swim_default_config() -> str: ...

@final
class SwimEnv:
    def __new__(cls, config_json: str) -> SwimEnv: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def n_links(self) -> int: ...
    @property
    def link_lengths(self) -> list[float]: ...
    @property
    def elapsed_steps(self) -> int: ...
    @property
    def time(self) -> float: ...
    def state(self) -> _Array: ...
    def link_poses(self) -> _Array: ...
    def reset(self, seed: int | None = None) -> tuple[_Array32, _Array]: ...
    def step(self, action: _Array32) -> tuple[_Array32, float, bool, bool, _Array, str | None]: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    @classmethod
    def from_state(cls, state: bytes) -> SwimEnv: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __copy__(self) -> SwimEnv: ...
    def __deepcopy__(self, memo: Any) -> SwimEnv: ...

@final
class SwimBatch:
    def __new__(
        cls,
        config_json: str,
        num_envs: int,
        threads: int = 1,
        autoreset: str = "next_step",
        task: str = "swim",
    ) -> SwimBatch: ...
    @property
    def threads(self) -> int: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    @classmethod
    def from_state(cls, state: bytes) -> SwimBatch: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def n_info(self) -> int: ...
    @property
    def min_chunk(self) -> int: ...
    def link_poses(self, i: int) -> _Array: ...
    def reset(
        self, buffers: tuple[np.ndarray, ...], seeds: NDArray[np.uint64] | None = None
    ) -> None: ...
    def step(self, actions: _Array32, buffers: tuple[np.ndarray, ...]) -> None: ...

# --- cardiovascular model (cardio) ---
def cvs_settled_beat(params_json: str = "{}", numerics_json: str = "{}") -> dict[str, Any]: ...
def cvs_normalized_elastance(kind: str, t_n: _Array, shapes_json: str = "{}") -> _Array: ...
def cvs_platform_beat(
    params_json: str = "{}", platform_json: str = "{}", numerics_json: str = "{}"
) -> dict[str, Any]: ...

# --- PathFollowing environment (flagellum-py/src/env.rs) ---

def info_schema(task: str) -> list[tuple[str, str, str]]: ...
def obs_table(task: str) -> list[tuple[str, str, str, str, float, float]]: ...
def path_obs_names(n_joints: int, vessel: bool = False) -> list[str]: ...
def path_obs_bounds(n_joints: int, vessel: bool = False) -> tuple[_Array32, _Array32]: ...
def path_default_config(task: str = "path_following") -> str: ...

@final
class PathEnv:
    """One PathFollowing or VesselNavigation env (``task``: "path_following" or
    "vessel_navigation"); the config JSON is laid over the task's defaults."""

    def __new__(cls, config_json: str, task: str = "path_following") -> PathEnv: ...
    @property
    def task(self) -> str: ...
    def config_json(self) -> str: ...
    @property
    def body_length(self) -> float: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def peak_flow_speed(self) -> float: ...
    def vessel(self) -> tuple[list[float], list[float], float] | None: ...
    def link_poses(self) -> _Array: ...
    def waypoints(self) -> list[list[float]]: ...
    def reset(
        self, seed: int | None = None, waypoints: list[list[float]] | None = None
    ) -> tuple[_Array32, _Array]: ...
    def step(self, action: _Array32) -> tuple[_Array32, float, bool, bool, _Array, str | None]: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    @classmethod
    def from_state(cls, state: bytes) -> PathEnv: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    def __copy__(self) -> PathEnv: ...
    def __deepcopy__(self, memo: Any) -> PathEnv: ...

# --- closed-loop joint tracking (flagellum-core `joint_control`, `actuator`) ---

def run_joint_tracking(
    config_json: str,
    reference: Waveform,
    controller_name: str,
    controller_json: str = "{}",
    actuator_name: str = "dc",
    actuator_json: str = "{}",
    duration: float = 10.0,
    ts: float = 1e-4,
    dt: float = 1e-4,
    transient: float = 2.0,
    start_at_reference: bool = True,
    theta0: float = 0.0,
) -> tuple[dict[str, _Array], dict[str, Any]]:
    """Closed-loop joint tracking (controller pid/pdmu/pfl, actuator torque/servo/dc)."""

@final
class JointController:
    """One sampled pid or pdmu channel: error in, command out."""

    def __new__(
        cls,
        controller_name: str,
        controller_json: str = "{}",
        ts: float = 1e-4,
        limit: float | None = None,
    ) -> JointController: ...
    def step(self, e: float) -> float: ...
    def reset(self) -> None: ...

# --- IPMC link model (flagellum-core `actuator::ipmc`) ---

@final
class IpmcFilter:
    """Discrete IPMC link model: voltage samples in, deflection out."""

    def step(self, v: float) -> float: ...
    def filter(self, v: _Array) -> _Array: ...
    def freq_response(self, w: float) -> complex: ...
    def reset(self) -> None: ...

@final
class IpmcLink:
    """IPMC link P(s) = s^-0.5 a0 / (b2 s^2 + b1 s + 1), Table 6.3's G_1 for link 1-3."""

    def __new__(
        cls,
        link: int = 3,
        a0: float | None = None,
        b2: float | None = None,
        b1: float | None = None,
    ) -> IpmcLink: ...
    @property
    def params(self) -> tuple[float, float, float]: ...
    def freq_response(self, w: float) -> complex: ...
    def discretize(
        self, ts: float = 1e-3, w_b: float = 1e-3, w_h: float = 1e3, n: int = 12
    ) -> IpmcFilter: ...

def similarity_scales(
    physiological_json: str, radius: float, viscosity: float, density: float
) -> dict[str, float]: ...

@final
class FlowField:
    def __new__(cls, flow_json: str, viscosity: float, density: float) -> FlowField: ...
    def sample(self, points: _Array, t: float) -> dict[str, _Array]: ...
    def flow_rate(self, t: float) -> tuple[float, float]: ...

def ipmc_robot_run(
    controller: str,
    ts: float = 1e-3,
    duration: float = 200.0,
    swim_periods: float = 3.0,
    swim_dt: float = 0.01,
) -> dict[str, Any]: ...

# --- PathFollowing native batch (flagellum-py/src/env.rs) ---

@final
class PathBatch:
    """M PathFollowing or VesselNavigation envs (``task``) stepped in Rust; buffers as for
    SwimBatch."""

    def __new__(
        cls,
        config_json: str,
        num_envs: int,
        threads: int = 1,
        autoreset: str = "next_step",
        task: str = "path_following",
    ) -> PathBatch: ...
    @property
    def threads(self) -> int: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...
    @classmethod
    def from_state(cls, state: bytes) -> PathBatch: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes]]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def n_info(self) -> int: ...
    @property
    def body_length(self) -> float: ...
    @property
    def min_chunk(self) -> int: ...
    def waypoints(self, i: int) -> list[list[float]]: ...
    def link_poses(self, i: int) -> _Array: ...
    def reset(
        self, buffers: tuple[np.ndarray, ...], seeds: NDArray[np.uint64] | None = None
    ) -> None: ...
    def step(self, actions: _Array32, buffers: tuple[np.ndarray, ...]) -> None: ...

# --- speed loop (flagellum-py/src/guidance.rs) ---

def los_phi_t(
    beta: _Array, cross: _Array, mean_theta: _Array, lookahead: float, k_ph: float, phi_max: float
) -> _Array: ...

@final
class SpeedPi:
    """The speed PI [4.47] with anti-windup (config: a SpeedConfig as JSON)."""

    def __new__(cls, config_json: str) -> SpeedPi: ...
    def update(self, v: float, h: float) -> float: ...
    @property
    def output(self) -> float: ...
    @property
    def integral(self) -> float: ...
