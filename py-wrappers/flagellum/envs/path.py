"""The ``flagellum/PathFollowing-v0`` Gymnasium environment (one robot, stepped in Rust)."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _core
from ..config import ConfigLike
from ._config import path_config

INFO_KEYS: tuple[str, ...] = tuple(_core.path_info_keys())
_INT_KEYS = {"waypoint", "waypoints_reached", "elapsed_steps"}
_FAILURES = ("", "numerical")

#: The task fields PathFollowing accepts as keyword arguments, with their defaults.
PATH_DEFAULTS: dict[str, Any] = {
    k: v for k, v in json.loads(_core.path_default_config()).items() if k != "robot"
}


def _info(values: np.ndarray, message: str | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, v in zip(INFO_KEYS, values.tolist(), strict=True):
        if key in _INT_KEYS:
            out[key] = int(v)
        elif key == "success":
            out[key] = bool(v)
        elif key == "failure":
            out[key] = _FAILURES[int(v)]
        else:
            out[key] = float(v)
    if message:
        out["failure_message"] = message
    return out


class PathFollowingEnv(gym.Env):
    """Follow a seeded random waypoint path by setting the waveform (alpha_w, phi_t).

    ## Description

    The thesis's 6-link robot (six 0.1 m tail links and a 0.1 m head) in the test-platform
    fluid at rest (mu = 0.1 Pa s, rho = 964 kg/m^3), low Reynolds number, swims a random
    path of 4 segments (0.5-1.0 m each, turning by up to 45 deg, a new path every episode)
    from the origin. The joints follow the fractional travelling waveform exactly
    (prescribed shape, projection discretization); the agent sets, once per 0.5 s decision
    (a quarter of the 2 s beat), the waveform's fractional order alpha_w and the turning
    offset phi_t on the joint next to the head — exactly what the LOS baseline outputs.
    Waypoints switch by the thesis's Algorithm 1 (acceptance circle r_a = 0.1 m or the
    half-plane past the waypoint).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``alpha_w = (a[0] + 1) / 2`` in [0, 1] and
    ``phi_t = a[1] * phi_max`` (rad, phi_max = 0.8; phi_t > 0 turns counter-clockwise).

    ## Observation Space

    ``Box(low, high, (14,), float32)``; L is the body length (0.7 m), theta_bar the
    circular mean of the head angle over the decision times of the last beat, beta the
    current segment's direction, theta_LOS the LOS heading beta + atan(-e_w / Delta),
    Delta = 0.3 m:

    | index | observation | unit |
    | --- | --- | --- |
    | 0 | cross-track error e_w, positive left of the path | L |
    | 1 | along-track distance left on the segment | L |
    | 2, 3 | sin, cos of theta_bar - beta | - |
    | 4, 5 | sin, cos of theta_bar - theta_LOS | - |
    | 6, 7 | head displacement over the last decision / 0.5 s, along and across theta_bar | L/s |
    | 8 | rate of theta_bar over the last decision | rad/s |
    | 9 | current alpha_w | - |
    | 10 | current phi_t / phi_max | - |
    | 11, 12 | sin, cos of the next segment's direction relative to the current (0, 1 on the last) | - |
    | 13 | distance from the head to the current waypoint | L |

    ## Rewards

    ``progress_weight * ds / L - cross_track_weight * |e_w| / L - energy_weight * |P| dt
    + waypoint_bonus * (waypoint reached) - corridor_penalty * (corridor left)`` with ds the
    along-track progress on the segment current at the decision's start and P the joint
    power (W) at its end; defaults 1, 0.1, 0, 1, 10. ``info`` reports every term
    (``reward_progress``, ``reward_cross_track``, ``reward_energy``, ``reward_waypoint``,
    ``reward_corridor``).

    ## Starting State

    Head at the origin, heading uniform in [-0.1, 0.1] rad about +x (the first segment
    also starts at the origin along +x), body straight, beat phase 0. ``reset(seed=...)``
    makes the path and the start reproducible.

    ## Episode End

    * Termination: every waypoint reached (``info["success"]``), |e_w| > 0.5 m (the
      corridor), or a numerical failure (``info["failure"] = "numerical"``, never a NaN).
    * Truncation: 600 decisions (300 s) through the registry's ``TimeLimit``.

    ## Arguments

    ``gymnasium.make("flagellum/PathFollowing-v0", robot="six_link", robot_overrides=(),
    model=None, control_dt=0.5, path={"n_segments": 4, "min_length": 0.5, "max_length": 1.0,
    "max_turn": 0.785}, acceptance_radius=0.1, half_plane=True, lookahead=0.3, phi_max=0.8,
    corridor=0.5, progress_weight=1.0, cross_track_weight=0.1, energy_weight=0.0,
    waypoint_bonus=1.0, corridor_penalty=10.0, reset_noise_scale=0.1)``. The robot's
    waveform is made fractional with the projection discretization unless
    ``robot_overrides`` says otherwise (the shape must stay fractional). Bad values raise
    ``ValueError`` naming the field.

    ``info`` also holds ``x_position``, ``y_position`` (head, m), ``theta_head`` (rad),
    ``waypoint`` (index of the target), ``waypoints_reached``, ``cross_track``,
    ``along_track`` (m), ``joint_power``, ``dissipated_power`` (W) and ``elapsed_steps``.

    ## Version History

    * v0: initial version (no rendering; the vector entry point is Gymnasium's
      SyncVectorEnv, not yet a native batch).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(
        self,
        robot: ConfigLike = "six_link",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        render_mode: str | None = None,
        max_episode_steps: int | None = None,
        **task: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                f"invalid input `render_mode`: PathFollowing-v0 does not render yet, got {render_mode!r}"
            )
        config_json, self.config = path_config(
            robot, robot_overrides, model, max_episode_steps, **task
        )
        self._env = _core.PathEnv(config_json)
        lo, hi = _core.path_obs_bounds()
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.render_mode = None
        self._seeded = False

    @property
    def waypoints(self) -> np.ndarray:
        """The current episode's waypoints (m), shape (K+1, 2), the start first."""
        return np.asarray(self._env.waypoints(), dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode on a new random path; ``seed`` makes it reproducible."""
        super().reset(seed=seed)
        if seed is not None:
            native: int | None = int(seed) % 2**64
        elif not self._seeded:
            native = int(self.np_random.integers(0, 2**63))
        else:
            native = None
        self._seeded = True
        obs, info = self._env.reset(native)
        return obs, _info(info, None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One 0.5 s decision (the GIL is released while the robot swims)."""
        a = np.ascontiguousarray(action, dtype=np.float32).reshape(-1)
        obs, reward, terminated, truncated, info, msg = self._env.step(a)
        return obs, float(reward), bool(terminated), bool(truncated), _info(info, msg)
