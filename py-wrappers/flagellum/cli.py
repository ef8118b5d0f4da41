"""The ``flagellum`` command line.

``flagellum swim``: prescribed-shape swimming of a robot under a waveform or gait table.
``flagellum speeds``: the mean-speed table of one robot over every waveform.
``flagellum configs``: the built-in configs.
``flagellum follow``: nested LOS path following (``commands/follow.py``).
``flagellum cvs`` / ``flagellum platform``: the cardiovascular model and the hydraulic platform.
``flagellum vessel``: swimming in a straight vessel with pulsatile flow.
``flagellum bench``: environment throughput (``commands/bench.py``).
``flagellum benchmark``: learned policies against LOS on the benchmark suites
(``commands/benchmark.py``).
``flagellum train`` / ``flagellum evaluate``: RL agents (``commands/train.py``, rl extra).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import Any

from . import _core
from .commands import baseline as _baseline
from .commands import bench as _bench
from .commands import benchmark as _benchmark
from .commands import cvs as _cvs
from .commands import follow as _follow
from .commands import joint_tracking
from .commands import platform as _platform
from .commands import report as _report
from .commands import soak as _soak
from .commands import train as _train
from .commands import vessel as _vessel
from .commands.options import add_key_value_option
from .config import builtin_names
from .gait import read_gait_csv
from .robot import WAVE_SHAPES, Robot


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "robot",
        nargs="?",
        default="six_link",
        help="built-in config name (%(default)s, ...) or a .toml/.json file",
    )
    add_key_value_option(
        p, help="override any config field by dotted key, e.g. body.n_links=9 or body.c_par=0.03"
    )
    p.add_argument("--periods", type=float, default=6.0, help="beat periods simulated (default 6)")
    p.add_argument(
        "--transient",
        type=float,
        default=1.0,
        help="leading periods discarded before measuring (default 1)",
    )
    p.add_argument(
        "--samples", type=int, default=50, help="samples recorded per period (default 50)"
    )
    p.add_argument(
        "--integrator",
        choices=("rk4", "adaptive"),
        default="rk4",
        help="fixed-step RK4 with the config's sim.dt, or adaptive Dormand-Prince 5(4)",
    )


# Subcommands defined in their own modules: each ``register(sub)`` adds its parser and
# sets ``handler`` (a callable taking the parsed args and returning the exit code) with
# ``parser.set_defaults(handler=...)``. Add a command by appending its register here.
_PLUGINS: list[Callable[[Any], None]] = [
    _follow.register,
    _bench.register,
    _cvs.register,
    _platform.register,
    _vessel.register,
    _baseline.register,
    _soak.register,
    _benchmark.register,
    _report.register,
    _train.register,
]


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flagellum", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    swim = sub.add_parser("swim", help="swim a robot under a waveform or gait (prescribed shape)")
    _add_robot_args(swim)
    swim.add_argument(
        "--waveform", choices=WAVE_SHAPES, help="beating waveform (default: the config's)"
    )
    swim.add_argument(
        "--alpha", type=float, help="fractional order alpha_w in [0, 1] (fractional waveform)"
    )
    swim.add_argument(
        "--gait", metavar="FILE.csv", help="gait table: time, then one column per joint (rad)"
    )
    swim.add_argument("--json", action="store_true", help="print one JSON object")
    joint_tracking.add_swim_args(swim)

    speeds = sub.add_parser("speeds", help="mean speed of a robot for every waveform (a table)")
    _add_robot_args(speeds)
    speeds.add_argument(
        "--alphas", default="0.2,0.5,0.8", help="fractional orders (comma separated)"
    )
    speeds.add_argument("--json", action="store_true", help="print JSON rows")

    for register in _PLUGINS:
        register(sub)

    cfgs = sub.add_parser("configs", help="list the built-in configs or print one")
    cfgs.add_argument("name", nargs="?", help="print this config's TOML")
    return parser


def _swim(args: argparse.Namespace) -> dict[str, Any]:
    overrides = list(args.overrides)
    if args.waveform:
        overrides.append(f"waveform.shape={json.dumps(args.waveform)}")
    if args.alpha is not None:
        shape = args.waveform or "fractional"
        if shape != "fractional":
            raise ValueError(
                f"invalid input `--alpha`: applies to the fractional waveform, not {shape}"
            )
        overrides.append('waveform.shape="fractional"')
        overrides.append(f"waveform.alpha_w={args.alpha!r}")
    if getattr(args, "controller", None):
        return joint_tracking.run_swim(args, overrides)
    robot = Robot(args.robot, overrides)
    if args.gait:
        if args.waveform or args.alpha is not None:
            raise ValueError("invalid input `--gait`: give either --gait or --waveform/--alpha")
        reference: _core.Gait | _core.Waveform = read_gait_csv(args.gait, robot.n_joints)
        label = "gait"
    else:
        reference = robot.waveform()
        label = robot.config["waveform"]["shape"]
    res = robot.swim(
        reference,
        periods=args.periods,
        transient_periods=args.transient,
        samples_per_period=args.samples,
        integrator=args.integrator,
    )
    out: dict[str, Any] = {
        "robot": robot.config["name"],
        "model": robot.config["model"],
        "n_links": robot.n_links,
        "waveform": label,
    }
    if label == "fractional":
        out["alpha_w"] = robot.config["waveform"]["alpha_w"]
    out.update(res.summary)
    return out


def _print_swim(out: dict[str, Any]) -> None:
    wave = out["waveform"] + (f" (alpha_w = {out['alpha_w']:g})" if "alpha_w" in out else "")
    dx, dy = out["net_displacement"]
    print(f"robot        {out['robot']} ({out['n_links']} links, {out['model']})")
    print(f"waveform     {wave}, period {out['period']:.4g} s")
    print(f"measured     {out['periods_measured']:.4g} periods")
    print(
        f"mean speed   {out['mean_speed'] * 1e3:.3f} mm/s  ({out['speed_body_lengths']:.4f} body lengths/s)"
    )
    print(f"forward      {out['forward_speed'] * 1e3:.3f} mm/s (along the mean heading)")
    print(
        f"displacement [{dx * 1e3:.3f}, {dy * 1e3:.3f}] mm, rotation {out['net_rotation']:.4g} rad"
    )
    print(
        f"power        joints {out['mean_joint_power'] * 1e3:.4g} mW, fluid {out['mean_dissipated_power'] * 1e3:.4g} mW"
    )


def _speeds(args: argparse.Namespace) -> list[dict[str, Any]]:
    rows = []
    alphas = [float(a) for a in args.alphas.split(",") if a.strip()]
    cases: list[tuple[str, float | None]] = [
        ("harmonic", None),
        ("quadratic", None),
        ("linear", None),
    ]
    cases += [("fractional", a) for a in alphas]
    for shape, alpha in cases:
        ns = argparse.Namespace(**vars(args), waveform=shape, alpha=alpha, gait=None)
        rows.append(_swim(ns))
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``flagellum`` console script."""
    args = _build_parser().parse_args(argv)
    try:
        handler = getattr(args, "handler", None)
        if handler is not None:
            return int(handler(args))
        if args.command == "configs":
            if args.name:
                from . import _core

                print(_core.builtin_toml(args.name))
            else:
                print("\n".join(builtin_names()))
        elif args.command == "swim":
            out = _swim(args)
            if args.json:
                print(json.dumps(out))
            elif args.controller:
                joint_tracking.print_swim(out)
            else:
                _print_swim(out)
        elif args.command == "speeds":
            rows = _speeds(args)
            if args.json:
                print(json.dumps(rows))
            else:
                print(
                    f"| waveform | alpha_w | mean speed (mm/s) | body lengths/s |  ({rows[0]['robot']})"
                )
                print("| --- | --- | --- | --- |")
                for r in rows:
                    a = f"{r['alpha_w']:g}" if "alpha_w" in r else "-"
                    print(
                        f"| {r['waveform']} | {a} | {r['mean_speed'] * 1e3:.2f} | {r['speed_body_lengths']:.4f} |"
                    )
    except (ValueError, RuntimeError) as e:
        print(f"flagellum: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Ctrl-C: one line and the shell's code for SIGINT (128 + 2), not a traceback.
        print("flagellum: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
