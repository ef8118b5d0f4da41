"""``flagellum benchmark``: the shipped learned policies and the baselines (``los-thesis``,
``los-tuned``, ``random`` in the waveform and heading modes) on the benchmark suites'
evaluation seeds (10_000 and up): the table with 95 % intervals, the verdict of each
learned policy against the better LOS, a JSON file and a figure. Nothing is trained.

``flagellum benchmark --tune``: searches ``los-tuned``'s and ``los-anticipate``'s gains per
suite and mode by CMA-ES on training seeds (0-19) and writes them, with each search's
history, to ``configs/benchmarks/los_tuned.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

MODES = ("waveform", "heading")


def register(sub: Any) -> None:
    """Adds the ``benchmark`` subcommand."""
    p = sub.add_parser(
        "benchmark",
        help="learned policies against the LOS controller on the benchmark suites",
        description=__doc__.splitlines()[0],
    )
    p.add_argument(
        "--suite",
        default="all",
        help="a suite name, a comma-separated list, 'all' (every suite but the frontier), "
        "or 'upstream-frontier' (default %(default)s)",
    )
    p.add_argument("--episodes", type=int, help="episodes per suite (default the suite's n_eval)")
    p.add_argument("--modes", default="waveform,heading", help="baseline modes (%(default)s)")
    p.add_argument("--no-learned", action="store_true", help="baselines only")
    p.add_argument("--no-baselines", action="store_true", help="shipped policies only")
    p.add_argument("--index", help="policy index (default: the shipped policies' index.toml)")
    p.add_argument(
        "--policy",
        metavar="FILE.zip",
        help="your own SB3 model instead of the shipped policies (needs --mode)",
    )
    p.add_argument("--mode", help="--policy's action mode (waveform, heading, joint, torque)")
    p.add_argument(
        "--algorithm", default="PPO", help="--policy's SB3 algorithm (default %(default)s)"
    )
    p.add_argument(
        "--groups",
        help="only these learned groups of the index (comma-separated; default every one "
        "listed for the suites)",
    )
    p.add_argument("--json", metavar="FILE", help="write every figure and episode as JSON")
    p.add_argument(
        "--records",
        metavar="FILE",
        help="write the per-episode records (the input of `flagellum report`; "
        "docs/data/benchmark/ holds the committed ones)",
    )
    p.add_argument(
        "--actuation",
        choices=("ideal", "motor"),
        default="ideal",
        help="joint actuation of every policy: ideal servos or the thesis's PID + DC motors "
        "(%(default)s)",
    )
    p.add_argument("--plot", metavar="FILE", help="save the figure (tracks, success, time)")
    p.add_argument("--tracks", type=int, default=3, help="episodes drawn per policy (%(default)s)")
    p.add_argument(
        "--tune",
        action="store_true",
        help="search the LOS baselines' gains on training seeds (CMA-ES) and save them",
    )
    p.add_argument(
        "--baseline",
        default="los-tuned,los-anticipate",
        help="with --tune: the baselines to search (%(default)s)",
    )
    p.add_argument(
        "--budget",
        type=int,
        default=40,
        help="with --tune: evaluations per search, each one episode per tuning seed (%(default)s)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def _progress(total: int, desc: str, off: bool) -> Any:
    if off:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm ships with the rl extra
        return None
    return tqdm(total=total, desc=desc, unit="episode", file=sys.stderr)


def _run_with_progress(
    run: Callable[..., Any],
    s: Any,
    name: str,
    episodes: int,
    total: int,
    index: list[Any],
    modes: list[str],
    args: argparse.Namespace,
) -> Any:
    """``run`` (``bench.run_suite`` or ``bench.run_frontier``) on the suite or frontier ``s``
    with ``episodes`` per case, behind a progress bar of ``total`` episodes named ``name``."""
    bar = _progress(total, name, args.no_progress)
    out = run(
        s,
        index,
        modes,
        episodes,
        not args.no_baselines,
        bar.update if bar else None,
        actuation=args.actuation,
    )
    if bar:
        bar.close()
    return out


def _suites(arg: str) -> list[str]:
    from ..benchmark.suites import benchmarks_dir, suite_names

    if arg == "all":
        names = [n for n in suite_names() if n != "upstream-frontier"]
        if not names:
            raise ValueError(
                f"invalid input `--suite`: 'all' found no suite in {benchmarks_dir()} "
                "(the package data; FLAGELLUM_ROOT, if set, must hold configs/benchmarks)"
            )
        return names
    names = [s.strip() for s in arg.split(",") if s.strip()]
    if not names:
        raise ValueError(f"invalid input `--suite`: no suite named in {arg!r}")
    return names


def _index(args: argparse.Namespace, loaded: dict[str, Any]) -> list[Any]:
    """The learned policies: ``--policy`` (a user's model) or the index."""
    from ..benchmark.shipped import load_index, user_policy

    if args.policy is None:
        if args.mode is not None:
            raise ValueError("invalid input `--mode`: it is --policy's action mode (no --policy)")
        return load_index(args.index)
    if args.index is not None:
        raise ValueError("invalid input `--policy`: give --policy or --index, not both")
    if args.mode is None:
        raise ValueError("invalid input `--mode`: --policy needs its action mode")
    return [user_policy(args.policy, args.mode, args.algorithm, loaded)]


def _check_output(flag: str, path: str | None) -> None:
    """An output file's directory must exist before hours of evaluation, not after."""
    if path is None:
        return
    d = Path(path).expanduser().resolve().parent
    if not d.is_dir():
        raise ValueError(f"invalid input `{flag}`: no such directory {d}")
    if Path(path).is_dir():
        raise ValueError(f"invalid input `{flag}`: {path} is a directory, expected a file")


def _write_json(
    path: str,
    args: argparse.Namespace,
    modes: list[str],
    results: list,
    frontier: Any,
    error: str | None = None,
) -> None:
    out = {
        "command": sys.argv,
        "episodes": args.episodes,
        "modes": modes,
        "python": platform.python_version(),
        "complete": error is None,
        "suites": [r.to_json(tracks=args.tracks) for r in results],
        "frontier": None if frontier is None else frontier.to_json(),
    }
    if error is not None:
        out["error"] = error
    with open(path, "w") as f:
        json.dump(out, f, indent=1, allow_nan=True)


def _write_records(
    path: str, args: argparse.Namespace, results: list, frontier: Any, error: str | None = None
) -> None:
    from ..benchmark.report import write_records
    from ..provenance import git_commit

    commit = git_commit()
    recs = [r for sr in results for r in sr.records(commit)]
    if frontier is not None:
        recs += frontier.records(commit)
    meta = {
        "command": ["flagellum", *sys.argv[1:]],
        "commit": commit,
        "actuation": args.actuation,
        "python": platform.python_version(),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "complete": error is None,
    }
    if error is not None:
        meta["error"] = error
    write_records(path, recs, meta)


def run(args: argparse.Namespace) -> int:
    """Runs the benchmark and prints the table. Every input and output is checked before
    the first episode (issue 24); if a suite fails or is interrupted, the suites that
    finished are still written to ``--json`` (``"complete": false``, with the error).
    The learned policies' inference runs under the thread policy (:mod:`flagellum.threads`)."""
    from ..benchmark import bench, suites
    from ..threads import resolve

    resolve().apply()

    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad:
        raise ValueError(f"invalid input `--modes`: {bad[0]!r} (baselines act in {MODES})")
    if args.no_learned and args.policy is not None:
        raise ValueError("invalid input `--no-learned`: with `--policy` the policy would not run")
    if args.no_learned and args.no_baselines:
        raise ValueError("invalid input `--no-learned`: with `--no-baselines` nothing would run")
    if not modes and not args.no_baselines and not args.tune:
        raise ValueError(
            f"invalid input `--modes`: no mode named in {args.modes!r} (baselines act in "
            f"{', '.join(MODES)}; or pass --no-baselines)"
        )
    if args.tune and not modes:
        raise ValueError(f"invalid input `--modes`: no mode named in {args.modes!r}")
    if args.episodes is not None and not 1 <= args.episodes <= 10_000:
        raise ValueError(f"invalid input `--episodes`: must be in [1, 10000], got {args.episodes}")
    if args.tracks < 0:
        raise ValueError(f"invalid input `--tracks`: must be >= 0, got {args.tracks}")
    _check_output("--json", args.json)
    _check_output("--plot", args.plot)
    _check_output("--records", args.records)
    if args.index is not None and not Path(args.index).is_file():
        raise ValueError(f"invalid input `--index`: no such file {args.index}")
    names = _suites(args.suite)
    loaded = {n: suites.load_suite(n) for n in names}
    if args.tune:
        return _tune(loaded, modes, args)
    index = [] if args.no_learned else _index(args, loaded)
    if args.groups is not None:
        wanted = [g.strip() for g in args.groups.split(",") if g.strip()]
        known = sorted({e.group for e in index})
        unknown = [g for g in wanted if g not in known]
        if unknown or not wanted:
            raise ValueError(
                f"invalid input `--groups`: {unknown[0] if unknown else args.groups!r} is "
                f"not a group of the index (known: {', '.join(known) or 'none'})"
            )
        index = [e for e in index if e.group in wanted]
    if args.no_baselines and not any(set(e.suites) & set(names) for e in index):
        raise ValueError(
            "invalid input `--no-baselines`: no learned policy of the index is listed for "
            f"{', '.join(names)}, so nothing would run"
        )
    t0 = time.perf_counter()
    results: list[Any] = []
    frontier = None
    try:
        for name, s in loaded.items():
            if isinstance(s, suites.Frontier):
                n_pts = len(s.values)
                per = args.episodes or s.base.n_eval
                rows = len(
                    bench.suite_specs(
                        s.points(per)[0], index, modes, not args.no_baselines, floor=False
                    )
                )
                total = n_pts * per * max(rows, 1)
                frontier = _run_with_progress(
                    bench.run_frontier, s, name, per, total, index, modes, args
                )
                continue
            n = args.episodes or s.n_eval
            specs = bench.suite_specs(s, index, modes, not args.no_baselines)
            total = n * sum(len(sp) for *_, sp in specs)
            results.append(
                _run_with_progress(bench.run_suite, s, name, n, total, index, modes, args)
            )
            if len(names) > 1:  # each suite's rows as soon as they exist
                print(bench.table(results[-1:]), flush=True)
                print(flush=True)
    except BaseException as e:
        if (args.json or args.records) and (results or frontier is not None):
            what = "interrupted" if isinstance(e, KeyboardInterrupt) else str(e)
            if args.json:
                _write_json(args.json, args, modes, results, frontier, error=what)
            if args.records:
                _write_records(args.records, args, results, frontier, error=what)
            print(
                f"flagellum: wrote the {len(results)} finished suite(s) to {args.json}",
                file=sys.stderr,
            )
        raise
    if len(results) > 1:
        print("All suites:")
    if results:
        print(bench.table(results))
    if frontier is not None:
        print()
        print(frontier.table())
    print(f"\n({time.perf_counter() - t0:.0f} s; evaluation seeds from {suites.EVAL_SEED0})")
    if args.json:
        _write_json(args.json, args, modes, results, frontier)
    if args.records:
        _write_records(args.records, args, results, frontier)
    if args.plot:
        bench.plot(results, frontier, args.plot, tracks=args.tracks)
    return 0


def _tune(loaded: dict[str, Any], modes: list[str], args: argparse.Namespace) -> int:
    from ..benchmark import baselines, suites

    names = [b.strip() for b in args.baseline.split(",") if b.strip()]
    bad = [b for b in names if b not in baselines.SEARCHED]
    if bad or not names:
        raise ValueError(
            f"invalid input `--baseline`: {bad[0] if bad else args.baseline!r} (searched "
            f"baselines: {', '.join(baselines.SEARCHED)})"
        )
    if not 8 <= args.budget <= 1000:
        raise ValueError(f"invalid input `--budget`: must be in [8, 1000], got {args.budget}")
    for name, s in loaded.items():
        # A frontier is searched where LOS's navigable flow is decided (its points from
        # 0.04 to 0.07), 8 training seeds a point; a suite on its 20 tuning seeds.
        if isinstance(s, suites.Frontier):
            target: Any = [
                p for v, p in zip(s.values, s.points(), strict=True) if 0.035 < v < 0.075
            ]
            seeds = range(0, 8)
        else:
            target, seeds = s, baselines.TUNE_SEEDS
        per = len(seeds) * (len(target) if isinstance(target, list) else 1)
        for mode in modes:
            for b in names:
                # los-anticipate also starts from los-tuned's optimum without anticipation
                # (R = 0), so it is never weaker than los-tuned on the training seeds.
                starts = []
                t = baselines.load_tuned().get(f"{name}/{mode}")
                if b == "los-anticipate" and t is not None:
                    keys = ("k_ph_per_L", "lookahead", "v_ref")
                    starts = [{**{k: t[k] for k in keys}, "radius": 0.0, "shrink": 1.0}]
                bar = _progress(args.budget * per, f"{b} {name}/{mode}", args.no_progress)
                res = baselines.search(
                    target,
                    mode,
                    b,
                    seeds=seeds,
                    budget=args.budget,
                    progress=bar.update if bar else None,
                    starts=starts,
                )
                if bar:
                    bar.close()
                path = baselines.save_search({f"{name}/{mode}": res}, b)  # saved as it goes
                extra = "".join(f", {k} {res[k]:.3g}" for k in ("radius", "shrink") if k in res)
                print(
                    f"{b} {name}/{mode}: K_ph {res['k_ph_per_L']:.3g} L, lookahead "
                    f"{res['lookahead']:.3g} m, v_ref {res['v_ref'] * 1e3:.3g} mm/s{extra}: "
                    f"training success {res['training_success']:.0%} ({path})",
                    flush=True,
                )
    return 0
