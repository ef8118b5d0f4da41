"""The ``flagellum/Swim-v0`` Gymnasium environment (one robot, stepped in Rust)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _core
from ..config import ConfigLike
from ._config import check_action, check_render_mode, episode_seed, link_radii, swim_config
from ._config import native_seed as check_seed
from ._docs import obs_doc_table
from ._info import InfoSchema
from ._state import EnvSnapshot
from .render import FrameOutput, draw_swimmer

#: The typed info record of Swim (names and types from the core).
INFO = InfoSchema("swim")
INFO_KEYS: tuple[str, ...] = INFO.keys
_INT_KEYS = INFO.int_keys
_BOOL_KEYS = INFO.bool_keys


def info_dict(values: np.ndarray, message: str | None = None) -> dict[str, Any]:
    """The ``info`` dict of one environment from the native info values."""
    return INFO.dict(values, message)


def observation_space(n_links: int) -> spaces.Box:
    """The observation space of an ``n_links`` robot (float32, see :class:`SwimEnv`)."""
    lo, hi = _core.swim_obs_bounds(n_links)
    return spaces.Box(lo, hi, dtype=np.float32)


class SwimEnv(EnvSnapshot, FrameOutput, gym.Env):
    __doc__ = (
        """Swim as fast as possible along +x by joint torques, like MuJoCo's ``Swimmer-v5``.

    ## Description

    A planar chain of N rigid links (default: Purcell's 3-link swimmer, three 0.1 m
    links, drag ratio 2) in a viscous fluid at rest (mu = 0.1 Pa s), simulated in Rust
    with resistive force theory (low Reynolds number) or with inertia and added mass
    (``model="medium_re"``). The agent sets the joint torques; the goal is to swim along
    +x as fast as possible. As in Swimmer-v5, one decision is held for 0.04 s, integrated
    as 4 RK4 steps of 0.01 s, and every joint has a stop at +-100 deg (a one-sided spring
    of stiffness 10 ``max_torque`` per rad).

    ## Action Space

    ``Box(-1, 1, (N-1,), float32)``: the torque at joint k (k = 0 joins the tail tip link
    and the next one; k = N-2 the head) as a fraction of ``max_torque`` (N m). Values
    outside [-1, 1] are clipped.

    ## Observation Space

    ``Box(low, high, (2N+3,), float32)``, for N links and J = N-1 joints, L the body length:

"""
        + obs_doc_table("swim")
        + """

    Velocities are instantaneous at the end of the decision (at low Re: under the torque
    that was acting). Values are clipped to the bounds (``info["obs_clipped"]``; the tests
    show it does not happen with the default robots).

    ## Rewards

    ``reward = forward_reward_weight * x_velocity - ctrl_cost_weight * sum(a^2)`` with
    ``x_velocity`` the head's mean velocity along x over the decision in body lengths per
    second, ``(x_head(t + dt) - x_head(t)) / (L dt)`` (Swimmer-v5 uses its front body, the
    same choice) and ``a`` the clipped action. Defaults 1 and 1e-4 (Swimmer-v5).

    ## Starting State

    Head at the origin heading along +x, the chain straight behind it, then uniform noise
    in [-c, c] on the head angle and every joint angle (rad), on the head position (body
    lengths) and, at medium Re, on the velocities (rad/s, body lengths/s), with
    c = ``reset_noise_scale`` = 0.1. ``reset(seed=...)`` makes it reproducible.

    ## Episode End

    * Termination: a numerical failure (non-finite or diverged state). The observation is
      that of the last good state, the reward 0, and ``info["failure"] = "numerical"`` with
      ``info["failure_message"]`` saying what failed. A NaN never reaches the agent.
    * Truncation: 1000 decisions (40 s) by default (``max_episode_steps``).

    ## Arguments

    ``gymnasium.make("flagellum/Swim-v0", robot="purcell", robot_overrides=(), model=None,
    control_dt=0.04, frame_skip=4, max_torque=1e-3, joint_limit=1.745, joint_limit_stiffness=None,
    forward_reward_weight=1.0, ctrl_cost_weight=1e-4, reset_noise_scale=0.1, render_mode=None,
    width=480, height=480)``: ``robot`` is a built-in config name (``purcell``, ``six_link``,
    ``ipmc_3link``, whose ``max_torque`` default is 1e-7), a ``.toml``/``.json`` file or a
    dict, ``robot_overrides`` dotted ``key=value`` strings or a mapping
    (``{"body.n_links": 5}``), ``model`` ``"low_re"`` or ``"medium_re"``. Every value is validated; a bad one raises ``ValueError`` naming it.
    ``render_mode`` is ``"rgb_array"`` (a top view, ``width`` x ``height``) or ``"human"``
    (a matplotlib window).

    ``info`` holds ``x_position``, ``y_position`` (head, m), ``distance_from_origin`` (m),
    ``x_velocity``, ``y_velocity`` (body lengths/s), ``reward_forward``, ``reward_ctrl``
    (the two reward terms), ``elapsed_steps``, ``obs_clipped`` and ``failure``.

    ## Version History

    * v0: initial version.
    """
    )

    # Not a ClassVar: gymnasium.Env declares `metadata` an instance attribute, and __init__
    # gives each instance its own copy with the config's render_fps (gymnasium.make reads the
    # class's render_modes).
    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 25}  # noqa: RUF012

    def __init__(
        self,
        robot: ConfigLike = "purcell",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        max_episode_steps: int | None = None,
        **task: Any,
    ) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        # The registry's TimeLimit wrapper truncates; the native limit is for direct use.
        task["max_episode_steps"] = int(max_episode_steps or 0)
        config_json, robot_cfg = swim_config(robot, robot_overrides, model, **task)
        self._env = _core.SwimEnv(config_json)
        self.config = robot_cfg
        n = self._env.n_links
        self.observation_space = observation_space(n)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._env.action_dim,), dtype=np.float32)
        control_dt = float(task.get("control_dt") or 0.04)
        self.metadata = dict(self.metadata, render_fps=round(1.0 / control_dt))
        self.render_mode = render_mode
        self._lengths = np.asarray(self._env.link_lengths)
        self._radii = np.asarray(link_radii(robot_cfg))
        self._size = (int(width), int(height))
        self._viewer = None
        self._seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; ``seed`` makes the start pose reproducible. ``Swim`` takes no
        reset options: any key is a ``ValueError``."""
        if options:
            key = str(next(iter(options)))[:40]
            raise ValueError(f"invalid input `options.{key}`: unknown reset option; known: none")
        if seed is not None:
            check_seed(seed)  # [0, 2**64): 2**64 no longer wraps to seed 0
        super().reset(seed=seed)
        obs, info = self._env.reset(episode_seed(self, seed))
        if self.render_mode == "human":
            self.render()
        return obs, info_dict(info)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Applies one decision; see the class docstring for what comes back."""
        a = check_action(action, self._env.action_dim)
        obs, reward, terminated, truncated, info, msg = self._env.step(a)
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), bool(terminated), bool(truncated), info_dict(info, msg)

    def link_poses(self) -> np.ndarray:
        """Every link's (theta rad, x m, y m), shape (N, 3), index 0 the tail tip."""
        return self._env.link_poses()

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the top view as an (H, W, 3) uint8 array; ``human``: shows it."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        w, h = self._size
        frame = draw_swimmer(self._env.link_poses(), self._lengths, self._radii, w, h)
        return self._output(frame, "flagellum/Swim-v0")
