"""Offline tuning of the joint controllers (thesis Section 4.4.1).

Costs [4.36, 4.37, 4.46]: ``itae`` = int t |e| dt, ``iae`` = int |e| dt and the
reference-model cost ``J = int (1/2 + t/2) |e| dt`` with e the gap between the controlled
response and an ideal reference model (here Bode's ideal loop ``L = (w_c / s)^gamma``,
whose closed-loop step response is ``1 - E_gamma(-(w_c t)^gamma)``, E the Mittag-Leffler
function). :func:`tune` minimizes a cost by Nelder-Mead (scipy) on the identified actuator
model (4.34) in position form, ``alpha(s) / nu(s) = k_l / (s (tau_l s + 1))``, the way the
thesis tuned Table 6.1; :func:`tune_on_robot` runs the same search on the full closed-loop
robot simulation.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import _core
from .joint_tracking import track_joints
from .robot import Robot

COSTS = ("itae", "iae", "reference_model")


def itae(t: np.ndarray, e: np.ndarray) -> float:
    """ITAE [4.36] of a sampled error (rectangle rule), summed over columns."""
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    return float(np.sum((t * dt)[:, None] * np.abs(np.reshape(e, (len(t), -1)))))


def iae(t: np.ndarray, e: np.ndarray) -> float:
    """IAE [4.37] of a sampled error (rectangle rule), summed over columns."""
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    return float(np.sum(dt[:, None] * np.abs(np.reshape(e, (len(t), -1)))))


def reference_model_cost(t: np.ndarray, e: np.ndarray) -> float:
    """Reference-model cost [4.46]: int (1/2 + t/2) |e| dt."""
    return 0.5 * iae(t, e) + 0.5 * itae(t, e)


def bode_reference_step(t: np.ndarray, w_c: float, gamma: float) -> np.ndarray:
    """Step response of the unit-feedback ideal loop (w_c / s)^gamma, 0 < gamma < 2."""
    if not (0.0 < gamma < 2.0):
        raise ValueError(f"invalid input `gamma`: must be in (0, 2), got {gamma}")
    if not w_c > 0.0:
        raise ValueError(f"invalid input `w_c`: must be > 0, got {w_c}")
    return np.array([1.0 - _core.mittag_leffler(gamma, 1.0, -((w_c * ti) ** gamma)) for ti in t])


def simulate_actuator_model(
    controller: str,
    gains: dict[str, Any],
    reference: Callable[[np.ndarray], np.ndarray],
    k: float,
    tau: float,
    duration: float,
    ts: float = 1e-3,
    limit: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed loop of one joint controller (Rust ``JointController``) on the position-form
    actuator model (4.34), exact zero-order-hold discretization. Returns (t, alpha, error)."""
    if not (k > 0.0 and tau > 0.0):
        raise ValueError("invalid input `k/tau`: actuator gain and time constant must be > 0")
    c = _core.JointController(controller, json.dumps(gains), ts, limit)
    n = round(duration / ts)
    t = np.arange(n + 1) * ts
    r = np.asarray(reference(t), dtype=float)
    a = np.exp(-ts / tau)
    alpha = np.zeros(n + 1)
    err = np.zeros(n + 1)
    x, w = 0.0, 0.0
    for i in range(n + 1):
        alpha[i] = x
        err[i] = r[i] - x
        nu = c.step(err[i])
        # w' = (k nu - w) / tau, x' = w with nu held: exact over one sample.
        x = x + k * nu * ts + (w - k * nu) * tau * (1.0 - a)
        w = a * w + (1.0 - a) * k * nu
        if not np.isfinite(x):
            return t, alpha, np.full(n + 1, 1e6)
    return t, alpha, err


def _cost(name: str) -> Callable[[np.ndarray, np.ndarray], float]:
    if name == "itae":
        return itae
    if name == "iae":
        return iae
    if name == "reference_model":
        return reference_model_cost
    raise ValueError(f"invalid input `cost`: unknown cost `{name}`; expected one of {COSTS}")


def _nelder_mead_gains(
    run: Callable[[dict[str, Any]], Any],
    score: Callable[[Any], float],
    errors: tuple[type[Exception], ...],
    keys: Sequence[str],
    x0: Sequence[float],
    fixed: dict[str, Any] | None,
    maxiter: int,
) -> Any:
    """Nelder-Mead (scipy) over the gains ``keys`` from ``x0``, laid over ``fixed``: the cost
    of a trial is ``score(run(gains))``, 1e6 when a gain is negative or ``run`` raises one of
    ``errors``. Returns scipy's OptimizeResult."""
    from scipy.optimize import minimize

    def objective(x: np.ndarray) -> float:
        if np.any(x < 0.0):
            return 1e6
        gains = dict(fixed or {})
        gains.update(dict(zip(keys, map(float, x), strict=True)))
        try:
            out = run(gains)
        except errors:
            return 1e6
        return score(out)

    return minimize(
        objective, np.asarray(x0, float), method="Nelder-Mead", options={"maxiter": maxiter}
    )


def tune(
    controller: str,
    keys: Sequence[str],
    x0: Sequence[float],
    k: float,
    tau: float,
    cost: str = "itae",
    reference: Callable[[np.ndarray], np.ndarray] | None = None,
    duration: float = 1.0,
    ts: float = 1e-3,
    limit: float | None = None,
    fixed: dict[str, Any] | None = None,
    model: tuple[float, float] | None = None,
    maxiter: int = 200,
) -> Any:
    """Nelder-Mead over the gains ``keys`` (start ``x0``) on the actuator model (k, tau).

    ``reference`` defaults to the thesis's tuning signal, a pi/2 rad, 2 Hz sine. For the
    ``reference_model`` cost the error is the gap between the unit-step response and the
    Bode reference model ``model = (w_c, gamma)``. Gains are kept >= 0 (a negative trial
    costs 1e6). Returns scipy's OptimizeResult with ``x`` the tuned gains.
    """
    f = _cost(cost)
    if cost == "reference_model":
        if model is None:
            raise ValueError("invalid input `model`: the reference_model cost needs (w_c, gamma)")
        ref = reference or (lambda t: np.ones_like(t))
    else:
        ref = reference or (lambda t: 0.5 * np.pi * np.sin(2.0 * np.pi * 2.0 * t))

    def score(run: tuple[np.ndarray, np.ndarray, np.ndarray]) -> float:
        t, y, e = run
        if cost == "reference_model":
            assert model is not None
            e = bode_reference_step(t, model[0], model[1]) - y
        return f(t, e)

    return _nelder_mead_gains(
        lambda gains: simulate_actuator_model(controller, gains, ref, k, tau, duration, ts, limit),
        score,
        (ValueError,),
        keys,
        x0,
        fixed,
        maxiter,
    )


def tune_on_robot(
    robot: Robot,
    controller: str,
    keys: Sequence[str],
    x0: Sequence[float],
    cost: str = "itae",
    actuator: str | None = None,
    fixed: dict[str, Any] | None = None,
    duration: float = 2.0,
    ts: float = 1e-3,
    maxiter: int = 40,
) -> Any:
    """Nelder-Mead on the full closed-loop robot: the cost summed over all joints
    (``itae`` or ``iae`` from the run's summary)."""
    if cost not in ("itae", "iae"):
        raise ValueError("invalid input `cost`: tune_on_robot takes itae or iae")
    return _nelder_mead_gains(
        lambda gains: track_joints(
            robot, controller, actuator, gains, duration=duration, ts=ts, transient=0.0
        ),
        lambda res: float(sum(res.summary[cost])),
        (ValueError, RuntimeError),
        keys,
        x0,
        fixed,
        maxiter,
    )
