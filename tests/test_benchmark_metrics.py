"""The benchmark's metrics against independent numbers: Wilson intervals (Newcombe 1998's
published examples and scipy), IQM of known arrays, the stratified bootstrap, the navigable flow and the episode recorder
(the paired "beats / ties / loses" rule: tests/test_benchmark_paired.py)."""

from __future__ import annotations

import numpy as np
import pytest

from flagellum.benchmark.metrics import (
    EpisodeMetrics,
    EpisodeRecorder,
    iqm,
    iqm_interval,
    navigable_flow,
    path_length,
    summarize,
    summarize_seeds,
    wilson_interval,
)


# Newcombe, "Two-sided confidence intervals for the single proportion: comparison of seven
# methods", Statistics in Medicine 17 (1998), Table II, method 3 (Wilson score, no
# continuity correction), four decimals as published.
@pytest.mark.parametrize(
    ("k", "n", "lo", "hi"),
    [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_matches_newcombe_table(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=5e-5)
    assert got[1] == pytest.approx(hi, abs=5e-5)


@pytest.mark.parametrize(("k", "n"), [(0, 50), (3, 10), (25, 50), (49, 50), (50, 50), (7, 1000)])
def test_wilson_matches_scipy(k, n):
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(ci.low, abs=1e-9)
    assert hi == pytest.approx(ci.high, abs=1e-9)


def test_wilson_closed_form_edges_and_errors():
    z2 = 1.959963984540054**2
    # 0/n: upper bound z^2 / (n + z^2); n/n: lower bound n / (n + z^2).
    assert wilson_interval(0, 10) == (0.0, pytest.approx(z2 / (10 + z2)))
    assert wilson_interval(10, 10) == (pytest.approx(10 / (10 + z2)), 1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(5, 4)


def test_iqm_of_known_arrays():
    # 8 values: the middle 4 are 3, 4, 5, 6.
    assert iqm([8, 1, 7, 2, 6, 3, 5, 4]) == pytest.approx(4.5)
    # Outliers in the outer quartiles do not move it.
    assert iqm([-1e9, 3, 4, 5, 6, 1e9, 4, 5]) == pytest.approx(4.5)
    # 4 values: trim one from each end.
    assert iqm([0.0, 0.2, 0.6, 1.0]) == pytest.approx(0.4)


def test_iqm_interval_through_rliable():
    # Optional: rliable is the `rl` extra (only this interval uses it).
    pytest.importorskip("rliable")
    scores = [0.1, 0.5, 0.6, 0.7, 0.9]
    point, (lo, hi) = iqm_interval(scores, reps=2000, seed=1)
    assert point == pytest.approx(np.mean([0.5, 0.6, 0.7]))
    assert lo <= point <= hi and 0.1 <= lo and hi <= 0.9 and hi - lo > 0.05
    # Reproducible with the same seed, and it leaves numpy's global generator alone.
    np.random.seed(7)  # noqa: NPY002 (the global generator rliable uses)
    a = np.random.rand()  # noqa: NPY002
    np.random.seed(7)  # noqa: NPY002
    again = iqm_interval(scores, reps=2000, seed=1)
    assert np.random.rand() == a  # noqa: NPY002
    assert again == (point, (lo, hi))
    # Identical runs: no spread at all.
    assert iqm_interval([0.3] * 5, reps=200)[1] == (pytest.approx(0.3), pytest.approx(0.3))


def _ep(seed, success, time=100.0, energy=1.0, cross=0.01):
    return EpisodeMetrics(
        seed=seed,
        success=success,
        end="success" if success else "time limit",
        decisions=int(time / 0.5),
        ret=1.0,
        time=time,
        elapsed=time,
        mean_abs_cross_track=cross,
        max_abs_cross_track=2 * cross,
        energy=energy,
        path_length=2.0,
        energy_per_metre=energy / 2.0,
        wall_hits=0,
        corridor_exits=0 if success else 1,
        waypoints_reached=4 if success else 2,
        n_waypoints=4,
    )


def _eps(n, k, times=None, energy=1.0):
    rng = np.random.default_rng(n * 100 + k)
    out = []
    for i in range(n):
        t = float(times[i % len(times)]) if times is not None else 100.0 + rng.normal(0, 2)
        out.append(_ep(10_000 + i, i < k, t if i < k else 400.0, energy))
    return out


def test_summary_counts_and_medians():
    eps = [
        _ep(0, True, 80.0, 2.0),
        _ep(1, True, 100.0, 3.0),
        _ep(2, True, 300.0, 10.0),
        _ep(3, False, 400.0),
    ]
    s = summarize("p", "still", eps)
    assert (s.episodes, s.successes, s.success_rate) == (4, 3, 0.75)
    assert s.success_interval == wilson_interval(3, 4)
    assert s.median_time == 100.0 and s.median_energy == 3.0 and s.median_energy_per_metre == 1.5
    assert s.corridor_exits == 1 and s.wall_hits == 0


def test_summarize_seeds_widens_the_interval():
    # Optional: rliable is the `rl` extra (only this interval uses it).
    pytest.importorskip("rliable")
    runs = {0: _eps(50, 50), 1: _eps(50, 48), 2: _eps(50, 10), 3: _eps(50, 49), 4: _eps(50, 47)}
    s = summarize_seeds("ppo", "s", runs, reps=500)
    assert s.seeds == 5 and s.episodes == 250
    rates = sorted([1.0, 0.96, 0.2, 0.98, 0.94])
    assert s.iqm_success == pytest.approx(np.mean(rates[1:4]))
    pooled = wilson_interval(204, 250)
    assert s.success_interval[0] <= pooled[0] and s.success_interval[1] >= pooled[1]
    assert s.success_interval[0] <= s.iqm_success_interval[0]


def test_navigable_flow():
    x = [0.01, 0.02, 0.03, 0.04, 0.05]
    assert navigable_flow(x, [1.0, 1.0, 1.0, 0.5, 0.0]) == pytest.approx(0.04)
    assert navigable_flow(x, [1.0, 1.0, 0.75, 0.25, 0.0]) == pytest.approx(0.035)
    assert navigable_flow(x, [1, 1, 1, 1, 1]) == pytest.approx(0.05)
    assert navigable_flow(x, [0.4, 0.2, 0, 0, 0]) == 0.0
    # Not monotone: the last crossing counts (a 60 % blip at 0.05).
    assert navigable_flow(x, [1, 0.2, 0.2, 0.2, 0.6]) == pytest.approx(0.05)
    with pytest.raises(ValueError):
        navigable_flow([0.02, 0.01], [1, 0])


def test_recorder_sums_energy_and_flags():
    wps = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    assert path_length(wps) == pytest.approx(7.0)
    rec = EpisodeRecorder(10_001, {"x_position": 0.0, "y_position": 0.0}, wps, time_limit=30.0)
    infos = [
        {"x_position": 0.1, "y_position": 0.0, "cross_track": 0.02, "energy": 0.5, "time": 0.5},
        {
            "x_position": 0.2,
            "y_position": 0.1,
            "cross_track": -0.06,
            "energy": 0.25,
            "time": 1.0,
            "left_corridor": True,
            "waypoints_reached": 1,
        },
    ]
    rec.step(1.0, False, False, infos[0])
    rec.step(-10.0, True, False, infos[1])
    e = rec.finish()
    assert e.energy == pytest.approx(0.75) and e.energy_per_metre == pytest.approx(0.75 / 7)
    assert e.mean_abs_cross_track == pytest.approx(0.04) and e.max_abs_cross_track == 0.06
    assert e.end == "corridor" and not e.success and e.corridor_exits == 1
    assert e.time == 30.0 and e.elapsed == 1.0 and e.xy.shape == (3, 2)
    assert e.ret == -9.0 and e.decisions == 2
