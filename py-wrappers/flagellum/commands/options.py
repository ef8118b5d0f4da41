"""Command-line options and values that several subcommands share."""

from __future__ import annotations

import argparse
import json
from typing import Any


def add_key_value_option(
    p: Any, flag: str = "--set", dest: str = "overrides", help: str | None = None
) -> None:
    """Adds a repeatable ``KEY=VALUE`` option to the parser or group ``p``, collected into a
    list at ``dest`` (empty when not given)."""
    p.add_argument(flag, dest=dest, action="append", default=[], metavar="KEY=VALUE", help=help)


def gains_json(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--gains`` option's JSON object; a ValueError naming ``--gains`` otherwise."""
    try:
        gains = json.loads(args.gains)
    except json.JSONDecodeError as e:
        raise ValueError(f"invalid input `--gains`: not JSON ({e})") from e
    if not isinstance(gains, dict):
        raise ValueError("invalid input `--gains`: must be a JSON object")
    return gains
