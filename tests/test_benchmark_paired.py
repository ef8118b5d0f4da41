"""The paired statistics and the results-from-data report (issue 20), against independent
expectations: McNemar's exact test, the normal approximation of a proportion's interval,
exact ratios, the resampling distribution of two seeds."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import binomtest

from flagellum.benchmark import paired, report
from flagellum.benchmark.paired import Runs, compare, success_difference, success_interval


def _runs(success, time=None, energy=None, paths=None):
    s = np.atleast_2d(np.asarray(success, dtype=bool))
    t = np.full(s.shape, 100.0) if time is None else np.atleast_2d(np.asarray(time, float))
    e = np.ones(s.shape) if energy is None else np.atleast_2d(np.asarray(energy, float))
    p = np.arange(10_000, 10_000 + s.shape[1]) if paths is None else np.asarray(paths)
    return Runs(p, np.arange(s.shape[0]), s, t, e)


def test_single_seed_interval_matches_the_normal_approximation_of_a_proportion():
    rng = np.random.default_rng(3)
    ok = rng.permutation(np.r_[np.ones(100, bool), np.zeros(100, bool)])
    point, (lo, hi) = success_interval(_runs(ok), reps=4000)
    half = 1.959964 * np.sqrt(0.25 / 200)
    assert point == 0.5
    assert lo == pytest.approx(0.5 - half, abs=0.012) and hi == pytest.approx(0.5 + half, abs=0.012)


def test_training_seeds_are_resampled_two_seeds_all_or_nothing():
    """Seed 0 solves every path, seed 1 none: a quarter of the resamples draw seed 1 twice,
    so the 2.5 % quantile is 0 and the 97.5 % is 1 (a pooled Wilson over 2 x 50 episodes
    would claim [40 %, 60 %])."""
    r = _runs([np.ones(50, bool), np.zeros(50, bool)])
    point, (lo, hi) = success_interval(r, reps=4000)
    assert point == 0.5 and lo == 0.0 and hi == 1.0


@pytest.mark.parametrize(("a_only", "b_only"), [(8, 0), (7, 1), (5, 3), (4, 4), (0, 8)])
def test_paired_success_verdict_agrees_with_mcnemar(a_only, b_only):
    """Both solve the same 20 paths and fail the same 22; A alone solves ``a_only`` more, B
    alone ``b_only``. McNemar's exact test (a binomial test on the discordant paths) is the
    textbook paired test: the verdict separates the two exactly when it rejects (the
    bootstrap alone would already at 7 to 1, p = 0.07)."""
    both, neither = 20, 22
    a = np.r_[np.ones(both), np.ones(a_only), np.zeros(b_only), np.zeros(neither)].astype(bool)
    b = np.r_[np.ones(both), np.zeros(a_only), np.ones(b_only), np.zeros(neither)].astype(bool)
    d, (lo, hi) = success_difference(_runs(a), _runs(b), reps=4000)
    assert d == pytest.approx((a_only - b_only) / len(a))
    p = binomtest(a_only, a_only + b_only, 0.5).pvalue
    c = compare(_runs(a), _runs(b))
    assert c.sign_test_p == pytest.approx(p)
    assert (c.outcome in ("beats", "loses")) == (p < 0.05)
    if p < 0.05:
        assert c.outcome == ("beats" if a_only > b_only else "loses")
        assert lo > 0 or hi < 0  # the interval agrees


def test_pairing_finds_what_unpaired_intervals_miss():
    """8 discordant paths all for A (McNemar p = 0.008) while 30/50 and 22/50 have
    overlapping Wilson intervals: the paired verdict says beats."""
    from flagellum.benchmark.metrics import wilson_interval

    a = np.r_[np.ones(30), np.zeros(20)].astype(bool)
    b = np.r_[np.ones(22), np.zeros(28)].astype(bool)
    wa, wb = wilson_interval(30, 50), wilson_interval(22, 50)
    assert wa[0] < wb[1]  # overlapping
    c = compare(_runs(a), _runs(b))
    assert c.outcome == "beats" and "success" in c.reason


def test_time_reduction_is_exact_on_shared_paths_and_needs_ten():
    """A takes 0.7 x B's time on every path: a reduction of exactly 30 % with a degenerate
    interval; B's extra successes do not enter (A did not finish them)."""
    n = 12
    a_ok = np.r_[np.ones(n), np.zeros(2)].astype(bool)
    b_ok = np.ones(n + 2, bool)
    tb = np.linspace(100, 200, n + 2)
    ta = np.where(a_ok, 0.7 * tb, 999.0)
    r, (lo, hi), k = paired.paired_reduction(_runs(a_ok, ta), _runs(b_ok, tb), "time", reps=500)
    assert k == n and r == pytest.approx(0.3) and lo == pytest.approx(0.3)
    assert hi == pytest.approx(0.3)
    assert compare(_runs(a_ok, ta), _runs(b_ok, tb)).outcome == "beats"
    # Nine paths both finished: no time verdict.
    a9 = np.r_[np.ones(9), np.zeros(5)].astype(bool)
    c = compare(_runs(a9, ta), _runs(np.r_[np.ones(9), np.zeros(5)].astype(bool), tb))
    assert c.outcome == "too few" and c.paired == 9


def test_slower_by_the_margin_loses_and_within_it_ties():
    tb = np.linspace(100, 200, 20)
    ok = np.ones(20, bool)
    assert compare(_runs(ok, 1.3 * tb), _runs(ok, tb)).outcome == "loses"
    assert compare(_runs(ok, 1.1 * tb), _runs(ok, tb)).outcome == "ties"


def test_navigable_flow_interval_brackets_the_point_and_is_degenerate_when_certain():
    values = [0.01, 0.02, 0.03, 0.04]
    sure = [_runs(np.ones(20, bool)), _runs(np.ones(20, bool))] + [
        _runs(np.zeros(20, bool)) for _ in range(2)
    ]
    nav, (lo, hi) = paired.navigable_interval(values, sure)
    # 100 % at 0.02, 0 % at 0.03: the 50 % crossing half-way.
    assert nav == pytest.approx(0.025) and lo == pytest.approx(0.025) and hi == pytest.approx(0.025)
    mixed = [*sure[:1], _runs(np.r_[np.ones(11), np.zeros(9)].astype(bool)), *sure[2:]]
    nav, (lo, hi) = paired.navigable_interval(values, mixed, reps=1000)
    assert lo <= nav <= hi and hi - lo > 0


def test_runs_from_records_refuse_gaps_and_duplicates():
    rec = {"training_seed": 0, "path_seed": 1, "success": True, "time": 1.0, "energy": 1.0}
    with pytest.raises(ValueError, match="twice"):
        Runs.from_records([rec, dict(rec)])
    with pytest.raises(ValueError, match="same paths"):
        Runs.from_records([rec, {**rec, "training_seed": 1, "path_seed": 2}])


def _records(policy, kind, successes, times, seed=0, mode="waveform", suite="s"):
    return [
        {
            "suite": suite,
            "policy": policy,
            "mode": mode,
            "kind": kind,
            "training_seed": seed,
            "path_seed": 10_000 + j,
            "success": bool(ok),
            "end": "success" if ok else "time limit",
            "time": float(t),
            "elapsed": float(t),
            "energy": 0.1,
            "electrical_energy": None,
            "energy_per_metre": 0.05,
            "decisions": 10,
            "actuation": "ideal",
            "commit": "abc",
            "params": {},
        }
        for j, (ok, t) in enumerate(zip(successes, times, strict=True))
    ]


def test_report_tables_from_records_and_the_page_check(tmp_path):
    n = 30
    los = _records("los-thesis", "baseline", [True] * 12 + [False] * 18, [100.0] * n)
    tuned = _records("los-tuned", "baseline", [True] * 15 + [False] * 15, [90.0] * n)
    learned = [
        r
        for s in range(5)
        for r in _records("ppo-x", "learned", [True] * 28 + [False] * 2, [50.0] * n, seed=s)
    ]
    f = tmp_path / "run.json"
    report.write_records(f, los + tuned + learned, {"commit": "abc"})
    recs = report.load_records([tmp_path])
    assert len(recs) == 2 * n + 5 * n
    (v,) = report.verdicts(recs)
    assert v["against"] == "los-tuned (waveform)"  # the better LOS row
    assert v["outcome"] == "beats" and v["seeds"] == 5
    blocks = report.tables(recs)
    assert "| s | ideal | ppo-x (waveform, 5) | los-tuned (waveform) |" in blocks["verdicts"]
    page = tmp_path / "page.md"
    page.write_text(
        "intro\n"
        + "".join(f"<!-- generated:{k} -->\nold\n<!-- /generated:{k} -->\n" for k in blocks)
    )
    assert report.update_page(page, blocks, check=True) == list(blocks)
    assert "old" in page.read_text()  # check writes nothing
    assert report.update_page(page, blocks) == list(blocks)
    assert report.update_page(page, blocks, check=True) == []
    # The same row twice across files is refused.
    report.write_records(tmp_path / "again.json", los, {})
    with pytest.raises(ValueError, match="one row per run"):
        report.load_records([tmp_path])


def test_committed_benchmark_page_agrees_with_its_records():
    """docs/benchmark.md's generated tables are exactly what the committed records give."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    data = root / "docs" / "data" / "benchmark"
    recs = report.load_records([data])
    changed = report.update_page(root / "docs" / "benchmark.md", report.tables(recs), check=True)
    assert changed == [], f"docs/benchmark.md is stale in {changed}: run flagellum report"
    meta = [json.loads(p.read_text())["meta"] for p in sorted(data.glob("*.json"))]
    assert all(m.get("complete") for m in meta)


def test_benchmark_records_feed_the_report_command(tmp_path, capsys):
    """`flagellum benchmark --records` then `flagellum report`: every episode one record of
    the run's actuation and commit, and the tables printed from them."""
    from flagellum import cli

    out = tmp_path / "still.json"
    argv = ["benchmark", "--suite", "still", "--episodes", "2", "--modes", "heading"]
    argv += ["--no-learned", "--no-progress", "--tracks", "0", "--records", str(out)]
    assert cli.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["meta"]["complete"] and data["meta"]["actuation"] == "ideal"
    recs = data["records"]
    assert {r["path_seed"] for r in recs} == {10_000, 10_001}
    assert all(r["mode"] == "heading" and r["electrical_energy"] is None for r in recs)
    # The commit of this checkout, as git itself reports it.
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    head = subprocess.run(
        ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert head and all(r["commit"].startswith(head) for r in recs)
    capsys.readouterr()
    assert cli.main(["report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| still | ideal | los-thesis | heading | 1 | 2 |" in text
    assert cli.main(["benchmark", "--suite", "still", "--groups", "no-such-group"]) != 0
    assert "invalid input `--groups`: 'no-such-group'" in capsys.readouterr().err
