"""The native batches as Stable-Baselines3 ``VecEnv`` adapters (PPO, SAC, ... train on them
directly): :class:`SwimSB3VecEnv`, :class:`PathFollowingSB3VecEnv` and
:class:`VesselNavigationSB3VecEnv`.

SB3's conventions: ``reset()`` returns only the observations; a finished environment
is reset in the same step, its last observation is in ``infos[i]["terminal_observation"]``
and ``infos[i]["TimeLimit.truncated"]`` says the time limit (not a termination) ended
it; rewards are float32, ``dones`` bool.

``get_attr``, ``set_attr`` and ``env_method`` reach the environments: env i is an
:class:`EnvView` (its own link poses, and for the path tasks its waypoints; attributes set
with ``set_attr`` are kept per env), which falls back to the attributes every env of the
batch shares (spaces, ``config``, ``render_mode``).

Threads: ``threads`` (the batch's workers) defaults to the usable cores; building an adapter lowers torch's intra-op threads, if torch is loaded, to what
leaves the batch's workers their cores (:func:`flagellum.threads.fit_torch_to`: one
thread on a 2-core machine), because torch's spinning OpenMP workers and the batch's
rayon workers on the same cores slow training by up to ten times (docs/agents.md).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from .. import _core
from ..config import ConfigLike
from ..threads import fit_torch_to
from ._config import path_config, swim_config
from ._state import BatchSnapshot
from .path import info_dict as path_info
from .path import observation_space as path_observation_space
from .swim import info_dict, observation_space
from .vector import NativeBatch, NativeFactory, check_reset_options, default_threads


class EnvView:
    """Environment ``index`` of a native batch, as ``get_attr``/``set_attr``/``env_method``
    see it: its own state from Rust (:meth:`link_poses`), attributes set on it with
    ``set_attr``, then the attributes the batch's environments share (looked up on the
    adapter: ``observation_space``, ``action_space``, ``config``, ``render_mode``, ...)."""

    def __init__(self, owner: NativeSB3VecEnv, index: int) -> None:
        self._owner = owner
        self.index = int(index)

    def link_poses(self) -> np.ndarray:
        """The links' (theta rad, x m, y m), shape (N, 3), the tail tip first."""
        return np.asarray(self._owner._batch.native.link_poses(self.index), dtype=np.float64)

    def __getattr__(self, name: str) -> Any:
        # Only called for names not found on the view: the batch's shared attributes.
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._owner, name)


class PathEnvView(EnvView):
    """Environment ``index`` of a path-task batch (see :class:`EnvView`)."""

    @property
    def waypoints(self) -> np.ndarray:
        """The current episode's waypoints (m), shape (K+1, 2), the start first."""
        return np.asarray(self._owner._batch.native.waypoints(self.index), dtype=np.float64)

    @property
    def body_length(self) -> float:
        """Total chain length L (m)."""
        return float(self._owner._batch.native.body_length)


#: What ``step_wait`` puts in the infos: every env's info dict, or only finished envs'.
INFO_MODES = ("all", "final")


class NativeSB3VecEnv(BatchSnapshot, VecEnv):
    """A native batch (same-step autoreset) seen by SB3 as a ``VecEnv``; the layer the
    tasks' adapters share. ``info_dict(values)`` turns one env's native info row into
    the single env's ``info`` dict.

    ``infos="all"`` (default) builds every env's info dict every step; ``infos="final"``
    builds only those of the envs whose episode ended in the step (with
    ``terminal_observation`` and ``TimeLimit.truncated``) and leaves an empty dict for the
    others: all that SB3's algorithms, ``VecMonitor``, ``EvalCallback`` and
    ``evaluate_policy`` read, at a fraction of the cost (``flagellum train`` uses it;
    building a path task's dict costs about a third of a decision).
    """

    _view_class: ClassVar[type[EnvView]] = EnvView

    def __init__(
        self,
        native: NativeFactory,
        config_json: str,
        num_envs: int,
        threads: int | None,
        observation_space: spaces.Box,
        info_dict: Callable[[np.ndarray], dict[str, Any]],
        infos: str = "all",
    ) -> None:
        if infos not in INFO_MODES:
            raise ValueError(f"invalid input `infos`: must be one of {INFO_MODES}, got {infos!r}")
        self.infos = infos
        self.render_mode = None
        self._views: list[EnvView] = []
        self._info_dict = info_dict
        threads = default_threads() if threads is None else threads
        self._batch = NativeBatch(native, config_json, num_envs, threads, "same_step")
        fit_torch_to(self._batch.threads)
        act_space = spaces.Box(-1.0, 1.0, shape=(self._batch.action_dim,), dtype=np.float32)
        super().__init__(self._batch.num_envs, observation_space, act_space)
        self._views = [self._view_class(self, i) for i in range(self.num_envs)]
        self._actions: np.ndarray | None = None
        self._started = False

    #: Reset options the task's single env takes (refused by the batch, with a hint).
    _single_env_options: ClassVar[tuple[str, ...]] = ()

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """SB3's reset options: a native batch takes none, so anything but None or empty
        dicts is a ``ValueError`` naming the key, here rather than ignored at reset."""
        for o in options if isinstance(options, list) else [options]:
            check_reset_options(o, self._single_env_options)
        super().set_options(options)

    def reset(self) -> VecEnvObs:
        """Resets every environment with the seeds given to :meth:`seed` (then forgets them);
        reset options are refused (:meth:`set_options`)."""
        for o in self._options:
            check_reset_options(o, self._single_env_options)
        seeds = None
        if any(s is not None for s in self._seeds):
            seeds = [int(s) if s is not None else i for i, s in enumerate(self._seeds)]
        elif not self._started:
            seeds = [
                int(s) for s in np.random.default_rng().integers(0, 2**63, self._batch.num_envs)
            ]
        self._batch.reset(seeds)
        self._started = True
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [self._info_dict(row) for row in self._batch.info]
        return self._batch.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        """Stores the actions (M, action_dim) for :meth:`step_wait`."""
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self) -> VecEnvStepReturn:
        """Steps every environment in Rust, resetting finished ones in the same step."""
        if self._actions is None:
            raise RuntimeError("step_async must be called before step_wait")
        if not self._started:
            raise RuntimeError("call reset() before step()")
        b = self._batch
        b.step(self._actions)
        self._actions = None
        dones = b.terminated | b.truncated
        if self.infos == "all":
            infos = [self._info_dict(row) for row in b.info]
        else:
            infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(b.final_mask):
            info = self._info_dict(b.final_info[i])
            info["terminal_observation"] = b.final_obs[i].copy()
            info["TimeLimit.truncated"] = bool(b.truncated[i] and not b.terminated[i])
            self.reset_infos[i] = infos[i] if self.infos == "all" else self._info_dict(b.info[i])
            infos[i] = info
        return b.obs.copy(), b.reward.astype(np.float32), dones, infos

    def _python_state(self) -> dict[str, Any]:
        return {"reset_infos": [dict(i) for i in self.reset_infos]}

    def _restore_python_state(self, state: dict[str, Any]) -> None:
        self.reset_infos = [dict(i) for i in state["reset_infos"]]
        self._actions = None

    def close(self) -> None:
        """Nothing to release: the native batch is freed with the object."""

    def _selected(self, indices: VecEnvIndices) -> list[EnvView]:
        if not self._views:  # SB3's VecEnv.__init__ asks for render_mode before they exist
            return [EnvView(self, i) for i in self._get_indices(indices)]
        return [self._views[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute ``attr_name`` of each selected environment (an :class:`EnvView`)."""
        return [getattr(view, attr_name) for view in self._selected(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Sets ``attr_name`` on each selected environment's :class:`EnvView` (kept per
        env; it does not reach the Rust state, and read-only ones such as ``waypoints``
        raise ``AttributeError``)."""
        for view in self._selected(indices):
            setattr(view, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Calls method ``method_name`` of each selected environment (an :class:`EnvView`),
        e.g. ``env_method("link_poses", indices=[0, 2])``."""
        return [
            getattr(view, method_name)(*method_args, **kwargs) for view in self._selected(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """No environment is wrapped by a gymnasium wrapper."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering through the SB3 adapter (use the Gymnasium envs)."""
        return [None for _ in range(self.num_envs)]


class SwimSB3VecEnv(NativeSB3VecEnv):
    """M ``Swim`` robots stepped together in Rust, seen by SB3 as a ``VecEnv``.

    Takes the keyword arguments of :class:`flagellum.envs.SwimEnv` plus ``num_envs``,
    ``max_episode_steps`` (default 1000, enforced in Rust), ``threads`` and ``infos``.
    """

    def __init__(
        self,
        num_envs: int = 1,
        robot: ConfigLike = "purcell",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        max_episode_steps: int | None = 1000,
        threads: int | None = None,
        infos: str = "all",
        **task: Any,
    ) -> None:
        task["max_episode_steps"] = int(max_episode_steps or 0)
        config_json, robot_cfg = swim_config(robot, robot_overrides, model, **task)
        self.config = robot_cfg
        obs_space = observation_space(robot_cfg["body"]["n_links"])
        super().__init__(
            _core.SwimBatch, config_json, num_envs, threads, obs_space, info_dict, infos
        )


class PathFollowingSB3VecEnv(NativeSB3VecEnv):
    """M ``PathFollowing`` robots stepped together in Rust, seen by SB3 as a ``VecEnv``.

    Takes the keyword arguments of :class:`flagellum.envs.PathFollowingEnv` plus
    ``num_envs``, ``max_episode_steps`` (default 600, enforced in Rust), ``threads`` and
    ``infos`` (:class:`NativeSB3VecEnv`).
    Infos are the single env's (without ``failure_message``).
    """

    _task: ClassVar[str] = "path_following"
    _view_class: ClassVar[type[EnvView]] = PathEnvView
    _single_env_options: ClassVar[tuple[str, ...]] = ("waypoints",)

    def __init__(
        self,
        num_envs: int = 1,
        robot: ConfigLike = "six_link",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        max_episode_steps: int | None = 600,
        threads: int | None = None,
        infos: str = "all",
        **fields: Any,
    ) -> None:
        config_json, robot_cfg = path_config(
            robot, robot_overrides, model, max_episode_steps, task=self._task, **fields
        )
        self.config = robot_cfg
        n_joints = int(robot_cfg["body"]["n_links"]) - 1
        obs_space = path_observation_space(n_joints, self._task == "vessel_navigation")
        super().__init__(
            functools.partial(_core.PathBatch, task=self._task),
            config_json,
            num_envs,
            threads,
            obs_space,
            _path_info_dict,
            infos,
        )


def _path_info_dict(values: np.ndarray) -> dict[str, Any]:
    return path_info(values, None)


class VesselNavigationSB3VecEnv(PathFollowingSB3VecEnv):
    """M ``VesselNavigation`` robots stepped together in Rust, seen by SB3 as a ``VecEnv``
    (the keyword arguments of :class:`flagellum.envs.VesselNavigationEnv`, plus those of
    :class:`PathFollowingSB3VecEnv`)."""

    _task: ClassVar[str] = "vessel_navigation"
