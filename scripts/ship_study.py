"""Ship a trained study's models: copy each seed's model to ``agents/policies/`` and list
it in ``agents/policies/index.toml`` (docs/benchmark.md, "How to add an agent").

    .venv/bin/python scripts/ship_study.py ppo_sharp_waveform --group ppo-sharp-waveform \
        --suites sharp [--study runs/study] [--model best_model] [--notes "..."]

Takes every ``<study>/<config>_s<seed>/`` with a finished ``model.zip``; the shipped file
is ``best_model.zip`` by default (chosen by the run's EvalCallback on training seeds
9,000-9,015, never an evaluation seed) or ``model.zip`` (the final one). Reads the env id,
action mode, algorithm, seed, steps, hyperparameters and env keywords from the run's
resolved ``config.toml``, and the commit, source config and env streams from its
``run.json``; the shipped step is the evaluation at which the ``EvalCallback`` saved
``best_model.zip`` (the first best mean return in ``eval/evaluations.npz``), or the run's
last step for ``model``. Replaces the index entries of the same group.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import tomllib

from flagellum.agents.common import to_toml

ROOT = Path(__file__).resolve().parent.parent
POLICIES = ROOT / "agents" / "policies"
MAX_BYTES = 2 * 1024 * 1024


def shipped_step(run: Path, model: str, done: int) -> int:
    """The training step of the shipped file: for ``best_model`` the first evaluation with
    the best mean return (SB3's ``EvalCallback`` saves on a strict improvement)."""
    if model == "model":
        return done
    ev = np.load(run / "eval" / "evaluations.npz")
    means = ev["results"].mean(axis=1)
    return int(ev["timesteps"][int(np.argmax(means))])


def entry(run: Path, group: str, suites: list[str], model: str, notes: str) -> tuple[str, Path]:
    """The index entry of one run and the file to copy."""
    cfg = tomllib.loads((run / "config.toml").read_text())
    seed = int(cfg["seed"])
    name = f"{group}-s{seed}"
    src = run / f"{model}.zip"
    if src.stat().st_size > MAX_BYTES:
        sys.exit(f"{src}: {src.stat().st_size} bytes, over the 2 MB a shipped policy may have")
    kwargs = cfg.get("env_kwargs", {})
    info = json.loads((run / "run.json").read_text())
    done = int(info["timesteps_done"])
    source = Path(info["command"][2]) if len(info["command"]) > 2 else None
    record: dict = {
        "name": name,
        "group": group,
        "suites": suites,
        "env_id": cfg["env_id"],
        "action_mode": kwargs.get("action_mode", "waveform"),
        "algorithm": cfg["algorithm"],
        "file": name.replace("-", "_") + ".zip",
        "training_seed": seed,
        "timesteps": done,
        "shipped_step": shipped_step(run, model, done),
        "commit": str(info.get("commit") or "unknown"),
        "config": f"configs/agents/{source.name}" if source is not None else "unknown",
    }
    if "env_streams" in info:
        record["env_streams"] = [int(x) for x in info["env_streams"]]
    if notes:
        record["notes"] = notes
    if kwargs:
        record["env_kwargs"] = kwargs
    if cfg.get("hyperparams"):
        record["hyperparams"] = cfg["hyperparams"]
    return "[[policy]]\n" + to_toml(record, "policy.") + "\n", src


def drop_group(text: str, group: str) -> str:
    """The index without the ``[[policy]]`` blocks of ``group``."""
    blocks = re.split(r"(?m)^(?=\[\[policy\]\])", text)
    keep = [b for b in blocks if f'group = "{group}"' not in b]
    return "".join(keep).rstrip() + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("config", help="the agent config's stem, e.g. ppo_sharp_waveform")
    p.add_argument("--group", required=True)
    p.add_argument("--suites", required=True, help="comma-separated suite names")
    p.add_argument("--study", default=str(ROOT / "runs" / "study"))
    p.add_argument("--model", choices=["best_model", "model"], default="best_model")
    p.add_argument("--notes", default="")
    args = p.parse_args()
    runs = sorted(
        r for r in Path(args.study).glob(f"{args.config}_s*") if (r / "model.zip").exists()
    )
    if not runs:
        sys.exit(f"no finished runs {args.study}/{args.config}_s*")
    index = POLICIES / "index.toml"
    text = drop_group(index.read_text(), args.group)
    for run in runs:
        block, src = entry(run, args.group, args.suites.split(","), args.model, args.notes)
        dst = POLICIES / re.search(r'file = "([^"]+)"', block).group(1)
        shutil.copyfile(src, dst)
        text += "\n" + block
        print(f"shipped {src} -> {dst.relative_to(ROOT)}")
    index.write_text(text)


if __name__ == "__main__":
    main()
