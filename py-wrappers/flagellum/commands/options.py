"""Command-line options and values that several subcommands share."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..joint_tracking import ACTUATORS, CONTROLLERS


def add_key_value_option(
    p: Any, flag: str = "--set", dest: str = "overrides", help: str | None = None
) -> None:
    """Adds a repeatable ``KEY=VALUE`` option to the parser or group ``p``, collected into a
    list at ``dest`` (empty when not given)."""
    p.add_argument(flag, dest=dest, action="append", default=[], metavar="KEY=VALUE", help=help)


def add_joint_controller_options(p: Any, controller_help: str) -> None:
    """Adds the joint level of ``swim`` and ``follow`` to the parser or group ``p``:
    ``--controller`` (described by ``controller_help``), ``--actuator``, ``--gains`` (JSON,
    read by :func:`gains_json`) and ``--ts``."""
    p.add_argument("--controller", choices=CONTROLLERS, help=controller_help)
    p.add_argument(
        "--actuator",
        choices=ACTUATORS,
        help="actuator for --controller (default dc for pid/pdmu, torque for pfl)",
    )
    p.add_argument(
        "--gains",
        metavar="JSON",
        default="{}",
        help='joint controller parameters, e.g. \'{"kp": 400, "ki": 20, "kd": 3}\' (default: Table 6.1 ITAE)',
    )
    p.add_argument(
        "--ts", type=float, default=1e-4, help="joint controller sample time in s (default 1e-4)"
    )


def gains_json(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--gains`` option's JSON object; a ValueError naming ``--gains`` otherwise."""
    try:
        gains = json.loads(args.gains)
    except json.JSONDecodeError as e:
        raise ValueError(f"invalid input `--gains`: not JSON ({e})") from e
    if not isinstance(gains, dict):
        raise ValueError("invalid input `--gains`: must be a JSON object")
    return gains
