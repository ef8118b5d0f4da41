"""``flagellum swim`` for every built-in config and waveform, and the README's speed claims."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import Robot, builtin_names
from flagellum.cli import main

WAVEFORMS = ["harmonic", "linear", "quadratic", "fractional"]


def run_cli(capsys, *args: str) -> dict:
    code = main(["swim", *args, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


# Body lengths from the configs' link lengths (README's robot table), not from the run.
BODY_LENGTH = {"six_link": 0.7, "purcell": 0.3, "ipmc_3link": 0.03}


@pytest.mark.parametrize("robot", builtin_names())
@pytest.mark.parametrize("waveform", WAVEFORMS)
def test_swim_json_for_every_builtin_and_waveform(capsys, robot, waveform):
    out = run_cli(capsys, robot, "--waveform", waveform, "--periods", "3")
    frequency = Robot(robot).config["waveform"]["frequency"]
    assert out["period"] == pytest.approx(1.0 / frequency, rel=1e-12)
    assert out["periods_measured"] == pytest.approx(2.0)
    assert out["body_length"] == pytest.approx(BODY_LENGTH[robot], rel=1e-12)
    assert out["speed_body_lengths"] == pytest.approx(out["mean_speed"] / BODY_LENGTH[robot])
    assert out["mean_speed"] > 0
    if out["model"] == "low_re":
        # Straight-line swimming: a symmetric wave (phi_t = 0) does not turn the robot.
        assert abs(out["net_rotation"]) < 1e-6


@pytest.mark.parametrize("robot", builtin_names())
def test_swim_summary_is_the_trajectory_s_net_motion(capsys, robot):
    # The summary against the raw trajectory of the same run: the head's net motion from
    # the end of the discarded first period to the end (README: "net head displacement
    # over the measured periods divided by their duration").
    out = run_cli(capsys, robot, "--periods", "3")
    traj = Robot(robot).swim(periods=3).trajectory
    t, head = traj["time"], traj["head_pose"]
    first = int(np.argmin(np.abs(t - out["period"])))
    assert t[first] == pytest.approx(out["period"], rel=1e-9)
    d = head[-1, 1:] - head[first, 1:]
    np.testing.assert_allclose(out["net_displacement"], d, rtol=1e-9, atol=1e-15)
    assert out["net_rotation"] == pytest.approx(head[-1, 0] - head[first, 0], abs=1e-12)
    assert out["mean_speed"] == pytest.approx(np.hypot(*d) / (t[-1] - t[first]), rel=1e-9)


def test_medium_re_start_up_turn_decays():
    # At medium Re the robot starts from rest, the start-up transient turns it, and by the
    # gait's mirror symmetry (y -> -y with a half-period shift) the turning rate must decay
    # toward zero once it has settled (time constant (m + ca) / c of a few periods here).
    robot = Robot("ipmc_3link")
    traj = robot.swim(periods=16, transient_periods=0, samples_per_period=10).trajectory
    theta = traj["head_pose"][::10, 0]  # once per period
    per_period = np.abs(np.diff(theta))
    assert per_period[-1] < 0.05 * per_period[0], per_period


def test_alpha_selects_the_fractional_wave(capsys):
    a = run_cli(capsys, "--alpha", "0.2", "--periods", "3")
    b = run_cli(capsys, "--alpha", "0.8", "--periods", "3")
    assert a["waveform"] == "fractional" and a["alpha_w"] == 0.2
    assert a["mean_speed"] > b["mean_speed"]


def test_set_overrides_link_count(capsys):
    out = run_cli(capsys, "--set", "body.n_links=9", "--periods", "3")
    assert out["n_links"] == 9
    assert out["body_length"] == pytest.approx(0.9)


def test_gait_csv_drives_purcell(tmp_path, capsys):
    t = np.linspace(0, 2, 100, endpoint=False)
    a1, a2 = 0.6 * np.cos(np.pi * t), 0.6 * np.sin(np.pi * t)
    path = tmp_path / "loop.csv"
    np.savetxt(path, np.column_stack([t, a1, a2]), delimiter=",", header="t,alpha1,alpha2")
    out = run_cli(capsys, "purcell", "--gait", str(path), "--periods", "3")
    assert out["waveform"] == "gait"
    assert out["period"] == pytest.approx(2.0)
    assert out["mean_speed"] > 0


def test_readable_summary(capsys):
    assert main(["swim", "--periods", "2"]) == 0
    text = capsys.readouterr().out
    assert "mean speed" in text and "mm/s" in text


def test_fitting_beats_projection_for_the_six_link_robot():
    # The projection method shortens the discretized flagellum (MODEL.md 5), so it swims slower.
    fit = Robot("six_link", {"waveform.discretization": "fitting"}).swim(periods=3).summary
    proj = Robot("six_link", {"waveform.discretization": "projection"}).swim(periods=3).summary
    assert fit["mean_speed"] > proj["mean_speed"]


def test_adaptive_and_rk4_agree():
    robot = Robot("six_link")
    a = robot.swim(periods=2, integrator="rk4").summary
    b = robot.swim(periods=2, integrator="adaptive").summary
    assert a["mean_speed"] == pytest.approx(b["mean_speed"], rel=1e-6)
