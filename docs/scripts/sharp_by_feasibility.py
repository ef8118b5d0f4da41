"""Success on `sharp` split by the reachability bound: reads `flagellum benchmark --json`
output and `docs/scripts/sharp_feasibility.py` output, prints per policy its successes on
the paths an ideal car can follow and on those it cannot (docs/benchmark.md).

    .venv/bin/python docs/scripts/sharp_by_feasibility.py BENCH.json FEASIBILITY.log
"""

from __future__ import annotations

import json
import re
import sys


def main() -> None:
    bench, feas_log = sys.argv[1], sys.argv[2]
    feas = {}
    for line in open(feas_log):
        m = re.match(r"seed (\d+): (\w+)", line)
        if m:
            feas[int(m.group(1))] = m.group(2) == "feasible"
    data = json.load(open(bench))
    suite = next(s for s in data["suites"] if s["suite"]["name"] == "sharp")
    n_f = sum(feas.values())
    print(
        f"| policy | mode | success on the {n_f} feasible paths | on the {len(feas) - n_f} others |"
    )
    print("| --- | --- | ---: | ---: |")
    for r in suite["policies"]:
        counts = {True: [0, 0], False: [0, 0]}
        for eps in r["episodes"].values():
            for e in eps:
                c = counts[feas[e["seed"]]]
                c[0] += bool(e["success"])
                c[1] += 1
        cell = {k: f"{v[0]}/{v[1]} ({v[0] / v[1]:.0%})" for k, v in counts.items()}
        print(f"| {r['name']} | {r['mode']} | {cell[True]} | {cell[False]} |")


if __name__ == "__main__":
    main()
