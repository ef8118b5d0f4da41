"""Swimming in a blood vessel: config tables for the vessel flow field, the
physiological-to-platform similarity scaling, and a sampler of the field.

The field (Rust core, ``fluid/vessel.rs``) is a straight vessel of radius R with a plug
or Poiseuille profile u(r) = 2 U(t) (1 - r^2 / R^2), U = Q / (pi R^2), the flow rate Q(t)
from a constant, a table over one beat (periodic cubic spline) or a physiological beat
scaled to the platform keeping the Reynolds and Womersley numbers. Runs in a vessel report
``wall_clearance`` (m, per sample) and ``wall_contact_time`` (s, or None).

>>> from flagellum import Robot
>>> flow = vessel_flow(0.3, constant_rate(1e-3))
>>> Robot("six_link", {"fluid.flow": flow}).swim(periods=2).summary["wall_contact_time"] is None
True
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core

FlowField = _core.FlowField

#: Human descending aorta and blood (radius m, viscosity Pa s, density kg/m^3, bpm).
DESCENDING_AORTA: dict[str, float] = {
    "radius": 0.01,
    "viscosity": 3.5e-3,
    "density": 1060.0,
    "heart_rate": 75.0,
}


def constant_rate(q: float) -> dict[str, Any]:
    """A steady flow rate Q (m^3/s)."""
    return {"kind": "constant", "value": float(q)}


def table_rate(samples: Sequence[float], period: float) -> dict[str, Any]:
    """One beat of Q (m^3/s) at equally spaced times over ``period`` (s), platform units."""
    return {"kind": "table", "samples": [float(v) for v in samples], "period": float(period)}


def physiological_rate(
    samples_ml_s: Sequence[float], similarity: dict[str, float] | None = None
) -> dict[str, Any]:
    """One physiological beat of Q in ml/s over 60/HR s, scaled to the platform by the core.

    ``similarity``: the physiological vessel (``radius``, ``viscosity``, ``density``,
    ``heart_rate``), default :data:`DESCENDING_AORTA`.
    """
    return {
        "kind": "physiological",
        "samples_ml_s": [float(v) for v in samples_ml_s],
        "similarity": dict(similarity or DESCENDING_AORTA),
    }


def vessel_flow(
    radius: float,
    flow_rate: dict[str, Any],
    profile: str = "poiseuille",
    axis_point: Sequence[float] = (0.0, 0.0),
    axis_direction: Sequence[float] = (1.0, 0.0),
    phase: float = 0.0,
) -> dict[str, Any]:
    """The ``[fluid.flow]`` table of a straight vessel (pass it as ``{"fluid.flow": ...}``)."""
    return {
        "kind": "vessel",
        "radius": float(radius),
        "profile": profile,
        "axis_point": [float(v) for v in axis_point],
        "axis_direction": [float(v) for v in axis_direction],
        "phase": float(phase),
        "flow_rate": flow_rate,
    }


def similarity_scales(
    physiological: dict[str, float], radius: float, viscosity: float, density: float
) -> dict[str, float]:
    """Platform/physiological factors ``length``, ``velocity``, ``time``, ``flow_rate``."""
    return dict(_core.similarity_scales(json.dumps(physiological), radius, viscosity, density))


def reynolds(u: float, radius: float, viscosity: float, density: float) -> float:
    """Reynolds number U D / nu of the mean velocity U in a tube of radius R."""
    return u * 2.0 * radius * density / viscosity


def womersley(period: float, radius: float, viscosity: float, density: float) -> float:
    """Womersley number R sqrt(omega / nu), omega = 2 pi / period."""
    return radius * math.sqrt(2.0 * math.pi / period * density / viscosity)


def field(flow: dict[str, Any], viscosity: float = 0.1, density: float = 964.0) -> _core.FlowField:
    """Builds a sampler of any ``[fluid.flow]`` table in the given fluid."""
    return _core.FlowField(json.dumps(flow), viscosity, density)


def profile_samples(
    flow: dict[str, Any], t: float, n: int = 101, viscosity: float = 0.1, density: float = 964.0
) -> tuple[np.ndarray, np.ndarray]:
    """Signed offsets s (m) across the lumen and the axial velocity u(s, t) (m/s)."""
    f = field(flow, viscosity, density)
    r = flow["radius"]
    e = np.asarray(flow["axis_direction"], dtype=np.float64)
    e = e / np.linalg.norm(e)
    nrm = np.array([-e[1], e[0]])
    s = np.linspace(-r, r, n)
    pts = np.asarray(flow["axis_point"], dtype=np.float64) + s[:, None] * nrm
    v = f.sample(np.ascontiguousarray(pts), t)["velocity"]
    return s, v @ e
