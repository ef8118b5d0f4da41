"""The benchmark's suites, seeds, baselines in every action mode and the runner."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import flagellum.envs  # noqa: F401
from flagellum.benchmark import baselines as bl
from flagellum.benchmark import paired, suites
from flagellum.benchmark.metrics import summarize, wilson_interval
from flagellum.benchmark.runner import RandomPolicy, run_policy
from flagellum.envs.baseline import HeadingLOSPolicy, LOSPolicy
from flagellum.envs.path import INFO_KEYS, PATH_DEFAULTS

# The path-task contract the suites are written against (ENVS/BENCHMARK.md): the generator's
# turn bounds in degrees, the uniform current, info["energy"]. The env ships them, so a
# missing one is a defect: it fails here (it used to skip the tests that need it).


def test_env_has_the_benchmark_contract():
    assert "min_turn_deg" in PATH_DEFAULTS["path"] and "max_turn_deg" in PATH_DEFAULTS["path"]
    assert "current" in PATH_DEFAULTS
    assert "energy" in INFO_KEYS


PATH_ID = "flagellum/PathFollowing-v1"
VESSEL_ID = "flagellum/VesselNavigation-v1"
MODES = ("waveform", "heading", "joint", "torque")
SHIPPED = (
    "still",
    "sharp",
    "current",
    "vessel",
    "vessel-upstream",
    "vessel-upstream-hard",
    "carotid",
    "upstream-frontier",
)


def test_every_spec_suite_is_shipped():
    assert set(SHIPPED) <= set(suites.suite_names())


@pytest.mark.parametrize(
    "name",
    SHIPPED,
)
def test_suite_loads_builds_and_uses_evaluation_seeds(name):
    s = suites.load_suite(name)  # builds its env(s): a bad keyword fails here
    cases = s.points() if isinstance(s, suites.Frontier) else [s]
    for case in cases:
        seeds = list(case.eval_seeds)
        assert seeds[0] == 10_000 and len(seeds) == case.n_eval
        assert case.n_eval >= (20 if isinstance(s, suites.Frontier) else 50)
        with pytest.raises(ValueError, match="evaluation seeds"):
            suites.check_training_seeds(seeds[:1])
    env = cases[0].make_env()
    dt = float(env.unwrapped.task_config["control_dt"])
    assert env.spec.max_episode_steps * dt == pytest.approx(cases[0].time_limit, abs=dt)
    env.close()


def test_suite_settings_reach_the_env():
    sharp = suites.load_suite("sharp")
    env = sharp.make_env()
    env.reset(seed=10_000)
    wps = env.unwrapped.waypoints
    assert len(wps) == 6  # 5 segments
    seg = np.diff(wps, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    assert np.all(lengths >= 0.4 - 1e-9) and np.all(lengths <= 0.8 + 1e-9)
    ang = np.degrees(np.abs(np.diff(np.unwrap(np.arctan2(seg[:, 1], seg[:, 0])))))
    assert np.all(ang >= 45 - 1e-6) and np.all(ang <= 90 + 1e-6)
    up = suites.load_suite("vessel-upstream-hard").make_env()
    cfg = up.unwrapped.task_config["vessel"]
    assert cfg["direction"] == "upstream" and cfg["flow_scale"] == 0.05
    frontier = suites.load_suite("upstream-frontier")
    pts = frontier.points()
    assert [p.kwargs()["vessel"]["flow_scale"] for p in pts] == list(frontier.values)
    assert frontier.values[0] == 0.01 and frontier.values[-1] == pytest.approx(0.12)


def test_training_seeds_below_evaluation_seeds():
    suites.check_training_seeds(range(9_990, 10_000))
    for bad in ([10_000], [5, 12_345]):
        with pytest.raises(ValueError, match="< 10000"):
            suites.check_training_seeds(bad)
    s = suites.Suite("t", "", PATH_ID, 5.0, 50)
    with pytest.raises(ValueError, match="tuning seeds"):
        bl.tune(s, "waveform", seeds=[9_999, 10_000])


RAW = {
    "name": "t",
    "env_id": PATH_ID,
    "time_limit": 100.0,
    "n_eval": 50,
    "path": {"n_segments": 2},
}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"n_evals": 50}, "n_evals"),
        ({"n_eval": 10}, "n_eval"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"env_id": "CartPole-v1"}, "env_id"),
        ({"env_kwargs": {"max_episode_steps": 10}}, "env_kwargs.max_episode_steps"),
        ({"env_kwargs": {"path": {}}}, "env_kwargs.path"),
        ({"sweep": "vessel.flow_scale"}, "sweep"),
        ({"kind": "frontier", "n_eval": 20, "sweep": "x", "values": [2, 1]}, "values"),
        ({"env_kwargs": {"cooridor": 1.0}}, "cooridor"),
    ],
)
def test_bad_suites_name_the_field(change, field):
    with pytest.raises(ValueError, match=field):
        suites.validate({**copy.deepcopy(RAW), **change})


def test_unknown_suite_lists_the_known_ones():
    with pytest.raises(ValueError, match="sharp"):
        suites.load_suite("no-such-suite")


def _short(env_id=PATH_ID, **kw):
    return suites.Suite("short", "", env_id, 3.0, 50, env_kwargs=kw)


def test_los_policy_reads_the_env():
    env = gym.make(
        PATH_ID,
        control_dt=0.25,
        phi_max=0.6,
        lookahead=0.5,
        speed={"v_ref": 0.04, "kp": 7.0},
        robot_overrides={"body.n_links": 9},
    )
    p = LOSPolicy(env)
    assert p.body_length == pytest.approx(0.9) and p.control_dt == 0.25
    assert p.phi_max == 0.6 and p.lookahead == 0.5 and p.window == 8  # 2 s beat / 0.25 s
    assert (p.v_ref, p.kp, p.ki) == (0.04, 7.0, 4.0)
    t = LOSPolicy.thesis(env)
    assert t.k_ph == pytest.approx(1.8) and t.v_ref == 0.025
    obs, _ = env.reset(seed=0)
    a, _ = p.predict(obs)
    assert a.shape == (2,) and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="heading"):
        LOSPolicy(gym.make(PATH_ID, action_mode="heading"))
    with pytest.raises(ValueError, match="waveform"):
        HeadingLOSPolicy(gym.make(PATH_ID))


def test_own_lookahead_rebuilds_the_env_los_angle():
    """With a look-ahead of its own equal (to 1e-9) to the env's, the policy rebuilds the LOS
    error from e_w and theta_bar - beta: it must agree with the env's observation 4, 5."""
    env = gym.make(PATH_ID)
    env_los = LOSPolicy(env, speed=False)
    own = LOSPolicy(env, speed=False, lookahead=0.3 + 1e-9)
    assert own._own_lookahead and not env_los._own_lookahead
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    errs = []
    for _ in range(12):
        obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        errs.append((env_los.heading_error(obs[None])[0], own.heading_error(obs[None])[0]))
    errs = np.array(errs)
    assert np.ptp(errs[:, 0]) > 0.05  # the heading error moved
    np.testing.assert_allclose(errs[:, 1], errs[:, 0], atol=2e-4)  # float32 observations


@pytest.mark.parametrize("mode", MODES)
def test_baselines_fit_every_mode_and_run(mode):
    specs = bl.baselines(
        "short", mode, tuned={"short/heading": {"k_ph_per_L": 3.0, "lookahead": 0.5, "v_ref": 0.03}}
    )
    names = [s.name for s in specs]
    if mode == "waveform":
        assert names == ["los-thesis", "random"]
    elif mode == "heading":
        assert names == ["los-thesis", "los-tuned", "random"]
    else:
        assert names == ["random"]
    extra = {"control_dt": 0.1} if mode in ("joint", "torque") else {}
    s = _short(**extra)
    for spec in specs:
        eps = bl.run_spec(spec, s, seeds=[3, 4])
        assert [e.seed for e in eps] == [3, 4]
        assert all(e.decisions == round(3.0 / (extra.get("control_dt", 0.5))) for e in eps)
        assert all(np.isfinite(e.energy) and e.energy >= 0 for e in eps)


def test_heading_tuned_gains_reach_the_env():
    spec = bl.los_spec("los-tuned", "heading", 3.0, 0.5, 0.03)
    ov = bl.resolve(_short(), spec)
    env = _short().make_env(**ov)
    cfg = env.unwrapped.task_config
    assert cfg["action_mode"] == "heading" and cfg["lookahead"] == 0.5
    assert cfg["k_ph"] == pytest.approx(3.0 * 0.7) and cfg["speed"]["v_ref"] == 0.03
    assert cfg["speed"]["enabled"]  # the rest of the speed table kept


def test_runner_batch_equals_single_env_loop():
    """The runner's batched episodes equal a plain single-env loop on the same seeds."""
    s = suites.Suite("t", "", PATH_ID, 20.0, 50)
    eps = run_policy(lambda env: LOSPolicy(env), s, seeds=[7, 8, 9], batch=2)
    env = s.make_env()
    for e in eps:
        pol = LOSPolicy(env)
        obs, info = env.reset(seed=e.seed)
        ret, n, energy, state, start = 0.0, 0, 0.0, None, np.ones(1, dtype=bool)
        while True:
            a, state = pol.predict(obs[None], state, start)
            start[:] = False
            obs, r, term, trunc, info = env.step(a[0])
            ret, n, energy = ret + r, n + 1, energy + info["energy"]
            if term or trunc:
                break
        assert (n, bool(info["success"])) == (e.decisions, e.success)
        assert ret == pytest.approx(e.ret, rel=1e-6) and energy == pytest.approx(e.energy, rel=1e-6)
        np.testing.assert_allclose(env.unwrapped.waypoints, e.waypoints)


class ConstantPolicy:
    """The same action for every robot whatever it observes (SB3's ``predict``)."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile(self.action, (len(obs), 1)), state


def _runs(episodes):
    return paired.Runs.from_records(
        [
            {"training_seed": 0, "path_seed": e.seed, **{k: getattr(e, k) for k in KEYS}}
            for e in episodes
        ]
    )


KEYS = ("success", "time", "energy")


def test_metrics_and_verdict_tell_los_from_constant_policies():
    """The benchmark's numbers respond to the policy. On the same 8 paths (2 segments of
    0.5-1 m turning by 25-45 deg): the benchmark's LOS (the thesis gains) finishes every one; the straight gait LOS starts from
    (alpha_w 0.5, phi_t 0), held without feedback, misses the turns on most and swims farther
    off the path; joints held straight never move: no waypoint, no energy, the time limit
    charged as its time. The paired rule says LOS beats doing nothing (and not the reverse)."""
    path = {"n_segments": 2, "min_length": 0.5, "max_length": 1.0}
    s = suites.Suite("short", "", PATH_ID, 100.0, 50, path={**path, "min_turn_deg": 25.0})
    seeds = list(range(8))
    (spec,) = [b for b in bl.baselines("short", "waveform") if b.name == "los-thesis"]
    los = bl.run_spec(spec, s, seeds=seeds)  # the benchmark's own LOS row
    straight = run_policy(ConstantPolicy([0.0, 0.0]), s, seeds=seeds)
    still = run_policy(
        ConstantPolicy([0.0] * 6), s, seeds=seeds, overrides={"action_mode": "joint"}
    )
    for a, b, c in zip(los, straight, still, strict=True):  # the same paths for all three
        np.testing.assert_array_equal(a.waypoints, b.waypoints)
        np.testing.assert_array_equal(a.waypoints, c.waypoints)
    sums = {
        name: summarize(name, "short", eps)
        for name, eps in (("los", los), ("straight", straight), ("still", still))
    }
    assert sums["los"].successes == 8
    assert 0 < sums["straight"].successes <= 4
    assert sums["still"].successes == 0
    # (measured: 0.082 m against 0.136 m)
    assert sums["los"].mean_abs_cross_track < 0.75 * sums["straight"].mean_abs_cross_track
    # (straight's corridor penalties put its mean return below still's 0)
    assert sums["los"].mean_return > max(sums["straight"].mean_return, 0.0)
    assert sums["still"].mean_return == 0.0
    for e in los:
        assert e.end == "success" and e.waypoints_reached == e.n_waypoints == 2
        assert 0 < e.time < s.time_limit and e.energy > 0.05
    for e in still:
        assert e.end == "time limit" and e.waypoints_reached == 0 and e.decisions == 200
        assert e.time == s.time_limit and e.energy == pytest.approx(0.0, abs=1e-12)
    assert {e.end for e in straight} == {"success", "corridor"}
    verdict = paired.compare(_runs(los), _runs(still))
    assert verdict.outcome == "beats" and verdict.success == (1.0, 0.0), verdict
    assert paired.compare(_runs(still), _runs(los)).outcome == "loses"


def test_random_policy_is_seeded():
    a = RandomPolicy(2, 5).predict(np.zeros((3, 28)))[0]
    b = RandomPolicy(2, 5).predict(np.zeros((3, 28)))[0]
    assert a.shape == (3, 2) and np.array_equal(a, b)


def test_frontier_curves_and_navigable_flow():
    """A two-point sweep through the frontier runner: a corridor so narrow that every
    episode leaves it, then a wide one where the 0.15 m path is finished; navigable value
    interpolated between them at 50 % success."""
    from flagellum.benchmark import bench

    path = {"n_segments": 1, "min_length": 0.15, "max_length": 0.15}
    base = suites.Suite("f", "", PATH_ID, 20.0, 20, path=path)
    fr = suites.Frontier("f", "", base, "corridor", (0.001, 5.0))
    res = bench.run_frontier(fr, [], modes=("waveform",), episodes=3, reps=50)
    (label,) = res.curves()
    xs, ys, cis = res.curves()[label]
    assert label == "los-thesis (waveform)" and xs == [0.001, 5.0]
    ends = [[e.end for e in pt.results[0].all_episodes()] for pt in res.points]
    assert ends == [["corridor"] * 3, ["success"] * 3]
    assert ys == [0.0, 1.0] and cis[1] == wilson_interval(3, 3)
    # Rising curve: success >= 50 % at the top value.
    assert res.navigable()[label] == 5.0
    # The table comes from the records, with the navigable flow's bootstrap interval
    # (degenerate here: every episode of each point ends the same way).
    assert "| f | ideal | los-thesis | waveform | 0% | 100% | 5.000 [5.000, 5.000] (>= top) |" in (
        res.table()
    )
