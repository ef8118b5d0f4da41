"""Screen trained runs for the energy sweep (issue 21): each run's ``best_model.zip`` on a
suite's path generator at *screening* seeds 9,100-9,163 (below 10,000: no evaluation seed,
and outside both the training env streams of seeds 0-4 with 64 envs, 0-319, and the
model-selection seeds 9,000-9,015); success and the median energy per metre (J/m, fluid
energy over path length) of the finished episodes. Used only to pick which energy weights
get 5 seeds; the benchmark's evaluation seeds never are.

    PYTHONPATH=py-wrappers .venv/bin/python scripts/energy_screen.py runs/energy [--suite sharp]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import tomllib

from flagellum.benchmark.runner import run_policy
from flagellum.benchmark.suites import load_suite

SEEDS = list(range(9_100, 9_164))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("study", help="a directory of runs (each with best_model.zip)")
    p.add_argument("--suite", default="sharp")
    p.add_argument("--model", default="best_model")
    args = p.parse_args()
    from stable_baselines3 import PPO

    suite = load_suite(args.suite)
    for run in sorted(Path(args.study).glob("*_s*")):
        f = run / f"{args.model}.zip"
        if not (run / "model.zip").exists() or not f.exists():
            continue
        cfg = tomllib.loads((run / "config.toml").read_text())
        kw = cfg.get("env_kwargs", {})
        model = PPO.load(f, device="cpu")
        eps = run_policy(model, suite, SEEDS, {"action_mode": kw["action_mode"]}, keep_track=False)
        ok = [e for e in eps if e.success]
        epm = np.median([e.energy_per_metre for e in ok]) if ok else float("nan")
        energy = np.median([e.energy for e in ok]) if ok else float("nan")
        print(
            f"{run.name:40s} w={kw.get('energy_weight', 0.0):<5g} success {len(ok)}/{len(eps)} "
            f"median {1e3 * epm:6.0f} mJ/m  {energy:5.2f} J a path"
        )


if __name__ == "__main__":
    main()
