"""The user-facing robot: build from a config, swim under a waveform or gait, step under torques."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .config import ConfigLike, apply_override, load_config, resolve_parameters, to_json

WAVE_SHAPES = ("harmonic", "linear", "quadratic", "fractional")


@dataclass(frozen=True)
class SwimResult:
    """A prescribed-shape run: ``summary`` (floats) and ``trajectory`` (numpy arrays).

    Summary keys: ``mean_speed`` (m/s, net head displacement over the measured periods
    divided by their duration), ``forward_speed`` (m/s along the mean heading, positive
    head first), ``net_displacement`` ([dx, dy] m), ``net_rotation`` (rad), ``period`` (s),
    ``periods_measured``, ``body_length`` (m), ``speed_body_lengths`` (1/s),
    ``mean_joint_power`` and ``mean_dissipated_power`` (W).

    Trajectory keys: ``time`` (S,), ``head_pose`` (S, 3: theta, x, y), ``head_velocity``
    (S, 3), ``link_pose`` (S, N, 3), ``alpha``, ``alphadot``, ``torque``, ``joint_power``
    (S, N-1) and ``dissipated_power`` (S,).
    """

    summary: dict[str, Any]
    trajectory: dict[str, np.ndarray]


#: Largest joint torque (N m) ``Robot.step`` and ``Robot.rollout`` take: the Swim task's
#: ``max_torque`` bound, a plausibility bound (issue 24: a torque of 1e300 was integrated).
MAX_JOINT_TORQUE = 1e3


def _torques(name: str, u: np.ndarray) -> np.ndarray:
    """``u`` if every value is finite with |value| <= :data:`MAX_JOINT_TORQUE`, else
    ``ValueError`` naming ``name`` and the bound."""
    bad = ~(np.abs(u) <= MAX_JOINT_TORQUE)
    if bad.any():
        value = u[bad].flat[0]
        raise ValueError(
            f"invalid input `{name}`: joint torques must be finite and within "
            f"[-1e3, 1e3] N m, got {value:.6g}"
        )
    return u


def _vector(name: str, x: Any, n: int | None = None) -> np.ndarray:
    """A 1-D float64 input, else ``ValueError`` naming it (not numpy's TypeError)."""
    try:
        a = np.asarray(x)
    except (ValueError, TypeError) as e:
        raise ValueError(f"invalid input `{name}`: expected a 1-D array of numbers ({e})") from None
    if a.dtype.kind not in "iuf":
        raise ValueError(f"invalid input `{name}`: expected real numbers, got dtype {a.dtype}")
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "a 1-D array"
        raise ValueError(f"invalid input `{name}`: expected shape {want}, got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


class Robot:
    """A simulated robot from a config (built-in name, file or dict) with overrides.

    >>> robot = Robot("six_link", overrides=["waveform.shape=fractional", "waveform.alpha_w=0.5"])
    >>> robot.swim(periods=3).summary["mean_speed"] > 0
    True
    """

    def __init__(
        self,
        config: ConfigLike = "six_link",
        overrides: Iterable[str] | Mapping[str, Any] = (),
    ) -> None:
        self.config: dict[str, Any] = load_config(config, overrides)
        self.links, self.joints = resolve_parameters(self.config)
        self.swimmer = _core.Swimmer(json.dumps(self.config))

    @property
    def n_links(self) -> int:
        """Number of links N, head included."""
        return self.swimmer.n_links

    @property
    def n_joints(self) -> int:
        """Number of joints N-1."""
        return self.swimmer.n_joints

    @property
    def body_length(self) -> float:
        """Total chain length (m)."""
        return self.swimmer.body_length

    def waveform(self, **overrides: Any) -> _core.Waveform:
        """The config's waveform with field overrides (e.g. ``shape="linear"``, ``alpha_w=0.2``),
        checked as the robot config's would be (``waveform.frequency`` in [1e-4, 1e3] Hz, the
        amplitude at most a body length; ``ValueError`` naming the field)."""
        params = dict(self.config["waveform"])
        for key, value in overrides.items():
            apply_override(params, key, value)
        # The robot's config with this waveform: its bounds (issue 24: frequency=1e9 swam
        # at 7.6e7 m/s, the overrides were never checked).
        robot = dict(self.config, waveform=params)
        _core.resolve_config(to_json(robot, _core.resolve_config))
        return _core.Waveform(
            to_json(params, None, "waveform"), np.asarray(self.links["length"], dtype=np.float64)
        )

    def gait(
        self, times: np.ndarray, angles: np.ndarray, period: float | None = None
    ) -> _core.Gait:
        """A periodic gait table: ``times`` (T,), ``angles`` (T, N-1) in rad."""
        try:
            a = np.asarray(angles)
        except (ValueError, TypeError) as e:
            raise ValueError(f"invalid input `gait.angles`: expected a 2-D array ({e})") from None
        if a.dtype.kind not in "iuf" or a.ndim != 2 or a.shape[1] != self.n_joints:
            raise ValueError(
                f"invalid input `gait.angles`: expected a real (T, {self.n_joints}) array, "
                f"got shape {a.shape} of dtype {a.dtype}"
            )
        if period is not None:
            if isinstance(period, (bool, np.bool_)) or not isinstance(
                period, (int, float, np.integer, np.floating)
            ):
                raise ValueError(f"invalid input `gait.period`: expected a number, got {period!r}")
            period = float(period)
        return _core.Gait(
            _vector("gait.times", times), np.ascontiguousarray(a, dtype=np.float64), period
        )

    def swim(
        self,
        reference: _core.Waveform | _core.Gait | None = None,
        periods: float = 6.0,
        transient_periods: float = 1.0,
        samples_per_period: int = 50,
        integrator: str = "rk4",
        dt: float | None = None,
    ) -> SwimResult:
        """Prescribed-shape swimming (ideal joint servos) under a waveform or gait."""
        n = samples_per_period
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            # -1 raised OverflowError from the binding (issue 24).
            raise ValueError(
                f"invalid input `samples_per_period`: must be an integer >= 1, got {n!r:.40}"
            )
        ref = reference if reference is not None else self.waveform()
        traj, summary = self.swimmer.run_prescribed(
            ref,
            periods=periods,
            transient_periods=transient_periods,
            samples_per_period=samples_per_period,
            integrator=integrator,
            dt=dt,
        )
        return SwimResult(summary=summary, trajectory=traj)

    def initial_state(
        self,
        theta_head: float = 0.0,
        q: tuple[float, float] = (0.0, 0.0),
        alpha: np.ndarray | None = None,
    ) -> np.ndarray:
        """Torque-driven state at rest: z = (theta_0..theta_{N-1}, q_x, q_y) [, zdot]."""
        a = None if alpha is None else np.ascontiguousarray(alpha, dtype=np.float64)
        return self.swimmer.initial_state(theta_head, q, a)

    def step(
        self,
        state: np.ndarray,
        torque: np.ndarray,
        n_steps: int = 1,
        dt: float | None = None,
        t: float = 0.0,
    ) -> np.ndarray:
        """Torque-driven dynamics: ``n_steps`` RK4 steps with the joint torques (N m) held."""
        return self.swimmer.step(
            _vector("state", state, self.swimmer.state_dim),
            _torques("torque", _vector("torque", torque, self.n_joints)),
            n_steps,
            dt,
            t,
        )

    def rollout(
        self, state: np.ndarray, torques: np.ndarray, substeps: int = 1, dt: float | None = None
    ) -> dict[str, np.ndarray]:
        """Torque-driven rollout: row k of ``torques`` (K, N-1) held for ``substeps`` RK4 steps.

        Returns ``time`` (K+1,), ``state`` (K+1, state_dim), ``joint_power`` (K, N-1) and
        ``dissipated_power`` (K,) (W, at each interval's start).
        """
        u = np.asarray(torques)
        if u.dtype.kind not in "iuf" or u.ndim != 2:
            raise ValueError(
                f"invalid input `torques`: expected a real (K, {self.n_joints}) array, "
                f"got shape {u.shape} of dtype {u.dtype}"
            )
        return self.swimmer.rollout(
            _vector("state", state, self.swimmer.state_dim),
            _torques("torques", np.ascontiguousarray(u, dtype=np.float64)),
            substeps,
            dt,
        )

    def link_positions(self, state: np.ndarray) -> np.ndarray:
        """Centres of mass (N, 2) in m of every link for a state."""
        return self.swimmer.link_positions(np.ascontiguousarray(state, dtype=np.float64))
