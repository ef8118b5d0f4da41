"""The cardiovascular model from Python and ``flagellum cvs`` (MODEL.md section 8).

Expectations are independent of the implementation: clinical ranges (Tables 6.7, 6.8),
the stressed volume fixed by the initial state, flow balance, Ohm's law on the means.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flagellum import cardio
from flagellum.cli import main


def _cli_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(["cvs", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_json_has_unit_keys_and_clinical_values(capsys: pytest.CaptureFixture[str]) -> None:
    out = _cli_json(capsys)
    for key in (
        "sv_ml",
        "co_l_min",
        "ap_sys_mmHg",
        "aop_sys_mmHg",
        "lvv_max_ml",
        "vtot_ml",
        "lap_min_mmHg",
        "lcf_min_ml_s",
        "ef_percent",
        "lcp_mean_mmHg",
    ):
        assert key in out and math.isfinite(out[key]), key
    assert 60 <= out["sv_ml"] <= 100 and 4 <= out["co_l_min"] <= 8
    assert 90 <= out["ap_sys_mmHg"] <= 140 and 60 <= out["ap_dia_mmHg"] <= 90
    assert 77 <= out["lvv_max_ml"] <= 195 and 19 <= out["lvv_min_ml"] <= 72
    # V_tot = (140 - 10) + 8.8 * 5 + (1.33 + 0.08 + 0.09) * 90 from the initial state
    assert out["vtot_ml"] == pytest.approx(309.0, rel=1e-10)
    assert out["vtot_drift_ml"] < 1e-8
    assert out["co_l_min"] == pytest.approx(out["sv_ml"] * out["hr_bpm"] / 1000, rel=1e-12)
    assert out["beat_change_max_rel"] < 1e-4


def test_cli_options_change_the_physiology(capsys: pytest.CaptureFixture[str]) -> None:
    base = _cli_json(capsys)
    afterload = _cli_json(capsys, "--set", "R_S=1.4")
    assert afterload["sv_ml"] < base["sv_ml"] and afterload["ap_mean_mmHg"] > base["ap_mean_mmHg"]
    preload = _cli_json(capsys, "--set", "r_m=0.05")
    assert preload["lvv_max_ml"] < base["lvv_max_ml"]
    weak = _cli_json(capsys, "--delta", "0.6")
    assert weak["sv_ml"] < base["sv_ml"]
    fast = _cli_json(capsys, "--hr", "100", "--beats", "25")
    assert fast["period_s"] == pytest.approx(0.6) and fast["hr_bpm"] == 100
    off = _cli_json(capsys, "--set", "carotid=false")
    assert off["lcf_max_ml_s"] == 0 and off["vtot_ml"] == pytest.approx(309.0 - 0.09 * 90)
    for kind in cardio.ELASTANCES:
        out = _cli_json(capsys, "--elastance", kind)
        assert out["elastance"] == kind and 60 <= out["sv_ml"] <= 100, kind


def test_cli_espvr_sweep_slope_is_emax(capsys: pytest.CaptureFixture[str]) -> None:
    out = _cli_json(capsys, "--espvr", "r_s=0.8,1.0,1.3", "--set", "carotid=off")
    assert out["carotid"] is False and len(out["espvr_points"]) == 3
    # end-systolic points on a line of slope ~E_max = 2 through ~V_0 = 10 ml (Figure 6.18)
    assert out["espvr_slope_mmHg_ml"] == pytest.approx(2.0, rel=0.05)
    assert out["espvr_v_intercept_ml"] == pytest.approx(10.0, abs=5.0)
    assert main(["cvs", "--espvr", "r_s=1"]) == 2
    assert "`--espvr`" in capsys.readouterr().err


def test_mean_pressures_obey_ohms_law_on_the_settled_beat() -> None:
    beat = cardio.settled_beat()
    w, i = beat.waveforms, beat.indices
    # mean systemic return (AP - LAP) / R_S plus carotid return equals the cardiac output
    t = w["t"]
    q_sys = np.trapezoid((w["ap"] - w["lap"]) / 1.0, t) / beat.period_s
    q_car = np.trapezoid((w["lcp"] - w["lap"]) / 10.0, t) / beat.period_s
    assert q_sys + q_car == pytest.approx(i["sv_ml"] / beat.period_s, rel=1e-4)
    assert np.trapezoid(beat.flow_ml_s("descending-aorta"), t) == pytest.approx(
        i["sv_ml"], rel=1e-4
    )
    assert np.trapezoid(beat.flow_ml_s("carotid"), t) == pytest.approx(
        q_car * beat.period_s, rel=1e-4
    )
    # PV loop: LVP = E(t) (LVV - V_0) at every sample
    assert np.allclose(w["lvp"], w["elastance"] * (w["lvv"] - 10.0), rtol=1e-12, atol=1e-12)


def test_normalized_elastances_peak_near_one() -> None:
    t = np.linspace(0.0, 2.5, 5001)
    for kind in cardio.ELASTANCES:
        e = cardio.normalized_elastance(kind, t)
        assert e.max() == pytest.approx(1.0, abs=0.05), kind
        assert abs(t[e.argmax()] - 1.0) < 0.15, kind
        assert e.min() >= 0.0
    sheffer = cardio.normalized_elastance("sheffer", [0.5])
    assert sheffer[0] == pytest.approx(-1.84 * 0.125 + 2.68 * 0.25 + 0.15 * 0.5)


def test_plot_is_written(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    # Optional: matplotlib is the `plot`/`envs` extra (only the human window and plots use it).
    pytest.importorskip("matplotlib")
    path = tmp_path / "beat.png"
    assert main(["cvs", "--beats", "5", "--plot", str(path)]) == 0
    assert "stroke volume" in capsys.readouterr().out
    assert path.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--set", "R_S=0"], "r_s"),
        (["--set", "c_a=-1"], "c_a"),
        (["--hr", "0"], "hr"),
        (["--delta", "1.5"], "delta"),
        (["--delta", "0"], "delta"),
        (["--set", "bogus=1"], "bogus"),
        (["--dt", "1e-3"], "numerics.dt_max"),
    ],
)
def test_bad_input_exits_2_naming_the_field(
    argv: list[str], field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["cvs", *argv]) == 2
    assert f"`{field}`" in capsys.readouterr().err


def test_unknown_elastance_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="elastance"):
        cardio.normalized_elastance("nope", [0.1])
    with pytest.raises(ValueError, match="`elastance`"):
        cardio.settled_beat({"elastance": "nope"})
