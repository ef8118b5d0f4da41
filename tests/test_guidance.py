"""``flagellum follow`` and the nested controller from Python (MODEL.md section 6).

The runs use the projection discretization (about 8x faster than fitting) to keep the file short.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import Robot, _core
from flagellum.cli import main
from flagellum.guidance import THESIS_PATH, NestedController, follow, trial

PROJ = 'waveform.discretization="projection"'
KEYS = (
    "reached",
    "total",
    "completed",
    "time",
    "mean_abs_cross_track",
    "max_abs_cross_track",
    "energy",
    "path_length_swum",
)


def test_follow_thesis_path_completes_and_plots(capsys, tmp_path):
    png = tmp_path / "follow.png"
    code = main(["follow", "--path", "thesis", "--set", PROJ, "--json", "--plot", str(png)])
    out = capsys.readouterr().out
    assert code == 0, out
    m = json.loads(out)
    for key in KEYS:
        assert key in m
    assert (m["reached"], m["total"], m["completed"]) == (6, 6, True)
    assert 0 < m["time"] < 400
    assert 0 <= m["mean_abs_cross_track"] <= m["max_abs_cross_track"]
    # Low Re: every joule the joints put in is dissipated in the fluid.
    assert m["energy"] == pytest.approx(m["dissipated_energy"], rel=1e-9)
    assert png.stat().st_size > 10_000


def test_follow_csv_path_and_record(tmp_path):
    robot = Robot("six_link", [PROJ])
    res = follow(robot, {"path": {"waypoints": [[0, 0], [0.6, 0.0]]}, "t_max": 60})
    m, rec = res["metrics"], res["record"]
    assert m["completed"] and m["reached"] == 1
    # The last waypoint is accepted on the 0.1 m circle or the half-plane x >= 0.6.
    x, y = rec["head_pose"][-1, 1:]
    assert np.hypot(x - 0.6, y) <= 0.1 or x >= 0.6
    n = len(rec["time"])
    assert rec["head_pose"].shape == (n, 3) and rec["phi_t"].shape == (n,)
    # Energy is the trapezoid of the joint power (an independent numpy integral).
    e = np.sum(0.5 * np.diff(rec["time"]) * (rec["joint_power"][1:] + rec["joint_power"][:-1]))
    assert m["energy"] == pytest.approx(e, rel=1e-12)
    csv = tmp_path / "wp.csv"
    csv.write_text("x,y\n0,0\n0.6,0\n")
    assert main(["follow", "--path", str(csv), "--set", PROJ, "--t-max", "60", "--json"]) == 0


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--lookahead", "0"], "guidance.heading.lookahead"),
        (["--acceptance-radius", "-1"], "guidance.acceptance_radius"),
        (["--path", "nowhere"], "--path"),
        (["--path", "random:x"], "--path"),
    ],
)
def test_follow_bad_input_names_the_field(capsys, args, field):
    assert main(["follow", "--set", PROJ, *args]) == 2
    assert field in capsys.readouterr().err


def test_one_point_path_is_rejected(capsys, tmp_path):
    csv = tmp_path / "one.csv"
    csv.write_text("0,0\n")
    assert main(["follow", "--path", str(csv)]) == 2
    assert "path.waypoints" in capsys.readouterr().err


def test_controller_steers_toward_the_lookahead_point():
    # Heading east, 0.2 m left of an eastward path: LOS asks for atan(-e / Delta) and the
    # proportional law a clockwise turn (phi_t < 0), once a beat has been averaged.
    cfg = {"heading": {"lookahead": 0.5, "k_ph": 1.0, "phi_max": 1.5}}
    c = NestedController(json.dumps(cfg), np.array([[0.0, 0.0], [5.0, 0.0]]), 2.0, 0.7)
    assert c.total == 1 and c.control_dt == 0.05
    for k in range(41):
        out = c.step(0.0, 0.01 * k, 0.2)
    assert out["active"]
    assert out["theta_ref"] == pytest.approx(np.arctan(-0.2 / 0.5), abs=1e-12)
    assert out["phi_t"] == pytest.approx(np.arctan(-0.2 / 0.5), abs=1e-12)
    # Entering the acceptance circle of the last waypoint finishes the path.
    out = c.step(0.0, 4.95, 0.0)
    assert out["switched"] and c.done and c.reached == 1


def test_thesis_path_constant_and_turning_sign():
    assert THESIS_PATH.shape == (7, 2)
    robot = Robot("six_link", [PROJ])
    phi = np.radians(10.0)
    rec = trial(robot, {"kind": "phi_t", "schedule": [[0.0, 1e9, phi]], "duration": 24.0})
    # phi_t > 0 turns the robot counter-clockwise (MODEL.md section 5).
    assert rec["mean_theta"][-1] - rec["mean_theta"][40] > 0
    assert np.all(rec["phi_t"] == phi)


def test_builtin_and_random_paths(capsys):
    from flagellum import _core

    np.testing.assert_array_equal(_core.path_waypoints('{"builtin": "thesis"}'), THESIS_PATH)
    a = _core.path_waypoints('{"random": {"seed": 3, "n_segments": 5}}')
    b = _core.path_waypoints('{"random": {"seed": 3, "n_segments": 5}}')
    np.testing.assert_array_equal(a, b)
    assert a.shape == (6, 2)
    seg = np.hypot(*np.diff(a, axis=0).T)
    assert np.all((seg >= 0.5 - 1e-12) & (seg <= 1.0 + 1e-12))
    assert main(["follow", "--path", "random:3", "--set", PROJ, "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["completed"] and m["total"] == 4


def test_los_phi_t_is_the_los_law_4_53_4_54() -> None:
    """The core's heading loop over arrays against [4.53]-[4.54] written out: theta_ref =
    beta + atan(-e_w / Delta), phi_t = K_ph wrap(theta_ref - theta_bar) saturated."""
    rng = np.random.default_rng(4)
    n = 200
    beta, cross = rng.uniform(-np.pi, np.pi, n), rng.uniform(-0.5, 0.5, n)
    mean = rng.uniform(-np.pi, np.pi, n)
    delta, k, phi_max = 0.3, 1.4, 0.8
    ref = beta + np.arctan(-cross / delta)
    err = np.angle(np.exp(1j * (ref - mean)))  # wrapped to (-pi, pi]
    want = np.clip(k * err, -phi_max, phi_max)
    got = _core.los_phi_t(beta, cross, mean, delta, k, phi_max)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.any(np.abs(got) == phi_max) and np.any(np.abs(got) < phi_max)
    with pytest.raises(ValueError, match="`k_ph`"):
        _core.los_phi_t(beta, cross, mean, delta, 0.0, phi_max)
    with pytest.raises(ValueError, match="length of beta"):
        _core.los_phi_t(beta, cross[:-1], mean, delta, k, phi_max)
