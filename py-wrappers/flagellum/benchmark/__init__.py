"""The RL-vs-LOS benchmark (``../shared/spec/BENCHMARK.md``, ``docs/benchmark.md``).

* :mod:`.suites`: ``configs/benchmarks/*.toml`` (env, path generator, time limit, evaluation
  seeds from 10_000) and the seed rule (:func:`check_training_seeds`);
* :mod:`.metrics`: per-episode and per-suite figures, Wilson intervals, IQM with rliable's
  stratified bootstrap over training seeds, the navigable flow;
* :mod:`.paired`: the "beats / ties / loses / too few" rule, paired by path (:func:`compare`);
* :mod:`.report`: per-episode records and the tables made from them;
* :mod:`.baselines`: ``los-thesis``, ``los-tuned`` and ``los-anticipate`` (searched by CMA-ES
  on training seeds), ``random`` in the waveform and heading modes;
* :mod:`.runner`: policies on a suite's seeds through the native batch;
* :mod:`.shipped`: ``agents/policies/index.toml``;
* :mod:`.planner`: the CEM-MPC planner bound on env copies (``docs/planner.md``);
* :mod:`.feasibility`: which paths an ideal car of a given turning radius can follow;
* :mod:`.bench`: the run behind ``flagellum benchmark`` (table, JSON, figure, frontier).
"""

from .metrics import (
    EpisodeMetrics,
    SuiteSummary,
    iqm,
    iqm_interval,
    navigable_flow,
    summarize,
    wilson_interval,
)
from .paired import Runs, compare
from .suites import EVAL_SEED0, Frontier, Suite, check_training_seeds, load_suite, suite_names

__all__ = [
    "EVAL_SEED0",
    "EpisodeMetrics",
    "Frontier",
    "Runs",
    "Suite",
    "SuiteSummary",
    "check_training_seeds",
    "compare",
    "iqm",
    "iqm_interval",
    "load_suite",
    "navigable_flow",
    "suite_names",
    "summarize",
    "wilson_interval",
]
