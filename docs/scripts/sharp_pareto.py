"""The Pareto front on a suite (issue 21): success against energy per metre of path, every
policy row of the committed records (ideal actuation, fluid dissipation), LOS's rows on the
same axes, each with its 95 % intervals (success: paths and training seeds; energy per
metre: the bootstrap of the median over finished episodes), and the goal's box (>= 90 %
success at <= 1.5x the best LOS row's energy per metre). The numbers are
``flagellum.benchmark.report.pareto_rows``, the same as the page's ``pareto`` table.

    .venv/bin/python docs/scripts/sharp_pareto.py [docs/data/benchmark] [docs/img/sharp_pareto.png] [sharp]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from flagellum.benchmark.report import LOS_ROWS, load_records, pareto_rows


def main() -> None:
    data = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/data/benchmark")
    out = Path(sys.argv[2] if len(sys.argv) > 2 else "docs/img/sharp_pareto.png")
    suite = sys.argv[3] if len(sys.argv) > 3 else "sharp"
    rows = [r for r in pareto_rows(load_records([data])) if r["suite"] == suite]
    rows = [r for r in rows if np.isfinite(r["energy_per_metre"])]
    if not rows:
        sys.exit(f"no finished episodes of suite {suite!r} in {data}")
    fig, ax = plt.subplots(figsize=(7.6, 4.8))
    best = next(r for r in rows if r["best_los"] == f"{r['policy']} ({r['mode']})")
    goal = 1.5 * 1e3 * best["energy_per_metre"]
    ax.fill_between([0, goal], 0.9, 1.05, color="C2", alpha=0.12, lw=0, label="goal")
    front = sorted((r for r in rows if r["front"]), key=lambda r: r["energy_per_metre"])
    ax.step(
        [1e3 * r["energy_per_metre"] for r in front],
        [r["success"] for r in front],
        where="post",
        color="0.6",
        lw=1,
        zorder=0,
        label="Pareto front",
    )
    seen: set[str] = set()
    for r in rows:
        x, y = 1e3 * r["energy_per_metre"], r["success"]
        xlo, xhi = (1e3 * v for v in r["energy_per_metre_interval"])
        ylo, yhi = r["success_interval"]
        name = f"{r['policy']} ({r['mode']})"
        if r["policy"] in LOS_ROWS:
            kind = f"LOS rows, {r['mode']} mode"
            style = {"marker": "s", "color": "C3" if r["mode"] == "waveform" else "C1"}
            text = f"best LOS: {name}" if r is best else ""
        elif r["kind"] == "bound":
            kind, style, text = "planner (bound)", {"marker": "D", "color": "0.3"}, "planner"
        elif r["kind"] == "learned":
            w = r["energy_weight"] or 0.0
            kind = "PPO, energy on the reward" if w else "PPO, energy_weight 0"
            style = {"marker": "o", "color": "C0" if w else "C4"}
            text = r["policy"] if not w else f"w = {w:g}"
        else:
            kind, style, text = "random", {"marker": "x", "color": "0.5"}, ""
        ax.errorbar(
            x,
            y,
            xerr=[[x - xlo], [xhi - x]],
            yerr=[[y - ylo], [yhi - y]],
            ms=6,
            lw=0.8,
            capsize=2,
            ls="none",
            label=None if kind in seen else kind,
            **style,
        )
        seen.add(kind)
        if text:
            up = r["kind"] == "learned" and bool(r["energy_weight"])
            off = (-12, 7) if up else (5, -10)
            ax.annotate(text, (x, y), textcoords="offset points", xytext=off, fontsize=7)
    ax.set_xlim(0, None)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("fluid energy per metre of path (mJ/m; median over finished episodes)")
    ax.set_ylabel("success (50 evaluation paths x training seeds)")
    ax.set_title(
        f"{suite}: success against energy per metre (ideal actuation), 95 % intervals\n"
        f"goal: >= 90 % success at <= 1.5x the best LOS row's energy per metre ({goal:.0f} mJ/m)",
        fontsize=8.5,
    )
    ax.legend(fontsize=7, loc="center right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
