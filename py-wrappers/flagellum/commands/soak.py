"""``flagellum soak --minutes N``: a reliability benchmark (not a test). Random and extreme
actions on every task and action mode, single envs and native batches, round-robin for N
minutes; counts env-steps, episodes, non-finite observations or rewards, errors and panics,
and samples the resident memory. Exits 1 on a NaN, a panic, an unexpected error or memory
growth beyond ``--max-rss-growth-mb`` (measured from the end of the first round, when every
case has been built and stepped once)."""

from __future__ import annotations

import argparse
import functools
import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

#: Path-task action modes soaked.
MODES = ("waveform", "heading", "joint", "torque")


def rss_mb() -> float:
    """Resident set size of this process (MB), from /proc (0 where unavailable)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):  # pragma: no cover - not Linux
        return 0.0


@dataclass
class CaseStats:
    """Counts of one case."""

    steps: int = 0
    calls: int = 0
    episodes: int = 0
    resets: int = 0
    nonfinite: int = 0
    errors: int = 0
    panics: int = 0
    last_error: str = ""


@dataclass
class SoakReport:
    """What a soak measured."""

    minutes: float
    env_steps: int = 0
    calls: int = 0
    episodes: int = 0
    resets: int = 0
    nonfinite: int = 0
    errors: int = 0
    panics: int = 0
    rss_start_mb: float = 0.0
    rss_end_mb: float = 0.0
    rss_max_mb: float = 0.0
    rss_samples: list[float] = field(default_factory=list)
    cases: dict[str, CaseStats] = field(default_factory=dict)


def _actions(rng: np.random.Generator, shape: tuple[int, ...], k: int) -> np.ndarray:
    """Action pattern k: uniform, bang-bang, the corners, zeros, far out of range."""
    kind = k % 6
    if kind == 0:
        a = rng.uniform(-1, 1, shape)
    elif kind == 1:
        a = rng.choice([-1.0, 1.0], shape)
    elif kind == 2:
        a = np.ones(shape)
    elif kind == 3:
        a = -np.ones(shape)
    elif kind == 4:
        a = np.zeros(shape)
    else:
        a = rng.uniform(-1e6, 1e6, shape)  # clipped to [-1, 1] inside
    return a.astype(np.float32)


class _Case:
    """One env (single or batch) stepped with generated actions."""

    def __init__(self, name: str, make: Callable[[], Any], batch: bool) -> None:
        self.name, self.make, self.batch = name, make, batch
        self.env: Any = None
        self.stats = CaseStats()
        self.k = 0

    def _reset(self, rng: np.random.Generator) -> Any:
        obs, _ = self.env.reset(seed=int(rng.integers(2**31)))
        return obs


def _step_case(case: _Case, rng: np.random.Generator, seconds: float) -> None:
    s = case.stats
    end = time.monotonic() + seconds
    try:
        if case.env is None:
            case.env = case.make()
            obs = case._reset(rng)
            s.resets += 1
            s.nonfinite += int(not np.all(np.isfinite(obs)))
        space = case.env.action_space
        first = True
        while first or time.monotonic() < end:
            first = False
            a = _actions(rng, space.shape, case.k)
            case.k += 1
            for _ in range(int(rng.integers(1, 8))):
                obs, reward, term, trunc, _info = case.env.step(a)
                s.calls += 1
                n = int(np.size(reward))
                s.steps += n
                s.nonfinite += int(not np.all(np.isfinite(obs)))
                s.nonfinite += int(not np.all(np.isfinite(reward)))
                done = np.logical_or(term, trunc)
                s.episodes += int(np.sum(done))
                if not case.batch and bool(done):
                    case._reset(rng)
                    s.resets += 1
            if rng.random() < 0.05:
                case._reset(rng)
                s.resets += 1
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # PyO3's PanicException derives from BaseException
        if type(e).__name__ == "PanicException":
            s.panics += 1
        else:
            s.errors += 1
        s.last_error = f"{type(e).__name__}: {str(e)[:200]}"
        case.env = None


def cases(batch_envs: int, threads: int) -> list[_Case]:
    """Every task and mode, single and batched."""
    import gymnasium as gym

    import flagellum.envs  # noqa: F401  (registers the ids)

    out = [
        _Case("Swim-v0/single", lambda: gym.make("flagellum/Swim-v0"), False),
        _Case(
            "Swim-v0/batch",
            lambda: gym.make_vec("flagellum/Swim-v0", num_envs=16 * batch_envs, threads=threads),
            True,
        ),
        _Case(
            "Swim-v0/six_link/batch",
            lambda: gym.make_vec(
                "flagellum/Swim-v0", num_envs=batch_envs, threads=threads, robot="six_link"
            ),
            True,
        ),
    ]
    for task in ("PathFollowing-v1", "VesselNavigation-v1"):
        for mode in MODES:
            kw: dict[str, Any] = {"action_mode": mode}
            if mode in ("joint", "torque"):
                kw["control_dt"] = 0.1
            out.append(
                _Case(
                    f"{task}/{mode}/single",
                    functools.partial(gym.make, f"flagellum/{task}", **kw),
                    False,
                )
            )
            out.append(
                _Case(
                    f"{task}/{mode}/batch",
                    functools.partial(
                        gym.make_vec,
                        f"flagellum/{task}",
                        num_envs=batch_envs,
                        threads=threads,
                        **kw,
                    ),
                    True,
                )
            )
    return out


def soak(
    minutes: float,
    seed: int = 0,
    batch_envs: int = 4,
    threads: int = 2,
    slice_s: float = 1.0,
    progress: Callable[[str], None] | None = None,
) -> SoakReport:
    """Runs the soak and returns its report."""
    rng = np.random.default_rng(seed)
    todo = cases(batch_envs, threads)
    rep = SoakReport(minutes=minutes)
    end = time.monotonic() + 60.0 * minutes
    first_round = True
    last_sample = 0.0
    while first_round or time.monotonic() < end:
        for case in todo:
            _step_case(case, rng, slice_s if not first_round else 0.2)
            now = time.monotonic()
            if now - last_sample >= 1.0:
                rep.rss_samples.append(round(rss_mb(), 1))
                last_sample = now
            if not first_round and now >= end:
                break
        if first_round:
            rep.rss_start_mb = rss_mb()
            first_round = False
        if progress is not None:
            total = sum(c.stats.steps for c in todo)
            progress(f"{total} env-steps, RSS {rss_mb():.1f} MB")
    rep.rss_end_mb = rss_mb()
    rep.rss_max_mb = max([rep.rss_end_mb, *rep.rss_samples])
    for c in todo:
        rep.cases[c.name] = c.stats
        rep.env_steps += c.stats.steps
        rep.calls += c.stats.calls
        rep.episodes += c.stats.episodes
        rep.resets += c.stats.resets
        rep.nonfinite += c.stats.nonfinite
        rep.errors += c.stats.errors
        rep.panics += c.stats.panics
        if c.env is not None:
            c.env.close()
    return rep


def register(sub: Any) -> None:
    """Adds the ``soak`` subcommand."""
    p = sub.add_parser(
        "soak", help="reliability soak: random and extreme actions on every task and mode"
    )
    p.add_argument("--minutes", type=float, default=1.0, help="duration (%(default)s min)")
    p.add_argument("--seed", type=int, default=0, help="action and episode seed (%(default)s)")
    p.add_argument("--batch-envs", type=int, default=4, help="path-task batch size (%(default)s)")
    p.add_argument("--threads", type=int, default=2, help="batch worker threads (%(default)s)")
    p.add_argument(
        "--max-rss-growth-mb",
        type=float,
        default=64.0,
        help="fail when RSS grows more than this after the first round (%(default)s MB)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Runs the soak, prints the report; 1 on a NaN, panic, error or memory growth."""
    if not (0 < args.minutes <= 24 * 60):
        raise ValueError(f"invalid input `--minutes`: must be in (0, 1440], got {args.minutes}")
    rep = soak(args.minutes, args.seed, args.batch_envs, args.threads)
    growth = rep.rss_end_mb - rep.rss_start_mb
    failures = []
    if rep.nonfinite:
        failures.append(f"{rep.nonfinite} non-finite observations or rewards")
    if rep.panics:
        failures.append(f"{rep.panics} panics")
    if rep.errors:
        failures.append(f"{rep.errors} unexpected errors")
    if growth > args.max_rss_growth_mb:
        failures.append(f"RSS grew {growth:.1f} MB > {args.max_rss_growth_mb} MB")
    if args.json:
        d = asdict(rep)
        d["failures"] = failures
        print(json.dumps(d))
    else:
        print(
            f"soak {rep.minutes:g} min: {rep.env_steps} env-steps in {rep.calls} calls, "
            f"{rep.episodes} episodes ended, {rep.resets} resets; non-finite {rep.nonfinite}, errors {rep.errors}, "
            f"panics {rep.panics}; RSS {rep.rss_start_mb:.1f} -> {rep.rss_end_mb:.1f} MB "
            f"(max {rep.rss_max_mb:.1f}, bound +{args.max_rss_growth_mb:g} MB)"
        )
        print("| case | env-steps | episodes ended | resets | non-finite | errors | panics |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for name, c in rep.cases.items():
            print(
                f"| {name} | {c.steps} | {c.episodes} | {c.resets} | {c.nonfinite} | {c.errors} "
                f"| {c.panics} |"
            )
            if c.last_error:
                print(f"|   last error: {c.last_error} |")
        for f in failures:
            print(f"soak: FAILED: {f}")
    return 1 if failures else 0
