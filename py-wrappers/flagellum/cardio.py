"""The electrical cardiovascular model (MODEL.md section 8): a settled beat and its indices.

Units are the thesis's clinical ones: mmHg, ml, s. ``settled_beat`` runs the Rust core for
``beats`` beats from the default initial state (LVV 140 ml, LAP 5, AP = AoP = LCP 90 mmHg)
and returns the last beat. Parameters are Table 5.5's unless overridden by a dict whose
keys may be dotted (``{"shapes.stergiopulos.a": 1.2}``) or the thesis's symbols (``R_S``).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .config import apply_override, parse_overrides, to_json

ELASTANCES = ("stergiopulos", "atilio", "sheffer", "mittag-leffler")
METHODS = ("rk4", "dormand_prince")
CONTROLLERS = ("fbl", "fbl-fd", "pid", "fpd")
REFERENCES = ("elastance", "electrical")

#: Waveforms of a settled beat: name -> (label, unit).
WAVEFORMS = {
    "lvp": ("left-ventricular pressure x1", "mmHg"),
    "lap": ("left atrial pressure x2", "mmHg"),
    "ap": ("descending-aorta pressure x3", "mmHg"),
    "aop": ("ascending-aorta pressure x4", "mmHg"),
    "f": ("aortic flow x5", "ml/s"),
    "lcp": ("carotid pressure x6", "mmHg"),
    "lcf": ("carotid flow x7", "ml/s"),
    "lvv": ("left-ventricular volume", "ml"),
    "elastance": ("elastance E(t)", "mmHg/ml"),
    "q_aortic_valve": ("aortic-valve flow", "ml/s"),
    "q_mitral": ("mitral flow", "ml/s"),
    "q_return": ("return flow into the atrium", "ml/s"),
    "vtot": ("total stressed volume", "ml"),
}


@dataclass
class SettledBeat:
    """One settled beat: ``indices`` (unit-suffixed names), the ``previous`` beat's indices,
    ``waveforms`` (numpy arrays sampled from 0 to ``period_s`` inclusive, see ``WAVEFORMS``),
    the resolved ``params`` and the run's total stressed volume bookkeeping."""

    indices: dict[str, float]
    previous: dict[str, float]
    waveforms: dict[str, np.ndarray]
    params: dict[str, Any]
    period_s: float
    vtot_initial_ml: float
    vtot_drift_ml: float
    steps: int

    def flow_ml_s(self, site: str = "descending-aorta") -> np.ndarray:
        """Flow at ``site``: ``descending-aorta`` (x5) or ``carotid`` (x7), in ml/s."""
        if site == "descending-aorta":
            return self.waveforms["f"]
        if site == "carotid":
            return self.waveforms["lcf"]
        raise ValueError(
            f"invalid input `site`: expected descending-aorta or carotid, got {site!r}"
        )


def build_params(
    overrides: Mapping[str, Any] | Iterable[str] = (),
    **fields: Any,
) -> dict[str, Any]:
    """A parameter dict from dotted-key overrides (a mapping, or ``key=value`` strings)
    and keyword fields (``elastance=``, ``hr=``, ``delta=``, ...); ``None`` values are skipped."""
    items = overrides.items() if isinstance(overrides, Mapping) else parse_overrides(overrides)
    out: dict[str, Any] = {}
    for key, value in items:
        if key == "carotid" and value in ("on", "off"):
            value = value == "on"
        apply_override(out, key, value)
    for key, value in fields.items():
        if value is not None:
            apply_override(out, key, value)
    return out


def settled_beat(
    params: Mapping[str, Any] | Iterable[str] = (),
    *,
    beats: int = 20,
    method: str = "rk4",
    dt_max: float = 1e-4,
    rtol: float = 1e-9,
    atol: float = 1e-9,
) -> SettledBeat:
    """Runs ``beats`` beats and returns the last. ``method``: fixed-step ``rk4``
    (``dt_max`` <= 1.5e-4 s, the ejection phase is stiff) or adaptive ``dormand_prince``
    (step cap ``dt_max``). Bad values raise ``ValueError`` naming the field."""
    p = build_params(params)
    numerics = {"method": method, "dt_max": dt_max, "rtol": rtol, "atol": atol, "beats": beats}
    # A NaN is reported with the field's range: the validators run a two-beat check.
    short = to_json({"beats": 2})
    d = _core.cvs_settled_beat(
        to_json(p, lambda j: _core.cvs_settled_beat(j, short)),
        to_json(numerics, lambda j: _core.cvs_settled_beat("{}", j), "numerics"),
    )
    return SettledBeat(
        indices=dict(d["indices"]),
        previous=dict(d["previous"]),
        waveforms=dict(d["waveforms"]),
        params=json.loads(d["params_json"]),
        period_s=float(d["period_s"]),
        vtot_initial_ml=float(d["vtot_initial_ml"]),
        vtot_drift_ml=float(d["vtot_drift_ml"]),
        steps=int(d["steps"]),
    )


@dataclass
class PlatformBeat:
    """Settled beat of the hydraulic platform: ``indices`` as for the electrical model,
    the LVP tracking ``mse_mmHg2`` and ``max_error_mmHg``, the resolved ``config`` and
    ``gains`` (lambda, alpha, kp, ki, kd), and ``waveforms`` (with ``lvp_ref``, ``piston_speed``)."""

    indices: dict[str, float]
    mse_mmHg2: float
    max_error_mmHg: float
    vtot_drift_ml: float
    gains: list[float]
    config: dict[str, Any]
    waveforms: dict[str, np.ndarray]


def platform_beat(
    params: Mapping[str, Any] | Iterable[str] = (),
    platform: Mapping[str, Any] | None = None,
    *,
    beats: int = 20,
    dt_max: float = 1e-4,
) -> PlatformBeat:
    """Runs the piston-pump platform (``platform``: ``controller`` in ``CONTROLLERS``,
    ``reference`` in ``REFERENCES``, gains ``lambda``, ``alpha``, ``kp``, ``ki``, ``kd``,
    ``piston_area`` cm^2, ``chamber_compliance`` ml/mmHg, ``filter_cutoff`` rad/s) and
    returns its settled beat."""
    p = build_params(params)
    numerics = {"method": "rk4", "dt_max": dt_max, "beats": beats}
    d = _core.cvs_platform_beat(
        to_json(p),
        to_json(dict(platform or {}), None, "platform"),
        to_json(numerics, None, "numerics"),
    )
    return PlatformBeat(
        indices=dict(d["indices"]),
        mse_mmHg2=float(d["mse_mmHg2"]),
        max_error_mmHg=float(d["max_error_mmHg"]),
        vtot_drift_ml=float(d["vtot_drift_ml"]),
        gains=list(d["gains"]),
        config=json.loads(d["config_json"]),
        waveforms=dict(d["waveforms"]),
    )


def normalized_elastance(
    kind: str, t_n: Any, shapes: Mapping[str, Any] | None = None
) -> np.ndarray:
    """Normalized elastance E_n(t_n) of ``kind`` (one of ``ELASTANCES``) at ``t_n >= 0``."""
    t = np.ascontiguousarray(t_n, dtype=np.float64).ravel()
    return _core.cvs_normalized_elastance(kind, t, to_json(dict(shapes or {}), None, "shapes"))


def espvr_fit(points: Iterable[Sequence[float]]) -> tuple[float, float]:
    """Least-squares ESPVR line ``P = slope (V - V_int)`` through end-systolic
    (ESV ml, ESP mmHg) points; returns ``(slope mmHg/ml, V_int ml)``."""
    pts = np.asarray(list(points), dtype=float)
    if pts.ndim != 2 or pts.shape[0] < 2 or np.ptp(pts[:, 0]) == 0.0:
        raise ValueError("invalid input `points`: need at least two distinct volumes")
    slope, icpt = np.polyfit(pts[:, 0], pts[:, 1], 1)
    return float(slope), float(-icpt / slope)


def plot_beat(beat: SettledBeat, path: str) -> None:
    """Saves the pressures, volume, flows and PV loop of ``beat`` to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w, t = beat.waveforms, beat.waveforms["t"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    for key in ("lvp", "aop", "ap", "lcp", "lap"):
        ax[0, 0].plot(t, w[key], label=f"{key.upper()} ({WAVEFORMS[key][0].split(' x')[0]})")
    ax[0, 0].set(xlabel="t (s)", ylabel="pressure (mmHg)", title="pressures")
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].plot(t, w["lvv"], color="k")
    ax[0, 1].set(xlabel="t (s)", ylabel="LVV (ml)", title="left-ventricular volume")
    for key, lab in (
        ("q_aortic_valve", "aortic valve"),
        ("f", "aortic flow x5"),
        ("lcf", "carotid x7"),
    ):
        ax[1, 0].plot(t, w[key], label=lab)
    ax[1, 0].axhline(0.0, color="0.7", lw=0.5)
    ax[1, 0].set(xlabel="t (s)", ylabel="flow (ml/s)", title="flows")
    ax[1, 0].legend(fontsize=7)
    ax[1, 1].plot(w["lvv"], w["lvp"], color="C3")
    ax[1, 1].set(xlabel="LVV (ml)", ylabel="LVP (mmHg)", title="pressure-volume loop")
    i = beat.indices
    fig.suptitle(
        f"{beat.params['elastance']}, HR {i['hr_bpm']:g} bpm, delta {beat.params['delta']:g}: "
        f"SV {i['sv_ml']:.1f} ml, CO {i['co_l_min']:.2f} l/min, AP {i['ap_sys_mmHg']:.0f}/"
        f"{i['ap_dia_mmHg']:.0f} mmHg"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
