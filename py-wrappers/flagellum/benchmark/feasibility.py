"""Reachability of a path for an ideal car of minimum turning radius ``r_min``.

:func:`feasible` replaces the robot by an *ideal* car: it moves along a curve of curvature
|kappa| <= 1 / ``r_min`` that it may change instantly, has no beat wiggle and starts
exactly on the first segment's heading. Under the path tasks' own rules (switch to the
next segment inside the acceptance circle or past the waypoint's half-plane; fail when the
head is more than ``corridor`` from the current segment's line) it searches every
curvature sequence (5 levels, re-chosen every ``hold * ds``, states merged on a grid of
``grid`` = (metres, radians) cells) for one that reaches the last waypoint.

What it bounds: the paths such a car can follow. It bounds a waveform-mode policy only if
no waveform-mode gait turns tighter than ``r_min``, and that is not so for the 1.23 m
used in docs/benchmark.md (``docs/scripts/sharp_feasibility.py``): 1.23 m is the tightest
*constant* action (alpha_w = 0, phi_t = phi_max; ``docs/scripts/turning_radius.py``),
while a 4-decision action cycle turns steadily on 0.92 m (``docs/scripts/turning_cycle.py``,
``docs/data/turning_cycle.txt``). No radius is proven minimal either (the cycle was found
by a search) and the head's wiggle is ignored, so the verdict is a heuristic, not a bound
on what the mode can do; what a waveform-mode controller demonstrably solves is measured
by the planner (:mod:`.planner`, ``docs/planner.md``).

The merging keeps one state per cell and can lose a trajectory through a window narrower
than a cell (a single 90 deg turn at R_min = 1.6 m, feasible by one arc through a 6 cm
window, is missed); tested against the single-turn limits (``tests/test_feasibility.py``).
"""

from __future__ import annotations

import numpy as np

from .suites import Frontier, load_suite

#: Curvature levels, as fractions of 1 / R_min.
LEVELS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])


def feasible(
    waypoints: np.ndarray,
    r_min: float,
    corridor: float = 0.5,
    r_accept: float = 0.1,
    ds: float = 0.01,
    hold: int = 5,
    grid: tuple[float, float] = (0.01, np.radians(1.0)),
    max_arc: float = 12.8,
) -> bool:
    """True if an ideal car of minimum turning radius ``r_min`` can follow ``waypoints``
    under the env's switching and corridor rules (see the module docstring)."""
    w = np.asarray(waypoints, float)
    seg = np.diff(w, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    dirs = seg / lengths[:, None]
    n_seg = len(seg)
    theta0 = np.arctan2(dirs[0, 1], dirs[0, 0])
    # State rows: x, y, theta, segment index.
    s = np.array([[w[0, 0], w[0, 1], theta0, 0.0]])
    kappa = LEVELS / r_min
    # The robot's reach within the suite's time limit (400 s at <= 32 mm/s).
    max_steps = int(max_arc / (ds * hold)) + 1
    for _ in range(max_steps):
        # Every state times every curvature level, held for `hold` steps of ds.
        x = np.repeat(s[:, 0], len(kappa))
        y = np.repeat(s[:, 1], len(kappa))
        th = np.repeat(s[:, 2], len(kappa))
        k = np.repeat(s[:, 3].astype(int), len(kappa))
        kap = np.tile(kappa, len(s))
        alive = np.ones(len(x), bool)
        for _ in range(hold):
            th_new = th + kap * ds
            # Exact arc (chord along the mean heading; straight when kappa = 0).
            half = 0.5 * kap * ds
            chord = (
                np.where(np.abs(half) > 1e-12, np.sin(half) / np.where(half == 0, 1, half), 1.0)
                * ds
            )
            mid = th + half
            x = x + chord * np.cos(mid)
            y = y + chord * np.sin(mid)
            th = th_new
            # Switching (possibly several segments at once is impossible at ds << r_accept).
            kk = np.minimum(k, n_seg - 1)
            tx, ty = w[kk + 1, 0], w[kk + 1, 1]
            dx, dy = x - tx, y - ty
            along_past = dx * dirs[kk, 0] + dy * dirs[kk, 1] >= 0.0
            inside = dx * dx + dy * dy <= r_accept * r_accept
            k = np.where(alive & (k < n_seg) & (along_past | inside), k + 1, k)
            if np.any(alive & (k >= n_seg)):
                return True
            kk = np.minimum(k, n_seg - 1)
            cross = (x - w[kk, 0]) * dirs[kk, 1] - (y - w[kk, 1]) * dirs[kk, 0]
            alive &= np.abs(cross) <= corridor
            # Heading back along the segment: to move forward again the car must turn
            # through 90 deg, sweeping R |cos psi| sideways; beyond the corridor's width
            # it cannot (a sound prune: such a state never reaches the next waypoint).
            cos_psi = np.cos(th) * dirs[kk, 0] + np.sin(th) * dirs[kk, 1]
            alive &= ~((cos_psi < 0.0) & (r_min * -cos_psi > 2.0 * corridor))
        if not alive.any():
            return False
        x, y, th, k = x[alive], y[alive], th[alive], k[alive]
        th = np.mod(th + np.pi, 2 * np.pi) - np.pi
        # One int64 per cell (x, y within +-50 m at 1 cm, 180 heading bins, <= 64 segments).
        ix = np.round(x / grid[0]).astype(np.int64) + 5000
        iy = np.round(y / grid[0]).astype(np.int64) + 5000
        ith = np.round(th / grid[1]).astype(np.int64) + 500  # |theta| / grid <= 180
        key = ((ix * 10_000 + iy) * 1000 + ith) * 64 + k
        _, first = np.unique(key, return_index=True)
        s = np.stack([x[first], y[first], th[first], k[first].astype(float)], axis=1)
    return False


def turns_deg(waypoints: np.ndarray) -> np.ndarray:
    """The turn at each interior waypoint (deg, unsigned)."""
    d = np.diff(np.asarray(waypoints, float), axis=0)
    a = np.arctan2(d[:, 1], d[:, 0])
    return np.degrees(np.abs(np.mod(np.diff(a) + np.pi, 2 * np.pi) - np.pi))


def suite_paths(name: str, seeds: range) -> list[np.ndarray]:
    """The waypoints of suite ``name``'s episodes on ``seeds`` (a frontier, a sweep of
    suites, is a ``ValueError``: name one suite)."""
    suite = load_suite(name)
    if isinstance(suite, Frontier):
        raise ValueError(
            f"invalid input `suite`: {name!r} is a frontier (a sweep of {suite.sweep!r} "
            f"over suites), not one suite"
        )
    env = suite.make_env()
    out = []
    for seed in seeds:
        env.reset(seed=seed)
        out.append(np.array(env.unwrapped.waypoints))
    env.close()
    return out
