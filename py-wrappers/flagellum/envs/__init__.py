"""Gymnasium environments of flagellum, registered under the ``flagellum/`` namespace.

``import flagellum.envs`` registers them; then ``gymnasium.make("flagellum/Swim-v0")``
gives one robot (:class:`SwimEnv`) and ``gymnasium.make_vec("flagellum/Swim-v0",
num_envs=M)`` the native batch (:class:`SwimVectorEnv`: M robots stepped in Rust in
parallel). :class:`flagellum.envs.sb3.SwimSB3VecEnv` is the same batch for
Stable-Baselines3 (import it from ``flagellum.envs.sb3``; it needs stable-baselines3).
``gymnasium.make("flagellum/PathFollowing-v1")`` (:class:`PathFollowingEnv`) follows a
random waypoint path and ``gymnasium.make("flagellum/VesselNavigation-v0")``
(:class:`VesselNavigationEnv`) waypoints along a vessel in pulsatile flow, in the
``waveform`` (default), ``heading``, ``joint`` or ``torque`` action mode;
``gymnasium.make_vec`` gives their native batch (:class:`PathFollowingVectorEnv`) and
:class:`flagellum.envs.sb3.PathFollowingSB3VecEnv` the same batch for Stable-Baselines3.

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

import gymnasium as gym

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


def register_envs() -> None:
    """Registers every flagellum environment with Gymnasium (idempotent)."""
    for env_id, entry, vector_entry, steps in _ENTRY_POINTS:
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"flagellum.envs.{entry}",
                vector_entry_point=f"flagellum.envs.{vector_entry}",
                max_episode_steps=steps,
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
