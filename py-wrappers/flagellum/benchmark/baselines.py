"""The benchmark's baselines in every action mode, and the ``los-tuned`` grid.

* ``los-thesis``: the nested controller with the thesis's gains (K_ph = 2 L, speed PI to
  25 mm/s). Waveform mode: :class:`~flagellum.envs.baseline.LOSPolicy` built from the
  env; heading mode: zero offset, the env's own LOS law with ``k_ph`` = 2 L (its default).
* ``los-tuned``: the same controller with K_ph, the look-ahead and v_ref chosen per suite
  and mode by a grid on training seeds (:func:`tune`, seeds < 10_000), read from
  ``configs/benchmarks/los_tuned.json``; absent when a suite was not tuned.
* ``random``: seeded uniform actions, in every mode (the floor).

The joint and torque modes have no classical policy here (only ``random``).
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
#: The default grid of ``los-tuned``: heading gain (in units of L), look-ahead (m), v_ref (m/s).
GRID: dict[str, tuple[float, ...]] = {
    "k_ph_per_L": (2.0, 4.3, 7.0),
    "lookahead": (0.3, 0.6),
    "v_ref": (0.025, 0.04),
}
#: Training seeds of the grid (below the evaluation seeds).
TUNE_SEEDS = range(0, 20)


def tuned_file() -> Path:
    """Where ``los-tuned``'s parameters live (``configs/benchmarks/los_tuned.json``)."""
    return benchmarks_dir() / "los_tuned.json"


def load_tuned(path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """``{"<suite>/<mode>": {"k_ph": .., "lookahead": .., "v_ref": .., ...}}`` (empty if
    there is no file)."""
    p = Path(path) if path is not None else tuned_file()
    if not p.exists():
        return {}
    data = json.loads(p.read_text())
    return dict(data.get("tuned", {}))


def _heading_overrides(k_ph: float, lookahead: float, v_ref: float) -> dict[str, Any]:
    return {"k_ph": float(k_ph), "lookahead": float(lookahead), "speed.v_ref": float(v_ref)}


def los_spec(
    name: str,
    mode: str,
    k_ph_per_l: float | None,
    lookahead: float | None,
    v_ref: float,
    params: Mapping[str, Any] | None = None,
) -> PolicySpec:
    """The LOS controller in ``mode`` with K_ph = ``k_ph_per_l`` L (None: the env's), a
    look-ahead (None: the env's) and a speed set-point."""
    if mode == "waveform":

        def make(env: Any) -> Any:
            cfg = task_config_of(env)
            length = body_length_of(cfg)
            k = 2.0 * length if k_ph_per_l is None else k_ph_per_l * length
            return LOSPolicy(task_config=cfg, k_ph=k, lookahead=lookahead, v_ref=v_ref)

        overrides: dict[str, Any] = {}
    elif mode == "heading":

        def make(env: Any) -> Any:
            return HeadingLOSPolicy(env)

        overrides = {"speed.v_ref": float(v_ref)}
        if lookahead is not None:
            overrides["lookahead"] = float(lookahead)
        if k_ph_per_l is not None:
            overrides["k_ph_per_L"] = float(k_ph_per_l)  # resolved in :func:`resolve`
    else:
        raise ValueError(f"invalid input `mode`: LOS acts in {LOS_MODES}, got {mode!r}")
    p = {"k_ph_per_L": k_ph_per_l if k_ph_per_l is not None else 2.0, "v_ref": v_ref}
    if lookahead is not None:
        p["lookahead"] = lookahead
    p.update(params or {})
    return PolicySpec(name=name, mode=mode, make=make, env_overrides=overrides, params=p)


def random_spec(mode: str, seed: int = 0) -> PolicySpec:
    """Uniform random actions in ``mode``."""

    def make(env: Any) -> Any:
        return RandomPolicy(int(env.action_space.shape[0]), seed)

    return PolicySpec(name="random", mode=mode, make=make, params={"seed": seed})


def baselines(suite: str, mode: str, tuned: Mapping[str, Any] | None = None) -> list[PolicySpec]:
    """The baselines that fit ``mode`` on ``suite``: ``los-thesis``, ``los-tuned`` (if tuned)
    and ``random`` in the waveform and heading modes; only ``random`` in the others."""
    out: list[PolicySpec] = []
    if mode in LOS_MODES:
        out.append(los_spec("los-thesis", mode, None, None, 0.025))
        t = (load_tuned() if tuned is None else tuned).get(f"{suite}/{mode}")
        if t is not None:
            out.append(los_spec("los-tuned", mode, t["k_ph_per_L"], t["lookahead"], t["v_ref"], t))
    out.append(random_spec(mode))
    return out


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


def save_tuned(results: Mapping[str, Any], path: str | Path | None = None) -> Path:
    """Merges ``{"<suite>/<mode>": tune(...)}`` into the tuned file and writes it."""
    p = Path(path) if path is not None else tuned_file()
    data = json.loads(p.read_text()) if p.exists() else {}
    tuned = dict(data.get("tuned", {}))
    tuned.update(results)
    data = {
        "about": (
            "los-tuned: K_ph (units of the body length L), look-ahead (m) and v_ref (m/s) "
            "of the nested LOS controller per suite and action mode, chosen by "
            "flagellum.benchmark.baselines.tune on training seeds (< 10000); ranked by "
            "success rate, then median time to finish"
        ),
        "tuned": dict(sorted(tuned.items())),
    }
    p.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n")
    return p
