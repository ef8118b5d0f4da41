"""Reproduces the shape of the thesis's Table 6.2: the 6-link robot's joints track the
fractional waveform (alpha_w = 0.5) through PID and PD^mu controllers with Table 6.1's gains
and the Table 5.2 DC motors; ITAE/IAE per link, mean electrical and mechanical power,
efficiency. Writes docs/img/joint_control_errors.png and prints a markdown table.

Run: .venv/bin/python docs/scripts/joint_control_table.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from flagellum import Robot
from flagellum.joint_tracking import track_joints

# Table 6.1 (PD^mu by a 4-pair Oustaloup filter on [0.01, 100] rad/s, as the thesis says).
GAINS = {
    ("PID", "IAE"): ("pid", {"kp": 382.55, "ki": 3.89, "kd": 3.43}),
    ("PID", "ITAE"): ("pid", {"kp": 466.69, "ki": 25.56, "kd": 3.43}),
    ("PID", "RC"): ("pid", {"kp": 330.47, "ki": 109.98, "kd": 5.18}),
    ("PDmu", "IAE"): ("pdmu", {"kp": 499.93, "kd": 7.79, "mu": 0.95}),
    ("PDmu", "ITAE"): ("pdmu", {"kp": 499.68, "kd": 30.31, "mu": 0.78}),
    ("PDmu", "RC"): ("pdmu", {"kp": 382.32, "kd": 24.50, "mu": 0.90}),
}
DURATION, TRANSIENT, TS = 10.0, 2.0, 1e-4


def main() -> int:
    robot = Robot("six_link", {"waveform.shape": "fractional", "waveform.alpha_w": 0.5})
    rows, traces = [], {}
    for (name, method), (ctrl, gains) in GAINS.items():
        res = track_joints(robot, ctrl, "dc", gains, duration=DURATION, ts=TS, transient=TRANSIENT)
        s = res.summary
        # Thesis numbering: link 1 is the first actuator behind the head (our last joint).
        itae = s["itae"][::-1]
        iae = s["iae"][::-1]
        rows.append((name, method, itae, iae, s))
        traces[(name, method)] = res.trace
        print(f"done {name} {method}", file=sys.stderr)
    print(
        "| controller | method | "
        + " | ".join(f"L{k} ITAE | L{k} IAE" for k in range(1, 7))
        + " | P_e (W) | P_joint (mW) | P_prop (uW) | eta (1e-6) |"
    )
    print("| --- | --- |" + " --- |" * 16)
    for name, method, itae, iae, s in rows:
        cells = " | ".join(f"{a * 1e3:.2f} | {b * 1e3:.2f}" for a, b in zip(itae, iae, strict=True))
        print(
            f"| {name} | {method} | {cells} | {s['mean_electrical_power']:.3f} | "
            f"{s['mean_joint_power'] * 1e3:.2f} | {s['propulsive_power'] * 1e6:.2f} | "
            f"{s['efficiency'] * 1e6:.1f} |"
        )
    print(
        "\nforward speed (mm/s): "
        + ", ".join(f"{r[0]} {r[1]} {r[4]['forward_speed'] * 1e3:.2f}" for r in rows)
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, (label, joint) in zip(
        axes, [("link 1 (next to head)", 5), ("link 6 (tail)", 0)], strict=True
    ):
        for key in [("PID", "ITAE"), ("PDmu", "RC")]:
            tr = traces[key]
            e = tr["alpha_ref"][:, joint] - tr["alpha"][:, joint]
            ax.plot(tr["time"], np.degrees(e), lw=0.8, label=f"{key[0]} ({key[1]})")
        ax.set_ylabel(f"error {label} (deg)")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Joint tracking error, fractional waveform alpha_w = 0.5, DC motors")
    fig.tight_layout()
    out = Path(__file__).resolve().parents[1] / "img" / "joint_control_errors.png"
    fig.savefig(out, dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
