"""Energy per metre and the Pareto rows of success against it (issue 21), against hand-computed
cases and against the committed records read independently of the report's code."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from flagellum.benchmark import report
from flagellum.benchmark.metrics import EpisodeRecorder

ROOT = Path(__file__).resolve().parents[1]


def _rec(policy, kind, seed, path, ok, energy, length, mode="waveform", suite="s"):
    return {
        "suite": suite,
        "policy": policy,
        "mode": mode,
        "kind": kind,
        "training_seed": seed,
        "path_seed": 10_000 + path,
        "success": ok,
        "end": "success" if ok else "corridor",
        "time": 50.0 if ok else 400.0,
        "elapsed": 50.0,
        "energy": energy,
        "electrical_energy": None,
        "energy_per_metre": energy / length,
        "path_length": length,
        "decisions": 100,
        "actuation": "ideal",
        "commit": "abc",
        "params": {},
    }


def test_record_carries_the_path_length_and_energy_per_metre_of_a_hand_case():
    # A 3-4 corner: 7 m of path; 0.5 + 0.2 J over two decisions, finished -> 0.1 J/m.
    wps = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    rec = EpisodeRecorder(10_000, {"x_position": 0.0, "y_position": 0.0}, wps, time_limit=30.0)
    info = {"x_position": 3.0, "y_position": 0.0, "cross_track": 0.0, "time": 0.5}
    rec.step(1.0, False, False, {**info, "energy": 0.5})
    rec.step(1.0, True, False, {**info, "energy": 0.2, "time": 1.0, "success": True})
    r = report.record("s", "p", "waveform", "baseline", 0, rec.finish(), "ideal", "abc")
    assert r["success"] and r["path_length"] == pytest.approx(7.0)
    assert r["energy"] == pytest.approx(0.7) and r["energy_per_metre"] == pytest.approx(0.1)


def test_energy_per_metre_is_the_median_over_finished_episodes_only():
    # Finished: 0.6 J / 3 m = 0.2, 1.2 J / 4 m = 0.3, 2.0 J / 5 m = 0.4 -> median 0.3; the
    # unfinished episode (0.01 J, a crash) must not pull it down.
    recs = [
        _rec("ppo-a", "learned", 0, 0, True, 0.6, 3.0),
        _rec("ppo-a", "learned", 0, 1, True, 1.2, 4.0),
        _rec("ppo-a", "learned", 1, 0, True, 2.0, 5.0),
        _rec("ppo-a", "learned", 1, 1, False, 0.01, 4.0),
    ]
    assert report.energy_per_metre(recs) == pytest.approx(0.3)
    assert np.isnan(report.energy_per_metre([recs[3]]))


def test_pareto_rows_ratio_to_the_best_los_row_and_the_front():
    n = 10

    # los-tuned: 4/10 at 0.15 J/m (the best LOS row: the higher success); los-thesis: 2/10
    # at 0.10 J/m (cheaper, fewer successes: on the front too); ppo-hi: 10/10 at 0.60;
    # ppo-mid: 9/10 at 0.20; ppo-bad: 8/10 at 0.30 (dominated by ppo-mid).
    def row(policy, kind, k, epm):
        return [_rec(policy, kind, 0, j, j < k, epm * 3.0, 3.0) for j in range(n)]

    recs = (
        row("los-tuned", "baseline", 4, 0.15)
        + row("los-thesis", "baseline", 2, 0.10)
        + row("ppo-hi", "learned", 10, 0.60)
        + row("ppo-mid", "learned", 9, 0.20)
        + row("ppo-bad", "learned", 8, 0.30)
    )
    rows = {r["policy"]: r for r in report.pareto_rows(recs)}
    assert {r["best_los"] for r in rows.values()} == {"los-tuned (waveform)"}
    assert rows["ppo-mid"]["vs_best_los"] == pytest.approx(0.20 / 0.15)
    assert rows["ppo-hi"]["vs_best_los"] == pytest.approx(4.0)
    assert rows["ppo-mid"]["finished"] == 9 and rows["ppo-mid"]["success"] == 0.9
    front = {k for k, r in rows.items() if r["front"]}
    assert front == {"los-thesis", "los-tuned", "ppo-hi", "ppo-mid"}
    lo, hi = rows["ppo-mid"]["energy_per_metre_interval"]
    assert lo == pytest.approx(0.20) and hi == pytest.approx(0.20)  # every episode alike
    table = report.pareto_table(recs)
    assert "| s | ppo-mid | waveform | 1 | 90% " in table
    assert "| 200 [200, 200] | 1.33x | **yes** |" in table
    assert "| s | los-tuned (best LOS) | waveform |" in table


def test_committed_pareto_table_agrees_with_the_records():
    """Every sharp row of docs/benchmark.md's pareto block: the success and the median
    energy per metre over finished episodes recomputed from the committed JSON directly."""
    data = ROOT / "docs" / "data" / "benchmark"
    eps: dict[tuple[str, str], list[dict]] = {}
    for f in sorted(data.glob("*.json")):
        for r in json.loads(f.read_text())["records"]:
            if r["suite"] == "sharp" and r["actuation"] == "ideal":
                eps.setdefault((r["policy"], r["mode"]), []).append(r)
    page = (ROOT / "docs" / "benchmark.md").read_text()
    block = page.split("<!-- generated:pareto -->")[1].split("<!-- /generated:pareto -->")[0]
    seen = set()
    for line in block.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) < 9 or cells[0] != "sharp":
            continue
        policy = cells[1].replace(" (best LOS)", "")
        recs = eps[(policy, cells[2])]
        ok = [r for r in recs if r["success"]]
        rate = re.match(r"(\d+)%", cells[4])
        assert rate is not None
        assert int(rate.group(1)) == round(100 * len(ok) / len(recs)), line
        assert int(cells[5]) == len(ok), line
        if ok:
            mj = 1e3 * float(np.median([r["energy_per_metre"] for r in ok]))
            assert cells[6].split(" ")[0] == f"{mj:.0f}", line
        seen.add((policy, cells[2]))
    assert seen == set(eps), f"rows missing from the page: {set(eps) - seen}"
