"""Property tests (issue 12, hypothesis): over robot configs, env keyword arguments,
actions, gait tables and CVS parameters, every case ends in finite results or a
``ValueError``/``RuntimeError`` naming the field, never a panic, a hang or a silent NaN.

The budget is bounded (``max_examples`` per property, no deadline, derandomized so a
failure reproduces) so the file adds a few tens of seconds to ``make test``.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import flagellum.envs  # noqa: F401  (registers the ids)
from flagellum import Robot, cardio

SETTINGS = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)

#: Error messages name a field in backquotes (``invalid config field `body.length`: ...``).
NAMED = re.compile(r"`[^`]+`")


def wild(lo: float, hi: float) -> st.SearchStrategy:
    """Often ordinary values, sometimes zero, negative, huge, tiny, NaN, inf, numpy
    scalars, or values of the wrong type."""
    return st.one_of(
        st.floats(lo, hi),
        st.floats(lo, hi).map(np.float64),
        st.floats(lo, hi).map(np.float32),
        st.sampled_from(
            [0.0, -1.0, 1e19, 1e300, 1e-300, float("nan"), float("inf"), -float("inf")]
        ),
        st.sampled_from(["0.1", None, [0.1], {"a": 1}, True]),
    )


def named_failure(e: Exception) -> None:
    msg = str(e)
    assert NAMED.search(msg) or isinstance(e, RuntimeError), msg
    assert len(msg) < 600, msg


def finite_tree(x: object) -> bool:
    if isinstance(x, dict):
        return all(finite_tree(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(finite_tree(v) for v in x)
    if isinstance(x, (float, np.floating, np.ndarray)):
        return bool(np.all(np.isfinite(x)))
    return True


@SETTINGS
@given(
    n_links=st.one_of(st.integers(2, 6), st.sampled_from([0, 1, -3, 10**9]), st.just(np.int64(4))),
    length=wild(0.01, 0.2),
    radius=wild(0.001, 0.02),
    amplitude=wild(0.001, 0.1),
    frequency=wild(0.5, 3.0),
)
def test_robot_configs_swim_finite_or_fail_named(n_links, length, radius, amplitude, frequency):
    overrides = {
        "body.n_links": n_links,
        "body.length": length,
        "body.radius": radius,
        "waveform.amplitude": amplitude,
        "waveform.frequency": frequency,
    }
    try:
        r = Robot("six_link", overrides)
        res = r.swim(periods=0.6, transient_periods=0.0, samples_per_period=10)
    except (ValueError, RuntimeError) as e:
        named_failure(e)
        return
    assert finite_tree(res.summary)
    assert finite_tree(res.trajectory)


@SETTINGS
@given(
    kwargs=st.fixed_dictionaries(
        {},
        optional={
            "control_dt": wild(0.01, 0.2),
            "frame_skip": st.one_of(st.integers(1, 8), st.sampled_from([0, -1, 10**7, 2.5])),
            "max_torque": wild(1e-4, 1e-2),
            "joint_limit": wild(0.1, 2.0),
            "ctrl_cost_weight": wild(0.0, 1.0),
            "reset_noise_scale": wild(0.0, 0.5),
        },
    ),
    actions=st.lists(
        st.lists(
            st.one_of(st.floats(-1, 1), st.sampled_from([float("nan"), float("inf"), 1e30, -1e30])),
            min_size=2,
            max_size=2,
        ),
        min_size=1,
        max_size=6,
    ),
)
def test_swim_kwargs_and_actions_finite_or_fail_named(kwargs, actions):
    try:
        env = gym.make("flagellum/Swim-v0", **kwargs)
    except (ValueError, RuntimeError) as e:
        named_failure(e)
        return
    try:
        obs, _ = env.reset(seed=0)
        assert np.all(np.isfinite(obs))
        for a in actions:
            a = np.asarray(a, dtype=np.float32)
            try:
                obs, reward, term, trunc, _ = env.step(a)
            except ValueError as e:
                named_failure(e)
                assert not np.all(np.isfinite(a))
                continue
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            if term or trunc:
                env.reset()
    finally:
        env.close()


@settings(SETTINGS, max_examples=12)
@given(
    task=st.sampled_from(["flagellum/PathFollowing-v1", "flagellum/VesselNavigation-v1"]),
    mode=st.sampled_from(["waveform", "heading", "joint", "torque"]),
    kwargs=st.fixed_dictionaries(
        {},
        optional={
            "control_dt": wild(0.1, 0.5),
            "corridor": wild(0.5, 5.0),
            "inner_dt": wild(0.01, 0.1),
        },
    ),
    seed=st.integers(0, 2**31),
)
def test_path_task_kwargs_and_actions_finite_or_fail_named(task, mode, kwargs, seed):
    try:
        env = gym.make(task, action_mode=mode, **kwargs)
    except (ValueError, RuntimeError) as e:
        named_failure(e)
        return
    try:
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(2):
            a = rng.uniform(-3, 3, env.action_space.shape).astype(np.float32)
            obs, reward, terminated, truncated, _ = env.step(a)
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            if terminated or truncated:
                break
    finally:
        env.close()


@SETTINGS
@given(
    shape=st.sampled_from([(4, 2), (2, 4), (8,), (4,), (4, 2, 1), (), (0, 2)]),
    dtype=st.sampled_from(["float32", "float64", "int64", "bool", "complex64", "object", "U3"]),
)
def test_vector_actions_only_n_by_d_real(swim_vec, shape, dtype):
    v = swim_vec
    a = np.zeros(shape, dtype=dtype)
    ok = shape == (4, 2) and dtype in ("float32", "float64", "int64")
    if ok:
        obs, reward, *_ = v.step(a)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
    else:
        with pytest.raises(ValueError, match="`actions`"):
            v.step(a)


@SETTINGS
@given(
    times=st.lists(wild(0.0, 2.0), min_size=1, max_size=8),
    angle=st.one_of(st.floats(-1.0, 1.0), st.sampled_from([1e6, float("nan"), float("inf")])),
    period=st.one_of(st.none(), wild(0.5, 5.0)),
)
def test_gait_tables_swim_finite_or_fail_named(times, angle, period):
    r = Robot("purcell")
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            angles = np.outer(np.sin(np.arange(len(times))), [1.0, -1.0]) * np.float64(angle)
        g = r.gait(times, angles, period)
        res = r.swim(g, periods=1.2, transient_periods=0.2, samples_per_period=10)
    except (ValueError, RuntimeError) as e:
        named_failure(e)
        return
    assert finite_tree(res.summary)


@settings(SETTINGS, max_examples=20)
@given(
    params=st.fixed_dictionaries(
        {},
        optional={
            "R_S": wild(0.5, 2.0),
            "C_S": wild(0.5, 2.0),
            "v0": wild(0.0, 40.0),
            "hr": wild(50.0, 150.0),
            "e_max": wild(1.0, 3.0),
            "initial.lvv": wild(80.0, 200.0),
        },
    )
)
def test_cvs_params_settle_finite_or_fail_named(params):
    try:
        b = cardio.settled_beat(params, beats=2)
    except (ValueError, RuntimeError) as e:
        named_failure(e)
        return
    assert finite_tree(b.indices)
    for name in ("lvp", "ap", "aop", "lvv"):
        assert np.all(b.waveforms[name] > -0.5), name
