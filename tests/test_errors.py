"""Bad input is rejected with a ValueError naming the field; nothing panics or hangs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagellum import Robot, load_config
from flagellum.cli import main


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"body.length": -0.1}, "body.length"),
        ({"body.lengths": [0.1, 0.1, -0.1, 0.1, 0.1, 0.1, 0.1]}, "body.lengths[2]"),
        ({"body.lengths": [0.1, 0.1]}, "body.lengths"),
        ({"fluid.viscosity": -1.0}, "fluid.viscosity"),
        ({"fluid.viscosity": math.nan}, "fluid.viscosity"),
        ({"fluid.density": math.inf}, "fluid.density"),
        ({"body.n_links": 1}, "body.n_links"),
        ({"body.c_par": 0.0}, "body.c_par[0]"),
        ({"body.c_perp": [0.1] * 3}, "body.c_perp"),
        ({"body.radius": math.nan}, "body.radius"),
        ({"joints.damping": -0.1}, "joints.damping[0]"),
        ({"joints.actuated": [True]}, "joints.actuated"),
        ({"waveform.wavelength": 0.0}, "waveform.wavelength"),
        ({"waveform.alpha_w": 1.5}, "waveform.alpha_w"),
        ({"waveform.shape": "square"}, "waveform.shape"),
        ({"sim.dt": 0.0}, "sim.dt"),
        ({"model": "high_re"}, "model"),
        ({"body.n_link": 8}, "body"),
        ({"colour": "red"}, "colour"),
        ({"body.n_links": "seven"}, "body.n_links"),
        ({"fluid.flow": {"kind": "vortex"}}, "fluid.flow"),
    ],
)
def test_bad_config_names_the_field(overrides, field):
    with pytest.raises(ValueError) as exc:
        load_config("six_link", overrides)
    msg = str(exc.value)
    assert f"`{field}" in msg or field in msg, msg


def test_unknown_field_is_named():
    with pytest.raises(ValueError, match="n_link"):
        load_config("six_link", {"body.n_link": 8})


def test_malformed_toml_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[body\nn_links = 3\n")
    with pytest.raises(ValueError, match="toml"):
        load_config(bad)


def test_unknown_builtin():
    with pytest.raises(ValueError, match="robot"):
        load_config("seven_link")


def test_gait_table_of_wrong_width(tmp_path):
    path = tmp_path / "g.csv"
    np.savetxt(
        path,
        np.column_stack([np.linspace(0, 1, 10, endpoint=False), np.zeros((10, 3))]),
        delimiter=",",
    )
    robot = Robot("six_link")
    from flagellum import read_gait_csv

    with pytest.raises(ValueError, match="columns"):
        read_gait_csv(path, robot.n_joints)
    with pytest.raises(ValueError, match=r"gait\.angles"):
        robot.gait(np.linspace(0, 1, 10, endpoint=False), np.zeros((10, 3)))


def test_gait_with_nan_or_unsorted_times():
    robot = Robot("purcell")
    t = np.linspace(0, 1, 10, endpoint=False)
    a = np.zeros((10, 2))
    a[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"gait\.angles"):
        robot.gait(t, a)
    with pytest.raises(ValueError, match=r"gait\.times"):
        robot.gait(t[::-1].copy(), np.zeros((10, 2)))


def test_bad_run_arguments():
    robot = Robot("six_link")
    with pytest.raises(ValueError, match="periods"):
        robot.swim(periods=-1)
    with pytest.raises(ValueError, match="integrator"):
        robot.swim(integrator="euler")
    with pytest.raises(ValueError, match="torque"):
        robot.step(robot.initial_state(), np.zeros(3))
    with pytest.raises(ValueError, match="state"):
        robot.step(np.full(robot.swimmer.state_dim, np.nan), np.zeros(robot.n_joints))


def test_cli_reports_errors_without_traceback(capsys):
    assert main(["swim", "--set", "fluid.viscosity=-1", "--json"]) == 2
    err = capsys.readouterr().err
    assert "fluid.viscosity" in err
