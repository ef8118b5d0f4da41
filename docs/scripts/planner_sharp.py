"""The planner bound on `sharp` in the waveform mode, and LOS and PPO on the same seeds.

    .venv/bin/python docs/scripts/planner_sharp.py planner --seeds 10000:10010 --out FILE
    .venv/bin/python docs/scripts/planner_sharp.py baselines --seeds 10000:10050 --out FILE
    .venv/bin/python docs/scripts/planner_sharp.py merge FILE... --out docs/data/planner_sharp_waveform.json

`planner` appends one JSON line per finished episode to `--out` (nothing is lost when the
run is stopped; seeds already in the file are skipped); `baselines` runs `los-thesis`
and every shipped policy of the group `ppo-sharp-MODE` (`--mode`, default waveform) on
the seeds and writes their lines; `merge` joins line files into the data file (one record per suite,
policy, training seed and path seed) that `docs/scripts/planner_table.py` reads.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

SUITE = "sharp"
MODE = "waveform"


def _commit() -> str:
    root = Path(__file__).resolve().parents[2]
    r = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True)
    return r.stdout.decode().strip()


def _seeds(text: str) -> list[int]:
    """``A:B`` or ``A:B:STEP`` (the seeds of ``range(A, B, STEP)``) or ``S,S,...``."""
    if "," in text:
        return [int(v) for v in text.split(",")]
    return list(range(*(int(v) for v in text.split(":"))))


def _record(m, policy: str, training_seed, extra: dict, mode: str = MODE) -> dict:
    return {
        "suite": SUITE,
        "mode": mode,
        "policy": policy,
        "training_seed": training_seed,
        "path_seed": m.seed,
        "success": bool(m.success),
        "end": m.end,
        "time": m.time,
        "energy": m.energy,
        "energy_per_metre": m.energy_per_metre,
        "waypoints_reached": m.waypoints_reached,
        "n_waypoints": m.n_waypoints,
        "decisions": m.decisions,
        **extra,
    }


def _append(path: Path, rec: dict) -> None:
    with path.open("a") as f:
        f.write(json.dumps(rec) + "\n")


def run_planner_cmd(args: argparse.Namespace) -> None:
    from flagellum.benchmark.planner import PlannerBudget, planner_spec, run_planner
    from flagellum.benchmark.suites import load_suite

    out = Path(args.out)
    done = set()
    if out.exists():
        done = {json.loads(line)["path_seed"] for line in out.read_text().splitlines() if line}
    seeds = [s for s in _seeds(args.seeds) if s not in done]
    budget = PlannerBudget(**json.loads(args.budget))
    spec = planner_spec(budget, args.mode)
    commit = _commit()

    def on_episode(m, cost) -> None:
        extra = {"budget": spec, "cost": cost, "commit": commit}
        rec = _record(m, args.name, None, extra, args.mode)
        _append(out, rec)
        print(
            f"seed {m.seed}: {m.end:10s} {m.waypoints_reached}/{m.n_waypoints} wp, "
            f"{m.time:.1f} s, {cost['seconds_per_decision']:.2f} s/decision",
            flush=True,
        )

    run_planner(load_suite(SUITE), seeds, budget, args.mode, on_episode=on_episode)


def run_baselines_cmd(args: argparse.Namespace) -> None:
    import torch

    from flagellum.benchmark.baselines import baselines, run_spec
    from flagellum.benchmark.shipped import load_index
    from flagellum.benchmark.suites import load_suite

    torch.set_num_threads(1)
    suite = load_suite(SUITE)
    seeds = _seeds(args.seeds)
    commit = _commit()
    out = Path(args.out)
    specs = [s for s in baselines(SUITE, args.mode) if s.name == "los-thesis"]
    group = f"ppo-sharp-{args.mode}"
    specs += [p.spec() for p in load_index() if p.group == group]
    for spec in specs:
        eps = run_spec(spec, suite, seeds, keep_track=False)
        for m in eps:
            extra = {"params": spec.params, "commit": commit}
            _append(out, _record(m, spec.name, spec.seed, extra, args.mode))
        print(f"{spec.name} s{spec.seed}: {sum(m.success for m in eps)}/{len(eps)}", flush=True)


def merge_cmd(args: argparse.Namespace) -> None:
    recs: dict[tuple, dict] = {}
    for f in args.files:
        for line in Path(f).read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                recs[(r["suite"], r["policy"], r["training_seed"], r["path_seed"])] = r
    rows = sorted(
        recs.values(), key=lambda r: (r["policy"], r["training_seed"] or 0, r["path_seed"])
    )
    modes = ", ".join(sorted({r["mode"] for r in rows}))
    data = {
        "about": (
            f"Per-episode records on the sharp suite, {modes} mode: the planner "
            "(flagellum.benchmark.planner, CEM-MPC on env copies, its budget and measured cost "
            "per record), los-thesis and the shipped ppo-sharp policies of the mode on the same "
            "path seeds (docs/scripts/planner_sharp.py; docs/planner.md)"
        ),
        "episodes": rows,
    }
    Path(args.out).write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    print(f"{len(rows)} records -> {args.out}")


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("planner")
    a.add_argument("--seeds", default="10000:10050")
    a.add_argument("--out", required=True)
    a.add_argument("--budget", default="{}", help="PlannerBudget fields as JSON")
    a.add_argument("--name", default="planner", help="the policy name of the records")
    a.add_argument("--mode", default=MODE, help="the action mode (waveform or heading)")
    b = sub.add_parser("baselines")
    b.add_argument("--seeds", default="10000:10050")
    b.add_argument("--out", required=True)
    b.add_argument("--mode", default=MODE, help="the action mode (waveform or heading)")
    c = sub.add_parser("merge")
    c.add_argument("files", nargs="+")
    c.add_argument("--out", required=True)
    args = p.parse_args(argv)
    np.seterr(all="ignore")
    {"planner": run_planner_cmd, "baselines": run_baselines_cmd, "merge": merge_cmd}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
