"""The planner bound (``flagellum.benchmark.planner``): CEM on a known optimum, budgets,
planning leaves the real env untouched, and the planner on a straight path."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from flagellum.benchmark.planner import (
    Planner,
    PlannerBudget,
    PlannerPolicy,
    car_excess,
    cem_maximize,
    planner_spec,
    run_planner,
)
from flagellum.benchmark.suites import Suite
from named_errors import raises_named

STRAIGHT = [[0.0, 0.0], [0.25, 0.0]]


def _suite(waypoints, time_limit=60.0) -> Suite:
    return Suite(
        name="straight",
        description="a straight 2-waypoint path",
        env_id="flagellum/PathFollowing-v1",
        time_limit=time_limit,
        n_eval=50,
        path={"waypoints": waypoints},
        env_kwargs={"reset_noise_scale": 0.0},
    )


@pytest.mark.parametrize(
    ("field", "kw"),
    [
        ("samples", {"samples": 1}),
        ("horizon", {"horizon": 0}),
        ("iterations", {"iterations": 0}),
        ("elites", {"elites": 0}),
        ("elites", {"samples": 4, "elites": 5}),
        ("samples", {"samples": 2.5}),
        ("sigma", {"sigma": 0.0}),
        ("sigma", {"sigma": 0.1, "sigma_min": 0.2}),
        ("turn_radius", {"turn_radius": -1.0}),
        ("replan", {"horizon": 3, "replan": 4}),
        ("replan", {"replan": 0}),
        ("primitives", {"primitives": 1}),
        ("sigma", {"sigma": float("nan")}),
    ],
)
def test_budget_is_validated(field, kw):
    with raises_named(field):
        PlannerBudget(**kw)


def test_budget_counts_env_decisions():
    b = PlannerBudget(samples=5, horizon=7, iterations=3, elites=2, replan=2)
    assert b.env_decisions == 105
    spec = planner_spec(b)
    assert spec["env_decisions_per_plan"] == 105
    assert spec["env_decisions_per_decision"] == 52.5
    assert (spec["samples"], spec["horizon"], spec["iterations"]) == (5, 7, 3)


def test_cem_finds_a_known_optimum():
    """A 1-D concave objective with its maximum at 0.37 (not at a sample of the start)."""
    b = PlannerBudget(
        samples=32, horizon=1, iterations=12, elites=6, sigma=0.5, sigma_min=0.0, replan=1
    )
    rng = np.random.default_rng(3)
    best, value, mean = cem_maximize(lambda x: -((x[:, 0] - 0.37) ** 2), np.zeros(1), b, rng)
    assert abs(best[0] - 0.37) < 1e-3
    assert abs(mean[0] - 0.37) < 1e-2
    assert value == pytest.approx(-((best[0] - 0.37) ** 2))


def test_cem_respects_the_box_and_keeps_the_best():
    """The optimum outside the box: CEM ends on its edge; the best value never decreases
    with more iterations from the same seed."""
    obj = lambda x: x[:, 0] + x[:, 1]  # noqa: E731
    values = []
    for it in (1, 3, 6):
        b = PlannerBudget(samples=16, horizon=1, iterations=it, elites=4, replan=1)
        best, v, _ = cem_maximize(obj, np.zeros(2), b, np.random.default_rng(0))
        assert np.all(np.abs(best) <= 1.0)
        values.append(v)
    assert values == sorted(values)
    assert values[-1] > 1.8 > values[0]


def test_planning_leaves_the_real_env_unchanged():
    suite = _suite(STRAIGHT)
    env = suite.make_env()
    env.reset(seed=1)
    for _ in range(3):
        env.step(np.array([0.0, 0.2], np.float32))
    native = env.unwrapped._env
    before = native.get_state()
    planner = Planner(env, PlannerBudget(samples=4, horizon=3, iterations=2, elites=2, replan=1))
    action = planner.act(env)
    assert native.get_state() == before
    # The chosen action from here gives what a copy from the saved state gives.
    obs, *_ = env.step(action)
    from flagellum import _core

    copy = _core.PathEnv.from_state(before)
    obs_copy = copy.step(action)[0]
    np.testing.assert_array_equal(obs, obs_copy)
    assert planner.stats["env_decisions"] == 4 * 3 * 2


def test_rollout_returns_works_before_any_act():
    # rollout_returns is public, but only act() set the path its terminal term reads: called
    # first it raised AttributeError (found by mypy). It takes the path from `state` now.
    suite = _suite(STRAIGHT)
    env = suite.make_env()
    env.reset(seed=1)
    budget = PlannerBudget(samples=3, horizon=2, iterations=1, elites=1, replan=1)
    planner = Planner(env, budget)
    seqs = np.zeros((3, budget.horizon, planner.action_dim))
    returns = planner.rollout_returns(env.unwrapped._env.get_state(), seqs)
    assert returns.shape == (3,) and np.all(np.isfinite(returns))
    np.testing.assert_array_equal(planner.waypoints, env.unwrapped.waypoints)


def test_planner_follows_a_straight_path_symmetrically():
    """On a straight 2-waypoint path from the axis, heading along it, the task is mirror
    symmetric: the planner succeeds and its mean turning command is near 0 (phi_t at
    full turn is +-1), far from the saturated turn either way."""
    suite = _suite(STRAIGHT)
    budget = PlannerBudget(samples=8, horizon=6, iterations=1, elites=2)
    env = suite.make_env()
    env.reset(seed=0)
    planner = Planner(env, budget)
    phis = []
    for _ in range(suite.max_episode_steps()):
        a = planner.act(env)
        phis.append(float(a[1]))
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["success"]
    assert abs(np.mean(phis)) < 0.25
    # run_planner gives the same episode as EpisodeMetrics (deterministic physics).
    costs = []
    (m,) = run_planner(suite, [0], budget, on_episode=lambda m, c: costs.append(c))
    assert m.success and m.decisions == len(phis)
    # One plan every `replan` decisions, each of at most samples x horizon x iterations.
    assert costs[0]["plans"] == -(-m.decisions // budget.replan)
    assert costs[0]["env_decisions"] <= costs[0]["plans"] * budget.env_decisions


def test_policy_protocol_needs_bound_envs():
    suite = _suite(STRAIGHT)
    envs = [suite.make_env(), suite.make_env()]
    obs = np.stack([e.reset(seed=i)[0] for i, e in enumerate(envs)])
    budget = PlannerBudget(samples=3, horizon=2, iterations=1, elites=1, replan=1)
    pol = PlannerPolicy(budget).bind(envs)
    actions, state = pol.predict(obs, None, np.ones(2, bool), deterministic=True)
    assert actions.shape == (2, 2) and state is None
    with raises_named("obs"):
        pol.predict(obs[:1])
    with raises_named("env"):
        Planner(object())


@pytest.mark.parametrize(("radius", "d"), [(0.92, 0.2), (0.92, 0.05), (1.3, 0.5), (2.0, 1.0)])
def test_car_term_matches_the_single_turn_geometry(radius, d):
    """On the axis, heading along the first leg, d before a 90 deg left turn (half-plane
    switching): the best straight-then-turn manoeuvre turns at once and swings radius - d
    past the new leg's line after the switch (charged beyond the 0.5 m corridor); with
    room to spare (1 m of leg, a small radius) it costs nothing."""
    w = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    one = np.array([1.0 - d]), np.array([0.0]), np.array([0.0]), np.array([0])
    got = car_excess(*one, w, radius, 0.5, 0.1, ds=0.002)[0]
    assert got == pytest.approx(max(radius - d - 0.5, 0.0), abs=5e-3)
    assert car_excess(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1, int), w, 0.5, 0.5, 0.1)[
        0
    ] == pytest.approx(0.0)


def test_docs_tables_are_generated_from_the_data():
    """docs/planner.md holds exactly what docs/scripts/planner_table.py makes of each
    committed data file, between that file's markers."""
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location(
        "planner_table", root / "docs" / "scripts" / "planner_table.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    page = (root / "docs" / "planner.md").read_text()
    for name, path in mod.BLOCKS.items():
        start, end = mod.markers(name)
        block = page[page.index(start) + len(start) : page.index(end)]
        text = mod.tables(json.loads(path.read_text()), mod.feasibility_verdicts())
        assert block == "\n" + text + "\n", name
