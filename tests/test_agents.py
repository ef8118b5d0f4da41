"""Agent configs, tiny training runs and the evaluation against the baselines
(flagellum.agents, ``flagellum train`` / ``flagellum evaluate``)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

# Optional: Stable-Baselines3 (and torch) are the `rl` extra: the envs work without them, and
# the RLlib venv (make test-rllib) has no SB3. `make build` installs the extra, so `make test`
# runs this module; elsewhere it skips as a whole, reported by -ra (and it is marked `torch`).
pytest.importorskip("stable_baselines3")
from flagellum import cli, policies
from flagellum.agents import common
from flagellum.agents import evaluate as evaluate_mod
from flagellum.agents import train as train_mod

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.torch

SWIM = {
    "env_id": "flagellum/Swim-v0",
    "algorithm": "PPO",
    "total_timesteps": 256,
    "n_envs": 4,
    "seed": 3,
    "env_kwargs": {"max_episode_steps": 50},
    "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "policy_kwargs": {"net_arch": [16]},
}


def _write(path: Path, cfg: dict) -> Path:
    path.write_text(common.to_toml(cfg) + "\n")
    return path


SHIPPED_CONFIGS = sorted(p.stem for p in (ROOT / "configs" / "agents").glob("*.toml"))


def test_agent_configs_are_shipped():
    # An empty glob would parametrize nothing and pass: the configs are part of the checkout.
    assert len(SHIPPED_CONFIGS) >= 3, SHIPPED_CONFIGS
    assert any("sharp" in n for n in SHIPPED_CONFIGS)


@pytest.mark.parametrize("name", SHIPPED_CONFIGS)
def test_shipped_configs_load(name):
    cfg = common.load_config(ROOT / "configs" / "agents" / f"{name}.toml")
    assert cfg.total_timesteps > 0 and cfg.n_envs >= 1


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"n_env": 4}, "n_env"),
        ({"total_timesteps": 0}, "total_timesteps"),
        ({"n_envs": "4"}, "n_envs"),
        ({"env_id": "Swimmer-v5"}, "env_id"),
        ({"algorithm": "DQN"}, "algorithm"),
        ({"hyperparams": {"n_stepz": 8}}, "hyperparams.n_stepz"),
        ({"hyperparams": {"seed": 8}}, "hyperparams.seed"),
        ({"env_kwargs": {"max_torque": -1.0}}, "max_torque"),
        ({"env_kwargs": {"max_torqe": 1.0}}, "max_torqe"),
    ],
)
def test_config_errors_name_the_field(tmp_path, change, field):
    with pytest.raises(ValueError, match=rf"`?{field}"):
        common.load_config(_write(tmp_path / "c.toml", {**SWIM, **change}))


def test_missing_config_and_bad_toml(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        common.load_config(tmp_path / "nope.toml")
    (tmp_path / "bad.toml").write_text("env_id = \n")
    with pytest.raises(ValueError, match="not valid TOML"):
        common.load_config(tmp_path / "bad.toml")


def test_travelling_wave_policy_counts_per_episode():
    p = policies.TravellingWavePolicy(2, control_dt=0.25, frequency=1.0, phase_lag=np.pi / 2)
    obs = np.zeros((2, 7), np.float32)
    a0, s = p.predict(obs, None, np.array([True, True]))
    a1, s = p.predict(obs, s, np.array([False, True]))
    # t = 0.25 s: sin(pi/2) = 1 on joint 0, sin(0) = 0 on joint 1; a restarted env is at t = 0.
    np.testing.assert_allclose(a1[0], [1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(a1[1], a0[1], atol=0)
    np.testing.assert_allclose(a0[0], [0.0, -1.0], atol=1e-6)


def test_train_writes_model_and_monitor_and_evaluate_is_consistent(tmp_path):
    cfg_path = _write(tmp_path / "config.toml", SWIM)
    assert train_mod.main([str(cfg_path), "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "model.zip").exists()
    with open(tmp_path / "monitor.csv") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    # 4 envs x 64 steps with 50-step episodes: each env finishes exactly one episode.
    assert len(rows) == 4 and all(int(r["l"]) == 50 for r in rows)

    rows, results = evaluate_mod.evaluate(tmp_path, episodes=3, seed=10)
    assert [r.name for r in rows][1:] == ["random", "travelling wave (2 Hz)"]
    assert all(r.episodes == 3 for r in rows)
    assert (tmp_path / "evaluation.png").stat().st_size > 10_000
    length = 0.3  # Purcell's body (3 x 0.1 m)
    for eps in results.values():
        assert [e.seed for e in eps] == [10, 11, 12]
        for e in eps:
            assert e.length == 50
            # Sum of forward rewards = net head progress / (L dt); the rest is the control cost.
            np.testing.assert_allclose(e.ret + e.energy, e.x_speed * e.length / length, rtol=1e-4)
    # Same seeds, same starts, whatever the policy.
    starts = [[e.xy[0] for e in eps] for eps in results.values()]
    np.testing.assert_array_equal(starts[0], starts[1])
    # The open-loop stroke swims forward, faster than random torques.
    wave, rand = rows[2], rows[1]
    assert wave.mean_x_speed > 0 and wave.mean_x_speed > abs(rand.mean_x_speed)
    text = evaluate_mod.table(rows, "flagellum/Swim-v0")
    assert text.count("\n") == 1 + len(rows)


def _path_cfg(**over):
    cfg = {
        "env_id": "flagellum/PathFollowing-v1",
        "algorithm": "PPO",
        "total_timesteps": 32,
        "n_envs": 2,
        "seed": 0,
        "tensorboard": False,
        "hyperparams": {"n_steps": 16, "batch_size": 32, "n_epochs": 1},
        "policy_kwargs": {"net_arch": [8]},
    }
    cfg.update(over)
    return cfg


def test_path_run_writes_resolved_config_monitor_and_best_model(tmp_path, monkeypatch):
    cfg = _path_cfg(
        env_kwargs={"max_episode_steps": 6},
        eval_every=16,
        eval_episodes=2,
        eval_seed=9_000,
        vec_normalize=True,
        tensorboard=True,
    )
    src = _write(tmp_path / "src.toml", cfg)
    out = tmp_path / "run"
    # `flagellum train` from another directory than the checkout (in-process: a subprocess
    # would pay torch's import again).
    monkeypatch.chdir(tmp_path)
    argv = ["train", str(src), "--out", str(out), "--timesteps", "64", "--no-progress"]
    assert cli.main(argv) == 0
    resolved = common.load_config(out / "config.toml")
    assert resolved.total_timesteps == 64  # what ran, not the source's 32
    assert resolved.vec_normalize == {} and resolved.eval_every == 16
    run = json.loads((out / "run.json").read_text())
    assert run["timesteps_done"] >= 64 and run["source_config"].endswith("src.toml")
    with open(out / "monitor.csv") as f:
        header = json.loads(f.readline()[1:])
        rows = list(csv.DictReader(f))
    assert header["env_id"] == "flagellum/PathFollowing-v1"
    assert rows and all(int(r["l"]) == 6 for r in rows) and "success" in rows[0]
    assert (out / "best_model.zip").exists() and (out / "vecnormalize.pkl").exists()
    assert any((out / "tb").rglob("events.out.tfevents.*"))  # tensorboard: the rl extra
    # Evaluation acts through the saved statistics.
    rows, _ = evaluate_mod.evaluate(out, episodes=1, seed=0)
    assert rows[0].episodes == 1


def test_success_is_reported_as_is_success(tmp_path):
    """``is_success`` is the episode's ``success``, False and True: time limits (3 steps on
    the default path), then a 0.2 m straight path in a 5 cm corridor where one robot's
    episodes leave the corridor and the other's reach the waypoint; the monitor's
    ``success`` column records the same."""
    cfg = common.validate(_path_cfg(env_kwargs={"max_episode_steps": 3}))
    venv = common.make_vec_env(cfg)
    venv.reset()
    seen = []
    for _ in range(3):
        _, _, dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
        seen += [i for i, d in zip(infos, dones, strict=True) if d]
    assert len(seen) == 2 and all(i["is_success"] is i["success"] is False for i in seen)
    venv.close()

    kw = {"max_episode_steps": 20, "corridor": 0.05, "path": {"waypoints": [[0, 0], [0.2, 0]]}}
    cfg = common.validate(_path_cfg(env_kwargs=kw))
    venv = common.make_vec_env(cfg, monitor_file=tmp_path / "m")
    venv.reset()
    seen = []
    for _ in range(14):
        _, _, dones, infos = venv.step(np.array([[0.0, 0.0], [0.0, 1.0]], dtype=np.float32))
        seen += [i for i, d in zip(infos, dones, strict=True) if d]
    venv.close()
    assert all(i["is_success"] is i["success"] is (i["waypoints_reached"] == 1) for i in seen)
    assert {i["is_success"] for i in seen} == {True, False}
    assert any(i["left_corridor"] for i in seen if not i["is_success"])
    with open(tmp_path / "m.monitor.csv") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert [r["success"] for r in rows] == [str(i["success"]) for i in seen]


def test_seeds_of_training_and_selection_stay_below_10000():
    # 2 envs: training seed S has the streams 2S and 2S + 1.
    with pytest.raises(ValueError, match="seed"):
        common.validate(_path_cfg(seed=5_000), check_env=False)  # streams 10000, 10001
    with pytest.raises(ValueError, match="eval_seed"):
        common.validate(
            _path_cfg(eval_every=16, eval_seed=9_990, eval_episodes=16), check_env=False
        )
    common.validate(_path_cfg(seed=4_999), check_env=False)  # streams 9998, 9999
    # The streams may not run into the model-selection seeds either.
    with pytest.raises(ValueError, match="model-selection"):
        common.validate(_path_cfg(seed=4_500, eval_every=16, eval_seed=9_000), check_env=False)


def test_training_seeds_share_no_env_stream_and_env_i_is_that_streams_single_env():
    """Issue 20: with ``seed + i`` seeds 0-4 of a 16-env run shared 12-15 of their streams.
    Now the runs of one config are disjoint, and env i of seed S starts exactly the episode
    of a single env reset with seed S * n_envs + i (gymnasium's own seeding, independent)."""
    import gymnasium as gym

    cfgs = [common.validate(_path_cfg(seed=s, n_envs=16), check_env=False) for s in range(5)]
    streams = [set(common.env_seeds(c)) for c in cfgs]
    assert all(len(s) == 16 for s in streams)
    assert len(set().union(*streams)) == 5 * 16  # pairwise disjoint
    cfg = common.validate(_path_cfg(seed=3, n_envs=2, env_kwargs={"max_episode_steps": 4}))
    venv = common.make_vec_env(cfg)
    obs = venv.reset()
    for i in range(2):
        single = gym.make("flagellum/PathFollowing-v1", max_episode_steps=4)
        o, _ = single.reset(seed=3 * 2 + i)
        np.testing.assert_array_equal(obs[i], o)
        single.close()
    venv.close()


def test_suite_config_trains_on_the_suite_env():
    cfg = common.validate(_path_cfg(suite="sharp", env_kwargs={"action_mode": "heading"}))
    assert cfg.env_id == "flagellum/PathFollowing-v1" and cfg.action_mode == "heading"
    assert cfg.env_kwargs["path"]["min_turn_deg"] == 45.0
    assert cfg.env_kwargs["max_episode_steps"] == 800  # 400 s / 0.5 s
    with pytest.raises(ValueError, match="env_id"):
        common.validate(_path_cfg(suite="vessel"))  # vessel is not PathFollowing


@pytest.mark.parametrize(
    ("mode", "names"),
    [
        ("waveform", ["los-thesis (waveform)", "random (waveform)"]),
        ("heading", ["los-thesis (heading)", "random (heading)"]),
        ("joint", ["random (joint)"]),
        ("torque", ["random (torque)"]),
    ],
)
def test_evaluate_picks_the_baselines_of_every_action_mode(tmp_path, mode, names):
    kw = {"action_mode": mode, "max_episode_steps": 4}
    if mode in ("joint", "torque"):
        kw["control_dt"] = 0.1
    _write(tmp_path / "config.toml", _path_cfg(env_kwargs=kw))
    train_mod.train(common.load_config(tmp_path / "config.toml"), tmp_path)
    rows, results = evaluate_mod.evaluate(tmp_path, episodes=2, seed=0)
    assert [r.name for r in rows][1:] == names
    for eps in results.values():
        assert [e.seed for e in eps] == [0, 1] and all(e.length == 4 for e in eps)
    assert "| 0% [0%, " in evaluate_mod.table(rows, "flagellum/PathFollowing-v1")


def test_los_row_equals_sb3_evaluate_policy(tmp_path):
    """The evaluator's LOS episode (the benchmark runner, native batch) is SB3's
    ``evaluate_policy`` episode on the same seed."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from flagellum.envs.baseline import LOSPolicy

    cfg = _path_cfg(n_envs=1, env_kwargs={"max_episode_steps": 60})
    cfg["hyperparams"]["batch_size"] = 16
    _write(tmp_path / "config.toml", cfg)
    train_mod.train(common.load_config(tmp_path / "config.toml"), tmp_path)
    _, results = evaluate_mod.evaluate(tmp_path, episodes=1, seed=0)
    ep = results["los-thesis (waveform)"][0]
    assert ep.waypoints.shape == (5, 2) and ep.mean_abs_cross_track < 0.5
    cfg = common.load_config(tmp_path / "config.toml")
    venv = DummyVecEnv([lambda: Monitor(common.make_single_env(cfg))])
    venv.seed(0)
    los = LOSPolicy.thesis(common.make_single_env(cfg))
    rets, lens = evaluate_policy(los, venv, n_eval_episodes=1, return_episode_rewards=True)
    assert lens[0] == ep.length
    assert rets[0] == pytest.approx(ep.ret, rel=1e-5)


def test_curriculum_stages_train_in_order_and_are_recorded(tmp_path):
    cfg = _path_cfg(
        env_kwargs={"max_episode_steps": 6},
        curriculum=[{"timesteps": 32, "env_kwargs": {"max_episode_steps": 4}}],
        total_timesteps=64,
    )
    train_mod.train(common.validate(cfg), tmp_path, timesteps=128)  # scales the stages x2
    rows = {}
    for name in ("stage0.monitor.csv", "monitor.csv"):
        with open(tmp_path / name) as f:
            rows[name] = [int(r["l"]) for r in csv.DictReader(x for x in f if x[0] != "#")]
    assert rows["stage0.monitor.csv"] and set(rows["stage0.monitor.csv"]) == {4}
    assert rows["monitor.csv"] and set(rows["monitor.csv"]) == {6}
    resolved = common.load_config(tmp_path / "config.toml")
    assert resolved.total_timesteps == 128 and resolved.curriculum[0]["timesteps"] == 64
    with pytest.raises(ValueError, match="curriculum"):
        common.validate({**cfg, "total_timesteps": 32})
    with pytest.raises(ValueError, match=r"curriculum\[0\]\.env_kwargs"):
        common.validate({**cfg, "curriculum": [{"timesteps": 8, "env_kwargs": 3}]})


def _index(tmp_path, **over):
    entry = {
        "name": "tiny-s0",
        "group": "tiny",
        "suites": ["still"],
        "env_id": "flagellum/PathFollowing-v1",
        "action_mode": "heading",
        "algorithm": "PPO",
        "file": "tiny.zip",
        "training_seed": 0,
        "timesteps": 32,
        "env_kwargs": {"action_mode": "heading"},
    }
    entry.update(over)
    text = "[[policy]]\n" + common.to_toml(entry, "policy.") + "\n"
    (tmp_path / "index.toml").write_text(text)
    return tmp_path / "index.toml"


def test_shipped_index_loads_and_a_policy_runs_on_its_suite(tmp_path):
    from flagellum.benchmark import baselines, bench, shipped, suites

    cfg = _path_cfg(env_kwargs={"action_mode": "heading"})
    train_mod.train(common.validate(cfg), tmp_path / "run")
    (tmp_path / "tiny.zip").write_bytes((tmp_path / "run" / "model.zip").read_bytes())
    index = shipped.load_index(_index(tmp_path))
    assert [e.group for e in index] == ["tiny"] and index[0].file.stat().st_size < 2**21
    short = suites.Suite("still", "", "flagellum/PathFollowing-v1", 2.0, 50)
    res = bench.run_suite(short, index, modes=("heading",), episodes=2, reps=100)
    names = [(r.name, r.mode, r.kind) for r in res.results]
    # los-tuned runs where configs/benchmarks/los_tuned.json has this suite and mode.
    tuned = [
        (b, "heading", "baseline")
        for b in ("los-tuned", "los-anticipate")
        if "still/heading" in baselines.load_tuned(baseline=b)
    ]
    assert names == [
        ("los-thesis", "heading", "baseline"),
        *tuned,
        ("random", "heading", "baseline"),
        ("tiny", "heading", "learned"),
    ]
    learned = res.results[-1]
    los_rows = [f"{n} (heading)" for n, _, _ in names if n.startswith("los-")]
    assert learned.summary.episodes == 2 and learned.verdict["against"] in los_rows
    # Two paths: never 10 both finished, so no time or energy verdict can be given.
    assert learned.verdict["outcome"] in ("beats", "loses", "too few")
    assert "| still | ideal | tiny | heading | 1 | 2 |" in bench.table([res])
    for bad, field in (
        ({"training_seed": 10_000}, "training_seed"),
        ({"file": "missing.zip"}, "file"),
        ({"suites": []}, "suites"),
        ({"algorithm": "DQN"}, "algorithm"),
        ({"colour": "red"}, "colour"),
    ):
        with pytest.raises(ValueError, match=field):
            shipped.load_index(_index(tmp_path, **bad))


def test_every_shipped_policy_loads_and_runs_on_its_suites():
    """agents/policies/index.toml: each file < 2 MB loads with SB3 and acts on its suite's
    env (one short episode on the first evaluation seed)."""
    import dataclasses

    from flagellum.benchmark import baselines, shipped, suites

    index = shipped.load_index()
    assert index, "agents/policies/index.toml lists no policy"
    for entry in index:
        assert entry.file.stat().st_size < 2 * 1024 * 1024
        for name in entry.suites:
            suite = suites.load_suite(name, build=False)
            if isinstance(suite, suites.Frontier):  # its hardest point
                suite = suite.points()[-1]
            suite = dataclasses.replace(suite, time_limit=2.0)
            (ep,) = baselines.run_spec(entry.spec(), suite, seeds=[10_000])
            assert ep.decisions == 4 and np.isfinite(ep.ret) and ep.n_waypoints >= 1


def test_index_shipped_step_is_the_files_own_step():
    """Issue 20: `timesteps` is a run's length, `shipped_step` the step of the shipped file.
    SB3 stores the step a model was saved at (`num_timesteps` in its `data`), an
    independent record of it."""
    import zipfile

    from flagellum.benchmark import shipped

    for e in shipped.load_index():
        with zipfile.ZipFile(e.file) as z:
            step = json.loads(z.read("data"))["num_timesteps"]
        assert e.shipped_step == step, e.name
        assert e.config.startswith("configs/agents/") and e.commit
