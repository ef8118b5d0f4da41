"""Reproduce the thesis's guidance trials (Section 6.1.3-6.1.4) for ``docs/guidance.md``.

Run from the repository root (about 2-4 minutes on 2 cores; it prints what it measures):

    .venv/bin/python docs/scripts/guidance_report.py

* Turning trial (Figure 6.5): phi_t = +5 deg on [10, 30] s, -5 deg on [50, 70] s, 0 otherwise.
* Heading trial (Figure 6.6): theta_ref = +5 deg on [10, 60] s, -5 deg on [110, 160] s,
  K_ph = 2 (N_u + 1) l = 1.4.
* Path following on Figure 6.7's waypoints with the nested controller (harmonic wave, fitting
  discretization; and the fractional wave with the speed loop, projection discretization).

Everything is the 6-link robot (``six_link``: Tables 4.1, 5.1), prescribed shape (ideal joint
servos), low Re, RK4 at dt = 1 ms, control sample time 0.05 s. Figures go to ``docs/img``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from flagellum import Robot
from flagellum.guidance import follow, plot_follow, trial

IMG = Path(__file__).resolve().parents[1] / "img"
DEG = np.pi / 180.0
PROJ = 'waveform.discretization="projection"'


def rate(rec: dict, t0: float, t1: float) -> float:
    """Mean turning rate (deg/s) of the beat-averaged head angle over [t0, t1]."""
    t = rec["time"]
    i0, i1 = np.searchsorted(t, t0), np.searchsorted(t, t1)
    return float((rec["mean_theta"][i1] - rec["mean_theta"][i0]) / (t[i1] - t[i0]) / DEG)


def value_at(t: np.ndarray, v: np.ndarray, s: float) -> float:
    """The sample of ``v`` at the first time >= s."""
    return float(v[np.searchsorted(t, s)])


def turning_trial() -> dict:
    sched = [[10.0, 30.0, 5 * DEG], [50.0, 70.0, -5 * DEG]]
    out = {}
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
    for label, overrides in (("fitting", []), ("projection", [PROJ])):
        rec = trial(
            Robot("six_link", overrides), {"kind": "phi_t", "schedule": sched, "duration": 90.0}
        )
        # Rates over the on-intervals, skipping the first beat (the average lags by ~T/2).
        r_plus, r_minus = rate(rec, 12.0, 30.0), rate(rec, 52.0, 70.0)
        r_off = rate(rec, 32.0, 50.0)
        out[label] = {
            "rate_plus_deg_s": r_plus,
            "rate_minus_deg_s": r_minus,
            "rate_off_deg_s": r_off,
            "heading_end_deg": float(rec["mean_theta"][-1] / DEG),
        }
        print(
            f"turning trial ({label}): +5 deg -> {r_plus:.3f} deg/s, -5 deg -> {r_minus:.3f} deg/s, off -> {r_off:.4f} deg/s"
        )
        ax = axes[0]
        if label == "fitting":
            ax.plot(
                rec["time"],
                rec["head_pose"][:, 0] / DEG,
                lw=0.4,
                alpha=0.5,
                label="theta_7 (fitting)",
            )
        mean = np.where(rec["active"], rec["mean_theta"], np.nan)  # partial first beat hidden
        ax.plot(rec["time"], mean / DEG, label=f"mean theta_7 ({label})")
    axes[0].set_ylabel("head angle (deg)")
    axes[0].legend(fontsize=8)
    axes[1].plot(rec["time"], rec["phi_t"] / DEG, "k")
    axes[1].set_ylabel("phi_t (deg)")
    axes[1].set_xlabel("time (s)")
    fig.suptitle("Turning trial (thesis Figure 6.5), 6-link robot, harmonic wave")
    fig.savefig(IMG / "guidance_turning.png", dpi=110)
    plt.close(fig)
    return out


def heading_trial(turn: dict) -> dict:
    sched = [[10.0, 60.0, 5 * DEG], [110.0, 160.0, -5 * DEG]]
    out = {}
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
    for label, overrides in (("fitting", []), ("projection", [PROJ])):
        robot = Robot("six_link", overrides)
        k_ph = 2.0 * robot.n_links * 0.1
        cfg = {
            "kind": "theta_ref",
            "schedule": sched,
            "duration": 200.0,
            "guidance": {"heading": {"k_ph": k_ph}},
        }
        rec = trial(robot, cfg)
        t, th = rec["time"], rec["mean_theta"] / DEG
        # Time to 63 % of the +5 deg step, and the heading at the end of each step.
        i10 = np.searchsorted(t, 10.0)
        base = th[i10]
        i63 = i10 + int(np.argmax(th[i10:] - base >= 0.632 * (5.0 - base)))
        # First-order prediction from the open-loop turning gain c (1/s): tau = 1 / (c K_ph).
        c = turn[label]["rate_plus_deg_s"] / 5.0
        out[label] = {
            "k_ph": k_ph,
            "t63_s": float(t[i63] - 10.0),
            "tau_pred_s": 1.0 / (c * k_ph),
            "theta_60_deg": value_at(t, th, 59.9),
            "theta_110_deg": value_at(t, th, 109.9),
            "theta_160_deg": value_at(t, th, 159.9),
            "theta_200_deg": float(th[-1]),
            "max_phi_deg": float(np.max(np.abs(rec["phi_t"])) / DEG),
        }
        print(f"heading trial ({label}): {json.dumps(out[label])}")
        axes[0].plot(t, np.where(rec["active"], th, np.nan), label=f"mean theta_7 ({label})")
        axes[1].plot(t, rec["phi_t"] / DEG, lw=0.8, label=f"phi_t ({label})")
    axes[0].plot(t, np.degrees(rec["theta_ref"]), "k--", lw=1, label="theta_7,ref")
    axes[0].set_ylabel("head angle (deg)")
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("phi_t (deg)")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(fontsize=8)
    fig.suptitle("Heading trial (thesis Figure 6.6), K_ph = 2 (N_u + 1) l = 1.4")
    fig.savefig(IMG / "guidance_heading.png", dpi=110)
    plt.close(fig)
    return out


def path_following() -> dict:
    out = {}
    runs = {
        "harmonic_fitting": (Robot("six_link"), {}),
        "harmonic_projection": (Robot("six_link", [PROJ]), {}),
        "fractional_speed_projection": (
            Robot("six_link", [PROJ, 'waveform.shape="fractional"']),
            {"guidance": {"speed": {"enabled": True, "v_ref": 0.02}}, "t_max": 900.0},
        ),
    }
    for label, (robot, cfg) in runs.items():
        t0 = time.perf_counter()
        res = follow(robot, cfg)
        m = dict(res["metrics"])
        m["wall_s"] = time.perf_counter() - t0
        out[label] = m
        print(f"path following ({label}): {json.dumps(m)}")
        plot_follow(res, IMG / f"guidance_path_{label}.png")
    # Lookahead sweep (projection, harmonic).
    sweep = {}
    for delta in (0.3, 0.6, 1.0):
        res = follow(Robot("six_link", [PROJ]), {"guidance": {"heading": {"lookahead": delta}}})
        sweep[delta] = res["metrics"]
        print(f"lookahead {delta}: {json.dumps(res['metrics'])}")
    out["lookahead_sweep"] = sweep
    return out


def main() -> None:
    IMG.mkdir(exist_ok=True)
    turn = turning_trial()
    head = heading_trial(turn)
    path = path_following()
    print(json.dumps({"turning": turn, "heading": head, "path": path}, indent=1, default=str))


if __name__ == "__main__":
    main()
