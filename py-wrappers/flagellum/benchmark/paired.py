"""Paired statistics of the benchmark (``../shared/spec/BENCHMARK.md``, version 2).

Every policy runs the same evaluation paths (seeds), so comparisons are made path by path,
and the uncertainty has two sources: which paths were drawn and, for a learned policy,
which training seeds. A policy's results are a :class:`Runs`: per training seed (one for a
baseline) a success flag and the time and energies of every evaluation path.

* :func:`success_interval` - the success rate with a bootstrap interval over paths and
  training seeds together (two-stage: seeds resampled, paths resampled, the mean of the
  resampled cells). A deterministic baseline has one "seed": the bootstrap is over paths.
* :func:`success_difference` - A's success rate minus B's on the same paths, with a
  bootstrap that draws the *same* paths for both sides (the pairing) and each side's
  training seeds independently.
* :func:`paired_reduction` - how much lower A's mean time (or energy) is than B's on the
  paths both finished: per path, the mean over the seeds that finished it, then
  1 - mean_A / mean_B over the paths both sides finished; same bootstrap.
* :func:`sign_test` - the exact sign test over paths of the per-path success difference
  (A's mean over its training seeds minus B's): with one seed a side it is McNemar's exact
  test. The percentile bootstrap alone is too liberal with few discordant paths (7 to 1
  gives an interval excluding 0 where McNemar's p is 0.07).
* :func:`compare` - the verdict: **beats** / **loses** (the success difference's interval
  excludes 0 *and* the sign test gives p < 0.05; else a time or energy reduction of at least 20 % whose interval excludes 0,
  on at least :data:`MIN_PAIRED` paths both finished), **too few** (success not separated
  and fewer than :data:`MIN_PAIRED` paired successes: time and energy cannot be judged),
  otherwise **ties**.
* :func:`navigable_interval` - the navigable flow of a frontier with its bootstrap
  interval (paths resampled per flow value, training seeds shared across values).

The bootstraps are percentile intervals from :data:`REPS` resamples with a fixed seed, so a
table regenerated from the same records is identical.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

#: Resamples of every bootstrap.
REPS = 2000
#: The fewest paths both sides finished on which a time or energy verdict is given.
MIN_PAIRED = 10
#: The spec's margin: time or energy lower by at least this fraction.
MARGIN = 0.2


@dataclass
class Runs:
    """One policy's results on one suite's evaluation paths.

    ``paths`` are the path (evaluation) seeds, in order; ``seeds`` the training seeds (one
    entry, 0, for a baseline); ``success``, ``time`` and ``energy`` are arrays of shape
    (len(seeds), len(paths)) (time and energy only meaningful where ``success``).
    """

    paths: np.ndarray
    seeds: np.ndarray
    success: np.ndarray
    time: np.ndarray
    energy: np.ndarray

    def __post_init__(self) -> None:
        self.paths = np.asarray(self.paths, dtype=np.int64)
        self.seeds = np.asarray(self.seeds, dtype=np.int64)
        shape = (len(self.seeds), len(self.paths))
        self.success = np.asarray(self.success, dtype=bool)
        self.time = np.asarray(self.time, dtype=np.float64)
        self.energy = np.asarray(self.energy, dtype=np.float64)
        for name in ("success", "time", "energy"):
            if getattr(self, name).shape != shape:
                raise ValueError(
                    f"invalid input `{name}`: shape {getattr(self, name).shape}, expected "
                    f"(training seeds, paths) = {shape}"
                )
        if len(self.paths) == 0 or len(self.seeds) == 0:
            raise ValueError("invalid input `Runs`: needs at least one path and one seed")
        if len(set(self.paths.tolist())) != len(self.paths):
            raise ValueError("invalid input `paths`: a path seed appears twice")

    @classmethod
    def from_records(cls, records: Sequence[Mapping[str, Any]], energy: str = "energy") -> Runs:
        """From per-episode records (``training_seed``, ``path_seed``, ``success``,
        ``time``, ``energy`` ...; one per seed and path). Every training seed must have run
        the same paths."""
        if not records:
            raise ValueError("invalid input `records`: empty")
        seeds = sorted({int(r["training_seed"]) for r in records})
        paths = sorted({int(r["path_seed"]) for r in records})
        si = {s: i for i, s in enumerate(seeds)}
        pi = {p: j for j, p in enumerate(paths)}
        shape = (len(seeds), len(paths))
        seen = np.zeros(shape, dtype=bool)
        ok = np.zeros(shape, dtype=bool)
        t = np.full(shape, np.nan)
        e = np.full(shape, np.nan)
        for r in records:
            i, j = si[int(r["training_seed"])], pi[int(r["path_seed"])]
            if seen[i, j]:
                raise ValueError(
                    f"invalid input `records`: training seed {r['training_seed']}, path "
                    f"{r['path_seed']} twice"
                )
            seen[i, j] = True
            ok[i, j] = bool(r["success"])
            t[i, j] = float(r["time"])
            v = r.get(energy)
            e[i, j] = float("nan") if v is None else float(v)
        if not seen.all():
            i, j = np.argwhere(~seen)[0]
            raise ValueError(
                f"invalid input `records`: training seed {seeds[i]} has no episode on path "
                f"{paths[j]} (every seed must run the same paths)"
            )
        return cls(np.array(paths), np.array(seeds), ok, t, e)

    def on(self, paths: Sequence[int]) -> Runs:
        """The same runs restricted to (and ordered as) ``paths``."""
        idx = {int(p): j for j, p in enumerate(self.paths)}
        missing = [p for p in paths if int(p) not in idx]
        if missing:
            raise ValueError(f"invalid input `paths`: path {missing[0]} was not run")
        cols = [idx[int(p)] for p in paths]
        return Runs(
            np.asarray(paths),
            self.seeds,
            self.success[:, cols],
            self.time[:, cols],
            self.energy[:, cols],
        )

    @property
    def rate(self) -> float:
        """Success rate over every seed and path."""
        return float(self.success.mean())


def _percentile(x: np.ndarray, confidence: float) -> tuple[float, float]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    a = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(x, [a, 1.0 - a])
    return float(lo), float(hi)


def _draws(n: int, reps: int, rng: np.random.Generator) -> np.ndarray:
    """(reps, n) indices drawn with replacement."""
    return rng.integers(0, n, size=(reps, n))


def _resampled_means(m: np.ndarray, seed_idx: np.ndarray, path_idx: np.ndarray) -> np.ndarray:
    """Mean of ``m`` (seeds, paths) over each resample's seeds and paths: (reps,)."""
    # m[seed_idx[r]][:, path_idx[r]].mean() for every r, without a Python loop over cells.
    rows = m[seed_idx]  # (reps, S, P)
    return np.take_along_axis(rows, path_idx[:, None, :], axis=2).mean(axis=(1, 2))


def success_interval(
    runs: Runs, reps: int = REPS, seed: int = 0, confidence: float = 0.95
) -> tuple[float, tuple[float, float]]:
    """The success rate and its bootstrap interval over paths and training seeds."""
    rng = np.random.default_rng(seed)
    s, p = runs.success.shape
    means = _resampled_means(
        runs.success.astype(np.float64), _draws(s, reps, rng), _draws(p, reps, rng)
    )
    return runs.rate, _percentile(means, confidence)


def _common(a: Runs, b: Runs) -> tuple[Runs, Runs]:
    if list(a.paths) != list(b.paths):
        shared = [p for p in a.paths if p in set(b.paths.tolist())]
        if not shared:
            raise ValueError("invalid input: the two policies share no evaluation path")
        return a.on(shared), b.on(shared)
    return a, b


def success_difference(
    a: Runs, b: Runs, reps: int = REPS, seed: int = 0, confidence: float = 0.95
) -> tuple[float, tuple[float, float]]:
    """A's success rate minus B's on the paths both ran, with a paired bootstrap (the same
    resampled paths for both sides, each side's training seeds resampled on their own)."""
    a, b = _common(a, b)
    rng = np.random.default_rng(seed)
    p = len(a.paths)
    path_idx = _draws(p, reps, rng)
    ma = _resampled_means(a.success.astype(float), _draws(len(a.seeds), reps, rng), path_idx)
    mb = _resampled_means(b.success.astype(float), _draws(len(b.seeds), reps, rng), path_idx)
    return a.rate - b.rate, _percentile(ma - mb, confidence)


def sign_test(a: Runs, b: Runs) -> tuple[int, int, float]:
    """Paths where A's success rate (over its training seeds) is above B's, below it, and
    the two-sided exact binomial p-value of that split (ties dropped); p = 1 with no
    discordant path."""
    from scipy.stats import binomtest

    a, b = _common(a, b)
    d = a.success.mean(axis=0) - b.success.mean(axis=0)
    pos, neg = int((d > 0).sum()), int((d < 0).sum())
    if pos + neg == 0:
        return pos, neg, 1.0
    return pos, neg, float(binomtest(pos, pos + neg, 0.5).pvalue)


def _per_path_mean(ok: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., S, P) -> (..., P): mean of ``v`` over the seeds with ``ok``; nan where none."""
    n = ok.sum(axis=-2)
    tot = np.where(ok, v, 0.0).sum(axis=-2)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, tot / np.maximum(n, 1), np.nan)


def paired_count(a: Runs, b: Runs) -> int:
    """The number of paths both sides finished (in at least one training seed each)."""
    a, b = _common(a, b)
    return int((a.success.any(axis=0) & b.success.any(axis=0)).sum())


def paired_reduction(
    a: Runs,
    b: Runs,
    key: str = "time",
    reps: int = REPS,
    seed: int = 0,
    confidence: float = 0.95,
) -> tuple[float, tuple[float, float], int]:
    """How much lower A's ``key`` (``"time"`` or ``"energy"``) is than B's on the paths both
    finished: 1 - mean_A / mean_B over those paths (per path, the mean over the training
    seeds that finished it); the paired bootstrap interval; the number of such paths.
    nan (and count 0) if there is none."""
    if key not in ("time", "energy"):
        raise ValueError(f"invalid input `key`: 'time' or 'energy', got {key!r}")
    a, b = _common(a, b)
    va, vb = getattr(a, key), getattr(b, key)
    pa, pb = _per_path_mean(a.success, va), _per_path_mean(b.success, vb)
    both = np.isfinite(pa) & np.isfinite(pb)
    n = int(both.sum())
    if n == 0:
        return float("nan"), (float("nan"), float("nan")), 0
    point = float(1.0 - pa[both].mean() / pb[both].mean())
    rng = np.random.default_rng(seed)
    p = len(a.paths)
    path_idx = _draws(p, reps, rng)
    sa, sb = _draws(len(a.seeds), reps, rng), _draws(len(b.seeds), reps, rng)
    ra = _per_path_mean(a.success[sa], va[sa])  # (reps, P)
    rb = _per_path_mean(b.success[sb], vb[sb])
    ra = np.take_along_axis(ra, path_idx, axis=1)
    rb = np.take_along_axis(rb, path_idx, axis=1)
    ok = np.isfinite(ra) & np.isfinite(rb)
    cnt = ok.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_a = np.where(ok, ra, 0.0).sum(axis=1) / cnt
        mean_b = np.where(ok, rb, 0.0).sum(axis=1) / cnt
        d = np.where(cnt > 0, 1.0 - mean_a / mean_b, np.nan)
    return point, _percentile(d, confidence), n


@dataclass
class Comparison:
    """A against B on one suite, paired by path, with the evidence."""

    outcome: str  # "beats", "ties", "loses" or "too few"
    reason: str
    success: tuple[float, float]  # A's and B's success rates on the shared paths
    success_difference: float
    success_difference_interval: tuple[float, float]
    sign_test_p: float  # exact sign test over paths (McNemar with one seed a side)
    paired: int  # paths both finished
    time_reduction: float  # 1 - mean time A / mean time B on those paths
    time_interval: tuple[float, float]
    energy_reduction: float
    energy_interval: tuple[float, float]

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


def _pct(x: float) -> str:
    return f"{x:+.0%}" if np.isfinite(x) else "nan"


def compare(
    a: Runs,
    b: Runs,
    margin: float = MARGIN,
    min_paired: int = MIN_PAIRED,
    reps: int = REPS,
    seed: int = 0,
) -> Comparison:
    """The verdict of A against B (module docstring): success first, path by path; time and
    energy only on the paths both finished, and only from ``min_paired`` of them."""
    a, b = _common(a, b)
    d, (dlo, dhi) = success_difference(a, b, reps, seed)
    _, _, p = sign_test(a, b)
    t, ti, n = paired_reduction(a, b, "time", reps, seed + 1)
    en, ei, _ = paired_reduction(a, b, "energy", reps, seed + 2)

    def out(outcome: str, reason: str) -> Comparison:
        return Comparison(outcome, reason, (a.rate, b.rate), d, (dlo, dhi), p, n, t, ti, en, ei)

    ci = f"95 % interval {_pct(dlo)}..{_pct(dhi)}, sign test p = {p:.2g}"
    if dlo > 0 and p < 0.05:
        return out("beats", f"success {_pct(d)} on the same paths ({ci})")
    if dhi < 0 and p < 0.05:
        return out("loses", f"success {_pct(d)} on the same paths ({ci})")
    if n < min_paired:
        return out("too few", f"success not separated ({ci}); {n} paths both finished")
    for name, r, (lo, hi) in (("time", t, ti), ("energy", en, ei)):
        if np.isfinite(r) and r >= margin and lo > 0:
            return out("beats", f"{name} {_pct(-r)} on {n} shared paths ({_pct(-hi)}..{_pct(-lo)})")
    for name, r, (lo, hi) in (("time", t, ti), ("energy", en, ei)):
        # B lower than A by >= margin of A's value: (m_A - m_B) / m_A >= margin.
        if np.isfinite(r) and r < 0 and (-r) / (1 - r) >= margin and hi < 0:
            return out("loses", f"{name} {_pct(-r)} on {n} shared paths ({_pct(-hi)}..{_pct(-lo)})")
    return out("ties", f"success not separated ({ci}); no 20 % time or energy margin")


def best_of(runs: Mapping[str, Runs]) -> str:
    """The name of the best of several policies on the same paths: the higher success rate,
    then the lower mean time on the paths every one of them finished (if any)."""
    if not runs:
        raise ValueError("invalid input `runs`: empty")
    names = list(runs)
    everyone = np.logical_and.reduce([runs[k].success.any(axis=0) for k in names])

    def key(k: str) -> tuple[float, float]:
        r = runs[k]
        if everyone.any():
            t = float(_per_path_mean(r.success, r.time)[everyone].mean())
        else:
            t = float("inf")
        return (-r.rate, t)

    return min(names, key=key)


def navigable_interval(
    values: Sequence[float],
    runs: Sequence[Runs],
    level: float = 0.5,
    reps: int = REPS,
    seed: int = 0,
    confidence: float = 0.95,
) -> tuple[float, tuple[float, float]]:
    """The navigable flow (the largest swept value with success >= ``level``, interpolated:
    :func:`flagellum.benchmark.metrics.navigable_flow`) and its bootstrap interval: per
    resample the training seeds are drawn once (shared by every value: a seed is one
    policy) and the paths anew at each value."""
    from .metrics import navigable_flow

    if len(values) != len(runs) or not runs:
        raise ValueError("invalid input: one Runs per swept value")
    seeds = [list(r.seeds) for r in runs]
    if any(s != seeds[0] for s in seeds):
        raise ValueError("invalid input `runs`: every value must have the same training seeds")
    point = navigable_flow(values, [r.rate for r in runs], level)
    rng = np.random.default_rng(seed)
    s_idx = _draws(len(seeds[0]), reps, rng)
    curves = np.stack(
        [
            _resampled_means(r.success.astype(float), s_idx, _draws(len(r.paths), reps, rng))
            for r in runs
        ],
        axis=1,
    )  # (reps, values)
    nav = np.array([navigable_flow(values, c, level) for c in curves])
    return point, _percentile(nav, confidence)
