"""Issue 12's cases, each now a named error (or a correct run): bad values keep their
field name, numpy values are accepted, nonsense is refused with the bound it breaks."""

from __future__ import annotations

import datetime
import math

import gymnasium as gym
import numpy as np
import pytest

import flagellum.envs  # noqa: F401  (registers the ids)
from flagellum import Robot, cardio
from flagellum.config import load_config, to_json
from flagellum.envs.vector import check_actions
from flagellum.gait import read_gait_csv
from named_errors import raises_named

NAN, INF = float("nan"), float("inf")


# -- 2. the NaN mean_speed -------------------------------------------------------------


def test_a_run_with_no_measured_period_is_a_named_error() -> None:
    with raises_named("transient_periods", "no measured sample"):
        Robot("six_link").swim(periods=2, transient_periods=1.99)


# -- 3. NaN/inf keep the field and its range -------------------------------------------


@pytest.mark.parametrize("value", [NAN, INF, -INF])
def test_nan_in_a_robot_override_names_the_field_and_range(value: float) -> None:
    with raises_named("body.length", "[1e-6, 10]"):
        Robot("six_link", {"body.length": value})


@pytest.mark.parametrize(
    ("env_id", "kwargs", "field"),
    [
        ("flagellum/VesselNavigation-v1", {"vessel": {"radius": NAN}}, "vessel.radius"),
        ("flagellum/VesselNavigation-v1", {"control_dt": NAN}, "control_dt"),
        ("flagellum/PathFollowing-v1", {"corridor": INF}, "corridor"),
        ("flagellum/PathFollowing-v1", {"action_mode": "heading", "inner_dt": NAN}, "inner_dt"),
        ("flagellum/Swim-v0", {"max_torque": NAN}, "max_torque"),
        ("flagellum/Swim-v0", {"control_dt": -INF}, "control_dt"),
    ],
)
def test_nan_in_env_kwargs_names_the_field(env_id: str, kwargs: dict, field: str) -> None:
    with raises_named(field, "must", "nan" if "nan" in repr(kwargs) else "inf"):
        gym.make(env_id, **kwargs)


# -- 4. numpy values accepted; other types a ValueError naming the field ----------------


def test_numpy_scalars_and_arrays_are_config_values() -> None:
    a = Robot(
        "six_link",
        {"body.n_links": np.int64(7), "body.length": np.float32(0.1), "sim.dt": np.float64(1e-3)},
    )
    b = Robot("six_link", {"body.lengths": np.full(7, 0.1), "body.n_links": 7})
    assert a.config["body"]["n_links"] == 7
    assert b.config["body"]["lengths"] == [0.1] * 7
    env = gym.make("flagellum/Swim-v0", frame_skip=np.int64(4), max_torque=np.float32(1e-3))
    env.reset(seed=0)
    env.close()


@pytest.mark.parametrize(
    "value", [datetime.date(1979, 5, 27), object(), 1 + 2j, {1, 2}, np.array(["a", "b"])]
)
def test_other_types_name_the_field_and_the_expected_type(value: object) -> None:
    with raises_named("body.length", "expected"):
        Robot("six_link", {"body.length": value})


def test_a_toml_date_names_its_field(tmp_path) -> None:
    p = tmp_path / "robot.toml"
    p.write_text("name = 1979-05-27\n[body]\nn_links = 4\n")
    with raises_named("name", "datetime.date"):
        load_config(p)


def test_an_empty_toml_is_refused(tmp_path) -> None:
    p = tmp_path / "empty.toml"
    p.write_text("# nothing\n")
    with raises_named("<toml>", "no table"):
        load_config(p)


def test_to_json_keeps_plain_values() -> None:
    assert to_json({"a": [1, 2.5, True, None, "x"], "b": {"c": np.int32(3)}}) == (
        '{"a": [1, 2.5, true, null, "x"], "b": {"c": 3}}'
    )


@pytest.mark.parametrize("threads", [-1, 0, 10**6, 2.5, "2"])
def test_bad_thread_counts_are_value_errors(threads: object) -> None:
    with raises_named("threads"):
        gym.make_vec("flagellum/Swim-v0", num_envs=2, threads=threads)


def test_bad_step_arguments_are_value_errors() -> None:
    r = Robot("six_link")
    s = r.initial_state()
    u = np.zeros(r.n_joints)
    with raises_named("n_steps"):
        r.step(s, u, n_steps=-1)
    with raises_named("n_steps"):
        r.step(s, u, n_steps=10**12)
    with raises_named("torque", "shape"):
        r.step(s, np.zeros((2, r.n_joints)))
    with raises_named("torques"):
        r.rollout(s, np.zeros(r.n_joints))
    with raises_named("t", "finite"):
        r.step(s, u, t=NAN)
    with raises_named("dt", "[1e-9, 1]"):
        r.step(s, u, dt=1e6)
    # still a working robot
    assert np.all(np.isfinite(r.step(s, u, n_steps=3)))


# -- 5. vector actions: (N, d) or (N,) for d = 1, real numeric --------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda n, d: np.zeros((d, n), dtype=np.float32),  # transposed
        lambda n, d: np.zeros(n * d, dtype=np.float32),  # flat
        lambda n, d: np.full((n, d), "0.5"),  # string numerals
        lambda n, d: np.zeros((n, d), dtype=np.complex64),
        lambda n, d: np.zeros((n, d), dtype=object),
        lambda n, d: np.zeros((n, d), dtype=bool),
        lambda n, d: np.zeros((n, d, 1), dtype=np.float32),
    ],
)
def test_vector_env_refuses_scrambled_actions(swim_vec, make) -> None:
    n, d = swim_vec.num_envs, swim_vec.single_action_space.shape[0]
    assert n != d
    with raises_named("actions"):
        swim_vec.step(make(n, d))
    obs, *_ = swim_vec.step(np.zeros((n, d), dtype=np.float64))  # float64 (N, d) is fine
    assert obs.shape[0] == n


def test_check_actions_takes_a_flat_vector_for_one_dimensional_actions() -> None:
    assert check_actions(np.arange(3), 3, 1).shape == (3, 1)
    with pytest.raises(ValueError):
        check_actions(np.arange(3), 3, 2)


# -- 6. nonsense accepted before ---------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"body.length": 1e19}, "body.length"),
        ({"waveform.amplitude": 1000}, "waveform.amplitude"),
        ({"fluid.viscosity": 1e30}, "fluid.viscosity"),
        ({"body.radii": [0.01] * 6 + [5.0]}, "body.radii[6]"),
        ({"waveform.frequency": 1e9}, "waveform.frequency"),
    ],
)
def test_implausible_robots_are_refused(overrides: dict, field: str) -> None:
    with raises_named(field):
        Robot("six_link", overrides)


def test_gait_angles_beyond_pi_are_refused() -> None:
    r = Robot("purcell")
    t = np.linspace(0, 1, 5, endpoint=False)
    with raises_named("gait.angles[0, 0]", "[-pi, pi]"):
        r.gait(t, np.full((5, r.n_joints), 1e6))


def test_a_gait_csv_whose_first_row_holds_nan_is_refused(tmp_path) -> None:
    p = tmp_path / "g.csv"
    p.write_text("0,nan,0\n0.25,0.1,0\n0.5,0,0.1\n0.75,-0.1,0\n")
    with raises_named("gait", "row 0"):
        read_gait_csv(p, 2)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"control_dt": 1e30}, "control_dt"), ({"max_torque": 1e30}, "max_torque")],
)
def test_swim_refuses_huge_intervals_and_torques(kwargs: dict, field: str) -> None:
    with raises_named(field):
        gym.make("flagellum/Swim-v0", **kwargs)


def test_cvs_refuses_negative_pressure_states_and_endless_steps() -> None:
    with raises_named("initial.lvv"):
        cardio.settled_beat({"v0": 200})
    with raises_named("v0", "[0, 500]"):
        cardio.settled_beat({"v0": 1000})
    with raises_named("numerics.dt_max"):
        cardio.settled_beat(dt_max=1e-9)
    with raises_named("numerics.dt_max"):
        cardio.settled_beat(dt_max=1e-300)
    with raises_named("numerics.dt_max", "limit"):
        cardio.settled_beat(beats=1000, dt_max=1e-6)


def test_gait_period_of_two_million_seconds_is_refused() -> None:
    # Refused where the table is built (a gait period is at most 1e6 s; it used to be built
    # and refused by the swim's step-size floor).
    r = Robot("purcell")
    t = np.linspace(0, 2e6, 8, endpoint=False)
    with raises_named("gait.period", "at most 1000000 s"):
        r.gait(t, 0.3 * np.sin(2 * np.pi * np.outer(t / 2e6, [1, 1]) + [0, 1]))


# -- 7. misleading messages --------------------------------------------------------------


def test_heading_mode_with_a_tiny_control_interval_names_control_dt() -> None:
    with raises_named("control_dt", "[0.001, 60]"):
        gym.make("flagellum/PathFollowing-v1", action_mode="heading", control_dt=1e-9)
    with raises_named("inner_dt", "must not exceed control_dt"):
        gym.make("flagellum/PathFollowing-v1", action_mode="heading", control_dt=0.01)


def test_huge_numbers_print_short() -> None:
    with pytest.raises(ValueError) as e:
        Robot("six_link", {"sim.dt": 1e308})
    assert "1e308" in str(e.value)
    assert len(str(e.value)) < 200
    assert math.isfinite(1e308)
