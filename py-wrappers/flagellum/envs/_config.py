"""Building the native ``SwimConfig`` and ``PathFollowingConfig`` (JSON) from Gymnasium
keyword arguments.

Validation happens in Rust: a bad value raises ``ValueError`` naming the field
(``robot.body.n_links``, ``control_dt``, ...) and its allowed range.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .. import _core
from ..config import ConfigLike, load_config, parse_overrides, resolve_parameters, to_json

#: The task fields a ``Swim`` environment accepts as keyword arguments, with their defaults.
SWIM_DEFAULTS: dict[str, Any] = {
    k: v for k, v in json.loads(_core.swim_default_config()).items() if k != "robot"
}


#: ``Swim`` task defaults that depend on the robot, by the robot config's ``name``; a field
#: the caller gives (not None) wins. ``max_torque``'s default (1e-3 N m) is sized for
#: ``purcell`` and ``six_link``; on the 10 mm, 15 mg links of ``ipmc_3link`` in water it
#: turns a joint at about 1e6 rad/s, so the first decision of any non-zero action diverged
#: (RK4 at control_dt / frame_skip = 0.01 s: "non-finite state"). At 1e-7 N m random and
#: bang-bang actions keep its joint rates below 60 rad/s (the bound is 200) at the default
#: ``frame_skip`` (within 0.1 % of ``frame_skip=200``), and a torque wave swims it.
SWIM_ROBOT_DEFAULTS: dict[str, dict[str, Any]] = {"ipmc_3link": {"max_torque": 1e-7}}


def _task_config(
    task_name: str,
    defaults: Mapping[str, Any],
    robot: ConfigLike,
    overrides: dict[str, Any],
    robot_overrides: Iterable[str] | Mapping[str, Any],
    model: str | None,
    task: Mapping[str, Any],
) -> dict[str, Any]:
    """The config dict of a task: the robot loaded with ``overrides`` (the task's own,
    then ``robot_overrides``, then ``model``) and the non-None ``task`` fields, which must
    be keys of ``defaults``."""
    unknown = sorted(set(task) - set(defaults))
    if unknown:
        raise ValueError(
            f"invalid config field `{unknown[0]}`: unknown {task_name} argument; known: "
            f"robot, robot_overrides, model, {', '.join(defaults)}"
        )
    if isinstance(robot_overrides, Mapping):
        overrides.update(robot_overrides)
    else:
        overrides.update(parse_overrides(robot_overrides))
    if model is not None:
        overrides["model"] = model
    cfg: dict[str, Any] = {"robot": load_config(robot, overrides)}
    cfg.update({k: v for k, v in task.items() if v is not None})
    return cfg


def swim_config(
    robot: ConfigLike = "purcell",
    robot_overrides: Iterable[str] | Mapping[str, Any] = (),
    model: str | None = None,
    **task: Any,
) -> tuple[str, dict[str, Any]]:
    """Returns ``(config_json, robot_config)`` for a ``Swim`` environment.

    ``robot`` is a built-in name, a ``.toml``/``.json`` file or a dict; ``robot_overrides``
    are dotted ``key=value`` strings or a mapping; ``model`` ("low_re" or "medium_re")
    overrides the robot's dynamics; the other keywords are the task fields of
    :data:`SWIM_DEFAULTS` (``None`` keeps the default, the robot's own from
    :data:`SWIM_ROBOT_DEFAULTS` where it has one).
    """
    cfg = _task_config("Swim", SWIM_DEFAULTS, robot, {}, robot_overrides, model, task)
    for key, value in SWIM_ROBOT_DEFAULTS.get(str(cfg["robot"].get("name")), {}).items():
        cfg.setdefault(key, value)
    return to_json(cfg, _core.SwimEnv), cfg["robot"]


def check_render_mode(render_mode: str | None, allowed: list[str]) -> None:
    """``ValueError`` naming ``render_mode`` unless it is None or one of ``allowed``."""
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(
            f"invalid input `render_mode`: must be None or one of {allowed}, got {render_mode!r}"
        )


def link_radii(robot_cfg: Mapping[str, Any]) -> list[float]:
    """Per-link radii (m) of a resolved robot config, for drawing."""
    links, _ = resolve_parameters(robot_cfg)
    return [float(r) for r in links["radius"]]


#: The path tasks' names (the core's ``Task``; the Python classes' ``_task``).
PATH_TASK_NAMES = ("path_following", "vessel_navigation")


def path_defaults(task: str = "path_following") -> dict[str, Any]:
    """The task fields a path task accepts as keyword arguments, with their defaults."""
    return {k: v for k, v in json.loads(_core.path_default_config(task)).items() if k != "robot"}


#: The task fields PathFollowing accepts as keyword arguments, with their defaults.
PATH_DEFAULTS: dict[str, Any] = path_defaults("path_following")


def path_config(
    robot: ConfigLike = "six_link",
    robot_overrides: Iterable[str] | Mapping[str, Any] = (),
    model: str | None = None,
    max_episode_steps: int | None = None,
    task: str = "path_following",
    **fields: Any,
) -> tuple[str, dict[str, Any]]:
    """Returns ``(config_json, robot_config)`` for a path task (``task`` one of
    :data:`PATH_TASK_NAMES`).

    The arguments are those of :func:`swim_config`, with the task fields of
    :func:`path_defaults` as ``fields`` (a ``vessel`` mapping is merged into the default
    vessel). The config is checked by building it natively for ``task``, whose defaults
    it is laid over. The robot's waveform is made
    fractional with the projection discretization unless ``robot_overrides`` says
    otherwise. ``max_episode_steps`` None or 0 disables the native time limit.
    """
    if task not in PATH_TASK_NAMES:
        raise ValueError(f"invalid input `task`: must be one of {PATH_TASK_NAMES}, got {task!r}")
    overrides: dict[str, Any] = {
        "waveform.shape": "fractional",
        "waveform.discretization": "projection",
    }
    name = "PathFollowing" if task == "path_following" else "VesselNavigation"
    fields = dict(fields)
    if isinstance(fields.get("path"), str):
        fields["path"] = {"name": fields["path"]}
    elif isinstance(fields.get("path"), Mapping) and "waypoints" in fields["path"]:
        fields["path"] = dict(fields["path"])
        fields["path"]["waypoints"] = waypoints_field(fields["path"]["waypoints"], "path.waypoints")
    cfg = _task_config(name, path_defaults(task), robot, overrides, robot_overrides, model, fields)
    # A physics step the user sets for the robot forces fixed RK4 steps of it (the reference
    # of the accuracy-controlled default).
    if _sets_sim_dt(robot_overrides) and "fixed_dt" not in fields:
        cfg["fixed_dt"] = float(cfg["robot"]["sim"]["dt"])
    cfg["max_episode_steps"] = _count("max_episode_steps", max_episode_steps or 0)
    return to_json(cfg, lambda text: _core.PathEnv(text, task)), cfg["robot"]


def _sets_sim_dt(robot_overrides: Iterable[str] | Mapping[str, Any]) -> bool:
    """True if the robot overrides set ``sim.dt``."""
    if isinstance(robot_overrides, Mapping):
        return "sim.dt" in robot_overrides or "dt" in robot_overrides.get("sim", {})
    return any(str(o).split("=", 1)[0].strip() == "sim.dt" for o in robot_overrides)


def _count(name: str, value: Any) -> int:
    """A non-negative integer argument (Python or numpy), else ``ValueError`` naming it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"invalid config field `{name}`: expected an integer >= 0, got {value!r}")
    if value < 0:
        raise ValueError(f"invalid config field `{name}`: must be an integer >= 0, got {value}")
    return int(value)


def native_seed(seed: Any, field: str = "seed") -> int:
    """A seed as the core takes it, an int in [0, 2**64): larger ones are refused, not
    wrapped (seed 2**64 gave the episode of seed 0)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"invalid input `{field}`: expected an int, got {seed!r:.60}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"invalid input `{field}`: must be in [0, 2**64 - 1], got {seed}")
    return int(seed)


def episode_seed(env: Any, seed: int | None) -> int | None:
    """The seed a single env's native reset takes, once ``gymnasium.Env.reset(seed=seed)``
    has run: ``seed`` itself; on the env's first reset without one, a draw from its
    ``np_random`` (so gymnasium's seeding fixes it); later None (the native env goes on
    with its own stream). Marks the env ``_seeded``."""
    if seed is not None:
        native: int | None = int(seed)
    elif not env._seeded:
        native = int(env.np_random.integers(0, 2**63))
    else:
        native = None
    env._seeded = True
    return native


def check_action(action: Any, action_dim: int) -> np.ndarray:
    """One env's action as a contiguous float32 (d,) array: shape (d,) (or a scalar when
    d = 1) of a real numeric dtype; complex, boolean, string and object values and other
    shapes (such as (d, 1)) are a ``ValueError``, not silently coerced (issue 24)."""
    a = np.asarray(action)
    if a.dtype.kind not in "iuf":
        raise ValueError(
            f"invalid input `action`: expected real numbers (integer or float), got dtype {a.dtype}"
        )
    if not (a.shape == (action_dim,) or (action_dim == 1 and a.shape == ())):
        raise ValueError(f"invalid input `action`: expected shape ({action_dim},), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32).reshape(-1)


def waypoints_field(value: Any, field: str) -> list[list[float]] | None:
    """Waypoints as a list of [x, y] floats (m), or None; ValueError naming ``field``."""
    if value is None:
        return None
    try:
        pts = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"invalid input `{field}`: expected a sequence of [x, y] points (m), got {value!r:.80}"
        ) from e
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(
            f"invalid input `{field}`: expected at least two [x, y] points (shape (K, 2)), "
            f"got shape {pts.shape}"
        )
    return pts.tolist()
