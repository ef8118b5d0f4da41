"""Property tests (issue 12, hypothesis): over robot configs, env keyword arguments,
actions, gait tables and CVS parameters, every case ends in finite results or a
``ValueError``/``RuntimeError`` naming the field, never a panic, a hang or a silent NaN.

Only the documented failures count as such: a ``ValueError`` whose message starts with
``invalid config field `X```/``invalid input `X``` for a field ``X`` the property varied and
says what was expected or what it got, or a ``RuntimeError`` that is a ``numerical failure:``
(``rust-env/flagellum-core/src/error.rs``). Half of each property's examples draw ordinary
values only (the other half the wild ones), and each property counts the examples that reach
its finite-results branch: ``test_every_property_reaches_its_finite_branch`` fails if too few
did, so a property that only ever exercised its error path cannot pass unnoticed.

The budget is bounded (``max_examples`` per property, no deadline, derandomized so a
failure reproduces and the counts are the same every run) so the file adds a few tens of
seconds to ``make test``.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Callable, Collection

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

#: The documented ValueError messages: the kind, the field in backquotes, then the reason.
NAMED = re.compile(r"^invalid (?:config field|input) `([^`]+)`: (.+)$", re.S)
#: The reason says what is allowed or what it got.
REASON = re.compile(r"\b(?:got|expected|need|must|not finite)\b")
#: The documented RuntimeError: a numerical failure, saying what failed.
NUMERICAL = re.compile(r"^numerical failure: \S")

#: Per property: the examples run and those that reached the finite-results branch.
EXAMPLES: Counter[str] = Counter()
FINITE: Counter[str] = Counter()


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


def ordinary_or_wild(
    ordinary: dict[str, st.SearchStrategy], odd: dict[str, st.SearchStrategy]
) -> st.SearchStrategy:
    """Keyword dicts: half of them every key drawn from ``ordinary`` (so the finite
    branch is reached), half each key optionally drawn from ``odd``."""
    return st.one_of(st.fixed_dictionaries(ordinary), st.fixed_dictionaries({}, optional=odd))


def named_failure(e: Exception, fields: Collection[str]) -> None:
    """``e`` is one of the documented failures, naming one of ``fields`` (a field
    ending in ``.`` or ``[`` stands for the fields under it; case-insensitive: the CVS
    model's thesis symbols, ``R_S``, are aliases of the fields its messages name, ``r_s``)."""
    msg = str(e)
    assert len(msg) < 600, msg
    if isinstance(e, RuntimeError) and not isinstance(e, ValueError):
        assert NUMERICAL.match(msg), f"undocumented RuntimeError: {msg}"
        return
    m = NAMED.match(msg)
    assert m, f"no field named: {msg}"
    field, reason = m.groups()
    field = field.lower()
    assert any(
        field == f.lower() or (f[-1] in ".[" and field.startswith(f.lower())) for f in fields
    ), f"`{field}` is not one of {sorted(fields)}: {msg}"
    assert REASON.search(reason), f"no limit or value stated: {msg}"


def count(name: str, finite: bool) -> None:
    EXAMPLES[name] += 1
    FINITE[name] += finite


def finite_tree(x: object) -> bool:
    if isinstance(x, dict):
        return all(finite_tree(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(finite_tree(v) for v in x)
    if isinstance(x, (float, np.floating, np.ndarray)):
        return bool(np.all(np.isfinite(x)))
    return True


ROBOT_FIELDS = {
    "body.n_links": st.integers(2, 6),
    "body.length": st.floats(0.01, 0.2),
    "body.radius": st.floats(0.001, 0.02),
    "waveform.amplitude": st.floats(0.001, 0.1),
    "waveform.frequency": st.floats(0.5, 3.0),
}


@SETTINGS
@given(
    overrides=ordinary_or_wild(
        ROBOT_FIELDS,
        {
            "body.n_links": st.one_of(
                st.integers(2, 6), st.sampled_from([0, 1, -3, 10**9]), st.just(np.int64(4))
            ),
            "body.length": wild(0.01, 0.2),
            "body.radius": wild(0.001, 0.02),
            "waveform.amplitude": wild(0.001, 0.1),
            "waveform.frequency": wild(0.5, 3.0),
        },
    )
)
def test_robot_configs_swim_finite_or_fail_named(overrides):
    try:
        r = Robot("six_link", overrides)
        res = r.swim(periods=0.6, transient_periods=0.0, samples_per_period=10)
    except (ValueError, RuntimeError) as e:
        # body.c_par: links too stubby for the slender-rod drag default, which names the
        # field to give instead (a consequence of body.length / body.radius).
        named_failure(e, {*ROBOT_FIELDS, "body.c_par"})
        count("robot", False)
        return
    assert finite_tree(res.summary)
    assert finite_tree(res.trajectory)
    count("robot", True)


SWIM_KWARGS = {
    "control_dt": wild(0.01, 0.2),
    "frame_skip": st.one_of(st.integers(1, 8), st.sampled_from([0, -1, 10**7, 2.5])),
    "max_torque": wild(1e-4, 1e-2),
    "joint_limit": wild(0.1, 2.0),
    "ctrl_cost_weight": wild(0.0, 1.0),
    "reset_noise_scale": wild(0.0, 0.5),
}


@SETTINGS
@given(
    kwargs=ordinary_or_wild(
        {
            "control_dt": st.floats(0.01, 0.2),
            "frame_skip": st.integers(1, 8),
            "max_torque": st.floats(1e-4, 1e-2),
            "joint_limit": st.floats(0.1, 2.0),
        },
        SWIM_KWARGS,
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
        named_failure(e, SWIM_KWARGS)
        count("swim", False)
        return
    stepped = False
    try:
        obs, _ = env.reset(seed=0)
        assert np.all(np.isfinite(obs))
        for a in actions:
            a = np.asarray(a, dtype=np.float32)
            try:
                obs, reward, term, trunc, _ = env.step(a)
            except ValueError as e:
                named_failure(e, {"action"})
                assert not np.all(np.isfinite(a))
                continue
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            stepped = True
            if term or trunc:
                env.reset()
    finally:
        env.close()
    count("swim", stepped)


PATH_KWARGS = {
    "control_dt": wild(0.1, 0.5),
    "corridor": wild(0.5, 5.0),
    "inner_dt": wild(0.01, 0.1),
}


@settings(SETTINGS, max_examples=12)
@given(
    task=st.sampled_from(["flagellum/PathFollowing-v1", "flagellum/VesselNavigation-v1"]),
    mode=st.sampled_from(["waveform", "heading", "joint", "torque"]),
    kwargs=ordinary_or_wild(
        {
            "control_dt": st.floats(0.1, 0.5),
            "corridor": st.floats(0.5, 5.0),
            "inner_dt": st.floats(0.01, 0.1),
        },
        PATH_KWARGS,
    ),
    seed=st.integers(0, 2**31),
)
def test_path_task_kwargs_and_actions_finite_or_fail_named(task, mode, kwargs, seed):
    try:
        env = gym.make(task, action_mode=mode, **kwargs)
    except (ValueError, RuntimeError) as e:
        named_failure(e, PATH_KWARGS)
        count("path", False)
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
    count("path", True)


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


#: Ordinary gait tables: 3-8 increasing sample times at least 10 ms apart in [0, 2] s.
ORDINARY_TIMES = st.lists(st.integers(0, 200), min_size=3, max_size=8, unique=True).map(
    lambda ts: [t / 100 for t in sorted(ts)]
)


@SETTINGS
@given(
    table=st.one_of(
        st.tuples(ORDINARY_TIMES, st.floats(-1.0, 1.0), st.none()),
        st.tuples(
            st.lists(wild(0.0, 2.0), min_size=1, max_size=8),
            st.one_of(st.floats(-1.0, 1.0), st.sampled_from([1e6, float("nan"), float("inf")])),
            st.one_of(st.none(), wild(0.5, 5.0)),
        ),
    )
)
def test_gait_tables_swim_finite_or_fail_named(table):
    times, angle, period = table
    r = Robot("purcell")
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            angles = np.outer(np.sin(np.arange(len(times))), [1.0, -1.0]) * np.float64(angle)
        g = r.gait(times, angles, period)
        res = r.swim(g, periods=1.2, transient_periods=0.2, samples_per_period=10)
    except (ValueError, RuntimeError) as e:
        named_failure(e, {"gait."})
        count("gait", False)
        return
    assert finite_tree(res.summary)
    count("gait", True)


CVS_PARAMS = {
    "R_S": wild(0.5, 2.0),
    "C_S": wild(0.5, 2.0),
    "v0": wild(0.0, 40.0),
    "hr": wild(50.0, 150.0),
    "e_max": wild(1.0, 3.0),
    "initial.lvv": wild(80.0, 200.0),
}


@settings(SETTINGS, max_examples=20)
@given(
    params=ordinary_or_wild(
        {
            "R_S": st.floats(0.5, 2.0),
            "C_S": st.floats(0.5, 2.0),
            "hr": st.floats(50.0, 150.0),
            "e_max": st.floats(1.0, 3.0),
        },
        CVS_PARAMS,
    )
)
def test_cvs_params_settle_finite_or_fail_named(params):
    try:
        b = cardio.settled_beat(params, beats=2)
    except (ValueError, RuntimeError) as e:
        named_failure(e, CVS_PARAMS)
        count("cvs", False)
        return
    assert finite_tree(b.indices)
    for name in ("lvp", "ap", "aop", "lvv"):
        assert np.all(b.waveforms[name] > -0.5), name
    count("cvs", True)


#: Each property and the share of its examples that must reach the finite branch.
PROPERTIES: dict[str, tuple[Callable[[], None], float]] = {
    "robot": (test_robot_configs_swim_finite_or_fail_named, 0.3),
    "swim": (test_swim_kwargs_and_actions_finite_or_fail_named, 0.3),
    "path": (test_path_task_kwargs_and_actions_finite_or_fail_named, 0.3),
    "gait": (test_gait_tables_swim_finite_or_fail_named, 0.3),
    "cvs": (test_cvs_params_settle_finite_or_fail_named, 0.3),
}


def test_every_property_reaches_its_finite_branch():
    """Runs after the properties above (file order) and reads their counts; a property
    not run in this session (``-k``) is run here first. Derandomized: the same examples
    every run, so the shares are fixed numbers, not a flaky draw."""
    for name, (prop, share) in PROPERTIES.items():
        if EXAMPLES[name] == 0:
            prop()
        n, hit = EXAMPLES[name], FINITE[name]
        assert n > 0, name
        assert hit >= share * n, f"{name}: {hit} of {n} examples reached the finite branch"
