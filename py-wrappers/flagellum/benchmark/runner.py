"""Running policies on a suite's evaluation (or training) seeds.

:func:`run_policy` steps one episode per seed on the task's native batch (one robot per
seed, all stepped together in Rust; the batch gives the same episodes as single envs on the
same seeds) and records each until its first end, with :class:`EpisodeRecorder`. Any object
with Stable-Baselines3's ``predict(obs, state, episode_start, deterministic)`` runs: an SB3
model, :class:`flagellum.envs.baseline.LOSPolicy`, :class:`RandomPolicy`, ...
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..names import VESSEL_ID
from ..policies import RandomPolicy as RandomPolicy  # the floor (re-exported)
from .metrics import EpisodeMetrics, EpisodeRecorder
from .suites import Suite

#: The info keys the recorder reads.
_KEYS = (
    "x_position",
    "y_position",
    "cross_track",
    "success",
    "wall_hit",
    "left_corridor",
    "failure",
    "waypoints_reached",
    "time",
)


@dataclass
class PolicySpec:
    """A policy to benchmark: ``make(env)`` builds it for a probe env of the suite (so it can
    read the env's config); ``mode`` is its action mode; ``env_overrides`` are env keywords
    (dotted) it needs, e.g. the heading mode's LOS gains; ``params`` describes it."""

    name: str
    mode: str
    make: Callable[[Any], Any]
    env_overrides: dict[str, Any] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)
    kind: str = "baseline"  # "baseline" or "learned"
    seed: int | None = None  # training seed of a learned policy


def vector_env(suite: Suite, num_envs: int, **overrides: Any) -> tuple[Any, Any]:
    """The suite's native batch of ``num_envs`` robots (time limit enforced in Rust) and a
    single probe env of the same config (for policies that read the env's config)."""
    from flagellum.envs.path_vector import PathFollowingVectorEnv, VesselNavigationVectorEnv

    probe = suite.make_env(**overrides)
    steps = suite.max_episode_steps(**overrides)
    cls = VesselNavigationVectorEnv if suite.env_id == VESSEL_ID else PathFollowingVectorEnv
    venv = cls(num_envs=num_envs, max_episode_steps=steps, **suite.kwargs(**overrides))
    return venv, probe


def run_policy(
    policy: Any,
    suite: Suite,
    seeds: Sequence[int] | None = None,
    overrides: dict[str, Any] | None = None,
    batch: int = 64,
    keep_track: bool = True,
    progress: Callable[[int], None] | None = None,
) -> list[EpisodeMetrics]:
    """One episode per seed (default the suite's evaluation seeds) of ``policy`` (an object
    with ``predict``, or a callable ``probe_env -> policy``), deterministic actions, in
    batches of ``batch`` robots. ``progress(n)`` is called with the episodes finished."""
    seeds = list(suite.eval_seeds if seeds is None else seeds)
    overrides = dict(overrides or {})
    out: list[EpisodeMetrics] = []
    for start in range(0, len(seeds), batch):
        chunk = seeds[start : start + batch]
        venv, probe = vector_env(suite, len(chunk), **overrides)
        pol = policy(probe) if callable(policy) and not hasattr(policy, "predict") else policy
        dt = float(probe.unwrapped.task_config["control_dt"])
        out.extend(_run_chunk(pol, venv, chunk, suite.time_limit, keep_track, progress, dt))
        venv.close()
        probe.close()
    return out


def _run_chunk(
    policy: Any,
    venv: Any,
    seeds: list[int],
    time_limit: float,
    keep_track: bool,
    progress: Callable[[int], None] | None,
    control_dt: float,
) -> list[EpisodeMetrics]:
    m = len(seeds)
    obs, info = venv.reset(seed=[int(s) for s in seeds])
    recs = [
        EpisodeRecorder(
            s,
            {k: info[k][i] for k in ("x_position", "y_position")},
            venv.waypoints(i),
            time_limit,
            keep_track,
            control_dt,
        )
        for i, s in enumerate(seeds)
    ]
    done = np.zeros(m, dtype=bool)
    results: list[EpisodeMetrics | None] = [None] * m
    state, start = None, np.ones(m, dtype=bool)
    if hasattr(policy, "reset"):
        policy.reset()
    while not done.all():
        action, state = policy.predict(obs, state, start, deterministic=True)
        start = np.zeros(m, dtype=bool)
        obs, reward, term, trunc, info = venv.step(action)
        cols = {k: info[k] for k in _KEYS}
        # info["energy"] (J per decision); older env builds: the power sample (fallback).
        for k in ("energy", "dissipated_power"):
            if k in info:
                cols[k] = info[k]
                break
        if "electrical_energy" in info:
            cols["electrical_energy"] = info["electrical_energy"]
        for i in np.nonzero(~done)[0]:
            row = {k: v[i] for k, v in cols.items()}
            recs[i].step(float(reward[i]), bool(term[i]), bool(trunc[i]), row)
            if term[i] or trunc[i]:
                done[i] = True
                results[i] = recs[i].finish()
                if progress is not None:
                    progress(1)
    return [r for r in results if r is not None]
