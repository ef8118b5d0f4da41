"""The native batch as a ``gymnasium.vector.VectorEnv`` (``gymnasium.make_vec``)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .. import _core
from ..config import ConfigLike
from ._config import link_radii, swim_config
from .render import draw_swimmer
from .swim import FAILURES, INFO_KEYS, observation_space

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
}


def default_threads() -> int:
    """Worker threads of a batch by default: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class NativeBatch:
    """The Rust batch with its numpy buffers (written in place by every call).

    Used by :class:`SwimVectorEnv` and the Stable-Baselines3 adapter. ``obs``,
    ``reward``, ``terminated``, ``truncated``, ``info`` (M x len(INFO_KEYS)),
    ``final_obs``, ``final_info`` and ``final_mask`` hold the last call's results.
    """

    def __init__(self, config_json: str, num_envs: int, threads: int, autoreset: str) -> None:
        self.native = _core.SwimBatch(config_json, int(num_envs), int(threads), autoreset)
        m, d = self.native.num_envs, self.native.obs_dim
        self.num_envs, self.obs_dim, self.action_dim = m, d, self.native.action_dim
        k = len(INFO_KEYS)
        self.obs = np.zeros((m, d), dtype=np.float32)
        self.reward = np.zeros(m, dtype=np.float64)
        self.terminated = np.zeros(m, dtype=np.bool_)
        self.truncated = np.zeros(m, dtype=np.bool_)
        self.info = np.zeros((m, k), dtype=np.float64)
        self.final_obs = np.zeros((m, d), dtype=np.float32)
        self.final_info = np.zeros((m, k), dtype=np.float64)
        self.final_mask = np.zeros(m, dtype=np.bool_)
        self._buffers = (
            self.obs,
            self.reward,
            self.terminated,
            self.truncated,
            self.info,
            self.final_obs,
            self.final_info,
            self.final_mask,
        )

    def reset(self, seeds: Sequence[int] | None) -> None:
        """Resets every env (``seeds``: one per env, or None to continue the streams)."""
        s = None if seeds is None else np.asarray([int(x) % 2**64 for x in seeds], dtype=np.uint64)
        self.native.reset(self._buffers, s)

    def step(self, actions: np.ndarray) -> None:
        """Steps every env (actions (M, action_dim) float32); the GIL is released."""
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, self.action_dim)
        self.native.step(a, self._buffers)


_FAILURE_NAMES = np.array(FAILURES, dtype=object)


def info_arrays(values: np.ndarray) -> dict[str, np.ndarray]:
    """Dict-of-arrays info (with Gymnasium's ``_key`` masks) from the native info matrix."""
    m = values.shape[0]
    cols = values.T.copy()
    masks = np.ones((len(INFO_KEYS), m), dtype=np.bool_)  # one allocation, a row per key
    out: dict[str, np.ndarray] = {}
    for j, key in enumerate(INFO_KEYS):
        col = cols[j]
        if key == "elapsed_steps":
            arr: np.ndarray = col.astype(np.int64)
        elif key == "obs_clipped":
            arr = col != 0.0
        elif key == "failure":
            arr = _FAILURE_NAMES[col.astype(np.intp)]
        else:
            arr = col
        out[key] = arr
        out[f"_{key}"] = masks[j]
    return out


class SwimVectorEnv(gym.vector.VectorEnv):
    """M ``flagellum/Swim-v0`` robots stepped together in Rust (``gymnasium.make_vec``).

    Same robots, observations, rewards and infos as :class:`flagellum.envs.SwimEnv`; all
    M step in one native call, in parallel on ``threads`` worker threads without the GIL,
    and reset themselves (``autoreset_mode``: ``AutoresetMode.NEXT_STEP``, the default, or
    ``SAME_STEP``, with ``final_obs``/``final_info`` in the infos). ``max_episode_steps``
    (1000 by default through the registry) is enforced in Rust. ``reset(seed=s)`` seeds env
    i with ``s + i`` (or give a list of M seeds), exactly like M single environments.
    With ``copy=True`` (default) every call returns fresh arrays; ``copy=False`` returns
    the native buffers, overwritten by the next call.
    """

    def __init__(
        self,
        num_envs: int = 1,
        robot: ConfigLike = "purcell",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        max_episode_steps: int | None = 1000,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        threads: int | None = None,
        copy: bool = True,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        **task: Any,
    ) -> None:
        mode = AutoresetMode(autoreset_mode)
        if mode not in _MODES:
            raise ValueError(
                f"invalid input `autoreset_mode`: must be NEXT_STEP or SAME_STEP, got {mode!r}"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"invalid input `render_mode`: must be None or 'rgb_array', got {render_mode!r}"
            )
        task["max_episode_steps"] = int(max_episode_steps or 0)
        config_json, robot_cfg = swim_config(robot, robot_overrides, model, **task)
        self.threads = default_threads() if threads is None else int(threads)
        self._batch = NativeBatch(config_json, num_envs, self.threads, _MODES[mode])
        self.num_envs = self._batch.num_envs
        self.config = robot_cfg
        self.metadata = {
            "autoreset_mode": mode,
            "render_modes": ["rgb_array"],
            "render_fps": 25,
        }
        self.render_mode = render_mode
        self.copy = bool(copy)
        self.single_observation_space = observation_space(robot_cfg["body"]["n_links"])
        self.single_action_space = spaces.Box(
            -1.0, 1.0, shape=(self._batch.action_dim,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._lengths = np.asarray(
            _core.SwimEnv(config_json).link_lengths
        )  # the per-env geometry is shared
        self._radii = np.asarray(link_radii(robot_cfg))
        self._size = (int(width), int(height))
        self._started = False

    @property
    def autoreset_mode(self) -> AutoresetMode:
        """When finished environments are reset."""
        return self.metadata["autoreset_mode"]

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self.copy else a

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every environment; an int ``seed`` seeds env i with ``seed + i``."""
        if seed is None:
            seeds = None
            if not self._started:
                rng = np.random.default_rng()
                seeds = [int(s) for s in rng.integers(0, 2**63, size=self.num_envs)]
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(int(seed))
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"invalid input `seed`: expected {self.num_envs} seeds, got {len(seeds)}"
                )
        self._batch.reset(seeds)
        self._started = True
        return self._out(self._batch.obs), info_arrays(self._batch.info)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every environment (actions (M, J) in [-1, 1]) with autoreset."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        b = self._batch
        b.step(np.asarray(actions, dtype=np.float32))
        infos = info_arrays(b.info)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and b.final_mask.any():
            idx = np.flatnonzero(b.final_mask)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in idx:
                final_obs[i] = b.final_obs[i].copy()
            final_info = info_arrays(b.final_info)
            for key in list(final_info):
                if key.startswith("_"):
                    final_info[key] = b.final_mask.copy()
            infos["final_obs"] = final_obs
            infos["_final_obs"] = b.final_mask.copy()
            infos["final_info"] = final_info
            infos["_final_info"] = b.final_mask.copy()
        return (
            self._out(b.obs),
            self._out(b.reward),
            self._out(b.terminated),
            self._out(b.truncated),
            infos,
        )

    def render(self) -> tuple[np.ndarray, ...] | None:
        """``rgb_array``: one top view per environment."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        w, h = self._size
        return tuple(
            draw_swimmer(self._batch.native.link_poses(i), self._lengths, self._radii, w, h)
            for i in range(self.num_envs)
        )

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the native batch is freed with the object."""
