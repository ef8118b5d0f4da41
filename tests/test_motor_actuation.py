"""``actuation="motor"`` on the path tasks (issue 18): the keyword reaches the core, the
info reports the motors' electrical energy, torque and voltage, and bad values raise
``ValueError`` naming the field."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import flagellum.envs  # noqa: F401  (registers the ids)

PATH_ID = "flagellum/PathFollowing-v1"


def _run(actuation: str, mode: str = "joint", steps: int = 4) -> list[dict]:
    env = gym.make(PATH_ID, action_mode=mode, actuation=actuation)
    env.reset(seed=1)
    rng = np.random.default_rng(2)
    infos = []
    for _ in range(steps):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        infos.append(info)
        assert not (term or trunc)
    env.close()
    return infos


def test_motor_actuation_reports_its_energy_and_follows_the_ideal_run() -> None:
    ideal = _run("ideal")
    motor = _run("motor")
    for i, m in zip(ideal, motor, strict=True):
        assert i["electrical_energy"] == 0.0 and i["max_voltage"] == 0.0
        # The motors deliver the joint work through a gearbox of efficiency 0.73 with losses.
        assert m["electrical_energy"] > m["joint_energy"] / 0.73 > 0.0
        assert 0.0 < m["max_joint_torque"] and 0.0 < m["max_voltage"]
        # The PID tracks the same references: the head stays within a millimetre.
        d = np.hypot(i["x_position"] - m["x_position"], i["y_position"] - m["y_position"])
        assert 0.0 < d < 1e-3


def test_motor_actuation_in_the_vector_env() -> None:
    venv = gym.make_vec(PATH_ID, num_envs=2, action_mode="waveform", actuation="motor")
    venv.reset(seed=0)
    _, _, _, _, info = venv.step(np.zeros((2, 2), dtype=np.float32))
    assert np.all(info["electrical_energy"] > 0.0)
    venv.close()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"actuation": "servo"}, "actuation"),
        ({"actuation": "motor", "action_mode": "torque"}, "actuation"),
        ({"actuation": "motor", "motor": {"ts": -1.0}}, "motor.ts"),
        ({"actuation": "motor", "motor": {"dc_motor": {"v_max": 0.0}}}, "motor.dc_motor.v_max"),
        ({"actuation": "motor", "motor": {"pid": {"kp": -1.0}}}, "motor.pid.kp"),
        ({"actuation": "motor", "motor": {"gains": 1.0}}, "motor"),
    ],
)
def test_bad_motor_config_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        gym.make(PATH_ID, **kwargs)
