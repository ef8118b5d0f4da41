"""Gymnasium environments of flagellum, registered under the ``flagellum/`` namespace.

``import flagellum.envs`` registers them; then ``gymnasium.make("flagellum/Swim-v0")``
gives one robot (:class:`SwimEnv`) and ``gymnasium.make_vec("flagellum/Swim-v0",
num_envs=M)`` the native batch (:class:`SwimVectorEnv`: M robots stepped in Rust in
parallel). :class:`flagellum.envs.sb3.SwimSB3VecEnv` is the same batch for
Stable-Baselines3 (import it from ``flagellum.envs.sb3``; it needs stable-baselines3).
``gymnasium.make("flagellum/PathFollowing-v1")`` (:class:`PathFollowingEnv`) follows a
random waypoint path and ``gymnasium.make("flagellum/VesselNavigation-v1")``
(:class:`VesselNavigationEnv`) waypoints along a vessel in pulsatile flow, in the
``waveform`` (default), ``heading``, ``joint`` or ``torque`` action mode;
``gymnasium.make_vec`` gives their native batch (:class:`PathFollowingVectorEnv`) and
:class:`flagellum.envs.sb3.PathFollowingSB3VecEnv` the same batch for Stable-Baselines3.
``flagellum/VesselNavigation-v0`` is a deprecated alias of ``VesselNavigation-v1`` (the
same env and batch, with a ``DeprecationWarning``; :data:`flagellum.names.DEPRECATED_IDS`).

``gymnasium.make_vec(..., threads=k)``: a path-task batch steps every robot as a task of
its own (k threads busy from k envs on); a ``Swim`` batch splits into tasks of at least 8
robots, so up to 8 envs step in the calling thread whatever ``threads`` says (the
``min_chunk`` property of the vector envs). Ray RLlib: :mod:`flagellum.rllib`.

Every env, vector env and SB3 adapter pickles and deep-copies with its whole native
state, and ``get_state()`` / ``set_state()`` (or :func:`get_state` / :func:`set_state` on
an env from ``gymnasium.make``, its ``TimeLimit`` included) restore an episode bit for bit
(:mod:`flagellum.envs._state`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from ..names import DEPRECATED_IDS, warn_deprecated_id
from ..names import PATH_ID as PATH_ID
from ..names import SWIM_ID as SWIM_ID
from ..names import VESSEL_ID as VESSEL_ID
from ._state import get_state, set_state
from .path import PathFollowingEnv, VesselNavigationEnv
from .path_vector import PathFollowingVectorEnv, VesselNavigationVectorEnv
from .swim import SwimEnv
from .vector import SwimVectorEnv

# Each env id: its entry point, its native batch's entry point, the registry's time limit.
_ENTRY_POINTS = (
    (SWIM_ID, "swim:SwimEnv", "vector:SwimVectorEnv", 1000),
    (PATH_ID, "path:PathFollowingEnv", "path_vector:PathFollowingVectorEnv", 600),
    (VESSEL_ID, "path:VesselNavigationEnv", "path_vector:VesselNavigationVectorEnv", 600),
)


def _vessel_navigation_v0(**kwargs: Any) -> VesselNavigationEnv:
    """``flagellum/VesselNavigation-v0``'s entry point: warns, then makes v1's env."""
    warn_deprecated_id("flagellum/VesselNavigation-v0")
    return VesselNavigationEnv(**kwargs)


def _vessel_navigation_vector_v0(**kwargs: Any) -> VesselNavigationVectorEnv:
    """``flagellum/VesselNavigation-v0``'s vector entry point: warns, then makes v1's batch."""
    warn_deprecated_id("flagellum/VesselNavigation-v0")
    return VesselNavigationVectorEnv(**kwargs)


# gymnasium.make reads the entry point's metadata (render modes) before calling it.
_vessel_navigation_v0.metadata = VesselNavigationEnv.metadata  # type: ignore[attr-defined]

# Each deprecated id: the entry points that warn and build the current id's env.
_ALIASES = {
    "flagellum/VesselNavigation-v0": (
        "flagellum.envs:_vessel_navigation_v0",
        "flagellum.envs:_vessel_navigation_vector_v0",
    ),
}


def register_envs() -> None:
    """Registers every flagellum environment with Gymnasium (idempotent), and each
    deprecated id as an alias of its current one (same time limit)."""
    steps_of: dict[str, int] = {}
    for env_id, entry, vector_entry, steps in _ENTRY_POINTS:
        steps_of[env_id] = steps
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"flagellum.envs.{entry}",
                vector_entry_point=f"flagellum.envs.{vector_entry}",
                max_episode_steps=steps,
            )
    for old, (entry, vector_entry) in _ALIASES.items():
        if old not in gym.registry:
            gym.register(
                id=old,
                entry_point=entry,
                vector_entry_point=vector_entry,
                max_episode_steps=steps_of[DEPRECATED_IDS[old]],
            )


register_envs()

__all__ = [
    "PATH_ID",
    "SWIM_ID",
    "VESSEL_ID",
    "PathFollowingEnv",
    "PathFollowingVectorEnv",
    "SwimEnv",
    "SwimVectorEnv",
    "VesselNavigationEnv",
    "VesselNavigationVectorEnv",
    "get_state",
    "register_envs",
    "set_state",
]
