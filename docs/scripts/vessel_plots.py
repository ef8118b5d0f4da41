"""Figures and numbers of docs/vessel.md: the worked similarity example (human descending
aorta -> the thesis's platform fluid), the beat, the Poiseuille profile across the lumen
through the beat, and the 6-link robot swimming in the scaled vessel.

Run: .venv/bin/python docs/scripts/vessel_plots.py   (writes docs/img/vessel_*.png)
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from flagellum import Robot
from flagellum.vessel import (
    DESCENDING_AORTA,
    field,
    physiological_rate,
    profile_samples,
    reynolds,
    similarity_scales,
    vessel_flow,
    womersley,
)

IMG = Path(__file__).resolve().parents[1] / "img"
MU, RHO = 0.1, 964.0  # the thesis's platform fluid (Table 4.1)
R_PLATFORM = 0.25  # m: a tube wider than the robot's 0.16 m lateral excursion (our choice)


def synthetic_beat(n: int = 200, hr: float = 75.0) -> np.ndarray:
    """A descending-aorta-like beat in ml/s (systolic half sine, brief backflow, diastolic runoff)."""
    period = 60.0 / hr
    t = period * np.arange(n) / n
    ts = 0.32 * period
    q = np.where(t < ts, 250.0 * np.sin(np.pi * t / ts), 0.0)
    back = (t >= ts) & (t < ts + 0.06)
    q = q - 25.0 * back * np.sin(np.pi * (t - ts) / 0.06)
    q = q + 12.0 * (t >= ts + 0.06) * np.exp(-(t - ts - 0.06) / 0.25)
    return q


def main() -> None:
    IMG.mkdir(exist_ok=True)
    phys = DESCENDING_AORTA
    q_ml = synthetic_beat()
    sc = similarity_scales(phys, R_PLATFORM, MU, RHO)
    t_p = 60.0 / phys["heart_rate"]
    t_m = t_p * sc["time"]
    u_p = q_ml.mean() * 1e-6 / (np.pi * phys["radius"] ** 2)
    u_m = u_p * sc["velocity"]
    numbers = {
        "scales": sc,
        "q_mean_ml_s": float(q_ml.mean()),
        "q_peak_ml_s": float(q_ml.max()),
        "phys": {
            "U_mean": u_p,
            "period": t_p,
            "Re_mean": reynolds(u_p, phys["radius"], phys["viscosity"], phys["density"]),
            "Re_peak": reynolds(
                u_p * q_ml.max() / q_ml.mean(), phys["radius"], phys["viscosity"], phys["density"]
            ),
            "Wo": womersley(t_p, phys["radius"], phys["viscosity"], phys["density"]),
        },
        "platform": {
            "U_mean": u_m,
            "period": t_m,
            "Q_mean_m3_s": float(q_ml.mean() * 1e-6 * sc["flow_rate"]),
            "Re_mean": reynolds(u_m, R_PLATFORM, MU, RHO),
            "Wo": womersley(t_m, R_PLATFORM, MU, RHO),
        },
    }
    flow = vessel_flow(R_PLATFORM, physiological_rate(q_ml, phys))
    f = field(flow, MU, RHO)

    # The beat on both scales.
    tt = np.linspace(0.0, t_m, 400)
    qm = np.array([f.flow_rate(t)[0] for t in tt])
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    ax.plot(tt / t_m, qm * 1e3, label="platform Q (l/s)")
    ax.plot(
        np.arange(len(q_ml)) / len(q_ml),
        q_ml / 1e3 * sc["flow_rate"],
        "--",
        lw=1,
        label="physiological samples x flow-rate scale",
    )
    ax.set_xlabel("phase t / T")
    ax.set_ylabel("Q (l/s)")
    ax.legend(fontsize=8)
    ax.set_title(f"beat: T_p = {t_p:.2f} s -> T_m = {t_m:.2f} s")
    fig.tight_layout()
    fig.savefig(IMG / "vessel_beat.png", dpi=120)

    # Profiles across the lumen through the beat.
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for ph in (0.0, 0.08, 0.16, 0.3, 0.36, 0.6):
        s, u = profile_samples(flow, ph * t_m, n=201, viscosity=MU, density=RHO)
        ax.plot(s / R_PLATFORM, u, label=f"t/T = {ph:.2f}")
    plug = dict(flow, profile="plug")
    s, u = profile_samples(plug, 0.16 * t_m, n=201, viscosity=MU, density=RHO)
    ax.plot(s / R_PLATFORM, u, "k:", label="plug, t/T = 0.16")
    ax.set_xlabel("s / R (signed distance from the axis)")
    ax.set_ylabel("u (m/s)")
    ax.set_title("quasi-steady Poiseuille profile u = 2 U(t) (1 - s^2/R^2)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(IMG / "vessel_profile.png", dpi=120)

    # The 6-link robot in the vessel: still vs pulsatile flow (1 % of the scaled flow,
    # otherwise it is swept away), started on the axis heading downstream (+x).
    runs = {}
    for label, scale in (("still", 0.0), ("1 % flow", 0.01)):
        fl = vessel_flow(R_PLATFORM, physiological_rate(q_ml * scale, phys))
        robot = Robot("six_link", {"fluid.flow": fl})
        res = robot.swim(periods=12, transient_periods=0, samples_per_period=25)
        runs[label] = res
        numbers[f"swim_{label}"] = {
            k: res.summary[k] for k in ("forward_speed", "wall_contact_time", "net_displacement")
        }
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    for label, res in runs.items():
        hp = res.trajectory["head_pose"]
        ax.plot(hp[:, 1], hp[:, 2], label=f"head, {label}")
    for y in (-R_PLATFORM, R_PLATFORM):
        ax.axhline(y, color="k", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=8)
    ax.set_title("six_link in the vessel (walls in black), 12 beats of the robot")
    fig.tight_layout()
    fig.savefig(IMG / "vessel_swim.png", dpi=120)
    print(json.dumps(numbers, indent=1))


if __name__ == "__main__":
    main()
