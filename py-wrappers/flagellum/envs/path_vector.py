"""The native batch of the path tasks as ``gymnasium.vector.VectorEnv``s
(``gymnasium.make_vec("flagellum/PathFollowing-v1", num_envs=M)`` and
``gymnasium.make_vec("flagellum/VesselNavigation-v1", num_envs=M)``)."""

from __future__ import annotations

import functools
import json
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from .. import _core
from ..config import ConfigLike
from ._config import check_render_mode, link_radii, path_config
from ._info import FAILURES
from .path import BOOL_KEYS, INFO_KEYS, INT_KEYS, _link_lengths, observation_space
from .render_path import NavigationRenderer
from .vector import NativeVectorEnv, tile_frames, typed_info_arrays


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
    a list of M seeds), exactly like M single environments (``seed_stride=k``: ``s * k + i``,
    see :class:`~flagellum.envs.vector.NativeVectorEnv`). ``copy=True`` (default) returns
    fresh arrays from every call, ``copy=False`` the native buffers, overwritten by the next.
    Infos are dicts of arrays with Gymnasium's ``_key`` masks; the single env's
    ``failure_message`` text is not carried (``info["failure"]`` still says "numerical").
    ``reset`` takes no ``options``: ``options={"waypoints": ...}`` (a single env's) and
    unknown keys are a ``ValueError``; give ``path={"waypoints": [...]}`` for a fixed path.

    ``render_mode="rgb_array"``: :meth:`render` returns one top view per environment (a
    tuple, Gymnasium's vector contract, which ``gymnasium.wrappers.vector.HumanRendering``
    tiles on screen) and :meth:`render_tiled` one frame with every view in a grid; each
    view is the single env's (``width`` x ``height``, with the head's trail of its
    episode). Rendering reads every robot's pose after each step, so leave it off when
    training.

    ``threads``: every robot is a task of its own (a decision is ~5 ms of CPU, far more
    than a worker's wake-up), so ``threads=2`` keeps two cores busy from two envs on.
    """

    _task: ClassVar[str] = "path_following"
    _single_env_options: tuple[str, ...] = ("waypoints",)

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
        width: int = 640,
        height: int = 480,
        seed_stride: int = 1,
        **fields: Any,
    ) -> None:
        check_render_mode(render_mode, ["rgb_array"])
        config_json, robot_cfg = path_config(
            robot, robot_overrides, model, max_episode_steps, task=self._task, **fields
        )
        n_joints = int(robot_cfg["body"]["n_links"]) - 1
        self._start(
            functools.partial(_core.PathBatch, task=self._task),
            config_json,
            num_envs,
            threads,
            autoreset_mode,
            copy,
            observation_space(n_joints, self._task == "vessel_navigation"),
            {"render_modes": ["rgb_array"]},
        )
        self._set_seed_stride(seed_stride)
        self.config = robot_cfg
        self.render_mode = render_mode
        self._renderers: list[NavigationRenderer] = []
        if render_mode is not None:
            self._start_rendering(config_json, robot_cfg, int(width), int(height))

    def _start_rendering(
        self, config_json: str, robot_cfg: Mapping[str, Any], width: int, height: int
    ) -> None:
        """The drawing state of every env; the scene (vessel, flow, acceptance radius) is
        read once from one single env of the same config."""
        one = _core.PathEnv(config_json, self._task)
        cfg = json.loads(one.config_json())
        vessel = one.vessel()
        self._vessel = (
            None
            if vessel is None
            else (np.asarray(vessel[0]), np.asarray(vessel[1]), float(vessel[2]))
        )
        self._peak_flow = float(one.peak_flow_speed)
        self._acceptance = float(cfg["acceptance_radius"])
        self.metadata["render_fps"] = max(1, round(1.0 / float(cfg["control_dt"])))
        lengths = np.asarray(_link_lengths(robot_cfg))
        radii = np.asarray(link_radii(robot_cfg))
        self._renderers = [
            NavigationRenderer(lengths, radii, width, height) for _ in range(self.num_envs)
        ]

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every environment (see :class:`NativeVectorEnv`)."""
        out = super().reset(**kwargs)
        for i, r in enumerate(self._renderers):
            r.reset(self.link_poses(i), self.waypoints(i), self._acceptance, self._vessel)
        return out

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Steps every environment (see :class:`NativeVectorEnv`)."""
        out = super().step(actions)
        if self._renderers:
            steps = self._batch.info[:, INFO_KEYS.index("elapsed_steps")]
            for i, r in enumerate(self._renderers):
                poses = self.link_poses(i)
                if steps[i] == 0:  # autoreset: a new episode, a new path
                    r.reset(poses, self.waypoints(i), self._acceptance, self._vessel)
                else:
                    r.record(poses)
        return out

    def link_poses(self, i: int) -> np.ndarray:
        """Environment ``i``'s links (theta rad, x m, y m), shape (N, 3), the tail tip first."""
        return np.asarray(self._batch.native.link_poses(int(i)), dtype=np.float64)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """``rgb_array``: one top view per environment (robot, path, waypoints, walls, flow)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if not self._started:
            raise RuntimeError("call reset() before render()")
        info = self._batch.info
        waypoint = info[:, INFO_KEYS.index("waypoint")]
        flow = info[:, INFO_KEYS.index("flow_speed")]
        phase = info[:, INFO_KEYS.index("cardiac_phase")]
        frames = []
        for i, r in enumerate(self._renderers):
            f = None if self._vessel is None else (float(flow[i]), max(self._peak_flow, 1e-12))
            p = None if self._vessel is None else float(phase[i])
            frames.append(r.frame(self.link_poses(i), int(waypoint[i]), f, p))
        return tuple(frames)

    def render_tiled(self, columns: int | None = None) -> np.ndarray | None:
        """``rgb_array``: every env's view in one frame (:func:`~flagellum.envs.vector.
        tile_frames`: ``columns`` wide, default ceil(sqrt(num_envs)), env 0 top left)."""
        frames = self.render()
        return None if frames is None else tile_frames(frames, columns)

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
    """M ``flagellum/VesselNavigation-v1`` robots stepped together in Rust
    (``gymnasium.make_vec``); see :class:`PathFollowingVectorEnv` for the batch semantics
    and :class:`flagellum.envs.VesselNavigationEnv` for the task. The flow table is computed
    once and shared by the M robots."""

    _task: ClassVar[str] = "vessel_navigation"
