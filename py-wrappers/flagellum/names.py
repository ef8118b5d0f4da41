"""The names the envs, the benchmark and the training code share without importing each
other: the env ids, the path tasks, and the learning algorithms a config or a shipped policy
may name (Stable-Baselines3's and sb3-contrib's). The classes are imported only when asked,
so importing this module needs neither gymnasium nor torch."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # SB3 is not followed by mypy (pyproject): Any, named for the reader
    from stable_baselines3.common.base_class import BaseAlgorithm

SWIM_ID = "flagellum/Swim-v0"
PATH_ID = "flagellum/PathFollowing-v1"
VESSEL_ID = "flagellum/VesselNavigation-v0"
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
