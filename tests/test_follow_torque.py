"""``flagellum follow --controller``: the full nested controller (MODEL.md section 6, Figure
4.11), the guidance loops driving the joints through joint controllers and actuators.

Projection discretization and short paths keep the file short (the joint loop runs at 0.1 ms).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import Robot
from flagellum.cli import main
from flagellum.guidance import follow

PROJ = 'waveform.discretization="projection"'
STRAIGHT = {"path": {"waypoints": [[0, 0], [0.3, 0.0]]}, "t_max": 30}


def _cli_json(capsys, argv: list[str]) -> dict:
    code = main(argv)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_stiff_pfl_loop_reproduces_the_ideal_servo_run(capsys, tmp_path):
    # PFL at low Re holds each joint within ~1e-6 rad of its reference, so the torque-driven
    # robot must swim the ideal-servo run's trajectory (to 1e-5 m) and hit the same times.
    robot = Robot("six_link", [PROJ])
    ideal = follow(robot, STRAIGHT)
    pfl = follow(robot, STRAIGHT, controller="pfl", gains={"kp": 200.0})
    a, b = ideal["record"]["head_pose"], pfl["record"]["head_pose"]
    assert a.shape == b.shape
    assert np.max(np.hypot(*(a[:, 1:] - b[:, 1:]).T)) < 1e-5
    assert pfl["metrics"]["time"] == pytest.approx(ideal["metrics"]["time"], abs=1e-9)
    assert pfl["metrics"]["electrical_energy"] is None
    # The CLI runs the same thing.
    csv = tmp_path / "wp.csv"
    csv.write_text("x,y\n0,0\n0.3,0\n")
    m = _cli_json(
        capsys,
        [
            *("follow", "--path", str(csv), "--set", PROJ, "--json", "--controller", "pfl"),
            *("--gains", '{"kp": 200}', "--t-max", "30"),
        ],
    )
    assert m["controller"] == "pfl" and m["completed"]
    assert m["time"] == pytest.approx(ideal["metrics"]["time"], abs=1e-9)


def test_pid_dc_motor_reports_electrical_energy(capsys, tmp_path):
    # Table 6.1 PID through the Table 5.2 DC motor (the defaults): the motors draw more than
    # the joint work over the gearbox efficiency (0.73), copper and damping losses on top.
    csv = tmp_path / "wp.csv"
    csv.write_text("x,y\n0,0\n0.15,0\n")
    m = _cli_json(
        capsys, ["follow", "--path", str(csv), "--set", PROJ, "--json", "--controller", "pid"]
    )
    assert m["completed"]
    assert m["electrical_energy"] > m["energy"] / 0.73 > 0
    ideal = _cli_json(capsys, ["follow", "--path", str(csv), "--set", PROJ, "--json"])
    assert ideal["electrical_energy"] is None and ideal["controller"] is None
    assert m["time"] == pytest.approx(ideal["time"], abs=0.5)


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        (["--actuator", "dc"], "--actuator"),
        (["--controller", "pfl", "--actuator", "dc"], "actuator"),
        (["--controller", "pid", "--gains", "[1]"], "--gains"),
        (["--controller", "pid", "--gains", '{"kq": 1}'], "kq"),
        (["--controller", "pid", "--ts", "3e-4"], "control_dt"),
        (["--controller", "pid", "--ts", "-1"], "ts"),
    ],
)
def test_bad_joint_level_options_exit_2_naming_the_field(capsys, extra, field):
    code = main(["follow", "--set", PROJ, "--t-max", "0.1", *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    assert field in err
