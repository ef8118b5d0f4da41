"""The env docstrings' observation and info tables against the running envs.

The tables are generated from the core's tables (``_core.obs_table``, ``_core.info_schema``),
and so are the observation space and the info converter: comparing those with each other
only shows they come from one place. What these tests compare instead is the docstring,
read back row by row, with what a made env really returns after real decisions: at the
index a row gives (evaluated for the robot's joint count), the observation must be the
quantity the row names, computed here from the env's state the test can see (link poses,
waypoints, the action it sent, the info record), within the bound the row states; the info
table must list the keys of the info dict in order, each value of the documented type and
the documented keys meaning what they say. A row whose position, meaning or bound drifts
from what the env writes fails here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

from flagellum.envs import PathFollowingEnv, SwimEnv, VesselNavigationEnv

ROW = re.compile(r"^\s*\| ([0-9J+ .]+) \| ``(\w+)`` \| .* \| (\S+|\[0, \S+\]) \|$")
INFO_ROW = re.compile(r"^\s*\| ``(\w+)`` \| (float|int|bool|failure) \|", re.M)
TYPES = {"float": float, "int": int, "bool": bool, "failure": str}


def _eval(index: str, joints: int) -> int:
    """``16+2J`` and the like for ``joints`` joints."""
    total = 0
    for term in index.split("+"):
        term = term.strip()
        if term.endswith("J"):
            total += (int(term[:-1]) if term[:-1] else 1) * joints
        else:
            total += int(term)
    return total


def _bounds(text: str) -> tuple[float, float]:
    """(low, high) of a bound cell: ``1``, ``pi`` or ``[0, 100]``."""
    high_text = text.strip("[]").split(",")[-1].strip()
    high = math.pi if high_text == "pi" else float(high_text)
    return (0.0 if text.startswith("[0,") else -high), high


def doc_layout(cls: type, joints: int, vessel: bool) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The observation vector the docstring of ``cls`` describes for ``joints`` joints:
    each element's name and its (low, high) bounds, in order."""
    rows = [m.groups() for m in map(ROW.match, (cls.__doc__ or "").splitlines()) if m]
    assert rows, "no observation table in the docstring"
    names: list[str] = []
    lows: list[float] = []
    highs: list[float] = []
    for index, name, bound in rows:
        if "VesselNavigation only" in _row_text(cls, name) and not vessel:
            continue
        first, _, last = index.partition("..")
        a, b = _eval(first, joints), _eval(last or first, joints)
        assert a == len(names), f"{name}: row at {a}, expected {len(names)}"
        if last:  # a per-joint row: ``name_k`` for k = 0 .. J-1
            assert name.endswith("_k"), name
            names += [f"{name[:-2]}_{k}" for k in range(b - a + 1)]
        else:
            names.append(name)
        low, high = _bounds(bound)
        lows += [low] * (b - a + 1)
        highs += [high] * (b - a + 1)
    return names, np.array(lows), np.array(highs)


def _row_text(cls: type, name: str) -> str:
    return next(line for line in (cls.__doc__ or "").splitlines() if f"``{name}``" in line)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _joint_angles(poses: np.ndarray) -> np.ndarray:
    """alpha_k = theta_{k+1} - theta_k from the link poses, tail joint first."""
    return _wrap(np.diff(poses[:, 0]))


def _check_bounds(names, low, high, space, obs) -> None:
    """The documented bounds are the space's, and the running values stay inside them."""
    assert len(names) == space.shape[0] == obs.shape[0]
    np.testing.assert_allclose(space.low, low, rtol=1e-6)
    np.testing.assert_allclose(space.high, high, rtol=1e-6)
    assert np.all(obs >= low - 1e-6) and np.all(obs <= high + 1e-6)


#: Rows without a value the test can rebuild from outside (instantaneous rates of the
#: integrator, theta_bar's beat average), checked only for their bounds; every other row
#: must have its expectation below, so a new row needs one.
SWIM_UNCHECKED = {"head_forward_velocity", "head_lateral_velocity", "head_angular_rate"}


@pytest.mark.parametrize("robot", ["purcell", "six_link"])
def test_swim_observation_rows_are_what_the_env_observes(robot: str) -> None:
    env = SwimEnv(robot=robot)
    joints = env.action_space.shape[0]
    names, low, high = doc_layout(SwimEnv, joints, vessel=False)
    obs, _ = env.reset(seed=1)
    for t in range(12):
        a = np.sin(2.0 * t - 1.2 * np.arange(joints)).astype(np.float32)
        obs, *_ = env.step(a)
        _check_bounds(names, low, high, env.observation_space, obs)
        o = dict(zip(names, obs.tolist(), strict=True))
        poses = env.link_poses()
        head = poses[-1, 0]
        want = {"cos_theta_head": np.cos(head), "sin_theta_head": np.sin(head)}
        want |= {f"alpha_{k}": v for k, v in enumerate(_joint_angles(poses))}
        rates = {n for n in names if n.startswith("alphadot_")}
        assert set(names) == set(want) | SWIM_UNCHECKED | rates, names
        for name, value in want.items():
            assert o[name] == pytest.approx(value, abs=2e-6), name
        # The joints moved: the angle rows were checked on a bent body, not a straight one.
        assert np.ptp([o[f"alpha_{k}"] for k in range(joints)] + [0.0]) > 0
    env.close()


#: Rows of theta_bar (the beat-averaged head angle, inside the env): the sin/cos pairs are
#: checked to be a sin and a cos of one angle, the rate only for its bound.
PATH_UNCHECKED = {"turn_rate", "sin_heading_error", "cos_heading_error"}
PATH_UNCHECKED |= {"sin_los_error", "cos_los_error"}


def _path_expectations(env, info, prev_xy, action, mode) -> dict[str, float]:
    """What each documented path-task observation is (docstring and docs/envs.md), from
    the waypoints, the link poses, the action and the info record (m -> L)."""
    u = env.unwrapped
    length = u.body_length
    cfg = u.task_config
    wps = u.waypoints
    k = min(info["waypoint"], len(wps) - 1)
    w0, w1 = wps[k - 1], wps[k]
    seg = w1 - w0
    head = np.array([info["x_position"], info["y_position"]])
    r = head - w0
    cross = (seg[0] * r[1] - seg[1] * r[0]) / np.linalg.norm(seg)
    along = seg @ r / np.linalg.norm(seg)
    turn = 0.0
    if k + 1 < len(wps):
        nxt = wps[k + 1] - w1
        turn = math.atan2(nxt[1], nxt[0]) - math.atan2(seg[1], seg[0])
    poses = u.link_poses()
    want = {
        "cross_track": cross / length,
        "along_track_left": (np.linalg.norm(seg) - along) / length,
        "waypoint_distance": np.linalg.norm(w1 - head) / length,
        "sin_next_turn": math.sin(turn),
        "cos_next_turn": math.cos(turn),
        # |(forward, lateral)| is the head's displacement over the decision / (dt L),
        # whatever theta_bar is.
        "speed": np.linalg.norm(head - prev_xy) / (cfg["control_dt"] * length),
    }
    want |= {f"joint_angle_{j}": v for j, v in enumerate(_joint_angles(poses))}
    if mode == "waveform":
        want |= {"alpha_w": (action[0] + 1) / 2, "phi_t": action[1]}
    else:
        want |= {"alpha_w": 0.0, "phi_t": 0.0}
        # The ideal servos reach the references a * joint_max by the decision's end.
        want |= {f"joint_angle_{j}": a * cfg["joint_max"] for j, a in enumerate(action)}
    if cfg.get("vessel"):
        # Poiseuille flow along +x: the centre-line speed times 1 - (y/R)^2, in the head frame.
        radius = cfg["vessel"]["radius"]
        u_head = info["flow_speed"] * (1 - (head[1] / radius) ** 2)
        theta = poses[-1, 0]
        phase = 2 * np.pi * info["cardiac_phase"]
        want |= {
            "flow_forward": u_head * math.cos(theta) / length,
            "flow_lateral": -u_head * math.sin(theta) / length,
            "sin_cardiac_phase": math.sin(phase),
            "cos_cardiac_phase": math.cos(phase),
            "wall_clearance": info["wall_clearance"] / length,
        }
    else:  # fluid at rest
        want |= {"flow_forward": 0.0, "flow_lateral": 0.0}
    return want


@pytest.mark.parametrize(
    ("make", "mode", "action"),
    [
        (VesselNavigationEnv, "waveform", [0.2, 0.25]),
        (PathFollowingEnv, "waveform", [-0.4, -0.5]),
        (PathFollowingEnv, "joint", [0.3, -0.2, 0.1, 0.4, -0.3, 0.2]),
    ],
)
def test_path_observation_rows_are_what_the_env_observes(
    make: Callable[..., gym.Env], mode: str, action: list[float]
) -> None:
    kw = {"control_dt": 0.1} if mode == "joint" else {}
    env = make(action_mode=mode, **kw)
    vessel = make is VesselNavigationEnv
    joints = len(env.unwrapped.link_poses()) - 1
    names, low, high = doc_layout(PathFollowingEnv, joints, vessel)
    obs, info = env.reset(seed=5)
    a = np.array(action, dtype=np.float32)
    for _ in range(6):
        prev = np.array([info["x_position"], info["y_position"]])
        obs, _, term, trunc, info = env.step(a)
        assert not (term or trunc)
        _check_bounds(names, low, high, env.observation_space, obs)
        o = dict(zip(names, obs.tolist(), strict=True))
        want = _path_expectations(env, info, prev, a.tolist(), mode)
        rates = {n for n in names if n.startswith("joint_rate_")}
        checked = (set(want) - {"speed"}) | {"forward_speed", "lateral_speed"}
        assert set(names) == checked | PATH_UNCHECKED | rates, sorted(set(names) ^ checked)
        speed = want.pop("speed")
        assert math.hypot(o["forward_speed"], o["lateral_speed"]) == pytest.approx(
            speed, rel=1e-4, abs=1e-6
        )
        for name, value in want.items():
            assert o[name] == pytest.approx(value, rel=1e-4, abs=2e-6), name
        for angle in ("heading", "los"):  # a sin and a cos of one angle
            assert o[f"sin_{angle}_error"] ** 2 + o[f"cos_{angle}_error"] ** 2 == pytest.approx(
                1, abs=1e-5
            )
    env.close()


@pytest.mark.parametrize("make", [PathFollowingEnv, VesselNavigationEnv])
def test_the_info_table_is_what_the_env_returns(make: Callable[..., gym.Env]) -> None:
    rows = INFO_ROW.findall(PathFollowingEnv.__doc__ or "")
    assert len(rows) > 20, "no info table in the docstring"
    env = make()
    _, info = env.reset(seed=2)
    dt = float(env.unwrapped.task_config["control_dt"])
    a = np.array([0.0, 0.3], dtype=np.float32)
    for step in range(1, 4):
        _, reward, *_, info = env.step(a)
        assert list(info) == [k for k, _ in rows]
        for key, kind in rows:
            assert type(info[key]) is TYPES[kind], (key, kind, info[key])
        # The documented meanings: the head's pose, the clocks, the reward terms.
        theta, x, y = env.unwrapped.link_poses()[-1]
        assert (info["theta_head"], info["x_position"], info["y_position"]) == pytest.approx(
            (theta, x, y), abs=1e-12
        )
        assert info["elapsed_steps"] == step and info["time"] == pytest.approx(step * dt)
        assert info["waypoints_reached"] == info["waypoint"] - 1
        terms = [info[k] for k, _ in rows if k.startswith("reward_")]
        assert sum(terms) == pytest.approx(reward, abs=1e-12)
        assert info["failure"] == "" and not info["success"]
        assert (info["wall_clearance"] == math.inf) is (make is PathFollowingEnv)
    env.close()


def test_the_swim_info_keys_are_what_the_env_returns() -> None:
    """The Swim docstring lists its info keys in a sentence: the same keys, in order."""
    text = (SwimEnv.__doc__ or "").split("``info`` holds", 1)[1].split("\n\n", 1)[0]
    keys = re.findall(r"``(\w+)``", text)
    env = gym.make("flagellum/Swim-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.ones(2, dtype=np.float32))
    assert keys == list(info)
    head = env.unwrapped.link_poses()[-1]
    assert (info["x_position"], info["y_position"]) == pytest.approx(tuple(head[1:]), abs=1e-12)
    env.close()
