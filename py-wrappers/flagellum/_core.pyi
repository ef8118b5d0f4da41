"""Typed stub of the compiled core ``flagellum._core`` (PyO3, built by maturin)."""

from typing import Any

import numpy as np
from numpy.typing import NDArray

__version__: str

Array = NDArray[np.float64]

def builtin_names() -> list[str]:
    """Names of the built-in robot configs."""

def builtin_toml(name: str) -> str:
    """TOML text of a built-in robot config; ValueError for an unknown name."""

def resolve_config(config_json: str) -> tuple[str, str, str]:
    """Validates a robot config (JSON); returns (config, links, joints) as JSON with defaults applied."""

class Waveform:
    """A travelling wave discretized onto a robot's tail links."""

    def __init__(self, params_json: str, link_lengths: Array) -> None: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def period(self) -> float: ...
    alpha_w: float
    phi_t: float
    def eval(self, t: float) -> tuple[Array, Array, Array]:
        """Joint angles, rates and accelerations at time t."""
    def relative_angles(self, t: float) -> Array: ...
    def tabulate(self, samples: int) -> Gait: ...

class Gait:
    """A periodic gait table interpolated by a periodic cubic spline."""

    def __init__(self, times: Array, angles: Array, period: float | None = None) -> None: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def period(self) -> float: ...
    def eval(self, t: float) -> tuple[Array, Array, Array]: ...

class Swimmer:
    """One simulated robot."""

    def __init__(self, config_json: str) -> None: ...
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
        alpha: Array | None = None,
    ) -> Array: ...
    def rhs(self, t: float, state: Array, torque: Array) -> Array: ...
    def step(
        self, state: Array, torque: Array, n_steps: int = 1, dt: float | None = None, t: float = 0.0
    ) -> Array: ...
    def rollout(
        self, state: Array, torques: Array, substeps: int = 1, dt: float | None = None
    ) -> dict[str, Array]: ...
    def link_positions(self, z: Array) -> Array: ...
    def power(self, t: float, z: Array, zdot: Array, torque: Array) -> dict[str, Any]: ...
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
    ) -> tuple[dict[str, Array], dict[str, Any]]: ...

# --- fractional-order tools (flagellum-core `fractional`) ---

def mittag_leffler(alpha: float, beta: float, z: float) -> float:
    """E_{alpha,beta}(z) for real z; ValueError for alpha outside (0, 10]."""

def mittag_leffler_complex(alpha: float, beta: float, z: complex) -> complex:
    """E_{alpha,beta}(z) for complex z (NaN where it cannot be evaluated)."""

def gl_derivative(mu: float, h: float, samples: Array, window: int | None = None) -> Array:
    """Grunwald-Letnikov derivative of order mu of uniform samples, memory `window` samples."""

def oustaloup(gamma: float, w_b: float, w_h: float, n: int) -> dict[str, Any]:
    """Oustaloup approximation of s^gamma: zeros, poles (rad/s), gain, num, den."""

class GlDerivative:
    """Streaming Grunwald-Letnikov derivative with a fixed memory window."""

    def __init__(self, mu: float, h: float, window: int) -> None: ...
    def step(self, x: float) -> float: ...
    def reset(self) -> None: ...

class OustaloupFilter:
    """Oustaloup s^gamma on [w_b, w_h], Tustin-discretized (second-order sections)."""

    def __init__(self, gamma: float, w_b: float, w_h: float, n: int, ts: float) -> None: ...
    def step(self, u: float) -> float: ...
    def filter(self, u: Array) -> Array: ...
    def freq_response(self, w: float) -> complex: ...
    def freq_response_discrete(self, w: float) -> complex: ...
    def reset(self) -> None: ...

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
) -> tuple[dict[str, Array], dict[str, Any]]:
    """Closed-loop joint tracking (controller pid/pdmu/pfl, actuator torque/servo/dc)."""

class JointController:
    """One sampled pid or pdmu channel: error in, command out."""

    def __init__(
        self,
        controller_name: str,
        controller_json: str = "{}",
        ts: float = 1e-4,
        limit: float | None = None,
    ) -> None: ...
    def step(self, e: float) -> float: ...
    def reset(self) -> None: ...

# --- IPMC link model (flagellum-core `actuator::ipmc`) ---

class IpmcFilter:
    """Discrete IPMC link model: voltage samples in, deflection out."""

    def step(self, v: float) -> float: ...
    def filter(self, v: Array) -> Array: ...
    def freq_response(self, w: float) -> complex: ...
    def reset(self) -> None: ...

class IpmcLink:
    """IPMC link P(s) = s^-0.5 a0 / (b2 s^2 + b1 s + 1), Table 6.3's G_1 for link 1-3."""

    def __init__(
        self,
        link: int = 3,
        a0: float | None = None,
        b2: float | None = None,
        b1: float | None = None,
    ) -> None: ...
    @property
    def params(self) -> tuple[float, float, float]: ...
    def freq_response(self, w: float) -> complex: ...
    def discretize(
        self, ts: float = 1e-3, w_b: float = 1e-3, w_h: float = 1e3, n: int = 12
    ) -> IpmcFilter: ...
