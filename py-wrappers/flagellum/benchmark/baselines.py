"""The benchmark's baselines in every action mode, and their search on training seeds.

* ``los-thesis``: the nested controller with the thesis's gains (K_ph = 2 L, speed PI to
  25 mm/s). Waveform mode: :class:`~flagellum.envs.baseline.LOSPolicy` built from the
  env; heading mode: :class:`~flagellum.envs.baseline.HeadingLOSPolicy`, the LOS offset
  on the env's heading law with ``k_ph`` = 2 L (its default).
* ``los-tuned``: the same controller with K_ph, the look-ahead and v_ref found per suite
  and mode by CMA-ES (the ``cma`` package) on training seeds (:func:`search`, seeds
  0-19 by default, < 10_000 enforced).
* ``los-anticipate``: LOS with turn anticipation (:mod:`flagellum.envs.anticipate`: a
  virtual switch at the tangent distance R tan(|turn| / 2), a look-ahead that shrinks
  before it), its K_ph, look-ahead, v_ref, R and shrink found the same way.
* ``random``: seeded uniform actions, in every mode (the floor).

The searched gains live in ``configs/benchmarks/los_tuned.json`` (``tuned`` and
``anticipate``, by ``"<suite>/<mode>"``), each with the search's whole history; a suite
absent there has no such row. The joint and torque modes have no classical policy here
(only ``random``).
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..envs.baseline import HeadingLOSPolicy, LOSPolicy, body_length_of, task_config_of
from .metrics import summarize
from .runner import PolicySpec, RandomPolicy, run_policy
from .suites import Suite, benchmarks_dir, check_training_seeds

#: Action modes with a classical (LOS) policy.
LOS_MODES = ("waveform", "heading")
#: The old grid of ``los-tuned`` (kept for :func:`tune`): K_ph (units of L), look-ahead (m),
#: v_ref (m/s).
GRID: dict[str, tuple[float, ...]] = {
    "k_ph_per_L": (2.0, 4.3, 7.0),
    "lookahead": (0.3, 0.6),
    "v_ref": (0.025, 0.04),
}
#: Training seeds of the searches (below the evaluation seeds and the model-selection
#: seeds 9000+).
TUNE_SEEDS = range(0, 20)
#: The searched parameters: name -> (low, high, scale) with scale "log" or "lin".
SPACE: dict[str, tuple[float, float, str]] = {
    "k_ph_per_L": (0.5, 15.0, "log"),
    "lookahead": (0.05, 1.5, "log"),
    "v_ref": (0.01, 0.07, "lin"),
    "radius": (0.0, 2.5, "lin"),
    "shrink": (0.2, 1.0, "lin"),
}
#: The parameters of each searched baseline, and its start (the thesis's gains).
SEARCHED: dict[str, dict[str, float]] = {
    "los-tuned": {"k_ph_per_L": 2.0, "lookahead": 0.3, "v_ref": 0.025},
    "los-anticipate": {
        "k_ph_per_L": 2.0,
        "lookahead": 0.3,
        "v_ref": 0.025,
        "radius": 1.2,
        "shrink": 0.5,
    },
}
#: The key of each searched baseline in the tuned file.
_FILE_KEY = {"los-tuned": "tuned", "los-anticipate": "anticipate"}


def tuned_file() -> Path:
    """Where ``los-tuned``'s parameters live (``configs/benchmarks/los_tuned.json``)."""
    return benchmarks_dir() / "los_tuned.json"


def load_tuned(
    path: str | Path | None = None, baseline: str = "los-tuned"
) -> dict[str, dict[str, Any]]:
    """``{"<suite>/<mode>": {"k_ph_per_L": .., "lookahead": .., "v_ref": .., ...}}`` of
    ``baseline`` (``los-tuned`` or ``los-anticipate``; empty if there is no file)."""
    p = Path(path) if path is not None else tuned_file()
    if not p.exists():
        return {}
    data = json.loads(p.read_text())
    return dict(data.get(_FILE_KEY[baseline], {}))


def _heading_overrides(k_ph: float, lookahead: float, v_ref: float) -> dict[str, Any]:
    return {"k_ph": float(k_ph), "lookahead": float(lookahead), "speed.v_ref": float(v_ref)}


def los_spec(
    name: str,
    mode: str,
    k_ph_per_l: float | None,
    lookahead: float | None,
    v_ref: float,
    params: Mapping[str, Any] | None = None,
    radius: float = 0.0,
    shrink: float = 1.0,
) -> PolicySpec:
    """The LOS controller in ``mode`` with K_ph = ``k_ph_per_l`` L (None: the env's), a
    look-ahead (None: the env's), a speed set-point and turn anticipation (``radius`` > 0
    or ``shrink`` < 1: :mod:`flagellum.envs.anticipate`)."""
    ant = {"radius": float(radius), "shrink": float(shrink)}
    if mode == "waveform":

        def make(env: Any) -> Any:
            cfg = task_config_of(env)
            length = body_length_of(cfg)
            k = 2.0 * length if k_ph_per_l is None else k_ph_per_l * length
            return LOSPolicy(
                task_config=cfg,
                k_ph=k,
                lookahead=lookahead,
                v_ref=v_ref,
                radius=ant["radius"],
                shrink=ant["shrink"],
            )

        overrides: dict[str, Any] = {}
    elif mode == "heading":

        def make(env: Any) -> Any:
            return HeadingLOSPolicy(env, radius=ant["radius"], shrink=ant["shrink"])

        overrides = {"speed.v_ref": float(v_ref)}
        if lookahead is not None:
            overrides["lookahead"] = float(lookahead)
        if k_ph_per_l is not None:
            overrides["k_ph_per_L"] = float(k_ph_per_l)  # resolved in :func:`resolve`
    else:
        raise ValueError(f"invalid input `mode`: LOS acts in {LOS_MODES}, got {mode!r}")
    p: dict[str, Any] = {
        "k_ph_per_L": k_ph_per_l if k_ph_per_l is not None else 2.0,
        "v_ref": v_ref,
    }
    if lookahead is not None:
        p["lookahead"] = lookahead
    if radius > 0 or shrink < 1:
        p.update(ant)
    p.update({k: v for k, v in (params or {}).items() if not isinstance(v, (list, dict))})
    return PolicySpec(name=name, mode=mode, make=make, env_overrides=overrides, params=p)


def random_spec(mode: str, seed: int = 0) -> PolicySpec:
    """Uniform random actions in ``mode``."""

    def make(env: Any) -> Any:
        return RandomPolicy(int(env.action_space.shape[0]), seed)

    return PolicySpec(name="random", mode=mode, make=make, params={"seed": seed})


def baselines(
    suite: str,
    mode: str,
    tuned: Mapping[str, Any] | None = None,
    anticipate: Mapping[str, Any] | None = None,
) -> list[PolicySpec]:
    """The baselines that fit ``mode`` on ``suite``: ``los-thesis``, ``los-tuned`` and
    ``los-anticipate`` (where searched; ``tuned`` / ``anticipate`` default to the tuned
    file's) and ``random`` in the waveform and heading modes; only ``random`` in the
    others."""
    out: list[PolicySpec] = []
    if mode in LOS_MODES:
        out.append(los_spec("los-thesis", mode, None, None, 0.025))
        t = (load_tuned() if tuned is None else tuned).get(f"{suite}/{mode}")
        if t is not None:
            out.append(searched_spec("los-tuned", mode, t))
        a = (load_tuned(baseline="los-anticipate") if anticipate is None else anticipate).get(
            f"{suite}/{mode}"
        )
        if a is not None:
            out.append(searched_spec("los-anticipate", mode, a))
    out.append(random_spec(mode))
    return out


def searched_spec(name: str, mode: str, p: Mapping[str, Any]) -> PolicySpec:
    """``los-tuned`` or ``los-anticipate`` from its parameters (a tuned-file entry)."""
    return los_spec(
        name,
        mode,
        p["k_ph_per_L"],
        p["lookahead"],
        p["v_ref"],
        p,
        radius=float(p.get("radius", 0.0)),
        shrink=float(p.get("shrink", 1.0)),
    )


def resolve(suite: Suite, spec: PolicySpec) -> dict[str, Any]:
    """The env overrides of a spec on a suite (``k_ph_per_L`` turned into ``k_ph`` with the
    suite's body length, and the mode)."""
    ov = dict(spec.env_overrides)
    ov["action_mode"] = spec.mode
    if len(ov) == 1:
        return ov
    probe = suite.make_env(action_mode=spec.mode)
    cfg = probe.unwrapped.task_config
    if "k_ph_per_L" in ov:
        ov["k_ph"] = ov.pop("k_ph_per_L") * float(probe.unwrapped.body_length)
    # A partial `speed` table would reset the other speed fields: pass the env's whole table.
    speed = {k[len("speed.") :]: ov.pop(k) for k in list(ov) if k.startswith("speed.")}
    if speed:
        ov["speed"] = {**dict(cfg["speed"]), **speed}
    probe.close()
    return ov


def run_spec(
    spec: PolicySpec,
    suite: Suite,
    seeds: Sequence[int] | None = None,
    progress: Callable[[int], None] | None = None,
    keep_track: bool = True,
    extra: Mapping[str, Any] | None = None,
) -> list[Any]:
    """Runs a :class:`PolicySpec` on a suite (its evaluation seeds unless ``seeds``);
    ``extra`` env keywords are laid over the spec's (e.g. ``{"actuation": "motor"}``)."""
    ov = resolve(suite, spec)
    ov.update(extra or {})
    return run_policy(spec.make, suite, seeds, ov, keep_track=keep_track, progress=progress)


def tune(
    suite: Suite,
    mode: str,
    seeds: Sequence[int] = TUNE_SEEDS,
    grid: Mapping[str, Sequence[float]] = GRID,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """``los-tuned`` on a suite and mode: every grid point on training ``seeds`` (< 10_000,
    enforced), ranked by success rate, then median time to finish; returns the best point
    with its training-seed score and the whole grid's scores."""
    seeds = list(seeds)
    check_training_seeds(seeds, "tuning")
    rows = []
    for k, la, v in itertools.product(grid["k_ph_per_L"], grid["lookahead"], grid["v_ref"]):
        spec = los_spec("grid", mode, k, la, v)
        eps = run_spec(spec, suite, seeds, progress=progress, keep_track=False)
        s = summarize("grid", suite.name, eps)
        rows.append(
            {
                "k_ph_per_L": k,
                "lookahead": la,
                "v_ref": v,
                "success_rate": s.success_rate,
                "median_time": s.median_time,
            }
        )

    def key(r: dict[str, Any]) -> tuple[float, float]:
        t = r["median_time"]
        return (-r["success_rate"], t if np.isfinite(t) else float("inf"))

    best = min(rows, key=key)
    return {
        "k_ph_per_L": best["k_ph_per_L"],
        "lookahead": best["lookahead"],
        "v_ref": best["v_ref"],
        "training_success": best["success_rate"],
        "training_median_time": best["median_time"],
        "tuning_seeds": [seeds[0], seeds[-1]],
        "grid": rows,
    }


def _decode(x: Sequence[float], names: Sequence[str]) -> dict[str, float]:
    """Unit-box coordinates -> parameters (log or linear in each :data:`SPACE` range)."""
    out = {}
    for v, n in zip(x, names, strict=True):
        lo, hi, scale = SPACE[n]
        u = float(np.clip(v, 0.0, 1.0))
        out[n] = float(lo * (hi / lo) ** u) if scale == "log" else float(lo + u * (hi - lo))
    return out


def _encode(p: Mapping[str, float], names: Sequence[str]) -> list[float]:
    out = []
    for n in names:
        lo, hi, scale = SPACE[n]
        v = float(np.clip(p[n], lo, hi))
        out.append(
            float(np.log(v / lo) / np.log(hi / lo)) if scale == "log" else (v - lo) / (hi - lo)
        )
    return out


def score(episodes: Sequence[Any], time_limit: float) -> float:
    """The search's objective on training episodes: the success rate, plus a quarter of the
    mean fraction of waypoints reached (a gradient where nothing succeeds yet), minus a
    twentieth of the mean time over the time limit (faster wins between equals)."""
    ok = np.mean([e.success for e in episodes])
    frac = np.mean([e.waypoints_reached / max(e.n_waypoints, 1) for e in episodes])
    t = np.mean([e.time for e in episodes]) / time_limit
    return float(ok + 0.25 * frac - 0.05 * t)


def search(
    suite: Suite | Sequence[Suite],
    mode: str,
    baseline: str = "los-tuned",
    seeds: Sequence[int] = TUNE_SEEDS,
    budget: int = 40,
    popsize: int = 8,
    seed: int = 0,
    progress: Callable[[int], None] | None = None,
    starts: Sequence[Mapping[str, float]] = (),
) -> dict[str, Any]:
    """CMA-ES (``cma``) over ``baseline``'s parameters (:data:`SEARCHED`, in the unit box
    of :data:`SPACE`) on training ``seeds`` (< 10_000, enforced), ``budget`` evaluations of
    one episode per seed each, started at the thesis's gains (which are evaluated first,
    so the result never scores below them on these seeds); ``starts`` are further points
    evaluated first (e.g. ``los-tuned``'s optimum with R = 0 for ``los-anticipate``, so
    that it never scores below ``los-tuned``), and CMA-ES starts from the best of them all.
    Several suites (a frontier's
    points): each evaluation runs every one and scores their mean. Returns the best point
    with its training score, success and median time, and the whole history."""
    import cma

    if baseline not in SEARCHED:
        raise ValueError(f"invalid input `baseline`: one of {sorted(SEARCHED)}, got {baseline!r}")
    if mode not in LOS_MODES:
        raise ValueError(f"invalid input `mode`: LOS acts in {LOS_MODES}, got {mode!r}")
    if not 2 <= popsize <= budget:
        raise ValueError(f"invalid input `popsize`: must be in [2, budget], got {popsize}")
    seeds = list(seeds)
    check_training_seeds(seeds, "tuning")
    names = list(SEARCHED[baseline])
    history: list[dict[str, Any]] = []

    group = [suite] if isinstance(suite, Suite) else list(suite)
    if not group:
        raise ValueError("invalid input `suite`: no suite to search on")

    def evaluate(p: dict[str, float]) -> float:
        spec = searched_spec("search", mode, p)
        eps, scores = [], []
        for su in group:
            got = run_spec(spec, su, seeds, progress=progress, keep_track=False)
            eps.extend(got)
            scores.append(score(got, su.time_limit))
        s = summarize("search", group[0].name, eps)
        f = float(np.mean(scores))
        history.append(
            {
                **{k: round(v, 6) for k, v in p.items()},
                "score": round(f, 6),
                "success_rate": s.success_rate,
                "median_time": s.median_time,
            }
        )
        return f

    firsts = [_encode(SEARCHED[baseline], names)]
    firsts += [_encode({**SEARCHED[baseline], **dict(p)}, names) for p in starts]
    scores = [evaluate(_decode(x, names)) for x in firsts]
    x0 = firsts[int(np.argmax(scores))]
    es = cma.CMAEvolutionStrategy(
        x0,
        0.3,
        {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9},
    )
    while len(history) + popsize <= budget and not es.stop():
        xs = es.ask()
        es.tell(xs, [-evaluate(_decode(x, names)) for x in xs])
    best = max(history, key=lambda r: r["score"])
    return {
        **{k: best[k] for k in names},
        "training_score": best["score"],
        "training_success": best["success_rate"],
        "training_median_time": best["median_time"],
        "tuning_seeds": [seeds[0], seeds[-1]],
        "suites": [su.name for su in group],
        "method": f"CMA-ES (cma {cma.__version__}), popsize {popsize}, sigma0 0.3 in the unit "
        f"box, {len(history)} evaluations x {len(seeds)} episodes, started at the best of the "
        f"thesis's gains and {len(starts)} given point(s)",
        "history": history,
    }


def save_tuned(results: Mapping[str, Any], path: str | Path | None = None) -> Path:
    """Merges ``{"<suite>/<mode>": tune(...)}`` into the tuned file and writes it."""
    return save_search(results, "los-tuned", path)


def save_search(results: Mapping[str, Any], baseline: str, path: str | Path | None = None) -> Path:
    """Merges ``{"<suite>/<mode>": search(...)}`` of ``baseline`` into the tuned file."""
    p = Path(path) if path is not None else tuned_file()
    data = json.loads(p.read_text()) if p.exists() else {}
    key = _FILE_KEY[baseline]
    merged = dict(data.get(key, {}))
    merged.update(results)
    data = {
        "about": (
            "Searched gains of the LOS baselines per suite and action mode, on training "
            "seeds (< 10000), with each search's history. tuned: los-tuned (K_ph in units "
            "of the body length L, look-ahead (m), v_ref (m/s)); anticipate: "
            "los-anticipate (those and the turning radius R (m) and the look-ahead's "
            "shrink). Entries with `method` come from flagellum.benchmark.baselines.search "
            "(CMA-ES on the objective `score`); entries with a `grid` from the older grid "
            "(tune), ranked by success rate, then median time"
        ),
        **{k: data[k] for k in ("tuned", "anticipate") if k in data and k != key},
        key: dict(sorted(merged.items())),
    }
    p.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    return p
