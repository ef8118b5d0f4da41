"""Which `sharp` paths can an ideal car of turning radius R_min follow?
(`flagellum.benchmark.feasibility`, whose docstring has the method and what it bounds):
the car under the env's switching and corridor rules.

    .venv/bin/python docs/scripts/sharp_feasibility.py [--seeds 10000:10050] [--radius 1.23]

Prints, per evaluation path, whether the ideal car gets through and the largest turn,
and the share of feasible paths (~3 minutes for the 50 evaluation paths at 1.23 m;
`--generous`, R_min 1.1 m in a 0.55 m corridor, takes far longer: its reachable sets
are larger). With R_min 1.23 m, the tightest *constant* action's turn, this is not an
upper bound on waveform-mode success: an action cycle turns on 0.92 m
(`docs/scripts/turning_cycle.py`; docs/planner.md).
"""

from __future__ import annotations

import argparse

from flagellum.benchmark.feasibility import feasible, suite_paths, turns_deg


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="sharp")
    p.add_argument("--seeds", default="10000:10050", help="A:B, the seeds A..B-1")
    p.add_argument("--radius", type=float, default=1.23, help="R_min (m)")
    p.add_argument("--corridor", type=float, default=0.5, help="corridor half-width (m)")
    p.add_argument("--generous", action="store_true", help="R_min 1.1 m, corridor 0.55 m")
    args = p.parse_args()
    if args.generous:
        args.radius, args.corridor = 1.1, 0.55
    a, b = (int(v) for v in args.seeds.split(":"))
    seeds = range(a, b)
    ok = []
    for seed, wps in zip(seeds, suite_paths(args.suite, seeds), strict=True):
        f = feasible(wps, args.radius, corridor=args.corridor)
        ok.append(f)
        t = turns_deg(wps)
        print(
            f"seed {seed}: {'feasible' if f else 'infeasible':10s} largest turn {t.max():5.1f} deg"
        )
    print(
        f"{sum(ok)}/{len(ok)} paths feasible for an ideal car of R_min {args.radius} m "
        f"in a {args.corridor} m corridor"
    )


if __name__ == "__main__":
    main()
