"""``flagellum bench``: env-steps per second of the Swim task, single and batched, against
MuJoCo's Swimmer-v5 (when ``gymnasium[mujoco]`` is installed), and of PathFollowing, single
and batched."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from typing import Any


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
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Runs the benchmark and prints the table."""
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
