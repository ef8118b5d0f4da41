"""The benchmark's metrics (``../shared/spec/BENCHMARK.md``): per episode, per suite and
policy, over training seeds, and the "beats / ties / loses" rule.

* :class:`EpisodeMetrics` - one episode: success, time to finish (s; the time limit if not
  finished), mean and max |cross-track error| (m), energy (J, the sum of ``info["energy"]``:
  the power dissipated in the fluid integrated over every physics step of each decision),
  energy per metre of the episode's path, wall hits, corridor exits. On an env build
  without ``info["energy"]`` the energy falls back to one ``dissipated_power`` sample per
  decision times ``control_dt`` and the episode says so (``energy_exact`` False).
* :func:`wilson_interval` - the Wilson score interval of a success count.
* :func:`summarize` - a policy's episodes on one suite: success rate with its Wilson 95 %
  interval, median time and energy over the successful episodes.
* :func:`iqm` and :func:`iqm_interval` - the interquartile mean over training seeds and its
  stratified bootstrap interval (rliable's ``get_interval_estimates``).
* the spec's "beats / ties / loses" rule, paired by path: :mod:`flagellum.benchmark.paired`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

#: z of a two-sided 95 % normal interval.
Z95 = 1.959963984540054


@dataclass
class EpisodeMetrics:
    """One evaluated episode (units: s, m, J)."""

    seed: int
    success: bool
    end: str  # "success", "wall", "corridor", "time limit", "numerical"
    decisions: int
    ret: float
    time: float  # s to finish; the suite's time limit if not finished
    elapsed: float  # s actually swum
    mean_abs_cross_track: float
    max_abs_cross_track: float
    energy: float  # J dissipated in the fluid
    path_length: float  # m, the episode's waypoint path
    energy_per_metre: float  # J/m of path
    wall_hits: int
    corridor_exits: int
    waypoints_reached: int
    n_waypoints: int
    energy_exact: bool = True  # False: one power sample per decision (no info["energy"])
    electrical_energy: float | None = None  # J, the motors' (motor actuation); None: ideal
    xy: np.ndarray | None = field(default=None, repr=False)  # head track (m)
    waypoints: np.ndarray | None = field(default=None, repr=False)

    def to_json(self, tracks: bool = False) -> dict[str, Any]:
        """A JSON-ready dict (the tracks as lists only if ``tracks``)."""
        out = asdict(self)
        xy, wps = out.pop("xy"), out.pop("waypoints")
        if tracks:
            out["xy"] = None if xy is None else np.asarray(xy).round(4).tolist()
            out["waypoints"] = None if wps is None else np.asarray(wps).round(4).tolist()
        return out


class EpisodeRecorder:
    """Accumulates one episode's metrics from the env's ``info`` dicts.

    ``reset_info`` is the info of ``reset``; :meth:`step` takes each step's reward, flags
    and info; :meth:`finish` returns the :class:`EpisodeMetrics`. ``time_limit`` (s) is the
    time to finish charged to an episode that did not succeed. ``control_dt`` (s) is only
    used without ``info["energy"]`` (the fallback estimate).
    """

    def __init__(
        self,
        seed: int,
        reset_info: Mapping[str, Any],
        waypoints: np.ndarray | None,
        time_limit: float,
        keep_track: bool = True,
        control_dt: float | None = None,
    ) -> None:
        self.seed = int(seed)
        self.control_dt = control_dt
        self.energy_exact = True
        # None: the path is not known to the caller (RLlib's episodes): no path length.
        self.waypoints = None if waypoints is None else np.asarray(waypoints, dtype=np.float64)
        self.time_limit = float(time_limit)
        self.keep_track = keep_track
        self.xy = (
            [(float(reset_info["x_position"]), float(reset_info["y_position"]))]
            if keep_track
            else []
        )
        self.cross: list[float] = []
        self.energy = 0.0
        self.electrical: float | None = None
        self.ret = 0.0
        self.n = 0
        self.last: Mapping[str, Any] = reset_info
        self.truncated = False

    def step(
        self, reward: float, terminated: bool, truncated: bool, info: Mapping[str, Any]
    ) -> None:
        """Adds one decision."""
        self.n += 1
        self.ret += float(reward)
        self.cross.append(abs(float(info["cross_track"])))
        if "energy" in info:
            self.energy += float(info["energy"])
        elif self.control_dt is not None:
            self.energy += float(info["dissipated_power"]) * self.control_dt
            self.energy_exact = False
        else:
            raise KeyError("info has no `energy` (and no control_dt was given for the estimate)")
        el = info.get("electrical_energy")
        if el is not None and np.isfinite(float(el)):
            self.electrical = (self.electrical or 0.0) + float(el)
        if self.keep_track:
            self.xy.append((float(info["x_position"]), float(info["y_position"])))
        self.last = info
        self.truncated = bool(truncated and not terminated)

    def finish(self) -> EpisodeMetrics:
        """The episode's metrics (call after the last step)."""
        info = self.last
        success = bool(info.get("success", False))
        if success:
            end = "success"
        elif info.get("wall_hit", False):
            end = "wall"
        elif info.get("left_corridor", False):
            end = "corridor"
        elif info.get("failure"):
            end = str(info["failure"])
        else:
            end = "time limit"
        elapsed = float(info.get("time", 0.0))
        length = float("nan") if self.waypoints is None else path_length(self.waypoints)
        cross = np.asarray(self.cross) if self.cross else np.zeros(1)
        return EpisodeMetrics(
            seed=self.seed,
            success=success,
            end=end,
            decisions=self.n,
            ret=self.ret,
            time=elapsed if success else self.time_limit,
            elapsed=elapsed,
            mean_abs_cross_track=float(cross.mean()),
            max_abs_cross_track=float(cross.max()),
            energy=self.energy,
            path_length=length,
            energy_per_metre=self.energy / length if length > 0 else float("nan"),
            wall_hits=int(bool(info.get("wall_hit", False))),
            corridor_exits=int(bool(info.get("left_corridor", False))),
            waypoints_reached=int(info.get("waypoints_reached", 0)),
            n_waypoints=0 if self.waypoints is None else len(self.waypoints) - 1,
            energy_exact=self.energy_exact,
            electrical_energy=self.electrical,
            xy=np.asarray(self.xy) if self.keep_track else None,
            waypoints=self.waypoints,
        )


def path_length(waypoints: np.ndarray) -> float:
    """Total length (m) of a waypoint polyline, shape (K+1, 2)."""
    w = np.asarray(waypoints, dtype=np.float64)
    if len(w) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())


def wilson_interval(successes: float, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of ``successes`` out of ``n`` trials (95 % by default).

    (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), p = successes/n; clipped to
    [0, 1] against rounding. ``n`` = 0 gives (0, 1). ``successes`` may be an effective,
    fractional count (:func:`~flagellum.benchmark.report.row_interval`: a pooled rate times
    the number of paths).
    """
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"invalid input: need 0 <= successes <= n, got {successes}/{n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    den = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / den
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    if successes == 0:
        lo = 0.0
    if successes == n:
        hi = 1.0
    return lo, hi


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else float("nan")


@dataclass
class SuiteSummary:
    """A policy's figures on one suite (one run, or pooled over training seeds).

    ``success_interval`` is the interval the rule uses: the Wilson 95 % interval of the
    pooled episodes, widened to cover the stratified-bootstrap interval of the IQM over
    training seeds when there are several (:func:`summarize_seeds`).
    """

    policy: str
    suite: str
    episodes: int
    successes: int
    success_rate: float
    success_interval: tuple[float, float]
    median_time: float  # s over successful episodes (nan if none)
    median_energy: float  # J over successful episodes
    median_energy_per_metre: float  # J/m over successful episodes
    mean_abs_cross_track: float  # m, over all episodes
    max_abs_cross_track: float  # m, over all episodes
    wall_hits: int
    corridor_exits: int
    mean_return: float
    seeds: int = 1  # training seeds pooled
    iqm_success: float | None = None  # IQM of per-seed success rates
    iqm_success_interval: tuple[float, float] | None = None
    iqm_time: float | None = None  # IQM of per-seed median times (s)
    iqm_time_interval: tuple[float, float] | None = None

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)


def summarize(policy: str, suite: str, episodes: Sequence[EpisodeMetrics]) -> SuiteSummary:
    """Success with its Wilson 95 % interval, medians over the successes, and the rest."""
    n = len(episodes)
    if n == 0:
        raise ValueError("invalid input `episodes`: empty")
    ok = [e for e in episodes if e.success]
    k = len(ok)
    return SuiteSummary(
        policy=policy,
        suite=suite,
        episodes=n,
        successes=k,
        success_rate=k / n,
        success_interval=wilson_interval(k, n),
        median_time=_median([e.time for e in ok]),
        median_energy=_median([e.energy for e in ok]),
        median_energy_per_metre=_median([e.energy_per_metre for e in ok]),
        mean_abs_cross_track=float(np.mean([e.mean_abs_cross_track for e in episodes])),
        max_abs_cross_track=float(np.max([e.max_abs_cross_track for e in episodes])),
        wall_hits=sum(e.wall_hits for e in episodes),
        corridor_exits=sum(e.corridor_exits for e in episodes),
        mean_return=float(np.mean([e.ret for e in episodes])),
    )


def iqm(scores: np.ndarray | Sequence[float]) -> float:
    """The interquartile mean: the mean of the middle 50 % (25 % trimmed from each end, as
    ``scipy.stats.trim_mean(x, 0.25)`` and rliable's ``metrics.aggregate_iqm``)."""
    from scipy.stats import trim_mean

    x = np.asarray(scores, dtype=np.float64).reshape(-1)
    if x.size == 0:
        raise ValueError("invalid input `scores`: empty")
    return float(trim_mean(x, proportiontocut=0.25, axis=None))


def iqm_interval(
    scores: np.ndarray | Sequence[float] | Sequence[Sequence[float]],
    reps: int = 2000,
    confidence: float = 0.95,
    seed: int = 0,
) -> tuple[float, tuple[float, float]]:
    """IQM over runs and its stratified bootstrap interval (percentile), through rliable.

    ``scores`` is (runs,) or (runs, tasks): one value per training seed (and suite); runs
    are resampled with replacement within each task (rliable's ``StratifiedBootstrap``).
    rliable draws its resamples from numpy's global generator, so it is seeded here with
    ``seed`` (and restored afterwards) to make the interval reproducible.
    """
    from rliable import library as rly
    from rliable import metrics

    x = np.asarray(scores, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] < 1:
        raise ValueError(f"invalid input `scores`: need (runs,) or (runs, tasks), got {x.shape}")
    saved = np.random.get_state()  # noqa: NPY002 (rliable draws from the global generator)
    np.random.seed(seed)  # noqa: NPY002
    try:
        point, ci = rly.get_interval_estimates(
            {"p": x},
            lambda s: np.array([metrics.aggregate_iqm(s)]),
            reps=int(reps),
            confidence_interval_size=confidence,
        )
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    return float(point["p"][0]), (float(ci["p"][0, 0]), float(ci["p"][1, 0]))


def summarize_seeds(
    policy: str, suite: str, runs: Mapping[int, Sequence[EpisodeMetrics]], reps: int = 2000
) -> SuiteSummary:
    """A learned policy over several training seeds (``runs``: training seed -> episodes).

    The pooled figures as :func:`summarize`, plus the IQM over seeds of the success rate and
    of the median time to finish with their stratified bootstrap intervals. With two or
    more seeds the rule's success interval is the hull of the pooled Wilson interval and the
    IQM's bootstrap interval (the wider of the episode and the seed uncertainty).
    """
    if not runs:
        raise ValueError("invalid input `runs`: no training seed")
    pooled = [e for eps in runs.values() for e in eps]
    s = summarize(policy, suite, pooled)
    s.seeds = len(runs)
    rates = [float(np.mean([e.success for e in eps])) for eps in runs.values()]
    s.iqm_success, s.iqm_success_interval = iqm_interval(rates, reps=reps)
    times = [
        _median([e.time for e in eps if e.success]) for eps in runs.values()
    ]  # nan for a seed with no success
    if all(np.isfinite(times)):
        s.iqm_time, s.iqm_time_interval = iqm_interval(times, reps=reps)
    if len(runs) >= 2:
        lo = min(s.success_interval[0], s.iqm_success_interval[0])
        hi = max(s.success_interval[1], s.iqm_success_interval[1])
        s.success_interval = (lo, hi)
    return s


def navigable_flow(
    flow_scales: Sequence[float], success: Sequence[float], level: float = 0.5
) -> float:
    """The largest flow_scale at which the piecewise-linear success curve is >= ``level``.

    ``flow_scales`` ascending. If the success is >= ``level`` at the largest scale, that
    scale (a lower bound); if it is below ``level`` everywhere, 0.
    """
    x = np.asarray(flow_scales, dtype=np.float64)
    y = np.asarray(success, dtype=np.float64)
    if x.shape != y.shape or x.size == 0:
        raise ValueError("invalid input: flow_scales and success must be equal, non-empty")
    if np.any(np.diff(x) <= 0):
        raise ValueError("invalid input `flow_scales`: must be strictly ascending")
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return 0.0
    i = int(above[-1])
    if i == x.size - 1:
        return float(x[-1])
    # y[i] >= level > y[i+1]: interpolate the crossing.
    return float(x[i] + (y[i] - level) / (y[i] - y[i + 1]) * (x[i + 1] - x[i]))
