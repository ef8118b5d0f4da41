"""Closed-loop joint tracking: the robot's joints follow the waveform through a joint
controller (``pid``, ``pdmu``, ``pfl``) and an actuator (``torque``, ``servo``, ``dc``).

The controller is sampled every ``ts`` (zero-order hold), the robot integrated by RK4 with
step ``dt`` (default ``ts`` = 0.1 ms, fast enough for the DC motor's ~ms mechanical
time constant with the thesis's gains). Summary keys: ``controller``, ``actuator``, ``itae`` and ``iae`` (per joint,
index 0 nearest the tail tip), ``max_abs_error`` (rad, after the transient),
``mean_electrical_power`` (W, sum V I over the motors), ``mean_joint_power`` (W, sum
u alphadot), ``propulsive_power`` (W, c_par,head U^2), ``efficiency`` (propulsive /
electrical, [6.1]), ``mean_speed`` and ``forward_speed`` (m/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .config import to_json
from .robot import Robot

CONTROLLERS = ("pid", "pdmu", "pfl")
ACTUATORS = ("torque", "servo", "dc")


@dataclass(frozen=True)
class TrackingResult:
    """A tracking run: ``summary`` (floats and per-joint lists) and ``trace`` (numpy arrays)."""

    summary: dict[str, Any]
    trace: dict[str, np.ndarray]


def track_joints(
    robot: Robot,
    controller: str = "pid",
    actuator: str | None = None,
    gains: dict[str, Any] | None = None,
    actuator_params: dict[str, Any] | None = None,
    reference: _core.Waveform | None = None,
    duration: float = 10.0,
    ts: float = 1e-4,
    dt: float | None = None,
    transient: float = 2.0,
    start_at_reference: bool = True,
) -> TrackingResult:
    """Runs the closed loop; ``gains`` override the thesis's defaults (Table 6.1, ITAE).

    ``actuator`` defaults to ``dc`` for pid/pdmu and ``torque`` for pfl.
    """
    if controller not in CONTROLLERS:
        raise ValueError(
            f"invalid input `controller`: unknown controller `{controller}`; expected one of {', '.join(CONTROLLERS)}"
        )
    if actuator is None:
        actuator = "torque" if controller == "pfl" else "dc"
    if actuator not in ACTUATORS:
        raise ValueError(
            f"invalid input `actuator`: unknown actuator `{actuator}`; expected one of {', '.join(ACTUATORS)}"
        )
    ref = reference if reference is not None else robot.waveform()
    trace, summary = _core.run_joint_tracking(
        to_json(robot.config),
        ref,
        controller,
        to_json(gains or {}),
        actuator,
        to_json(actuator_params or {}),
        duration=duration,
        ts=ts,
        dt=ts if dt is None else dt,
        transient=transient,
        start_at_reference=start_at_reference,
    )
    return TrackingResult(summary=summary, trace=trace)
