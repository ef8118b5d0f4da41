"""The native batch of the path tasks as ``gymnasium.vector.VectorEnv``s
(``gymnasium.make_vec("flagellum/PathFollowing-v1", num_envs=M)`` and
``gymnasium.make_vec("flagellum/VesselNavigation-v0", num_envs=M)``)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode

from .. import _core
from ..config import ConfigLike
from ._config import path_config
from ._info import FAILURES
from .path import BOOL_KEYS, INFO_KEYS, INT_KEYS, observation_space
from .vector import NativeVectorEnv, typed_info_arrays


def path_info_arrays(values: np.ndarray) -> dict[str, np.ndarray]:
    """Dict-of-arrays info of a path-task batch, typed like the single env's info (ints,
    flags, failure names)."""
    return typed_info_arrays(values, INFO_KEYS, INT_KEYS, BOOL_KEYS, FAILURES)


class PathFollowingVectorEnv(NativeVectorEnv):
    """M ``flagellum/PathFollowing-v1`` robots stepped together in Rust (``gymnasium.make_vec``).

    Same robots, paths, observations, rewards and infos as
    :class:`flagellum.envs.PathFollowingEnv` (which documents them); all M step in one
    native call, in parallel on ``threads`` worker threads (default: the cores this process
    may use) without the GIL, and reset themselves in Rust (``autoreset_mode``:
    ``AutoresetMode.NEXT_STEP``, the default, or ``SAME_STEP`` with ``final_obs`` and
    ``final_info`` in the infos). ``max_episode_steps`` (600 decisions by default through
    the registry) is enforced in Rust. ``reset(seed=s)`` seeds env i with ``s + i`` (or give
    a list of M seeds), exactly like M single environments. ``copy=True`` (default) returns
    fresh arrays from every call, ``copy=False`` the native buffers, overwritten by the next.
    Infos are dicts of arrays with Gymnasium's ``_key`` masks; the single env's
    ``failure_message`` text is not carried (``info["failure"]`` still says "numerical").
    No rendering (render single envs).
    """

    _scene: ClassVar[str] = "path_following"

    def __init__(
        self,
        num_envs: int = 1,
        robot: ConfigLike = "six_link",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        max_episode_steps: int | None = 600,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        threads: int | None = None,
        copy: bool = True,
        render_mode: str | None = None,
        **task: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(
                "invalid input `render_mode`: the path-task vector envs do not render, "
                f"got {render_mode!r}"
            )
        config_json, robot_cfg = path_config(
            robot, robot_overrides, model, max_episode_steps, scene=self._scene, **task
        )
        n_joints = int(robot_cfg["body"]["n_links"]) - 1
        self._start(
            _core.PathBatch,
            config_json,
            num_envs,
            threads,
            autoreset_mode,
            copy,
            observation_space(n_joints, self._scene == "vessel_navigation"),
            {"render_modes": []},
        )
        self.config = robot_cfg
        self.render_mode = None

    def _info_arrays(self, values: np.ndarray) -> dict[str, np.ndarray]:
        return path_info_arrays(values)

    @property
    def body_length(self) -> float:
        """Total chain length L (m) of the robots."""
        return float(self._batch.native.body_length)

    def waypoints(self, i: int) -> np.ndarray:
        """Environment ``i``'s current waypoints (m), shape (K+1, 2), the start first."""
        return np.asarray(self._batch.native.waypoints(int(i)), dtype=np.float64)


class VesselNavigationVectorEnv(PathFollowingVectorEnv):
    """M ``flagellum/VesselNavigation-v0`` robots stepped together in Rust
    (``gymnasium.make_vec``); see :class:`PathFollowingVectorEnv` for the batch semantics
    and :class:`flagellum.envs.VesselNavigationEnv` for the task. The flow table is computed
    once and shared by the M robots."""

    _scene: ClassVar[str] = "vessel_navigation"
