"""The path tasks as Gymnasium environments: ``flagellum/PathFollowing-v1`` and
``flagellum/VesselNavigation-v1`` (one robot each, stepped in Rust)."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import _core
from ..config import ConfigLike
from ..names import ACTION_MODES as ACTION_MODES  # the core checks `action_mode` itself
from ._config import PATH_DEFAULTS as PATH_DEFAULTS  # re-exported (agents/evaluate.py)
from ._config import (
    check_action,
    check_render_mode,
    episode_seed,
    link_radii,
    native_seed,
    path_config,
    path_defaults,
    waypoints_field,
)
from ._docs import info_doc_table, obs_doc_table
from ._info import InfoSchema
from ._state import EnvSnapshot
from .render import FrameOutput
from .render_path import NavigationRenderer

#: The typed info record of the path tasks (names and types from the core).
INFO = InfoSchema("path")
INFO_KEYS: tuple[str, ...] = INFO.keys
INT_KEYS = INFO.int_keys
BOOL_KEYS = INFO.bool_keys

#: The task fields VesselNavigation accepts as keyword arguments, with their defaults.
VESSEL_DEFAULTS: dict[str, Any] = path_defaults("vessel_navigation")


def info_dict(values: np.ndarray, message: str | None = None) -> dict[str, Any]:
    """The ``info`` dict of a path task from the native info values."""
    return INFO.dict(values, message)


def observation_space(n_joints: int, vessel: bool) -> spaces.Box:
    """The observation space of a path task for an ``n_joints`` robot."""
    lo, hi = _core.path_obs_bounds(n_joints, vessel)
    return spaces.Box(lo, hi, dtype=np.float32)


class _PathTaskEnv(EnvSnapshot, FrameOutput, gym.Env):
    """The common body of the path tasks (see the subclasses' docstrings)."""

    # Not a ClassVar: gymnasium.Env declares `metadata` an instance attribute, and __init__
    # gives each instance its own copy with the config's render_fps (gymnasium.make reads the
    # class's render_modes).
    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 2}  # noqa: RUF012
    _task: ClassVar[str] = "path_following"
    _title: ClassVar[str] = ""

    def __init__(
        self,
        robot: ConfigLike = "six_link",
        robot_overrides: Iterable[str] | Mapping[str, Any] = (),
        model: str | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        max_episode_steps: int | None = None,
        **fields: Any,
    ) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        # The registry's TimeLimit wrapper truncates; a native limit is for direct use.
        config_json, robot_cfg = path_config(
            robot, robot_overrides, model, max_episode_steps, task=self._task, **fields
        )
        self._env = _core.PathEnv(config_json, self._task)
        self.config = robot_cfg
        self.task_config: dict[str, Any] = json.loads(self._env.config_json())
        n_joints = int(robot_cfg["body"]["n_links"]) - 1
        vessel = self._env.vessel()
        self.observation_space = observation_space(n_joints, vessel is not None)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._env.action_dim,), dtype=np.float32)
        control_dt = float(self.task_config["control_dt"])
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / control_dt)))
        self.render_mode = render_mode
        self._lengths = np.asarray(_link_lengths(robot_cfg))
        self._radii = np.asarray(link_radii(robot_cfg))
        self._vessel = (
            None
            if vessel is None
            else (np.asarray(vessel[0]), np.asarray(vessel[1]), float(vessel[2]))
        )
        self._peak_flow = float(self._env.peak_flow_speed)
        self._renderer = (
            None
            if render_mode is None
            else NavigationRenderer(self._lengths, self._radii, int(width), int(height))
        )
        self._viewer = None
        self._info: dict[str, Any] = {}
        self._seeded = False

    @property
    def waypoints(self) -> np.ndarray:
        """The current episode's waypoints (m), shape (K+1, 2), the start first."""
        return np.asarray(self._env.waypoints(), dtype=np.float64)

    @property
    def body_length(self) -> float:
        """Total chain length L (m)."""
        return float(self._env.body_length)

    def link_poses(self) -> np.ndarray:
        """Every link's (theta rad, x m, y m), shape (N, 3), index 0 the tail tip."""
        return self._env.link_poses()

    def _python_state(self) -> dict[str, Any]:
        return {"info": dict(self._info)}

    def _restore_python_state(self, state: dict[str, Any]) -> None:
        # The drawing starts over at the restored pose (its trail is not state).
        self._info = dict(state["info"])
        self._reset_renderer()

    def _reset_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.reset(
                self._env.link_poses(),
                self.waypoints,
                float(self.task_config["acceptance_radius"]),
                self._vessel,
            )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts an episode; ``seed`` makes its path, start (and cardiac phase) reproducible.

        ``options={"waypoints": [[x0, y0], [x1, y1], ...]}`` (m) replaces the path for this
        episode only: the head starts at the first point, heading along the first segment
        (plus the start noise); the seed still draws everything else. At least two finite
        points, no zero-length segment (in VesselNavigation inside the lumen with the
        robot's clearance); anything else, or an unknown option key, is a ``ValueError``.
        """
        if seed is not None:
            native_seed(seed)  # [0, 2**64): 2**64 no longer wraps to seed 0
        super().reset(seed=seed)
        native = episode_seed(self, seed)
        waypoints = None
        if options:
            unknown = sorted(set(options) - {"waypoints"})
            if unknown:
                raise ValueError(
                    f"invalid input `options.{unknown[0]}`: unknown reset option; known: waypoints"
                )
            waypoints = waypoints_field(options.get("waypoints"), "options.waypoints")
        obs, values = self._env.reset(native, waypoints)
        self._info = info_dict(values)
        self._reset_renderer()
        if self.render_mode == "human":
            self.render()
        return obs, dict(self._info)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One decision (the GIL is released while the robot swims)."""
        a = check_action(action, self._env.action_dim)
        obs, reward, terminated, truncated, values, msg = self._env.step(a)
        self._info = info_dict(values, msg)
        if self._renderer is not None:
            self._renderer.record(self._env.link_poses())
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), bool(terminated), bool(truncated), dict(self._info)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: a top view (robot, path, waypoints, walls, flow); ``human``: shows it."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None or self._renderer.view is None:
            raise RuntimeError("call reset() before render()")
        flow = None
        phase = None
        if self._vessel is not None:
            flow = (float(self._info["flow_speed"]), max(self._peak_flow, 1e-12))
            phase = float(self._info["cardiac_phase"])
        frame = self._renderer.frame(
            self._env.link_poses(), int(self._info["waypoint"]), flow, phase
        )
        return self._output(frame, self._title)


def _link_lengths(robot_cfg: Mapping[str, Any]) -> list[float]:
    from ..config import resolve_parameters

    links, _ = resolve_parameters(robot_cfg)
    return [float(v) for v in links["length"]]


_COMMON_DOC = (
    """
    ## Action Space

    ``Box(-1, 1, (d,), float32)`` by ``action_mode``:

    * ``"waveform"`` (default, d = 2): ``alpha_w = (a[0] + 1) / 2`` in [0, 1] and
      ``phi_t = a[1] * phi_max`` (rad, phi_max = 0.8; phi_t > 0 turns counter-clockwise);
      the gait moves to them along one smoothstep over the decision (continuous joint
      rates). This is what the LOS baseline outputs.
    * ``"heading"`` (d = 1): heading offset ``a[0] * heading_max`` (rad, pi/3) relative to
      the current segment's direction; every 0.05 s the heading law [4.54] (K_ph = 2 L)
      steers the beat-averaged head angle to it and the speed PI [4.47] (25 mm/s) sets
      alpha_w.
    * ``"joint"`` (d = J = 6): joint references ``a * joint_max`` (rad, 1.0), reached by
      ideal servos along a smoothstep over the decision (use a short ``control_dt``).
    * ``"torque"`` (d = J): joint torques ``a * max_torque`` (N m, 3e-3) on the
      torque-driven dynamics, with spring stops at +-100 deg (use a short ``control_dt``).

    ## Observation Space

    ``Box(low, high, (16 + 2 J [+ 3],), float32)``; L is the body length (0.7 m),
    theta_bar the circular mean of the head angle over the decision times of the last beat,
    beta the current segment's direction, theta_LOS = beta + atan(-e_w / Delta), Delta = 0.3 m:

"""
    + obs_doc_table("path")
    + """

    ## Rewards

    ``progress_weight * ds / L - cross_track_weight * |e_w| / L - energy_weight * E
    + waypoint_bonus * (waypoints reached) - corridor_penalty * (corridor left)
    - wall_penalty * (wall touched)``, ds the along-track progress on the segment current
    at the decision's start, E the energy dissipated in the fluid during the decision (J,
    ``info["energy"]``, integrated over every physics step); defaults 1, 0.1, 0, 1, 10,
    10. ``info`` reports every term (``reward_progress``, ``reward_cross_track``,
    ``reward_energy``, ``reward_waypoint``, ``reward_corridor``, ``reward_wall``).

    ## Episode End

    * Termination: every waypoint reached (``info["success"]``), |e_w| > ``corridor``
      (``info["left_corridor"]``), the body touching the vessel wall (``info["wall_hit"]``,
      checked every 0.05 s), or a numerical failure (``info["failure"] = "numerical"``,
      never a NaN).
    * Truncation: 600 decisions (300 s) through the registry's ``TimeLimit``.

    ## Info

    Every key, in the native order (``info["failure_message"]`` is added when a step
    fails):

"""
    + info_doc_table("path")
    + """
"""
)


class PathFollowingEnv(_PathTaskEnv):
    __doc__ = (
        """Follow a seeded random waypoint path (``flagellum/PathFollowing-v1``).

    ## Description

    The thesis's 6-link robot (six 0.1 m tail links and a 0.1 m head) in the test-platform
    fluid at rest (mu = 0.1 Pa s, rho = 964 kg/m^3), low Reynolds number, swims a random
    path of 4 segments (0.5-1.0 m each, turning by up to 45 deg, a new path every episode)
    from the origin. One decision lasts 0.5 s (a quarter of the 2 s beat); waypoints switch
    by the thesis's Algorithm 1 (acceptance circle r_a = 0.1 m or the half-plane past the
    waypoint), checked every 0.05 s.
"""
        + _COMMON_DOC
        + """
    ## Starting State

    Head at the origin, heading uniform in [-0.1, 0.1] rad about the first segment (+x),
    beat phase 0. ``reset(seed=...)`` makes the path and the start reproducible.

    ## Arguments

    ``gymnasium.make("flagellum/PathFollowing-v1", robot="six_link", robot_overrides=(),
    model=None, render_mode=None, width=640, height=480, **task)`` with the task fields of
    ``PATH_DEFAULTS`` (``action_mode``, ``actuation`` (``"ideal"`` servos, the default, or
    ``"motor"``: the thesis's PID + geared DC motor on every joint in the waveform, heading
    and joint modes, parameters under ``motor = {"dc_motor": {...}, "pid": {...}, "ts": ...,
    "body_dt": ...}``; ``info`` then reports ``electrical_energy`` (J), ``max_joint_torque``
    (N m) and ``max_voltage`` (V) per decision), ``control_dt``, ``inner_dt``, ``path`` (the
    generator's ``n_segments``, ``min_length``, ``max_length`` (m), ``max_turn_deg``,
    ``min_turn_deg``; or ``{"waypoints": [[x, y], ...]}``, or a built-in name such as
    ``"thesis"``), ``current`` (a uniform current: ``min_speed``, ``max_speed`` (m/s),
    ``direction_deg``, None for a random direction per episode), ``fixed_dt`` (force
    fixed RK4 steps of this size; also set by ``robot_overrides={"sim.dt": h}``; default:
    each mode's accuracy-controlled rule), ``acceptance_radius``,
    ``half_plane``, ``lookahead``, ``phi_max``, ``heading_max``, ``k_ph``, ``speed``,
    ``joint_max``, ``max_torque``, ``joint_limit``, ``corridor``, the reward weights,
    ``reset_noise_scale``). The robot's waveform is made fractional with the projection
    discretization unless ``robot_overrides`` says otherwise (the waveform and heading
    modes need the fractional shape). Bad values raise ``ValueError`` naming the field.

    ## Version History

    * v1: path kwargs (``waypoints``, named paths, ``min_turn_deg``/``max_turn_deg``),
      ``reset(options={"waypoints": ...})``, a uniform ``current``, energy integrated over
      every physics step (``info["energy"]``, the reward's energy term), accuracy-controlled
      integration; action modes heading, joint and torque; fluid velocity, joint angles and rates in
      the observation (16 + 2 J values); waypoint checks every 0.05 s; rendering; native
      vector env.
    * v0: waveform mode only, 14 observations, no rendering.
    """
    )

    _task = "path_following"
    _title = "flagellum/PathFollowing-v1"


class VesselNavigationEnv(_PathTaskEnv):
    __doc__ = (
        """Follow waypoints along a vessel in pulsatile flow (``flagellum/VesselNavigation-v1``).

    ## Description

    The 6-link robot swims inside a straight vessel (lumen radius R = 0.25 m, axis along x
    through the origin) in the test-platform fluid. The fluid moves: Poiseuille flow
    u = 2 U(t) (1 - s^2 / R^2) toward +x whose flow rate is the cardiovascular model's
    settled beat at the descending aorta (MODEL.md section 8), mapped to the platform by
    Reynolds/Womersley similarity (beat period 15.9 s) and scaled by ``flow_scale`` = 0.01
    (mean centre-line speed 4.2 mm/s, systolic peak 48 mm/s, against the robot's ~28 mm/s).
    The path: 4 segments of 0.5 m along the axis, downstream (+x) or upstream (-x) at
    random, each waypoint offset laterally by up to 0.2 R. Touching the wall (any link's
    capsule crossing it) ends the episode.
"""
        + _COMMON_DOC
        + """
    ## Starting State

    Head at the origin on the axis, heading along the first segment +- 0.1 rad, a uniformly
    random cardiac phase and the beat's phase 0 at that instant. ``reset(seed=...)`` makes the
    path, direction, start and cardiac phase reproducible.

    ## Arguments

    As PathFollowing, plus ``vessel`` (a dict merged into the default: ``radius``,
    ``profile`` ("poiseuille" or "plug"), ``flow_rate`` (any vessel flow rate of
    docs/vessel.md, default the cardiovascular model), ``flow_scale`` in [0, 1],
    ``direction`` ("random", "downstream", "upstream"),
    ``lateral`` (fraction of R), ``random_phase``), ``path`` (``n_segments``,
    ``min_length``, ``max_length`` along the axis, default 4 x 0.5 m; or fixed
    ``waypoints`` inside the lumen) and ``wall_penalty``; the corridor defaults to 1 m (the
    wall bounds first).

    ## Version History

    * v1: v0 with its arguments changed: the path length and segments moved from
      ``vessel.length`` and ``vessel.n_segments`` to ``path`` (``n_segments``,
      ``min_length``, ``max_length``); custom waypoints, energy integrated over every physics
      step, accuracy-controlled integration. These changes first shipped under the v0 id;
      ``flagellum/VesselNavigation-v0`` is now a deprecated alias of v1 (the same env, with a
      ``DeprecationWarning``).
    * v0: initial version: the path given by ``vessel.length`` and ``vessel.n_segments``.
    """
    )

    _task = "vessel_navigation"
    _title = "flagellum/VesselNavigation-v1"
