"""Building the native ``SwimConfig`` (JSON) from Gymnasium keyword arguments.

Validation happens in Rust: a bad value raises ``ValueError`` naming the field
(``robot.body.n_links``, ``control_dt``, ...) and its allowed range.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

from .. import _core
from ..config import ConfigLike, load_config, resolve_parameters

#: The task fields a ``Swim`` environment accepts as keyword arguments, with their defaults.
SWIM_DEFAULTS: dict[str, Any] = {
    k: v for k, v in json.loads(_core.swim_default_config()).items() if k != "robot"
}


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
    :data:`SWIM_DEFAULTS` (``None`` keeps the default).
    """
    unknown = sorted(set(task) - set(SWIM_DEFAULTS))
    if unknown:
        raise ValueError(
            f"invalid config field `{unknown[0]}`: unknown Swim argument; known: "
            f"robot, robot_overrides, model, {', '.join(SWIM_DEFAULTS)}"
        )
    overrides: dict[str, Any] = {}
    if isinstance(robot_overrides, Mapping):
        overrides.update(robot_overrides)
    else:
        from ..config import parse_overrides

        overrides.update(parse_overrides(robot_overrides))
    if model is not None:
        overrides["model"] = model
    robot_cfg = load_config(robot, overrides)
    cfg: dict[str, Any] = {"robot": robot_cfg}
    cfg.update({k: v for k, v in task.items() if v is not None})
    return json.dumps(cfg, allow_nan=True), robot_cfg


def link_radii(robot_cfg: Mapping[str, Any]) -> list[float]:
    """Per-link radii (m) of a resolved robot config, for drawing."""
    links, _ = resolve_parameters(robot_cfg)
    return [float(r) for r in links["radius"]]


#: The path tasks' native names.
SCENES = ("path_following", "vessel_navigation")


def path_defaults(scene: str = "path_following") -> dict[str, Any]:
    """The task fields a path task accepts as keyword arguments, with their defaults."""
    return {k: v for k, v in json.loads(_core.path_default_config(scene)).items() if k != "robot"}


def path_config(
    robot: ConfigLike = "six_link",
    robot_overrides: Iterable[str] | Mapping[str, Any] = (),
    model: str | None = None,
    max_episode_steps: int | None = None,
    scene: str = "path_following",
    **task: Any,
) -> tuple[str, dict[str, Any]]:
    """Returns ``(config_json, robot_config)`` for a path task (``scene`` one of :data:`SCENES`).

    The robot's waveform is made fractional with the projection discretization unless
    ``robot_overrides`` says otherwise; the task keywords are those of :func:`path_defaults`
    (``None`` keeps the default; a ``vessel`` mapping is merged into the default vessel).
    ``max_episode_steps`` (``None``: no native limit) is enforced in Rust.
    """
    if scene not in SCENES:
        raise ValueError(f"invalid input `scene`: must be one of {SCENES}, got {scene!r}")
    known = path_defaults(scene)
    unknown = sorted(set(task) - set(known))
    if unknown:
        raise ValueError(
            f"invalid config field `{unknown[0]}`: unknown argument; known: "
            f"robot, robot_overrides, model, {', '.join(known)}"
        )
    overrides: dict[str, Any] = {
        "waveform.shape": "fractional",
        "waveform.discretization": "projection",
    }
    if isinstance(robot_overrides, Mapping):
        overrides.update(robot_overrides)
    else:
        from ..config import parse_overrides

        overrides.update(parse_overrides(robot_overrides))
    if model is not None:
        overrides["model"] = model
    robot_cfg = load_config(robot, overrides)
    cfg: dict[str, Any] = {"robot": robot_cfg}
    cfg.update({k: v for k, v in task.items() if v is not None})
    cfg["max_episode_steps"] = int(max_episode_steps or 0)
    return json.dumps(cfg, allow_nan=True), robot_cfg
