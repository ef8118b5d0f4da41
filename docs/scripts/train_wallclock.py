"""Learning curves against wall-clock time from ``flagellum bench --train ... --json`` reports.

    python docs/scripts/train_wallclock.py OUT.png LABEL=REPORT.json [LABEL=REPORT.json ...]

A REPORT may also be several RLlib runs, ``LABEL=a/results.json,b/results.json`` (one
``python -m flagellum.rllib train --solve`` run per training seed): read as one report of
the same form (:func:`rllib_report`).

One panel per report (a config on its suite): per training seed, the deterministic success
on the model-selection episodes at each evaluation (markers) and the success of the last
100 training episodes (stochastic actions, thin line), against the wall time since
training started; the dashed line is the target.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def rllib_report(paths: list[str]) -> dict:
    """``flagellum bench --train``'s report form from RLlib ``results.json`` files: per run,
    the evaluations (``eval_success``) as the curve and the training episodes' success of
    every iteration as the training curve, against the wall time since training started."""
    runs = []
    target = None
    for path in paths:
        rec = json.loads(Path(path).read_text())
        solve = rec["solve"]
        target = solve["target"]
        hist = rec["history"]
        curve = [
            (h["env_steps"], h["wall_seconds"], h["eval_success"])
            for h in hist
            if "eval_success" in h
        ]
        train = [(h["env_steps"], h["wall_seconds"], h.get("success") or 0.0) for h in hist]
        end = solve["solved"] or {
            "decisions": hist[-1]["env_steps"],
            "wall_seconds": hist[-1]["wall_seconds"],
        }
        runs.append(
            {
                "seed": rec["seed"],
                "solved": solve["solved"] is not None,
                "decisions": end["decisions"],
                "wall_s": end["wall_seconds"],
                "curve": curve,
                "train_curve": train,
            }
        )
    return {"target": target, "runs": runs}


def load_report(spec: str) -> dict:
    """One report: a ``flagellum bench --train --json`` file, or RLlib runs (comma-separated)."""
    paths = spec.split(",")
    rep = json.loads(Path(paths[0]).read_text())
    return rllib_report(paths) if "history" in rep else rep


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out, specs = Path(argv[0]), [a.split("=", 1) for a in argv[1:]]
    cols = min(2, len(specs))
    rows = -(-len(specs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.0 * cols, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(specs) :]:
        ax.set_visible(False)
    for ax, (label, path) in zip(axes.flat, specs, strict=False):
        rep = load_report(path)
        for k, run in enumerate(rep["runs"]):
            color = f"C{k}"
            if run.get("train_curve"):
                t = [w for _, w, _ in run["train_curve"]]
                s = [100 * r for _, _, r in run["train_curve"]]
                ax.plot(t, s, color=color, lw=0.8, alpha=0.6)
            t = [w for _, w, _ in run["curve"]]
            s = [100 * r for _, _, r in run["curve"]]
            end = f"solved {run['wall_s']:.0f} s" if run["solved"] else "not solved"
            ax.plot(t, s, "o-", color=color, ms=4, label=f"seed {run['seed']}: {end}")
        ax.axhline(100 * rep["target"], color="k", ls="--", lw=0.8)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("success (%)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(
        "Deterministic success on training seeds (markers) and of training episodes (lines)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
