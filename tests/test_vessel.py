"""The vessel flow field from Python: profile and flux against numpy, similarity
scaling, runs with wall contact, bad input and the ``flagellum vessel`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import Robot
from flagellum.cli import main
from flagellum.vessel import (
    DESCENDING_AORTA,
    constant_rate,
    field,
    physiological_rate,
    profile_samples,
    reynolds,
    similarity_scales,
    table_rate,
    vessel_flow,
    womersley,
)

R = 0.05


def _beat(n: int = 24) -> np.ndarray:
    ph = 2 * np.pi * np.arange(n) / n
    return 1e-4 * (0.3 + np.maximum(np.sin(ph), 0.0) ** 2)


def test_poiseuille_profile_and_flux_match_numpy() -> None:
    q = _beat()
    flow = vessel_flow(R, table_rate(q, 0.8), axis_point=(0.2, 0.1), axis_direction=(0, 1))
    for i in (0, 5, 13):
        t = 0.8 * i / len(q)
        s, u = profile_samples(flow, t, n=2001)
        expect = 2 * q[i] / (np.pi * R**2) * (1 - s**2 / R**2)
        np.testing.assert_allclose(u, expect, rtol=1e-12, atol=1e-15)
        # 2 pi int_0^R u r dr over the disc (Simpson on the r >= 0 half).
        r, ur = s[1000:], u[1000:]
        h = r[1] - r[0]
        w = np.ones_like(r)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        flux = 2 * np.pi * h / 3 * np.sum(w * ur * r)
        assert flux == pytest.approx(q[i], rel=1e-10)


def test_field_is_zero_outside_and_sampler_reports_inside() -> None:
    f = field(vessel_flow(R, constant_rate(1e-4), profile="plug"))
    out = f.sample(np.array([[0.0, 0.0], [0.0, 0.9 * R], [0.0, 1.1 * R]]), 0.0)
    u = 1e-4 / (np.pi * R**2)
    np.testing.assert_allclose(out["velocity"][:, 0], [u, u, 0.0])
    np.testing.assert_array_equal(out["inside"], [1.0, 1.0, 0.0])
    assert out["gradient"].shape == (3, 2, 2)
    assert f.flow_rate(0.3) == (1e-4, 0.0)


def test_similarity_keeps_reynolds_and_womersley() -> None:
    phys = DESCENDING_AORTA
    sc = similarity_scales(phys, 0.025, 0.1, 964.0)
    u_p, t_p = 0.2, 60.0 / phys["heart_rate"]
    re_p = reynolds(u_p, phys["radius"], phys["viscosity"], phys["density"])
    wo_p = womersley(t_p, phys["radius"], phys["viscosity"], phys["density"])
    assert reynolds(u_p * sc["velocity"], 0.025, 0.1, 964.0) == pytest.approx(re_p, rel=1e-12)
    assert womersley(t_p * sc["time"], 0.025, 0.1, 964.0) == pytest.approx(wo_p, rel=1e-12)
    assert sc["flow_rate"] == pytest.approx(sc["velocity"] * sc["length"] ** 2, rel=1e-12)
    # The physiological table is scaled by the core the same way.
    ml = np.array([50.0, 300.0, 100.0, 20.0])
    f = field(vessel_flow(0.025, physiological_rate(ml)), 0.1, 964.0)
    assert f.flow_rate(0.0)[0] == pytest.approx(50e-6 * sc["flow_rate"], rel=1e-12)
    assert f.flow_rate(t_p * sc["time"] / 4)[0] == pytest.approx(300e-6 * sc["flow_rate"])


def test_runs_report_wall_contact() -> None:
    roomy = Robot("six_link", {"fluid.flow": vessel_flow(0.5, constant_rate(1e-3))})
    res = roomy.swim(periods=2, transient_periods=0)
    assert res.summary["wall_contact_time"] is None
    assert res.trajectory["wall_clearance"].shape == res.trajectory["time"].shape
    assert np.all(res.trajectory["wall_clearance"] > 0)
    # A vessel barely wider than the beating tail: contact during the first beat.
    tight = Robot("six_link", {"fluid.flow": vessel_flow(0.13, constant_rate(0.0))})
    t_c = tight.swim(periods=2, transient_periods=0).summary["wall_contact_time"]
    assert t_c is not None and 0.0 < t_c < 2.0
    # Torque-driven rollout: clearance per state.
    st = tight.initial_state()
    out = tight.rollout(st, np.zeros((5, tight.n_joints)), substeps=2)
    assert out["wall_clearance"].shape == (6,)
    still = Robot("six_link").rollout(st, np.zeros((5, tight.n_joints)), substeps=2)
    assert still["wall_clearance"].shape == (0,) and still["wall_contact_time"] is None


def test_bad_vessel_input_names_the_field() -> None:
    with pytest.raises(ValueError, match=r"fluid\.flow\.radius"):
        Robot("six_link", {"fluid.flow": vessel_flow(-1.0, constant_rate(0.0))})
    with pytest.raises(ValueError, match=r"fluid\.flow\.flow_rate\.samples"):
        field(vessel_flow(R, table_rate([1.0, 2.0], 1.0)))
    with pytest.raises(ValueError, match=r"similarity\.heart_rate"):
        field(
            vessel_flow(
                R, physiological_rate([1.0, 2.0, 3.0], dict(DESCENDING_AORTA, heart_rate=0))
            )
        )
    with pytest.raises(ValueError, match="points"):
        field(vessel_flow(R, constant_rate(0.0))).sample(np.zeros((2, 3)), 0.0)


def test_vessel_command(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    q = tmp_path / "q.txt"
    q.write_text("\n".join(str(v) for v in 1e6 * _beat()))
    rc = main(["vessel", "--radius", "0.4", "--q-samples", str(q), "--periods", "2", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["wall_contact_time"] is None
    assert out["reynolds"] > 0 and out["womersley"] > 0
    assert main(["vessel", "--radius", "-1"]) == 2
