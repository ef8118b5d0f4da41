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

def similarity_scales(
    physiological_json: str, radius: float, viscosity: float, density: float
) -> dict[str, float]: ...

class FlowField:
    def __init__(self, flow_json: str, viscosity: float, density: float) -> None: ...
    def sample(self, points: Array, t: float) -> dict[str, Array]: ...
    def flow_rate(self, t: float) -> tuple[float, float]: ...
