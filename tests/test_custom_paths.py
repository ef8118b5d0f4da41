"""The path contract of BENCHMARK.md: custom and named paths, the generator's parameters in
both tasks, the uniform current, energy integrated over every physics step, and the errors."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import flagellum.envs  # noqa: F401  (registers the ids)
from flagellum import _core
from flagellum.envs._config import path_config

PF = "flagellum/PathFollowing-v1"
VN = "flagellum/VesselNavigation-v1"
THESIS = [[0.0, 0.0], [0.2, 0.0], [0.2, 1.0], [1.0, 1.0], [1.5, 0.0], [2.0, -0.5], [2.5, -1.0]]


def test_reset_with_waypoints_follows_them_for_one_episode() -> None:
    env = gym.make(PF, reset_noise_scale=0.0)
    wps = [[1.0, -0.5], [1.6, -0.5], [1.6, 0.3]]
    _, info = env.reset(seed=3, options={"waypoints": wps})
    assert np.array_equal(env.unwrapped.waypoints, np.array(wps))
    # The head starts on the first point, heading along the first segment (+x here).
    assert (info["x_position"], info["y_position"]) == (1.0, -0.5)
    assert info["theta_head"] == pytest.approx(0.0, abs=1e-12)
    _, info = env.reset(seed=3)
    assert not np.array_equal(env.unwrapped.waypoints[:3], np.array(wps))
    assert (info["x_position"], info["y_position"]) == (0.0, 0.0)


def test_fixed_and_named_paths_every_episode() -> None:
    wps = [[0.0, 0.0], [0.5, 0.2], [0.9, -0.1]]
    env = gym.make(PF, path={"waypoints": wps})
    for seed in (1, 2):
        env.reset(seed=seed)
        assert np.array_equal(env.unwrapped.waypoints, np.array(wps))
    thesis = gym.make(PF, path="thesis")
    thesis.reset(seed=0)
    assert np.array_equal(thesis.unwrapped.waypoints, np.array(THESIS))


def test_generator_parameters_are_honoured_in_both_tasks() -> None:
    env = gym.make(PF, path={"n_segments": 6, "min_turn_deg": 60.0, "max_turn_deg": 80.0})
    seen = set()
    for seed in range(5):
        env.reset(seed=seed)
        pts = env.unwrapped.waypoints
        assert pts.shape == (7, 2)
        d = np.diff(pts, axis=0)
        heading = np.arctan2(d[:, 1], d[:, 0])
        turns = np.degrees(np.abs(np.angle(np.exp(1j * np.diff(heading)))))
        assert np.all((turns >= 60.0 - 1e-9) & (turns <= 80.0 + 1e-9)), turns
        seen.add(tuple(pts.ravel()))
    assert len(seen) == 5  # a new path per seed
    vessel = gym.make(VN, path={"n_segments": 2, "min_length": 0.3, "max_length": 0.4})
    vessel.reset(seed=4)
    pts = vessel.unwrapped.waypoints
    assert pts.shape == (3, 2)
    assert np.all((np.abs(np.diff(pts[:, 0])) >= 0.3) & (np.abs(np.diff(pts[:, 0])) <= 0.4))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"path": {"seed": 5}}, "seed"),
        ({"path": {"max_turn_deg": 200.0}}, "path.max_turn_deg"),
        ({"path": {"min_turn_deg": 50.0, "max_turn_deg": 40.0}}, "path.min_turn_deg"),
        ({"path": "nowhere"}, "path"),
        ({"path": {"waypoints": [[0.0, 0.0]]}}, "path.waypoints"),
        ({"path": {"waypoints": [[0.0, 0.0], [0.0, 0.0]]}}, "path.waypoints[1]"),
        ({"current": {"min_speed": 0.02, "max_speed": 0.01}}, "current.max_speed"),
    ],
)
def test_bad_paths_name_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        gym.make(PF, **kwargs)


def test_bad_reset_options_name_the_field() -> None:
    env = gym.make(PF)
    with pytest.raises(ValueError, match=r"options\.colour"):
        env.reset(seed=0, options={"colour": 1})
    with pytest.raises(ValueError, match=r"options\.waypoints"):
        env.reset(seed=0, options={"waypoints": [[0.0, 0.0]]})
    with pytest.raises(ValueError, match=r"options\.waypoints\[1\]"):
        env.reset(seed=0, options={"waypoints": [[0.0, 0.0], [float("nan"), 1.0]]})
    vessel = gym.make(VN)
    # R = 0.25 m, link radius 12.5 mm: |y| <= 0.2375 m.
    with pytest.raises(ValueError, match=r"options\.waypoints\[1\].*lumen"):
        vessel.reset(seed=0, options={"waypoints": [[0.0, 0.0], [-0.5, 0.24]]})
    _, info = vessel.reset(seed=0, options={"waypoints": [[0.0, 0.0], [-0.5, 0.2]]})
    assert info["waypoint"] == 1
    with pytest.raises(ValueError, match="max_turn_deg"):
        gym.make(VN, path={"max_turn_deg": 30.0})
    with pytest.raises(ValueError, match="current"):
        gym.make(VN, current={"max_speed": 0.01})


def test_uniform_current_speed_and_random_direction() -> None:
    env = gym.make(PF, current={"min_speed": 0.010, "max_speed": 0.020})
    dirs = []
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        assert 0.010 <= info["flow_speed"] <= 0.020
        # Observations 14, 15: the fluid velocity at the head in the head frame (L/s).
        speed = np.hypot(obs[14], obs[15]) * env.unwrapped.body_length
        assert speed == pytest.approx(info["flow_speed"], rel=1e-5)
        dirs.append(np.arctan2(obs[15], obs[14]) + info["theta_head"])
    assert np.ptp(np.unwrap(dirs)) > 1.0  # not one direction
    fixed = gym.make(PF, current={"min_speed": 0.01, "max_speed": 0.01, "direction_deg": 90.0})
    obs, info = fixed.reset(seed=0)
    world = np.arctan2(obs[15], obs[14]) + info["theta_head"]
    assert world == pytest.approx(np.pi / 2, abs=1e-5)


def test_energy_is_integrated_over_every_physics_step() -> None:
    # The decision's dissipated energy against a 0.1 ms fixed-step reference, and at low Re
    # the joint work equals the dissipation (no springs, fluid at rest).
    actions = np.random.default_rng(5).uniform(-1, 1, (8, 2)).astype(np.float32)
    out = []
    for overrides in ({}, {"sim.dt": 1e-4}):
        env = gym.make(PF, robot_overrides=overrides)
        env.reset(seed=2)
        out.append([env.step(a)[4] for a in actions])
    for fast, fine in zip(*out, strict=True):
        assert fast["energy"] > 0.0
        assert fast["energy"] == pytest.approx(fine["energy"], rel=1e-3)
        assert fast["joint_energy"] == pytest.approx(fast["energy"], rel=1e-9)


def test_a_sim_dt_override_forces_the_fixed_step() -> None:
    cfg, _ = path_config(robot_overrides={"sim.dt": 1e-4})
    assert json.loads(_core.PathEnv(cfg).config_json())["fixed_dt"] == 1e-4
    cfg, _ = path_config(robot_overrides=["sim.dt=0.002"])
    assert json.loads(_core.PathEnv(cfg).config_json())["fixed_dt"] == 0.002
    cfg, _ = path_config()
    assert json.loads(_core.PathEnv(cfg).config_json())["fixed_dt"] is None


def test_info_schema_types_every_value() -> None:
    schema = {k: t for k, t, _ in _core.info_schema("path")}
    env = gym.make(PF)
    _, info = env.reset(seed=0)
    for key, kind in schema.items():
        expected = {"float": float, "int": int, "bool": bool, "failure": str}[kind]
        assert type(info[key]) is expected, key
