"""``flagellum report``: the benchmark's tables from per-episode records.

``flagellum report docs/data/benchmark`` prints the verdicts (every learned group against
the best LOS row of its suite, paired by path), the per-suite rows and the frontier, all
computed from the records (:mod:`flagellum.benchmark.report`); ``--page docs/benchmark.md``
writes them into the page's generated blocks, and ``--check`` fails (exit 1) when the page
and the records disagree.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any


def register(sub: Any) -> None:
    """Adds the ``report`` subcommand."""
    p = sub.add_parser(
        "report",
        help="the benchmark tables from per-episode records",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("records", nargs="+", help="record files or directories of them")
    p.add_argument("--page", help="update this page's <!-- generated:NAME --> blocks")
    p.add_argument("--check", action="store_true", help="with --page: exit 1 if the page is stale")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Prints the tables, or updates / checks the page."""
    from ..benchmark.report import load_records, tables, update_page

    if args.check and not args.page:
        raise ValueError("invalid input `--check`: needs --page")
    recs = load_records(args.records)
    if not recs:
        raise ValueError(f"invalid input `records`: no record in {', '.join(args.records)}")
    blocks = tables(recs)
    if args.page is None:
        for name, text in blocks.items():
            print(f"## {name}\n\n{text}\n")
        return 0
    changed = update_page(args.page, blocks, check=args.check)
    if args.check:
        if changed:
            print(
                f"flagellum: {args.page} disagrees with the records in block(s) "
                f"{', '.join(changed)}: run `flagellum report {' '.join(args.records)} "
                f"--page {args.page}`",
                file=sys.stderr,
            )
            return 1
        print(f"{args.page} agrees with {len(recs)} records")
        return 0
    print(f"{args.page}: updated {', '.join(changed) or 'nothing (already current)'}")
    return 0
