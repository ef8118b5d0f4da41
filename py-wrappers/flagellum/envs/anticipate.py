"""LOS guidance with turn anticipation, from a path task's observation (issue 20).

The env switches to the next segment only when the head passes the current waypoint
(acceptance circle or half-plane, MODEL.md section 6.4). A vehicle with a turning radius R
that waits for that switch overshoots every sharp corner; standard LOS practice (Fossen,
*Handbook of Marine Craft Hydrodynamics and Motion Control*, section 12.3) steers for the
next segment once it is within the turn's tangent distance

    d = R tan(|dpsi| / 2)

of the waypoint, dpsi the turn angle: the arc of radius R tangent to both segments starts
there. The guidance here does that on the observation alone (observations 0-3 and 11-13:
cross-track e, along-track distance left s, theta_bar - beta, the next turn dpsi):

* **virtual switch**: with s <= d the reference is the LOS heading of the *next* segment,
  its cross-track error rebuilt in the current segment's frame (the waypoint at the
  origin): e' = sin(dpsi) s + cos(dpsi) e;
* **corridor cap**: the env measures the corridor against the current segment until its
  own switch, and an arc started at distance d' from the waypoint has left the current
  line by R - sqrt(R^2 - d'^2) when it crosses the waypoint's half-plane, so d is capped at
  sqrt(R^2 - (R - c)^2), c = ``corridor_use`` x the corridor (a 90 deg turn at R = 1.2 m
  would otherwise leave a 0.5 m corridor);
* **shrinking look-ahead**: over the last look-ahead before the virtual switch the
  look-ahead falls linearly from Delta to ``shrink`` x Delta, tightening the approach.

:func:`reference_offset` returns theta_ref - beta (rad) per env: the heading mode's
action (over ``heading_max``) and, through the heading law, the waveform mode's phi_t.
"""

from __future__ import annotations

import numpy as np


def switch_distance(
    turn: np.ndarray | float, radius: float, corridor: float | None = None
) -> np.ndarray:
    """The distance before a waypoint at which to steer for the next segment:
    R tan(|turn| / 2), capped at sqrt(R^2 - (R - c)^2) when a corridor half-width ``c``
    smaller than R is given (0 with R = 0: no anticipation)."""
    if not (np.isfinite(radius) and radius >= 0):
        raise ValueError(f"invalid input `radius`: must be >= 0, got {radius}")
    t = np.abs(np.asarray(turn, dtype=np.float64))
    d = radius * np.tan(np.minimum(t, np.pi * 0.999) / 2.0)
    if corridor is not None and 0 < corridor < radius:
        d = np.minimum(d, np.sqrt(radius**2 - (radius - corridor) ** 2))
    return d


def reference_offset(
    obs: np.ndarray,
    body_length: float,
    lookahead: float,
    radius: float = 0.0,
    corridor: float | None = None,
    shrink: float = 1.0,
) -> np.ndarray:
    """theta_ref - beta (rad, wrapped) per row of (M, >= 16) path-task observations: the
    LOS reference atan(-e / Delta) of the current segment, or of the next one within the
    switch distance (module docstring). ``radius`` 0 and ``shrink`` 1 give plain LOS."""
    if not (np.isfinite(lookahead) and lookahead > 0):
        raise ValueError(f"invalid input `lookahead`: must be > 0, got {lookahead}")
    if not 0 < shrink <= 1:
        raise ValueError(f"invalid input `shrink`: must be in (0, 1], got {shrink}")
    b = np.asarray(obs, dtype=np.float64).reshape(-1, obs.shape[-1])
    e = b[:, 0] * body_length
    s = b[:, 1] * body_length
    turn = np.arctan2(b[:, 11], b[:, 12])
    last = (b[:, 11] == 0.0) & (b[:, 12] == 1.0)  # the last segment: no next turn
    d = np.where(last, 0.0, switch_distance(turn, radius, corridor))
    ahead = (s - d) / lookahead
    delta = lookahead * (shrink + (1.0 - shrink) * np.clip(ahead, 0.0, 1.0))
    current = np.arctan(-e / delta)
    e_next = np.sin(turn) * s + np.cos(turn) * e
    following = turn + np.arctan(-e_next / lookahead)
    out = np.where((s <= d) & ~last, following, current)
    return np.arctan2(np.sin(out), np.cos(out))
