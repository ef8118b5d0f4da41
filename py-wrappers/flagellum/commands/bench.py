"""``flagellum bench``: env-steps per second of the Swim task, single and batched, against
MuJoCo's Swimmer-v5 (when ``gymnasium[mujoco]`` is installed), and of the path tasks, single
and batched; with ``--train CONFIG``, the time to solve a path task from scratch
(:mod:`flagellum.agents.solve`) and, with ``--train-throughput``, the end-to-end training
rate beside the env's own batch rate."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..threads import add_arguments as add_thread_arguments


def _ints(text: str) -> list[int]:
    try:
        vals = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"invalid input `{text}`: expected comma-separated integers") from None
    if not vals or any(v < 1 for v in vals):
        raise ValueError(f"invalid input `{text}`: expected integers >= 1")
    return vals


def register(sub: Any) -> None:
    """Adds the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="env-steps/s of Swim (single, native batch) vs Swimmer-v5")
    p.add_argument("--batch", default="1,16,64,256,1024", help="batch sizes (%(default)s)")
    p.add_argument("--threads", default="1,2", help="thread counts (%(default)s)")
    p.add_argument("--path-batch", default="64,256", help="path-task batch sizes (%(default)s)")
    p.add_argument(
        "--path-modes",
        default="waveform,heading,joint,torque",
        help="path-task action modes (%(default)s)",
    )
    p.add_argument("--seconds", type=float, default=1.0, help="wall time per case (%(default)s s)")
    p.add_argument("--no-mujoco", action="store_true", help="skip Swimmer-v5 even if installed")
    p.add_argument("--json", action="store_true", help="print JSON rows instead of the table")
    t = p.add_argument_group("training (--train CONFIG)")
    t.add_argument(
        "--train",
        metavar="CONFIG",
        help="agent config (a path, or a name in configs/agents): time to solve it from "
        "scratch per training seed instead of the env table",
    )
    t.add_argument("--seeds", default="0,1,2", help="training seeds (%(default)s)")
    t.add_argument("--target", type=float, default=0.9, help="success to reach (%(default)s)")
    t.add_argument("--eval-every", type=int, help="decisions between evaluations")
    t.add_argument(
        "--eval-gate",
        type=float,
        default=0.0,
        help="evaluate only once this share of the last 100 training episodes succeeded "
        "(%(default)s; 0: every time)",
    )
    t.add_argument("--max-timesteps", type=int, help="budget per seed (default the config's)")
    t.add_argument(
        "--train-throughput",
        type=int,
        metavar="N",
        help="instead: train N decisions (no evaluation) and report decisions/s beside the "
        "batch's own rate",
    )
    add_thread_arguments(t)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Runs the benchmark and prints the table."""
    if args.train:
        return _run_train(args)
    if not (args.seconds > 0 and args.seconds <= 600):
        raise ValueError(f"invalid input `--seconds`: must be in (0, 600], got {args.seconds}")
    from ..envs.bench import run as run_bench
    from ..envs.bench import table

    rows = run_bench(
        _ints(args.batch),
        _ints(args.threads),
        args.seconds,
        mujoco=not args.no_mujoco,
        path_batch_sizes=_ints(args.path_batch),
        path_modes=[m.strip() for m in args.path_modes.split(",") if m.strip()],
    )
    if args.json:
        print(json.dumps([asdict(r) for r in rows]))
    else:
        print(table(rows))
    return 0


def config_path(name: str) -> Path:
    """An agent config from a path, or a name of the shipped agent configs (``configs/agents``)."""
    from ..resources import agent_config

    return agent_config(name, "--train")


def _run_train(args: argparse.Namespace) -> int:
    from ..agents.common import load_config
    from ..agents.solve import solve_report, table
    from ..agents.throughput import measure, throughput_table

    src = config_path(args.train)
    over: dict[str, Any] = {}
    threads = {
        k: v for k, v in (("env", args.env_threads), ("torch", args.torch_threads)) if v is not None
    }
    if threads:
        over["threads"] = threads
    cfg = load_config(src, overrides=over)
    if args.train_throughput:
        rows = measure(cfg, args.train_throughput)
        print(json.dumps(rows) if args.json else throughput_table(src.stem, rows))
        return 0
    try:
        seeds = [int(v) for v in args.seeds.split(",") if v.strip()]
    except ValueError:
        raise ValueError(
            f"invalid input `--seeds`: expected integers, got {args.seeds!r}"
        ) from None
    if not seeds:
        raise ValueError("invalid input `--seeds`: expected at least one seed")

    def show(r: Any) -> None:
        n, wall, rate = r.curve[-1]
        print(f"  seed {r.seed}: {n:>8,} decisions {wall:7.1f} s  success {rate:.0%}", flush=True)

    report = solve_report(
        cfg,
        src.stem,
        seeds,
        args.target,
        args.eval_every,
        args.max_timesteps,
        progress=None if args.json else show,
        gate=args.eval_gate,
    )
    print(json.dumps(report.to_json()) if args.json else table(report))
    return 0
