"""Closed-loop joint tracking, the swim --controller CLI and the tuning helpers."""

import json

import numpy as np
import pytest

from flagellum import Robot
from flagellum.cli import main
from flagellum.joint_tracking import track_joints
from flagellum.tuning import (
    bode_reference_step,
    iae,
    itae,
    reference_model_cost,
    simulate_actuator_model,
    tune,
)

ETA_G = 0.73  # Table 5.2 gear efficiency


@pytest.fixture(scope="module")
def pid_dc():
    return track_joints(Robot("six_link"), "pid", duration=2.0, transient=1.0)


def test_pid_dc_tracks_and_balances_power(pid_dc):
    tr, s = pid_dc.trace, pid_dc.summary
    amp = np.abs(tr["alpha_ref"]).max()
    assert s["actuator"] == "dc" and len(s["itae"]) == 6
    assert max(s["max_abs_error"]) < 0.1 * amp
    assert np.abs(tr["command"]).max() <= 5.0 + 1e-12  # supply saturation
    # electrical in = copper + rotor damping + (fluid + joint dampers + rotor kinetic) / eta_g
    rhs = (
        tr["motor_losses"]
        + (tr["dissipated_power"] + tr["damper_power"] + tr["rotor_power"]) / ETA_G
    )
    np.testing.assert_allclose(tr["electrical_power"], rhs, rtol=1e-9, atol=1e-12)
    # ITAE/IAE recomputed from the trace
    e = tr["alpha_ref"] - tr["alpha"]
    t = tr["time"]
    dt = t[1] - t[0]
    np.testing.assert_allclose(s["iae"], np.abs(e[:-1]).sum(axis=0) * dt, rtol=1e-9)
    np.testing.assert_allclose(
        s["itae"], (t[:-1, None] * np.abs(e[:-1])).sum(axis=0) * dt, rtol=1e-9
    )
    assert s["forward_speed"] > 0 and 0 < s["efficiency"] < 1


def test_pfl_low_re_error_is_first_order():
    kp = 12.0
    res = track_joints(
        Robot("six_link"),
        "pfl",
        gains={"kp": kp},
        duration=0.6,
        ts=5e-4,
        transient=0.0,
        start_at_reference=False,
    )
    e = res.trace["alpha_ref"] - res.trace["alpha"]
    expect = e[0] * np.exp(-kp * res.trace["time"])[:, None]
    assert np.abs(e - expect).max() < 0.01 * np.abs(e[0]).max()


def test_bad_controller_and_gains():
    robot = Robot("six_link")
    with pytest.raises(ValueError, match="controller"):
        track_joints(robot, "lqr")
    with pytest.raises(ValueError, match=r"controller\.kq"):
        track_joints(robot, "pid", gains={"kq": 1.0}, duration=0.1, transient=0.0)
    with pytest.raises(ValueError, match=r"pdmu\.mu"):
        track_joints(robot, "pdmu", gains={"mu": 1.5}, duration=0.1, transient=0.0)
    with pytest.raises(ValueError, match="actuator"):
        track_joints(robot, "pfl", actuator="dc", duration=0.1, transient=0.0)


def test_cli_swim_controller(capsys):
    rc = main(
        [
            "swim",
            "six_link",
            "--controller",
            "pdmu",
            "--periods",
            "0.75",
            "--transient",
            "0.25",
            "--json",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller"] == "pdmu" and out["actuator"] == "dc"
    assert len(out["iae"]) == 6 and out["mean_electrical_power"] > 0
    rc = main(["swim", "six_link", "--controller", "pid", "--gains", "[1]"])
    assert rc == 2
    rc = main(
        [
            "swim",
            "six_link",
            "--controller",
            "pfl",
            "--periods",
            "0.5",
            "--transient",
            "0",
            "--ts",
            "1e-3",
        ]
    )
    assert rc == 0
    assert "ITAE" in capsys.readouterr().out


def test_costs_and_reference_model():
    t = np.linspace(0.0, 2.0, 2001)
    one = np.ones_like(t)
    assert iae(t, one) == pytest.approx(2.0 + 1e-3, rel=1e-9)
    assert itae(t, one) == pytest.approx(np.sum(t) * 1e-3, rel=1e-9)
    # [4.46] with e = 1: int_0^T (1/2 + t/2) dt = T/2 + T^2/4
    assert reference_model_cost(t, one) == pytest.approx(1.0 + 1.0, rel=2e-3)
    # gamma = 1: the ideal loop w_c/s closes to 1/(s/w_c + 1): step 1 - exp(-w_c t)
    np.testing.assert_allclose(bode_reference_step(t, 5.0, 1.0), 1 - np.exp(-5.0 * t), atol=1e-12)
    with pytest.raises(ValueError, match="gamma"):
        bode_reference_step(t, 5.0, 2.5)


def test_actuator_model_p_control_is_analytic():
    # alpha'' = (k K e - alpha')/tau with r = 1: at steady state alpha = 1 (type-1 loop);
    # the P loop is the second-order system tau s^2 + s + k K.
    k, tau, kp = 20.0, 0.05, 2.0
    t, y, _ = simulate_actuator_model(
        "pid", {"kp": kp, "ki": 0.0, "kd": 0.0}, np.ones_like, k, tau, 1.5, ts=2e-5
    )
    wn = np.sqrt(k * kp / tau)
    zeta = 1.0 / (2.0 * tau * wn)
    wd = wn * np.sqrt(1 - zeta**2)
    exact = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    assert np.abs(y - exact).max() < 2e-3


def test_nelder_mead_lowers_itae():
    start = [5.0, 0.0, 0.05]
    res = tune(
        "pid", ["kp", "ki", "kd"], start, k=20.0, tau=0.05, duration=0.5, maxiter=60, limit=50.0
    )
    t, _, e0 = simulate_actuator_model(
        "pid",
        dict(zip(["kp", "ki", "kd"], start, strict=True)),
        lambda t: 0.5 * np.pi * np.sin(4 * np.pi * t),
        20.0,
        0.05,
        0.5,
        limit=50.0,
    )
    assert res.fun < 0.5 * itae(t, e0)
