"""Nested line-of-sight path following (MODEL.md section 6): closed-loop runs and plots.

The controller runs in the Rust core at its control sample time; the joints follow the
waveform exactly (prescribed shape, ideal joint servos) with the commanded turning offset
``phi_t`` and fractional order ``alpha_w`` — or, with ``follow(..., controller=...)``, track it
through joint controllers and actuators (the full nested controller of Figure 4.11).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .config import to_json
from .robot import Robot

NestedController = _core.NestedController

#: The thesis's Figure 6.7 waypoints (m).
THESIS_PATH = np.array(
    [[0.0, 0.0], [0.2, 0.0], [0.2, 1.0], [1.0, 1.0], [1.5, 0.0], [2.0, -0.5], [2.5, -1.0]]
)


def _load_table(path: Path) -> dict[str, Any]:
    text = path.read_text()
    if path.suffix == ".json":
        return json.loads(text)
    if path.suffix == ".toml":
        from ._toml import tomllib

        return tomllib.loads(text)
    raise ValueError(f"invalid input `--path`: unknown file type `{path.suffix}`")


def read_waypoints_csv(path: str | Path) -> list[list[float]]:
    """Waypoints from a CSV file: one ``x,y`` row per waypoint (m); a header row is skipped."""
    pts: list[list[float]] = []
    with open(path, newline="") as f:
        for i, row in enumerate(csv.reader(f)):
            cells = [c.strip() for c in row if c.strip()]
            if not cells or cells[0].startswith("#"):
                continue
            try:
                x, y = (float(c) for c in cells[:2])
            except ValueError:
                if i == 0 and not pts:
                    continue  # header
                raise ValueError(
                    f"invalid input `{path}`: row {i + 1} is not two numbers x,y: {row}"
                ) from None
            pts.append([x, y])
    return pts


def follow_config_from_path_arg(path: str) -> dict[str, Any]:
    """A follow config from ``--path``: ``thesis``, ``random:SEED``, a CSV of waypoints, or a
    ``.toml``/``.json`` file holding a follow config (``[path]``, ``[guidance]``, ...)."""
    if path == "thesis":
        return {"path": {"builtin": "thesis"}}
    if path.startswith("random:"):
        try:
            seed = int(path.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"invalid input `--path`: `{path}`, expected random:SEED") from None
        return {"path": {"random": {"seed": seed}}}
    p = Path(path)
    if not p.exists():
        raise ValueError(
            f"invalid input `--path`: `{path}` is neither a built-in path (thesis, random:SEED) nor a file"
        )
    if p.suffix == ".csv":
        return {"path": {"waypoints": read_waypoints_csv(p)}}
    cfg = _load_table(p)
    if not isinstance(cfg, dict):
        raise ValueError(f"invalid input `--path`: `{path}` does not hold a table")
    return cfg


def _merge(base: dict[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def follow(
    robot: Robot,
    config: Mapping[str, Any] | None = None,
    controller: str | None = None,
    actuator: str | None = None,
    gains: Mapping[str, Any] | None = None,
    actuator_params: Mapping[str, Any] | None = None,
    ts: float = 1e-4,
) -> dict[str, Any]:
    """Path following of ``robot`` with a follow config (dict; defaults: the thesis path and
    the default controller). Returns ``metrics``, ``waypoints`` (K, 2), ``k_ph`` and
    ``record`` (numpy time series at the control sample time).

    Without ``controller`` the joints follow the waveform exactly (ideal servos). With
    ``controller`` (``pid``, ``pdmu``, ``pfl``) they track it through that joint controller
    (``gains`` override Table 6.1's) and ``actuator`` (``torque``, ``servo``, ``dc``; default
    ``dc``, ``torque`` for pfl), sampled every ``ts`` s: the full nested controller of
    Figure 4.11. ``metrics["electrical_energy"]`` is then the motors' energy (J; None without
    motors)."""
    if controller is None:
        return _core.follow(to_json(robot.config), to_json(dict(config or {})))
    if actuator is None:
        actuator = "torque" if controller == "pfl" else "dc"
    return _core.follow(
        to_json(robot.config),
        to_json(dict(config or {})),
        controller,
        to_json(dict(gains or {})),
        actuator,
        to_json(dict(actuator_params or {})),
        ts,
    )


def trial(robot: Robot, config: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """A turning (``kind="phi_t"``) or heading (``kind="theta_ref"``) trial: the schedule's
    rows are ``[t_start, t_end, value]`` (s, s, rad). Returns the time series."""
    return _core.trial(to_json(robot.config), to_json(dict(config)))


def plot_follow(result: Mapping[str, Any], filename: str | Path, title: str = "") -> None:
    """Path, waypoints and head trajectory; heading and phi_t over time (a PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec = result["record"]
    wp = np.asarray(result["waypoints"])
    t = rec["time"]
    fig = plt.figure(figsize=(12, 5.5), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[:, 0])
    ax.plot(wp[:, 0], wp[:, 1], "k--", lw=1, label="path")
    ax.plot(wp[:, 0], wp[:, 1], "rx", ms=9, mew=2, label="waypoints")
    ax.plot(rec["head_pose"][:, 1], rec["head_pose"][:, 2], lw=0.8, label="head")
    mp = rec["mean_position"]
    ax.plot(mp[:, 0], mp[:, 1], lw=1.5, label="head, beat average")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best", fontsize=8)
    m = result["metrics"]
    ax.set_title(
        title
        or f"reached {m['reached']}/{m['total']} in {m['time']:.0f} s, mean |e| {m['mean_abs_cross_track']:.2f} m"
    )
    ah = fig.add_subplot(gs[0, 1])
    ah.plot(t, np.degrees(rec["head_pose"][:, 0]), lw=0.5, alpha=0.5, label="theta_N")
    ah.plot(t, np.degrees(np.unwrap(rec["theta_ref"])), label="theta_ref (LOS)")
    mean = np.where(rec["active"], rec["mean_theta"], np.nan)  # partial first beat hidden
    ah.plot(t, np.degrees(mean), label="mean theta_N (beat)")
    ah.set_ylabel("heading (deg)")
    ah.legend(fontsize=8)
    ap = fig.add_subplot(gs[1, 1], sharex=ah)
    ap.plot(t, np.degrees(rec["phi_t"]), label="phi_t")
    ap.set_ylabel("phi_t (deg)")
    ap.set_xlabel("time (s)")
    if np.ptp(rec["alpha_w"]) > 0:
        aa = ap.twinx()
        aa.plot(t, rec["alpha_w"], "g", lw=1, label="alpha_w")
        aa.set_ylabel("alpha_w")
    fig.savefig(filename, dpi=110)
    plt.close(fig)
