"""The tables of docs/planner.md, from docs/data/planner_sharp_waveform.json (and the
reachability verdicts of docs/data/sharp_feasibility.txt).

    .venv/bin/python docs/scripts/planner_table.py [DATA.json] [--write]

`--write` puts them into docs/planner.md between its `<!-- tables:start -->` and
`<!-- tables:end -->` markers (for docs/data/planner_sharp_heading.json:
`<!-- tables:heading:start -->` and `<!-- tables:heading:end -->`).

Every policy is counted on the path seeds the planner ran (the same paths for all);
`tests/test_planner.py` checks that docs/planner.md holds exactly these tables.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
from scipy.stats import binomtest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data" / "planner_sharp_waveform.json"
FEASIBILITY = ROOT / "docs" / "data" / "sharp_feasibility.txt"


def feasibility_verdicts(path: Path = FEASIBILITY) -> dict[int, bool]:
    """Path seed -> feasible for the R_min 1.23 m ideal car (``sharp_feasibility.py``)."""
    out = {}
    for line in path.read_text().splitlines():
        m = re.match(r"seed (\d+): (\w+)", line)
        if m:
            out[int(m.group(1))] = m.group(2) == "feasible"
    return out


def _median(values: list[float]) -> str:
    return f"{np.median(values):.0f}" if values else "-"


def tables(data: dict, feas: dict[int, bool]) -> str:
    """The Markdown tables (results, and by the reachability verdict)."""
    eps = data["episodes"]
    plan = [e for e in eps if e["policy"] == "planner"]
    seeds = sorted(e["path_seed"] for e in plan)
    on = set(seeds)
    groups: dict[str, dict] = {}
    for e in eps:
        if e["path_seed"] in on:
            g = groups.setdefault(e["policy"], {})
            g.setdefault(e["training_seed"], []).append(e)
    budget = [_budget_line(plan)] if plan else []
    # Rows that ran every one of the planner's seeds (per training seed); probes apart.
    probes = {k: v for k, v in groups.items() if any(len(r) < len(on) for r in v.values())}
    groups = {k: v for k, v in groups.items() if k not in probes}
    order = ["planner", "los-thesis", *sorted(set(groups) - {"planner", "los-thesis"})]
    n = len(seeds)
    lines = [
        *budget,
        "",
        f"On the {n} path seeds the planner ran ({_ranges(seeds)}):",
        "",
        "| policy | training seeds | successes (per training seed) | paths solved by any seed "
        "| mean waypoints reached | median time (s) | median energy (mJ) |",
        "| --- | ---: | --- | ---: | ---: | ---: | ---: |",
    ]
    solved: dict[str, set[int]] = {}
    for name in order:
        if name not in groups:
            continue
        runs = groups[name]
        counts = [sum(e["success"] for e in runs[k]) for k in sorted(runs, key=lambda k: k or 0)]
        ok = [e for r in runs.values() for e in r if e["success"]]
        solved[name] = {e["path_seed"] for e in ok}
        per = " + ".join(f"{c}/{n}" for c in counts)
        wp = np.mean([e["waypoints_reached"] for r in runs.values() for e in r])
        n_wp = runs[next(iter(runs))][0]["n_waypoints"]
        lines.append(
            f"| {name} | {len(runs)} | {per} | {len(solved[name])}/{n} | {wp:.1f} of {n_wp} | "
            f"{_median([e['time'] for e in ok])} | "
            f"{_median([1000 * e['energy'] for e in ok])} |"
        )
    lines += ["", "Split by the reachability verdict of `feasibility.py` (R_min 1.23 m):", ""]
    n_f = sum(feas[s] for s in seeds)
    lines += [
        f"| policy | solved of the {n_f} paths it calls feasible | "
        f"of the {n - n_f} it calls infeasible |",
        "| --- | ---: | ---: |",
    ]
    for name in solved:
        a = sum(feas[s] for s in solved[name])
        lines.append(f"| {name} | {a}/{n_f} | {len(solved[name]) - a}/{n - n_f} |")
    if "planner" in solved:
        others = set().union(*(v for k, v in solved.items() if k != "planner"))
        lines += [
            "",
            f"Paths the planner solves and no other row does: {len(solved['planner'] - others)}; "
            f"paths another row solves and the planner does not: {len(others - solved['planner'])}.",
            "",
            "Paired by path against the planner (exact two-sided sign test on the paths only "
            "one side solves):",
            "",
            "| policy | training seed | both | planner only | policy only | p |",
            "| --- | ---: | ---: | ---: | ---: | ---: |",
        ]
        mine = solved["planner"]
        for name in order:
            if name == "planner" or name not in groups:
                continue
            for ts in sorted(groups[name], key=lambda k: k or 0):
                theirs = {e["path_seed"] for e in groups[name][ts] if e["success"]}
                b, c = len(mine - theirs), len(theirs - mine)
                pv = binomtest(b, b + c, 0.5).pvalue if b + c else 1.0
                ts_cell = "-" if ts is None else ts
                lines.append(
                    f"| {name} | {ts_cell} | {len(mine & theirs)} | {b} | {c} | {pv:.2g} |"
                )
    for name, runs in probes.items():
        for r in runs.values():
            b = r[0].get("budget", {})
            cells = ", ".join(
                f"{e['path_seed']} {'solved' if e['success'] else e['end']} "
                f"({e['waypoints_reached']}/{e['n_waypoints']} wp)"
                for e in sorted(r, key=lambda e: e["path_seed"])
            )
            lines += [
                "",
                f"Probe `{name}` ({b.get('samples')} samples x {b.get('horizon')} decisions x "
                f"{b.get('iterations')} iterations, turn_radius {b.get('turn_radius')} m) on "
                f"{len(r)} paths: {cells}.",
            ]
    return "\n".join(lines) + "\n"


def _budget_line(plan: list[dict]) -> str:
    b = plan[0]["budget"]
    if any(e["budget"] != b for e in plan):
        raise ValueError("invalid data: the planner's episodes have different budgets")
    cost = [e["cost"] for e in plan]
    dec = sum(c["decisions"] for c in cost)
    env = sum(c["env_decisions"] for c in cost) / dec
    sec = sum(c["seconds"] for c in cost) / dec
    return (
        f"Budget: {b['samples']} samples x {b['horizon']} decisions x {b['iterations']} "
        f"CEM iterations = {b['env_decisions_per_plan']} simulated env decisions per plan, "
        f"one plan every {b['replan']} decisions ({b['env_decisions_per_decision']:g} per "
        f"decision). Measured over the {len(plan)} episodes ({dec} decisions): {env:.0f} "
        f"simulated env decisions and {sec:.2f} s of wall time per decision (one process on "
        f"the shared 2-core machine, nice 10)."
    )


def _ranges(seeds: list[int]) -> str:
    out, start = [], None
    for i, s in enumerate(seeds):
        if start is None:
            start = s
        if i + 1 == len(seeds) or seeds[i + 1] != s + 1:
            out.append(f"{start}" if start == s else f"{start}-{s}")
            start = None
    return ", ".join(out)


PAGE = ROOT / "docs" / "planner.md"
#: The data files the page shows, by the name of their markers.
BLOCKS = {"": DATA, "heading:": ROOT / "docs" / "data" / "planner_sharp_heading.json"}


def markers(name: str) -> tuple[str, str]:
    """The start and end markers of block ``name`` ("" or "heading:")."""
    return f"<!-- tables:{name}start -->\n", f"<!-- tables:{name}end -->"


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--write"]
    path = Path(args[0]) if args else DATA
    text = tables(json.loads(path.read_text()), feasibility_verdicts())
    if "--write" not in sys.argv:
        sys.stdout.write(text)
        return
    name = next(k for k, v in BLOCKS.items() if v.resolve() == path.resolve())
    start, end = markers(name)
    page = PAGE.read_text()
    a, b = page.index(start) + len(start), page.index(end)
    PAGE.write_text(page[:a] + "\n" + text + "\n" + page[b:])


if __name__ == "__main__":
    main()
