"""The IPMC robot's per-link tracking binding (Table 6.6 shape)."""

import math

import pytest

from flagellum._core import ipmc_robot_run


def test_pid_beats_fractional_and_gaits_swim_alike():
    pid, fi, ideal = (ipmc_robot_run(c) for c in ("pid", "fi", "ideal"))
    for p, f in zip(pid["iae"], fi["iae"], strict=True):
        assert math.isfinite(p) and 0.0 < p < f
    assert len(ideal["iae"]) == 0
    # Reference peaks grow along the body (amplitude c1 x).
    assert ideal["ref_peak"][0] < ideal["ref_peak"][1] < ideal["ref_peak"][2]
    assert ideal["forward_speed"] > 0.0
    assert pid["forward_speed"] == pytest.approx(ideal["forward_speed"], rel=0.02)


def test_bad_controller_name():
    with pytest.raises(ValueError, match="controller"):
        ipmc_robot_run("pd")
