"""The names the envs, the benchmark and the training code share without importing each
other: the env ids (and the deprecated ids kept as aliases), the path tasks, and the
learning algorithms a config or a shipped policy may name (Stable-Baselines3's and
sb3-contrib's). The classes are imported only when asked, so importing this module needs
neither gymnasium nor torch."""

from __future__ import annotations

import sys
import warnings
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # SB3 is not followed by mypy (pyproject): Any, named for the reader
    from stable_baselines3.common.base_class import BaseAlgorithm

SWIM_ID = "flagellum/Swim-v0"
PATH_ID = "flagellum/PathFollowing-v1"
VESSEL_ID = "flagellum/VesselNavigation-v1"
#: Deprecated ids, each registered as an alias of the current id it maps to (the same env).
DEPRECATED_IDS = {"flagellum/VesselNavigation-v0": VESSEL_ID}
#: Why each deprecated id was replaced (its warning says so).
_DEPRECATED_WHY = {
    "flagellum/VesselNavigation-v0": "`vessel.length` and `vessel.n_segments` moved to `path`",
}
#: The path tasks (waypoints, cross-track error, success).
PATH_TASKS = (PATH_ID, VESSEL_ID)
ENV_IDS = (SWIM_ID, PATH_ID, VESSEL_ID)
#: The path tasks by the short name a command line takes (``--task vessel``).
PATH_TASK_BY_SHORT_NAME = {"path": PATH_ID, "vessel": VESSEL_ID}
#: The path tasks' action modes (the core's `ActionMode`; the core checks an env's own
#: `action_mode`, this list checks a shipped policy's before any env is built; a test keeps
#: the two equal).
ACTION_MODES = ("waveform", "heading", "joint", "torque")
ALGORITHMS = ("PPO", "A2C", "SAC", "TD3", "DDPG", "RecurrentPPO")
#: Policies by algorithm (RecurrentPPO comes from sb3-contrib).
POLICIES = {"RecurrentPPO": ("MlpLstmPolicy",)}


def deprecation_message(old: str) -> str:
    """What a deprecated id's warning says: the id to use instead and why."""
    return (
        f"{old} is deprecated: use {DEPRECATED_IDS[old]}, the same env (the id changed "
        f"because {_DEPRECATED_WHY[old]})"
    )


def warn_deprecated_id(old: str) -> None:
    """Emits the ``DeprecationWarning`` of the deprecated id ``old``, attributed to the first
    caller outside flagellum and gymnasium (so Python's default filters show it to a script
    calling ``gymnasium.make`` or to the ``flagellum`` command)."""
    level, frame = 2, sys._getframe(1)
    while frame.f_back is not None and frame.f_globals.get("__name__", "").split(".")[0] in (
        "flagellum",
        "gymnasium",
    ):
        level, frame = level + 1, frame.f_back
    warnings.warn(deprecation_message(old), DeprecationWarning, stacklevel=level)


def current_id(env_id: Any) -> Any:
    """``env_id``, or the current id of a deprecated one (with its warning); what the config,
    suite and policy-index readers check, so a file naming a deprecated id still loads."""
    if isinstance(env_id, str) and env_id in DEPRECATED_IDS:
        warn_deprecated_id(env_id)
        return DEPRECATED_IDS[env_id]
    return env_id


def _err(name: str, reason: str) -> ValueError:
    return ValueError(f"invalid config field `{name}`: {reason}")


def algorithm_class(name: str) -> type[BaseAlgorithm]:
    """The Stable-Baselines3 (or sb3-contrib) class of an algorithm name."""
    if name not in ALGORITHMS:
        raise _err("algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    if name == "RecurrentPPO":
        try:
            import sb3_contrib
        except ImportError:
            raise _err(
                "algorithm", "RecurrentPPO needs sb3-contrib (pip install sb3-contrib)"
            ) from None
        return sb3_contrib.RecurrentPPO
    import stable_baselines3 as sb3

    return getattr(sb3, name)
