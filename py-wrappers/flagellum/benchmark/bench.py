"""The benchmark run behind ``flagellum benchmark``: every policy (baselines in the
waveform and heading modes, the shipped learned policies) on a suite's evaluation seeds,
the per-suite table with intervals, the verdict of each learned policy against the better
LOS, the upstream frontier, JSON and a figure. Nothing is trained or tuned here.

Every episode becomes a record (:mod:`flagellum.benchmark.report`); the verdicts are the
paired comparisons of :mod:`flagellum.benchmark.paired` (the same paths for both sides),
and the printed tables are made from the records, as docs/benchmark.md's are.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import report
from .baselines import LOS_MODES, baselines, load_tuned, run_spec
from .metrics import EpisodeMetrics, SuiteSummary, navigable_flow, summarize, summarize_seeds
from .paired import Runs, best_of, compare
from .runner import PolicySpec
from .shipped import ShippedPolicy, for_suite
from .suites import Frontier, Suite


@dataclass
class PolicyResult:
    """A policy's (or a learned group's) episodes and summary on one suite."""

    name: str
    mode: str
    kind: str  # "baseline" or "learned"
    summary: SuiteSummary
    episodes: dict[int, list[EpisodeMetrics]]  # training seed (0 for baselines) -> episodes
    params: dict[str, Any] = field(default_factory=dict)
    verdict: dict[str, Any] | None = None  # learned: against the better LOS

    @property
    def label(self) -> str:
        """``name (mode)``."""
        return f"{self.name} ({self.mode})"

    def all_episodes(self) -> list[EpisodeMetrics]:
        """Every episode, over training seeds."""
        return [e for eps in self.episodes.values() for e in eps]


@dataclass
class SuiteResult:
    """Every policy's result on one suite."""

    suite: Suite
    results: list[PolicyResult]
    best_los: str | None
    seconds: float
    actuation: str = "ideal"

    def records(self, commit: str | None = None) -> list[dict[str, Any]]:
        """Every episode as a record (:func:`flagellum.benchmark.report.record`)."""
        return [
            report.record(
                self.suite.name, r.name, r.mode, r.kind, seed, e, self.actuation, commit, r.params
            )
            for r in self.results
            for seed, eps in r.episodes.items()
            for e in eps
        ]

    def to_json(self, tracks: int = 0) -> dict[str, Any]:
        """JSON-ready (the first ``tracks`` episodes of each policy keep their tracks)."""
        return {
            "suite": self.suite.to_json(),
            "best_los": self.best_los,
            "actuation": self.actuation,
            "seconds": round(self.seconds, 1),
            "policies": [
                {
                    "name": r.name,
                    "mode": r.mode,
                    "kind": r.kind,
                    "params": _jsonable(r.params),
                    "summary": r.summary.to_json(),
                    "verdict_vs_best_los": r.verdict,
                    "episodes": {
                        str(seed): [e.to_json(tracks=j < tracks) for j, e in enumerate(eps)]
                        for seed, eps in r.episodes.items()
                    },
                }
                for r in self.results
            ],
        }


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    return {
        k: (str(v) if not isinstance(v, (int, float, str, bool, type(None))) else v)
        for k, v in d.items()
    }


def suite_specs(
    suite: Suite,
    index: list[ShippedPolicy],
    modes: Sequence[str] = LOS_MODES,
    with_baselines: bool = True,
    tuned: dict[str, Any] | None = None,
    floor: bool = True,
) -> list[tuple[str, str, str, list[PolicySpec]]]:
    """(name, mode, kind, specs) per policy row: one spec per baseline, one per training
    seed of a learned group."""
    rows: list[tuple[str, str, str, list[PolicySpec]]] = []
    if with_baselines:
        tuned = load_tuned() if tuned is None else tuned
        base = suite.name.split("@")[0]
        for mode in modes:
            for spec in baselines(base, mode, tuned):
                if spec.name == "random" and not floor:
                    continue
                rows.append((spec.name, mode, "baseline", [spec]))
    for group, entries in for_suite(suite.name.split("@")[0], index).items():
        specs = [e.spec() for e in sorted(entries, key=lambda e: e.training_seed)]
        rows.append((group, entries[0].action_mode, "learned", specs))
    return rows


def run_suite(
    suite: Suite,
    index: list[ShippedPolicy],
    modes: Sequence[str] = LOS_MODES,
    episodes: int | None = None,
    with_baselines: bool = True,
    progress: Callable[[int], None] | None = None,
    tuned: dict[str, Any] | None = None,
    reps: int = 2000,
    floor: bool = True,
    actuation: str = "ideal",
) -> SuiteResult:
    """Runs every policy row of :func:`suite_specs` on the suite's evaluation seeds (the
    first ``episodes`` of them if given) under ``actuation`` (``"ideal"`` or ``"motor"``)
    and the paired verdicts of the learned rows against the best LOS row."""
    if actuation not in ("ideal", "motor"):
        raise ValueError(f"invalid input `actuation`: 'ideal' or 'motor', got {actuation!r}")
    extra = {} if actuation == "ideal" else {"actuation": actuation}
    t0 = time.perf_counter()
    seeds = list(suite.eval_seeds)[: episodes or suite.n_eval]
    results: list[PolicyResult] = []
    for name, mode, kind, specs in suite_specs(suite, index, modes, with_baselines, tuned, floor):
        per_seed: dict[int, list[EpisodeMetrics]] = {}
        for spec in specs:
            per_seed[spec.seed or 0] = run_spec(spec, suite, seeds, progress=progress, extra=extra)
        if kind == "learned" and len(per_seed) > 1:
            summary = summarize_seeds(name, suite.name, per_seed, reps=reps)
        else:
            summary = summarize(name, suite.name, [e for v in per_seed.values() for e in v])
        params = dict(specs[0].params)
        if kind == "learned":
            params["training_seeds"] = sorted(per_seed)
        results.append(PolicyResult(name, mode, kind, summary, per_seed, params))
    los = {r.label: r for r in results if r.kind == "baseline" and r.name in report.LOS_ROWS}
    best = None
    if los:
        runs = {k: _runs(r) for k, r in los.items()}
        best = best_of(runs)
        for r in results:
            if r.kind == "learned":
                v = compare(_runs(r), runs[best], reps=reps)
                r.verdict = {"against": best, **v.to_json()}
    return SuiteResult(suite, results, best, time.perf_counter() - t0, actuation)


def _runs(r: PolicyResult) -> Runs:
    """A result's episodes as paired :class:`~flagellum.benchmark.paired.Runs`."""
    return Runs.from_records(
        [
            {
                "training_seed": s,
                "path_seed": e.seed,
                "success": e.success,
                "time": e.time,
                "energy": e.energy,
            }
            for s, eps in r.episodes.items()
            for e in eps
        ]
    )


def _ci(lo_hi: tuple[float, float]) -> str:
    return f"[{lo_hi[0]:.0%}, {lo_hi[1]:.0%}]"


def _num(x: float, scale: float = 1.0, fmt: str = ".0f") -> str:
    return format(x * scale, fmt) if x is not None and np.isfinite(x) else "-"


def table(results: Sequence[SuiteResult]) -> str:
    """The Markdown tables of a run, made from its records as docs/benchmark.md's are
    (:func:`flagellum.benchmark.report.suite_table` and, if there are learned rows,
    :func:`~flagellum.benchmark.report.verdict_table`)."""
    recs = [r for sr in results for r in sr.records()]
    out = report.suite_table(recs)
    if any(r["kind"] == "learned" for r in recs):
        out += "\n\nVerdicts (paired by path, against the best LOS row):\n\n"
        out += report.verdict_table(recs)
    if any(not e.energy_exact for sr in results for r in sr.results for e in r.all_episodes()):
        out += (
            "\n\nEnergy estimated from one dissipated-power sample per decision: this env "
            "build has no info['energy']."
        )
    return out


@dataclass
class FrontierResult:
    """Success against the swept value per policy, and each policy's navigable flow."""

    frontier: Frontier
    points: list[SuiteResult]

    def curves(self) -> dict[str, tuple[list[float], list[float], list[tuple[float, float]]]]:
        """label -> (values, success rates, Wilson intervals)."""
        out: dict[str, tuple[list[float], list[float], list[tuple[float, float]]]] = {}
        for v, pt in zip(self.frontier.values, self.points, strict=True):
            for r in pt.results:
                xs, ys, cis = out.setdefault(r.label, ([], [], []))
                xs.append(v)
                ys.append(r.summary.success_rate)
                cis.append(r.summary.success_interval)
        return out

    def navigable(self) -> dict[str, float]:
        """label -> navigable flow (largest value with >= 50 % success, interpolated)."""
        return {k: navigable_flow(x, y) for k, (x, y, _) in self.curves().items()}

    def records(self, commit: str | None = None) -> list[dict[str, Any]]:
        """Every episode of every point as a record (suites named ``<frontier>@<value>``)."""
        return [r for p in self.points for r in p.records(commit)]

    def table(self) -> str:
        """Markdown: success per value and the navigable flow with its bootstrap interval
        over paths and training seeds, a row per policy (from the records)."""
        return report.frontier_table(self.records())

    def to_json(self) -> dict[str, Any]:
        """JSON-ready curves and navigable flows (episodes per point without tracks)."""
        return {
            "name": self.frontier.name,
            "sweep": self.frontier.sweep,
            "values": list(self.frontier.values),
            "curves": {
                k: {"success": y, "interval": [list(c) for c in ci]}
                for k, (_, y, ci) in self.curves().items()
            },
            "navigable_flow": self.navigable(),
            "points": [p.to_json(tracks=0) for p in self.points],
        }


def run_frontier(
    frontier: Frontier,
    index: list[ShippedPolicy],
    modes: Sequence[str] = LOS_MODES,
    episodes: int | None = None,
    with_baselines: bool = True,
    progress: Callable[[int], None] | None = None,
    reps: int = 2000,
    actuation: str = "ideal",
) -> FrontierResult:
    """Every policy at every point of the frontier (learned policies that list the
    frontier's name in their ``suites``); no ``random`` row (it fails everywhere)."""
    pts = []
    for pt in frontier.points(episodes):
        pts.append(
            run_suite(
                pt,
                index,
                modes,
                None,
                with_baselines,
                progress,
                reps=reps,
                floor=False,
                actuation=actuation,
            )
        )
    return FrontierResult(frontier, pts)


def plot(
    results: Sequence[SuiteResult], frontier: FrontierResult | None, path: str, tracks: int = 3
) -> None:
    """A figure: per suite, the tracks of the first ``tracks`` episodes of the better LOS and
    of each learned policy, and success (with 95 % intervals) and median time per policy;
    the frontier's success curves if given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results) + (frontier is not None)
    fig, axes = plt.subplots(n, 2, figsize=(13, 3.6 * n), squeeze=False)
    for row, sr in zip(axes, results, strict=False):
        ax = row[0]
        shown = [r for r in sr.results if r.label == sr.best_los or r.kind == "learned"]
        shown = shown or sr.results[:1]
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for k, r in enumerate(shown):
            for j, e in enumerate(r.all_episodes()[:tracks]):
                if e.xy is None:
                    continue
                if k == 0 and e.waypoints is not None:
                    ax.plot(e.waypoints[:, 0], e.waypoints[:, 1], "o--", color="0.6", ms=3, lw=0.7)
                ax.plot(
                    e.xy[:, 0],
                    e.xy[:, 1],
                    color=colors[k % len(colors)],
                    lw=1,
                    label=r.label if j == 0 else None,
                )
                ax.plot(*e.xy[-1], "x" if not e.success else ".", color=colors[k % len(colors)])
        ax.set_title(f"{sr.suite.name}: first {tracks} episodes")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7)
        ax = row[1]
        labels = [r.label for r in sr.results]
        rates = np.array([r.summary.success_rate for r in sr.results])
        lo = np.array([r.summary.success_interval[0] for r in sr.results])
        hi = np.array([r.summary.success_interval[1] for r in sr.results])
        x = np.arange(len(labels))
        ax.bar(x, rates, color="tab:blue", alpha=0.7)
        ax.errorbar(x, rates, yerr=[rates - lo, hi - rates], fmt="none", ecolor="k", capsize=3)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success (95 % Wilson)")
        ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=7)
        ax2 = ax.twinx()
        times = [r.summary.median_time for r in sr.results]
        ax2.plot(x, times, "o", color="tab:red")
        ax2.set_ylabel("median time to finish (s)", color="tab:red")
        ax.set_title(f"{sr.suite.name}: success and time")
    if frontier is not None:
        ax = axes[-1][0]
        for label, (xs, ys, cis) in frontier.curves().items():
            lower = [c[0] for c in cis]
            upper = [c[1] for c in cis]
            (line,) = ax.plot(xs, ys, "o-", label=label, ms=3)
            ax.fill_between(xs, lower, upper, color=line.get_color(), alpha=0.12)
        ax.axhline(0.5, color="0.5", lw=0.8, ls=":")
        ax.set_xlabel(frontier.frontier.sweep)
        ax.set_ylabel("success")
        ax.set_title("upstream frontier")
        ax.legend(fontsize=7)
        ax = axes[-1][1]
        nav = frontier.navigable()
        x = np.arange(len(nav))
        ax.bar(x, list(nav.values()), color="tab:green", alpha=0.7)
        ax.set_xticks(x, list(nav), rotation=30, ha="right", fontsize=7)
        ax.set_ylabel(f"navigable {frontier.frontier.sweep}")
        ax.set_title("largest flow with >= 50 % success")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
