"""Learning curves of a training study: the EvalCallback's success rate (16 episodes on
training seeds 9000-9015, never an evaluation seed) against decisions, per configuration,
each training seed a thin line and their mean a thick one.

    .venv/bin/python docs/scripts/learning_curves.py [runs/study] [docs/img/learning_curves.png]
"""

from __future__ import annotations

import re
import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main() -> None:
    study = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/study")
    out = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/img/learning_curves.png")
    groups: dict[str, list[tuple[np.ndarray, np.ndarray]]] = defaultdict(list)
    for f in sorted(study.glob("*_s*/eval/evaluations.npz")):
        run = f.parent.parent.name
        e = np.load(f)
        if "successes" not in e.files or len(e["timesteps"]) == 0:
            continue
        groups[re.sub(r"_s\d+$", "", run)].append((e["timesteps"], e["successes"].mean(1)))
    cols = min(3, len(groups))
    rows = -(-len(groups) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.2 * rows), squeeze=False)
    for ax in axes.flat[len(groups) :]:
        ax.axis("off")
    for ax, (name, runs) in zip(axes.flat, sorted(groups.items()), strict=False):
        for t, s in runs:
            ax.plot(t / 1e3, 100 * s, lw=0.8, alpha=0.5, color="C0")
        n = min(len(t) for t, _ in runs)
        ax.plot(runs[0][0][:n] / 1e3, 100 * np.mean([s[:n] for _, s in runs], 0), lw=2, color="C0")
        ax.set_title(f"{name} ({len(runs)} seed{'s' * (len(runs) > 1)})", fontsize=9)
        ax.set_xlabel("decisions (thousands)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    for row in axes:
        row[0].set_ylabel("success on training seeds (%)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
