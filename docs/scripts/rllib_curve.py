"""The README's RLlib learning curve: PPO on VesselNavigation-v1 on the local two-node Ray
cluster, from the JSON lines ``python -m flagellum.rllib train`` prints (one per iteration).

    grep '^{"iteration"' runs/rllib_vessel_curve.log > docs/data/rllib_vessel_curve.jsonl
    .venv/bin/python docs/scripts/rllib_curve.py docs/data/rllib_vessel_curve.jsonl
"""

from __future__ import annotations

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(path: str, out: str = "docs/img/rllib_vessel_curve.png") -> None:
    rows = [json.loads(line) for line in open(path) if line.strip()]
    steps = np.array([r["env_steps"] for r in rows]) / 1000
    ret = np.array([r["episode_return_mean"] for r in rows], dtype=float)
    ok = np.array([r["success"] for r in rows], dtype=float)
    k = 5  # running mean over 5 iterations (each ~1k decisions, 4-10 episodes)
    smooth = np.convolve(ret, np.ones(k) / k, mode="valid")
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    ax[0].plot(steps, ret, ".", alpha=0.4, label="per iteration")
    ax[0].plot(steps[k - 1 :], smooth, "-", label=f"mean of {k}")
    ax[0].axhline(6.16, color="k", ls="--", lw=1, label="LOS baseline (6.16)")
    ax[0].set(xlabel="decisions (thousands)", ylabel="episode return")
    ax[0].legend(fontsize=8)
    ax[1].plot(steps, ok, ".", alpha=0.4)
    ax[1].plot(steps[k - 1 :], np.convolve(ok, np.ones(k) / k, mode="valid"), "-")
    ax[1].set(xlabel="decisions (thousands)", ylabel="success rate", ylim=(-0.05, 1.05))
    fig.suptitle("RLlib PPO, VesselNavigation-v1, 2 nodes x 1 env runner x 8 robots", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    for i in range(4, len(rows), 5):
        r = rows[i]
        print(
            f"| {r['iteration']} | {r['env_steps']} | {np.mean(ret[i - 4 : i + 1]):.2f} "
            f"| {np.mean(ok[i - 4 : i + 1]):.2f} | {r['wall_seconds'] / 60:.1f} |"
        )


if __name__ == "__main__":
    main(*sys.argv[1:])
