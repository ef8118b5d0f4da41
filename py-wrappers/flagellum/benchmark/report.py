"""The benchmark's results from data: per-episode records, and the tables made from them.

A **record** is one evaluated episode: ``suite`` (``name@value`` for a frontier point),
``policy`` (the row: a baseline, a learned group, ``planner``), ``mode``, ``kind``
(``baseline``, ``learned`` or ``bound``), ``training_seed`` (0 for a baseline),
``path_seed`` (the evaluation seed), ``success``, ``end``, ``time`` (s; the time limit if
not finished), ``elapsed``, ``energy`` (J dissipated in the fluid), ``electrical_energy``
(J, the motors', under ``motor`` actuation; None otherwise), ``energy_per_metre`` (J/m:
``energy`` over the length of the episode's waypoint polyline), ``decisions``, ``actuation`` (``ideal`` or ``motor``), ``commit`` and the policy's
``params``; records written since issue 21 also carry ``path_length`` (m, that polyline's
length; optional: older records lack it). ``flagellum benchmark --records FILE`` writes
them (with a ``meta`` block); the committed runs live in ``docs/data/benchmark/``.

:func:`tables` turns any set of records into the Markdown blocks of docs/benchmark.md
(``flagellum report``): per suite and actuation a row per policy (success with its interval
over paths and training seeds), and the **verdicts** of every learned group against the
best LOS row of its suite and actuation (:func:`flagellum.benchmark.paired.compare`), with
the planner's success beside it as the bound, and the **frontier** (navigable flow with its
bootstrap interval), and the **Pareto** rows of success against energy per metre
(:func:`pareto_rows`: per row the median energy per metre over its finished episodes, with
a bootstrap interval, its ratio to the best LOS row's, and whether no other row of the
suite has both a success rate as high and an energy per metre as low). :func:`update_page` replaces the page's generated blocks
(``<!-- generated:NAME -->`` ... ``<!-- /generated:NAME -->``) and, with ``check``, only
says whether the page and the data agree (a test runs it).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import EpisodeMetrics, wilson_interval
from .paired import REPS, Runs, best_of, compare, navigable_interval, success_interval

#: The fields every record has.
FIELDS = (
    "suite",
    "policy",
    "mode",
    "kind",
    "training_seed",
    "path_seed",
    "success",
    "end",
    "time",
    "elapsed",
    "energy",
    "electrical_energy",
    "energy_per_metre",
    "decisions",
    "actuation",
    "commit",
    "params",
)
#: The baselines a learned policy is judged against (the best of those present).
LOS_ROWS = ("los-thesis", "los-tuned", "los-anticipate")


def _round(x: Any) -> Any:
    if isinstance(x, float):
        return float(f"{x:.6g}") if np.isfinite(x) else None
    return x


def record(
    suite: str,
    policy: str,
    mode: str,
    kind: str,
    training_seed: int,
    ep: EpisodeMetrics,
    actuation: str,
    commit: str | None,
    params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """One episode as a record (floats to 6 significant digits; nan as None)."""
    return {
        "suite": suite,
        "policy": policy,
        "mode": mode,
        "kind": kind,
        "training_seed": int(training_seed),
        "path_seed": int(ep.seed),
        "success": bool(ep.success),
        "end": ep.end,
        "time": _round(float(ep.time)),
        "elapsed": _round(float(ep.elapsed)),
        "energy": _round(float(ep.energy)),
        "electrical_energy": _round(ep.electrical_energy) if actuation == "motor" else None,
        "energy_per_metre": _round(float(ep.energy_per_metre)),
        "path_length": _round(float(ep.path_length)),
        "decisions": int(ep.decisions),
        "actuation": actuation,
        "commit": commit or "unknown",
        "params": {k: _round(v) for k, v in dict(params or {}).items()},
    }


def write_records(path: str | Path, records: Sequence[Mapping[str, Any]], meta: Mapping) -> None:
    """Writes ``{"meta": ..., "records": [...]}`` (one record a line, for readable diffs)."""
    lines = ",\n".join(json.dumps(dict(r), sort_keys=True) for r in records)
    body = json.dumps(dict(meta), sort_keys=True)
    Path(path).write_text(f'{{"meta": {body},\n"records": [\n{lines}\n]}}\n')


def load_records(paths: Iterable[str | Path]) -> list[dict[str, Any]]:
    """Every record of the given files (directories: every ``*.json`` in them), checked
    for the fields of :data:`FIELDS`; the same (suite, policy, mode, actuation, seed, path)
    twice is an error (two runs of one row must not be mixed silently)."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files.extend(sorted(p.glob("*.json")))
        elif p.is_file():
            files.append(p)
        else:
            raise ValueError(f"invalid input `records`: no such file or directory {p}")
    out: list[dict[str, Any]] = []
    seen: dict[tuple, Path] = {}
    for f in files:
        data = json.loads(f.read_text())
        recs = data.get("records") if isinstance(data, dict) else None
        if not isinstance(recs, list):
            raise ValueError(f"invalid records file {f}: no `records` list")
        for i, r in enumerate(recs):
            missing = [k for k in FIELDS if k not in r]
            if missing:
                raise ValueError(f"invalid records file {f}: record {i} lacks `{missing[0]}`")
            key = tuple(
                r[k] for k in ("suite", "policy", "mode", "actuation", "training_seed", "path_seed")
            )
            if key in seen:
                raise ValueError(
                    f"invalid records: {key} appears in {seen[key]} and {f} (one row per run)"
                )
            seen[key] = f
            out.append(r)
    return out


def _key(r: Mapping[str, Any]) -> tuple[str, str, str, str]:
    return (r["suite"], r["actuation"], r["policy"], r["mode"])


def _rows(records: Sequence[Mapping[str, Any]]) -> dict[tuple[str, str, str, str], list]:
    rows: dict[tuple[str, str, str, str], list] = {}
    for r in records:
        rows.setdefault(_key(r), []).append(r)
    return rows


def _ci(lo_hi: tuple[float, float]) -> str:
    lo, hi = lo_hi
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "[-]"
    return f"[{lo:.0%}, {hi:.0%}]"


def _num(x: float | None, scale: float = 1.0, fmt: str = ".0f") -> str:
    return format(x * scale, fmt) if x is not None and np.isfinite(x) else "-"


def _median_ok(recs: Sequence[Mapping[str, Any]], key: str) -> float:
    v = [r[key] for r in recs if r["success"] and r[key] is not None]
    return float(np.median(v)) if v else float("nan")


def row_interval(runs: Runs) -> tuple[float, float]:
    """A row's success interval: the Wilson interval with the *paths* as the sample size
    (the pooled rate times the number of paths: S seeds x P paths are not S x P independent
    trials), widened, with two or more training seeds, to cover the bootstrap over paths and
    seeds together. A percentile bootstrap alone collapses to [100 %, 100 %] when every
    episode succeeds; the Wilson part keeps the interval honest at 0 % and 100 %."""
    n = len(runs.paths)
    lo, hi = wilson_interval(runs.rate * n, n)
    if len(runs.seeds) >= 2:
        blo, bhi = success_interval(runs)[1]
        lo, hi = min(lo, blo), max(hi, bhi)
    return lo, hi


def _suites(records: Sequence[Mapping[str, Any]]) -> list[tuple[str, str]]:
    return sorted({(r["suite"], r["actuation"]) for r in records if "@" not in r["suite"]})


def suite_table(records: Sequence[Mapping[str, Any]]) -> str:
    """Every policy row of every (suite, actuation): seeds, episodes, success with its
    interval, medians over the successes, electrical energy under ``motor``."""
    rows = _rows(records)
    lines = [
        "| suite | actuation | policy | mode | seeds | paths | success [95 % CI] "
        "| median time (s) | median energy (mJ) | median electrical (J) |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for suite, act in _suites(records):
        keys = [k for k in rows if k[0] == suite and k[1] == act]
        order = {"baseline": 0, "bound": 1, "learned": 2}
        keys.sort(key=lambda k: (order.get(rows[k][0]["kind"], 3), k[2], k[3]))
        for k in keys:
            recs = rows[k]
            runs = Runs.from_records(recs)
            lines.append(
                f"| {suite} | {act} | {k[2]} | {k[3]} | {len(runs.seeds)} | {len(runs.paths)} "
                f"| {runs.rate:.0%} {_ci(row_interval(runs))} "
                f"| {_num(_median_ok(recs, 'time'))} "
                f"| {_num(_median_ok(recs, 'energy'), 1e3, '.1f')} "
                f"| {_num(_median_ok(recs, 'electrical_energy'), 1.0, '.2f')} |"
            )
    return "\n".join(lines)


def verdicts(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Every learned group against the best LOS row of its suite and actuation (any mode),
    paired by path; the planner's success on the same suite beside it."""
    rows = _rows(records)
    out = []
    for suite, act in _suites(records):
        here = {k: v for k, v in rows.items() if k[0] == suite and k[1] == act}
        los = {
            f"{k[2]} ({k[3]})": Runs.from_records(v) for k, v in here.items() if k[2] in LOS_ROWS
        }
        planner = {k[3]: Runs.from_records(v) for k, v in here.items() if v[0]["kind"] == "bound"}
        if not los:
            continue
        best = best_of(los)
        for k, v in sorted(here.items()):
            if v[0]["kind"] != "learned":
                continue
            a = Runs.from_records(v)
            c = compare(a, los[best])
            bound = planner.get(k[3])
            out.append(
                {
                    "suite": suite,
                    "actuation": act,
                    "policy": k[2],
                    "mode": k[3],
                    "seeds": len(a.seeds),
                    "streams": v[0]["params"].get("streams", "-"),
                    "against": best,
                    "planner": None if bound is None else bound.on(list(a.paths)).rate,
                    **c.to_json(),
                }
            )
    return out


def _change(reduction: float, interval: tuple[float, float]) -> str:
    """A reduction and its interval as the change it is ("-52% [-54%, -50%]")."""
    if not np.isfinite(reduction):
        return "-"
    return f"{-reduction:+.0%} [{-interval[1]:+.0%}, {-interval[0]:+.0%}]"


def verdict_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The verdicts as Markdown."""
    lines = [
        "| suite | actuation | learned (mode, seeds) | vs best LOS | success: learned / LOS "
        "| difference [95 % CI] | paths both finished | time [95 % CI] | energy [95 % CI] "
        "| planner (bound) | verdict |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    legacy = False
    body = []
    for v in verdicts(records):
        t = _change(v["time_reduction"], v["time_interval"])
        e = _change(v["energy_reduction"], v["energy_interval"])
        d, (lo, hi) = v["success_difference"], v["success_difference_interval"]
        mark = ""
        if v["streams"] == "overlapping":
            mark, legacy = " \\*", True
        body.append(
            f"| {v['suite']} | {v['actuation']} | {v['policy']} ({v['mode']}, {v['seeds']}){mark} "
            f"| {v['against']} | {v['success'][0]:.0%} / {v['success'][1]:.0%} "
            f"| {d:+.0%} [{lo:+.0%}, {hi:+.0%}] | {v['paired']} | {t} | {e} "
            f"| {'-' if v['planner'] is None else format(v['planner'], '.0%')} "
            f"| **{v['outcome']}** |"
        )
    out = "\n".join(lines + body)
    if legacy:
        out += (
            "\n\n\\* trained before issue 20: env i of seed S on stream S + i, so its seeds "
            "share most env streams (to be retrained)."
        )
    return out


def frontier_table(records: Sequence[Mapping[str, Any]]) -> str:
    """Per frontier, actuation and policy: success at each swept value and the navigable
    flow with its bootstrap interval over paths and training seeds."""
    pts: dict[tuple[str, str, str, str], dict[float, list]] = {}
    for r in records:
        if "@" not in r["suite"]:
            continue
        name, value = r["suite"].split("@", 1)
        pts.setdefault((name, r["actuation"], r["policy"], r["mode"]), {}).setdefault(
            float(value), []
        ).append(r)
    if not pts:
        return "(no frontier records)"
    values = sorted({v for d in pts.values() for v in d})
    lines = [
        "| frontier | actuation | policy | mode | "
        + " | ".join(f"{v:g}" for v in values)
        + " | navigable flow [95 % CI] |",
        "| --- | --- | --- | --- | " + " | ".join("---:" for _ in values) + " | ---: |",
    ]
    for (name, act, pol, mode), d in sorted(pts.items()):
        xs = sorted(d)
        runs = [Runs.from_records(d[x]) for x in xs]
        cells = {x: f"{r.rate:.0%}" for x, r in zip(xs, runs, strict=True)}
        nav, (lo, hi) = navigable_interval(xs, runs)
        top = " (>= top)" if nav >= xs[-1] else ""
        lines.append(
            f"| {name} | {act} | {pol} | {mode} | "
            + " | ".join(cells.get(v, "-") for v in values)
            + f" | {nav:.3f} [{lo:.3f}, {hi:.3f}]{top} |"
        )
    return "\n".join(lines)


def energy_per_metre(records: Sequence[Mapping[str, Any]]) -> float:
    """A row's energy per metre (J/m): the median, over its *finished* episodes (every
    training seed and path), of the episode's fluid energy over its path's length. A
    finished episode has travelled the whole path, so this is energy per metre of path
    travelled; an unfinished one is left out (it would count an early crash as cheap).
    nan when nothing finished."""
    return _median_ok(records, "energy_per_metre")


def _median_interval(
    runs: Runs, reps: int = REPS, seed: int = 0, confidence: float = 0.95
) -> tuple[float, float]:
    """A percentile bootstrap interval of the median energy per metre over the finished
    episodes (``runs.energy`` holds the per-episode J/m): training seeds resampled, then
    paths (the two-stage bootstrap of the success intervals); resamples with no finished
    episode are dropped."""
    rng = np.random.default_rng(seed)
    n_s, n_p = runs.success.shape
    meds = np.full(reps, np.nan)
    for k in range(reps):
        cell = np.ix_(rng.integers(0, n_s, n_s), rng.integers(0, n_p, n_p))
        v = runs.energy[cell][runs.success[cell]]
        v = v[np.isfinite(v)]
        if v.size:
            meds[k] = np.median(v)
    meds = meds[np.isfinite(meds)]
    if not meds.size:
        return (float("nan"), float("nan"))
    a = (1.0 - confidence) / 2.0
    return (float(np.quantile(meds, a)), float(np.quantile(meds, 1.0 - a)))


def pareto_rows(
    records: Sequence[Mapping[str, Any]], actuation: str = "ideal"
) -> list[dict[str, Any]]:
    """Per suite (ideal actuation: the fluid dissipation) and policy row: the success rate
    with its interval (:func:`row_interval`), the episodes finished, the energy per metre
    (:func:`energy_per_metre`) with its bootstrap interval, its ratio to the best LOS row's
    (:func:`~flagellum.benchmark.paired.best_of` over :data:`LOS_ROWS`, the row the
    verdicts compare against) and ``front``: True when no other row of the suite has a
    success rate at least as high and an energy per metre at least as low, one of them
    strictly (rows that finished nothing are never on it)."""
    rows = _rows(records)
    out: list[dict[str, Any]] = []
    for suite, act in _suites(records):
        if act != actuation:
            continue
        here = {k: v for k, v in rows.items() if k[0] == suite and k[1] == act}
        los = {
            f"{k[2]} ({k[3]})": Runs.from_records(v) for k, v in here.items() if k[2] in LOS_ROWS
        }
        best = best_of(los) if los else None
        best_epm = float("nan")
        block: list[dict[str, Any]] = []
        order = {"baseline": 0, "bound": 1, "learned": 2}
        for k in sorted(here, key=lambda k: (order.get(here[k][0]["kind"], 3), k[2], k[3])):
            recs = here[k]
            runs = Runs.from_records(recs, energy="energy_per_metre")
            epm = energy_per_metre(recs)
            if best is not None and f"{k[2]} ({k[3]})" == best:
                best_epm = epm
            block.append(
                {
                    "suite": suite,
                    "actuation": act,
                    "policy": k[2],
                    "mode": k[3],
                    "kind": recs[0]["kind"],
                    "energy_weight": recs[0]["params"].get("energy_weight"),
                    "seeds": len(runs.seeds),
                    "paths": len(runs.paths),
                    "success": runs.rate,
                    "success_interval": row_interval(runs),
                    "finished": int(runs.success.sum()),
                    "energy_per_metre": epm,
                    "energy_per_metre_interval": _median_interval(runs),
                }
            )
        for r in block:
            r["best_los"] = best
            r["vs_best_los"] = r["energy_per_metre"] / best_epm
            r["front"] = bool(np.isfinite(r["energy_per_metre"])) and not any(
                np.isfinite(o["energy_per_metre"])
                and o["success"] >= r["success"]
                and o["energy_per_metre"] <= r["energy_per_metre"]
                and (o["success"] > r["success"] or o["energy_per_metre"] < r["energy_per_metre"])
                for o in block
            )
        out.extend(block)
    return out


def pareto_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The Pareto rows as Markdown (energy per metre in mJ/m)."""
    lines = [
        "| suite | policy | mode | seeds | success [95 % CI] | finished "
        "| energy per metre (mJ/m) [95 % CI] | x best LOS | on the front |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in pareto_rows(records):
        lo, hi = r["energy_per_metre_interval"]
        epm = _num(r["energy_per_metre"], 1e3)
        ci = f" [{_num(lo, 1e3)}, {_num(hi, 1e3)}]" if np.isfinite(r["energy_per_metre"]) else ""
        ratio = _num(r["vs_best_los"], 1.0, ".2f")
        best = " (best LOS)" if r["best_los"] == f"{r['policy']} ({r['mode']})" else ""
        lines.append(
            f"| {r['suite']} | {r['policy']}{best} | {r['mode']} | {r['seeds']} "
            f"| {r['success']:.0%} {_ci(r['success_interval'])} | {r['finished']} "
            f"| {epm}{ci} | {ratio if ratio == '-' else ratio + 'x'} "
            f"| {'**yes**' if r['front'] else ''} |"
        )
    return "\n".join(lines)


def tables(records: Sequence[Mapping[str, Any]]) -> dict[str, str]:
    """The generated blocks of docs/benchmark.md, by name."""
    return {
        "verdicts": verdict_table(records),
        "suites": suite_table(records),
        "frontier": frontier_table(records),
        "pareto": pareto_table(records),
    }


_BLOCK = re.compile(r"(<!-- generated:(\w+) -->\n)(.*?)(<!-- /generated:\2 -->)", re.S)


def update_page(page: str | Path, blocks: Mapping[str, str], check: bool = False) -> list[str]:
    """Replaces each ``<!-- generated:NAME -->`` block of ``page`` with ``blocks[NAME]``;
    returns the names whose text changed (with ``check`` nothing is written). A block of the
    page with no table, or a table with no block, is an error."""
    p = Path(page)
    text = p.read_text()
    found = [m.group(2) for m in _BLOCK.finditer(text)]
    unknown = sorted(set(found) - set(blocks))
    if unknown:
        raise ValueError(f"invalid page {p}: generated block {unknown[0]!r} has no table")
    missing = sorted(set(blocks) - set(found))
    if missing:
        raise ValueError(f"invalid page {p}: no <!-- generated:{missing[0]} --> block")
    changed: list[str] = []

    def sub(m: re.Match) -> str:
        new = blocks[m.group(2)].rstrip() + "\n"
        if m.group(3) != new:
            changed.append(m.group(2))
        return m.group(1) + new + m.group(4)

    out = _BLOCK.sub(sub, text)
    if changed and not check:
        p.write_text(out)
    return changed
