"""``flagellum platform``: the hydraulic piston-pump platform (MODEL.md section 8, last paragraph).

Independent expectations: the stressed volume fixed by the initial state, the clinical
ranges, and convergence to the electrical model (``flagellum cvs``) under tight tracking.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import cardio
from flagellum.cli import main


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("controller", cardio.CONTROLLERS)
def test_each_controller_tracks_and_is_physiological(
    controller: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = _json(capsys, "platform", "--controller", controller)
    assert out["controller"] == controller
    assert 0 < out["mse_mmHg2"] < 100 and out["max_error_mmHg"] < 30
    assert out["vtot_ml"] == pytest.approx(309.0, abs=1e-9) and out["vtot_drift_ml"] < 1e-9
    assert 60 <= out["sv_ml"] <= 100 and 4 <= out["co_l_min"] <= 8
    assert 90 <= out["ap_sys_mmHg"] <= 140 and 60 <= out["ap_dia_mmHg"] <= 90
    assert 100 <= out["lvp_max_mmHg"] <= 140


def test_tight_fbl_reproduces_the_electrical_model(capsys: pytest.CaptureFixture[str]) -> None:
    cvs = _json(capsys, "cvs")
    plat = _json(capsys, "platform", "--gain", "lambda=1000", "--gain", "filter_cutoff=5000")
    assert plat["mse_mmHg2"] < 0.5
    for key in ("sv_ml", "ap_sys_mmHg", "ap_dia_mmHg", "lvp_max_mmHg", "lvv_max_ml", "lvv_min_ml"):
        assert plat[key] == pytest.approx(cvs[key], rel=5e-3), key


def test_electrical_reference_and_waveforms() -> None:
    beat = cardio.platform_beat(platform={"controller": "fpd", "reference": "electrical"})
    w = beat.waveforms
    mse = np.mean((w["lvp_ref"][:-1] - w["lvp"][:-1]) ** 2)
    assert beat.mse_mmHg2 == pytest.approx(mse, rel=1e-9)
    assert beat.gains == [40.0, 0.2, 0.5, 0.0, 0.6]
    ref = cardio.settled_beat().waveforms["lvp"]
    # one period of the electrical LVP (the last sample wraps to the first)
    assert np.allclose(w["lvp_ref"][:-1], ref[:-1], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--gain", "alpha=2"], "platform.alpha"),
        (["--gain", "lambda=-1"], "platform.lambda"),
        (["--gain", "bogus=1"], "platform.bogus"),
        (["--set", "R_S=0"], "r_s"),
    ],
)
def test_bad_input_exits_2_naming_the_field(
    argv: list[str], field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["platform", *argv]) == 2
    assert f"`{field}`" in capsys.readouterr().err
