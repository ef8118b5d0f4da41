"""The native batches as ``gymnasium.vector.VectorEnv`` objects (``gymnasium.make_vec``):
the layer every task shares (:class:`NativeBatch`, :class:`NativeVectorEnv`) and the
``Swim`` vector env (:class:`SwimVectorEnv`)."""

from __future__ import annotations

import os
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from .. import _core
from ..config import ConfigLike
from ._config import check_render_mode, link_radii, native_seed, swim_config
from ._info import FAILURES
from ._state import BatchSnapshot, rng_from_state, rng_state
from .render import draw_swimmer
from .swim import _BOOL_KEYS, _INT_KEYS, INFO_KEYS, observation_space

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
}

#: A native batch class (``_core.SwimBatch``, ``_core.PathBatch``) or a factory of one:
#: ``native(config_json, num_envs, threads, autoreset)``.
NativeFactory = Callable[[str, int, int, str], Any]


def default_threads() -> int:
    """Worker threads of a batch by default: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: Most worker threads a batch accepts: more than this many per usable core only adds overhead.
MAX_THREADS_PER_CORE = 4


def check_count(name: str, value: Any, lo: int, hi: int) -> int:
    """An integer argument (Python or numpy) in [lo, hi], else ``ValueError`` naming it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"invalid input `{name}`: expected an integer, got {value!r:.60}")
    if not lo <= value <= hi:
        raise ValueError(f"invalid input `{name}`: must be an integer in [{lo}, {hi}], got {value}")
    return int(value)


def check_actions(actions: Any, num_envs: int, action_dim: int) -> np.ndarray:
    """The actions of a batch step as a contiguous float32 (M, d) array.

    Accepts only shape (M, d) (or (M,) when d = 1) of a real numeric dtype (integer or
    float); a transposed (d, M) or flat (M*d,) array, strings, complex, boolean and object
    arrays raise ``ValueError`` rather than being silently reshaped or parsed."""
    a = np.asarray(actions)
    if a.dtype.kind not in "iuf":
        raise ValueError(
            f"invalid input `actions`: expected a real numeric array (integer or float), "
            f"got dtype {a.dtype}"
        )
    m, d = num_envs, action_dim
    if not (a.shape == (m, d) or (d == 1 and a.shape == (m,))):
        allowed = f"({m}, {d})" + (f" or ({m},)" if d == 1 else "")
        raise ValueError(f"invalid input `actions`: expected shape {allowed}, got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32).reshape(m, d)


class NativeBatch:
    """A Rust batch with its numpy buffers (written in place by every call).

    ``native`` is the native class (``_core.SwimBatch``, ``_core.PathBatch``) or a factory
    of one (:data:`NativeFactory`). Used by the vector envs and the Stable-Baselines3
    adapters. ``obs``, ``reward``, ``terminated``, ``truncated``, ``info`` (M x the native
    ``n_info``), ``final_obs``, ``final_info`` and ``final_mask`` hold the last call's
    results.
    """

    def __init__(
        self, native: NativeFactory, config_json: str, num_envs: int, threads: int, autoreset: str
    ) -> None:
        cap = MAX_THREADS_PER_CORE * default_threads()
        num_envs = check_count("num_envs", num_envs, 1, 1 << 20)
        threads = check_count("threads", threads, 1, cap)
        self.native = native(config_json, num_envs, threads, autoreset)
        self.threads = threads
        m, d = self.native.num_envs, self.native.obs_dim
        self.num_envs, self.obs_dim, self.action_dim = m, d, self.native.action_dim
        k = self.native.n_info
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
        s = None if seeds is None else np.asarray([native_seed(x) for x in seeds], dtype=np.uint64)
        self.native.reset(self._buffers, s)

    def step(self, actions: np.ndarray) -> None:
        """Steps every env (actions (M, action_dim) float32); the GIL is released."""
        self.native.step(check_actions(actions, self.num_envs, self.action_dim), self._buffers)


def typed_info_arrays(
    values: np.ndarray,
    keys: Sequence[str],
    int_keys: Collection[str],
    bool_keys: Collection[str],
    failures: Sequence[str],
) -> dict[str, np.ndarray]:
    """Dict-of-arrays info (with Gymnasium's ``_key`` masks) from a native info matrix
    (M x len(keys)), typed like a single env's info: ``int_keys`` int64, ``bool_keys``
    bool, ``failure`` the names ``failures[code]`` (object), every other key float64."""
    m = values.shape[0]
    cols = values.T.copy()
    masks = np.ones((len(keys), m), dtype=np.bool_)  # one allocation, a row per key
    names = np.array(failures, dtype=object)
    out: dict[str, np.ndarray] = {}
    for j, key in enumerate(keys):
        col = cols[j]
        if key in int_keys:
            arr: np.ndarray = col.astype(np.int64)
        elif key in bool_keys:
            arr = col != 0.0
        elif key == "failure":
            arr = names[col.astype(np.intp)]
        else:
            arr = col
        out[key] = arr
        out[f"_{key}"] = masks[j]
    return out


def tile_frames(frames: Sequence[np.ndarray], columns: int | None = None) -> np.ndarray:
    """One RGB frame with ``frames`` (equal (H, W, 3) uint8 images) in a grid of ``columns``
    (default ``ceil(sqrt(n))``), row by row from the first, unused cells black."""
    if len(frames) == 0:
        raise ValueError("invalid input `frames`: expected at least one frame")
    shape = np.shape(frames[0])
    if any(np.shape(f) != shape for f in frames):
        raise ValueError("invalid input `frames`: every frame must have the same shape")
    n = len(frames)
    cols = int(np.ceil(np.sqrt(n))) if columns is None else int(columns)
    if cols < 1:
        raise ValueError(f"invalid input `columns`: must be >= 1, got {columns}")
    cols = min(cols, n)
    rows = -(-n // cols)
    h, w = shape[0], shape[1]
    out = np.zeros((rows * h, cols * w, *shape[2:]), dtype=np.asarray(frames[0]).dtype)
    for k, f in enumerate(frames):
        r, c = divmod(k, cols)
        out[r * h : (r + 1) * h, c * w : (c + 1) * w] = f
    return out


def check_reset_options(options: Any, single_env_options: Collection[str] = ()) -> None:
    """Refuses reset options a native batch cannot honour, rather than ignoring them
    (issue 24): anything but None or an empty dict is a ``ValueError`` naming the key.
    ``single_env_options`` (``waypoints`` for the path tasks) are those a single env
    takes; a batch refuses them too, pointing at the config that gives every robot the
    same path, since its robots each draw their own."""
    if options is None:
        return
    if not isinstance(options, Mapping):
        raise ValueError(
            f"invalid input `options`: expected a dict or None, got {type(options).__name__}"
        )
    for key in options:
        if key in single_env_options:
            raise ValueError(
                f"invalid input `options.{key}`: a vector env cannot reset its robots with "
                f"`{key}` (each draws its own episode); give "
                f'path={{"waypoints": [...]}} to gym.make_vec for a fixed path, or use '
                "gym.make for one robot"
            )
        known = ", ".join(single_env_options) or "none"
        raise ValueError(
            f"invalid input `options.{str(key)[:40]}`: unknown reset option; known: {known}"
        )


def info_arrays(values: np.ndarray) -> dict[str, np.ndarray]:
    """Dict-of-arrays info of a ``Swim`` batch, typed like :class:`SwimEnv`'s info."""
    return typed_info_arrays(values, INFO_KEYS, _INT_KEYS, _BOOL_KEYS, FAILURES)


class NativeVectorEnv(BatchSnapshot, gym.vector.VectorEnv):
    """The Gymnasium layer every native batch shares: seeding, autoreset, infos, copies.

    A task's subclass builds its config and observation space, calls :meth:`_start`, and
    types the infos (:meth:`_info_arrays`). ``autoreset_mode`` is
    ``AutoresetMode.NEXT_STEP`` (default) or ``SAME_STEP`` (with ``final_obs`` and
    ``final_info`` in the infos); ``reset(seed=s)`` seeds env i with ``s + i`` (or give a
    list of M seeds), exactly like M single environments (with ``seed_stride=k``:
    ``s * k + i``, so batches reset with seeds s, s+1, ... get disjoint seeds when k >= M,
    as RLlib's env runners do: runner w resets with the config's seed + w); ``copy=True`` returns fresh
    arrays from every call, ``copy=False`` the native buffers, overwritten by the next.
    """

    def _start(
        self,
        native: NativeFactory,
        config_json: str,
        num_envs: int,
        threads: int | None,
        autoreset_mode: AutoresetMode | str,
        copy: bool,
        single_observation_space: spaces.Box,
        metadata: Mapping[str, Any],
    ) -> None:
        """Builds the batch, the spaces and the metadata (from the subclass's ``__init__``)."""
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in _MODES:
            raise ValueError(
                "invalid input `autoreset_mode`: must be AutoresetMode.NEXT_STEP or SAME_STEP "
                f"(or 'next_step', 'same_step'), got {str(autoreset_mode)[:60]!r}"
            )
        threads = default_threads() if threads is None else threads
        self._batch = NativeBatch(native, config_json, num_envs, threads, _MODES[mode])
        self.threads = self._batch.threads
        self.num_envs = self._batch.num_envs
        self.metadata = {"autoreset_mode": mode, **metadata}
        self.copy = bool(copy)
        self.single_observation_space = single_observation_space
        self.single_action_space = spaces.Box(
            -1.0, 1.0, shape=(self._batch.action_dim,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._started = False
        self.seed_stride = 1

    #: Reset options the task's single env takes (refused by the batch, with a hint).
    _single_env_options: tuple[str, ...] = ()

    def _set_seed_stride(self, seed_stride: int) -> None:
        if isinstance(seed_stride, bool) or not isinstance(seed_stride, (int, np.integer)):
            raise ValueError(f"invalid input `seed_stride`: must be an int, got {seed_stride!r}")
        if seed_stride < 1:
            raise ValueError(f"invalid input `seed_stride`: must be >= 1, got {seed_stride}")
        self.seed_stride = int(seed_stride)

    def _info_arrays(self, values: np.ndarray) -> dict[str, np.ndarray]:
        """The task's dict-of-arrays info from a native info matrix."""
        raise NotImplementedError

    @property
    def min_chunk(self) -> int:
        """Fewest robots a worker thread steps at once: a batch of at most this many
        steps in the calling thread whatever ``threads`` says (8 for ``Swim``, 1 for the
        path tasks)."""
        return int(self._batch.native.min_chunk)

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
        """Resets every environment; an int ``seed`` seeds env i with
        ``seed * seed_stride + i`` (``seed + i`` by default). ``options`` must be None or
        empty: a native batch takes no reset options (:func:`check_reset_options`)."""
        check_reset_options(options, self._single_env_options)
        if seed is None:
            seeds = None
            if not self._started:
                rng = np.random.default_rng()
                seeds = [int(s) for s in rng.integers(0, 2**63, size=self.num_envs)]
        elif isinstance(seed, (int, np.integer)):
            base = int(seed) * self.seed_stride
            seeds = [base + i for i in range(self.num_envs)]
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(int(seed))
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"invalid input `seed`: expected {self.num_envs} seeds, got {len(seeds)}"
                )
        self._batch.reset(seeds)
        self._started = True
        return self._out(self._batch.obs), self._info_arrays(self._batch.info)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every environment (actions (M, action_dim) in [-1, 1]) with autoreset."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        b = self._batch
        b.step(actions)
        infos: dict[str, Any] = self._info_arrays(b.info)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and b.final_mask.any():
            idx = np.flatnonzero(b.final_mask)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in idx:
                final_obs[i] = b.final_obs[i].copy()
            final_info = self._info_arrays(b.final_info)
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

    def _python_state(self) -> dict[str, Any]:
        return {"np_random": rng_state(self._np_random), "np_random_seed": self._np_random_seed}

    def _restore_python_state(self, state: dict[str, Any]) -> None:
        self._np_random = rng_from_state(state["np_random"])
        self._np_random_seed = state["np_random_seed"]

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the native batch is freed with the object."""


class SwimVectorEnv(NativeVectorEnv):
    """M ``flagellum/Swim-v0`` robots stepped together in Rust (``gymnasium.make_vec``).

    Same robots, observations, rewards and infos as :class:`flagellum.envs.SwimEnv`; all
    M step in one native call, in parallel on ``threads`` worker threads without the GIL,
    and reset themselves (``autoreset_mode``: ``AutoresetMode.NEXT_STEP``, the default, or
    ``SAME_STEP``, with ``final_obs``/``final_info`` in the infos). ``max_episode_steps``
    (1000 by default through the registry) is enforced in Rust. ``reset(seed=s)`` seeds env
    i with ``s + i`` (or give a list of M seeds), exactly like M single environments.
    With ``copy=True`` (default) every call returns fresh arrays; ``copy=False`` returns
    the native buffers, overwritten by the next call.

    ``threads`` (default: the cores this process may use) and small batches: a ``Swim``
    step is tens of microseconds, so the robots are split into tasks of at least 8
    (``min_chunk``); a batch of 8 or fewer steps in the calling thread whatever
    ``threads`` says, and at most ``num_envs // 8`` threads are busy (16 envs keep two
    cores busy; the benchmarks use 256-1024).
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
        seed_stride: int = 1,
        **task: Any,
    ) -> None:
        check_render_mode(render_mode, ["rgb_array"])
        task["max_episode_steps"] = int(max_episode_steps or 0)
        config_json, robot_cfg = swim_config(robot, robot_overrides, model, **task)
        self._start(
            _core.SwimBatch,
            config_json,
            num_envs,
            threads,
            autoreset_mode,
            copy,
            observation_space(robot_cfg["body"]["n_links"]),
            {"render_modes": ["rgb_array"], "render_fps": 25},
        )
        self._set_seed_stride(seed_stride)
        self.config = robot_cfg
        self.render_mode = render_mode
        self._lengths = np.asarray(
            _core.SwimEnv(config_json).link_lengths
        )  # the per-env geometry is shared
        self._radii = np.asarray(link_radii(robot_cfg))
        self._size = (int(width), int(height))

    def _info_arrays(self, values: np.ndarray) -> dict[str, np.ndarray]:
        return info_arrays(values)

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

    def render_tiled(self, columns: int | None = None) -> np.ndarray | None:
        """``rgb_array``: every env's view in one frame (:func:`tile_frames`)."""
        frames = self.render()
        return None if frames is None else tile_frames(frames, columns)
