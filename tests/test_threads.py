"""The thread policy (flagellum.threads): the rule, its errors, and the counts actually in
force while ``learn()`` runs through ``flagellum train``, the time-to-solve benchmark and
the SB3 adapters."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flagellum import threads


def test_default_gives_the_cores_to_the_batch_and_one_thread_to_torch():
    p = threads.resolve(cores=2)
    assert (p.env, p.torch) == (2, 1)
    assert not p.oversubscribed
    p8 = threads.resolve(cores=8, num_envs=4)  # no worker without a robot
    assert (p8.env, p8.torch) == (4, 1)


def test_torch_set_alone_takes_its_cores_from_the_batch():
    p = threads.resolve(torch=2, cores=2)
    assert (p.env, p.torch) == (1, 2)  # the caller steps the batch; one OpenMP worker spins
    assert p.runnable == 2


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"env": 2, "torch": 2}, "threads.torch"),
        ({"env": 3}, "threads.env"),
        ({"torch": 3}, "threads.torch"),
        ({"env": 0}, "threads.env"),
        ({"torch": True}, "threads.torch"),
    ],
)
def test_oversubscribing_or_bad_counts_are_refused_by_name(kw, field):
    with pytest.raises(ValueError, match=f"`{field}`.*\\[1, "):
        threads.resolve(cores=2, **kw)


def test_in_force_reports_the_variables_and_cores():
    now = threads.in_force(env_threads=3)
    assert now["env"] == 3 and now["cores"] == threads.usable_cores()
    assert isinstance(now["variables"], dict)


# -- with torch --------------------------------------------------------------------------

PATH_CFG = {
    "env_id": "flagellum/PathFollowing-v1",
    "algorithm": "PPO",
    "total_timesteps": 64,
    "n_envs": 2,
    "seed": 5,
    "tensorboard": False,
    "env_kwargs": {"max_episode_steps": 10},
    "hyperparams": {"n_steps": 16, "batch_size": 32, "n_epochs": 1},
    "policy_kwargs": {"net_arch": [8]},
}


def _not_oversubscribed(seen: dict) -> None:
    assert seen["env"] + seen["torch"] - 1 <= seen["cores"], seen
    assert seen["torch_interop"] >= 1


@pytest.mark.torch
def test_train_puts_the_policy_in_force_during_learn(tmp_path):
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    torch = pytest.importorskip("torch")
    from flagellum.agents import common, train

    cores = threads.usable_cores()
    torch.set_num_threads(cores)  # torch's own default: oversubscribed beside the batch
    cfg = common.validate(PATH_CFG)
    train.train(cfg, tmp_path)
    run = json.loads((tmp_path / "run.json").read_text())
    seen = run["threads"]["in_force"]
    assert seen["env"] == run["threads"]["policy"]["env"] == min(cores, 2)
    assert seen["torch"] == 1
    _not_oversubscribed(seen)
    assert run["decisions_per_s"] > 0


@pytest.mark.torch
def test_config_threads_are_checked_and_used(tmp_path):
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    pytest.importorskip("torch")
    from flagellum.agents import common, train

    with pytest.raises(ValueError, match=r"`threads\.gpu`"):
        common.validate({**PATH_CFG, "threads": {"gpu": 1}}, check_env=False)
    with pytest.raises(ValueError, match=r"`env_kwargs\.threads`"):
        common.validate(
            {**PATH_CFG, "env_kwargs": {"threads": 2, "max_episode_steps": 10}}, check_env=False
        )
    cfg = common.validate({**PATH_CFG, "threads": {"env": 1, "torch": 1}})
    train.train(cfg, tmp_path)
    seen = json.loads((tmp_path / "run.json").read_text())["threads"]["in_force"]
    assert (seen["env"], seen["torch"]) == (1, 1)


@pytest.mark.torch
def test_sb3_adapter_lowers_torch_threads_that_would_oversubscribe():
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    torch = pytest.importorskip("torch")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv

    cores = threads.usable_cores()
    if cores < 2:  # the machine, not the package: one core cannot be oversubscribed
        pytest.skip("needs two cores to oversubscribe")
    torch.set_num_threads(cores)
    venv = PathFollowingSB3VecEnv(num_envs=2, threads=2)
    assert torch.get_num_threads() == cores - 1
    venv.close()
    torch.set_num_threads(1)
    PathFollowingSB3VecEnv(num_envs=2, threads=1).close()
    assert torch.get_num_threads() == 1  # a count that fits is kept


@pytest.mark.torch
def test_time_to_solve_stops_after_the_first_evaluation_at_the_target(monkeypatch):
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    pytest.importorskip("torch")
    from flagellum.agents import common, solve

    script = iter([0.0, 0.5, 0.95, 1.0, 1.0])
    calls: list[int] = []

    def scripted(model, cfg, episodes, seed, threads, target):
        calls.append(model.num_timesteps)
        return next(script), episodes

    monkeypatch.setattr(solve, "success_rate", scripted)
    cfg = common.validate(PATH_CFG)
    run = solve.time_to_solve(cfg, seed=5, target=0.9, eval_every=32, max_timesteps=10_000)
    # n_steps 16 x 2 envs = 32 decisions a rollout: evaluations after 32, 64, 96 decisions.
    assert calls == [32, 64, 96]
    assert run.solved and run.decisions == 96
    assert [rate for _, _, rate in run.curve] == [0.0, 0.5, 0.95]
    assert run.wall_s >= run.eval_s >= 0
    unsolved = solve.time_to_solve(cfg, seed=5, target=1.0, eval_every=1_000, max_timesteps=64)
    assert not unsolved.solved and unsolved.decisions == 64 and unsolved.curve == []
    # The gate: 10-decision episodes never succeed in training, so no evaluation runs.
    calls.clear()
    gated = solve.time_to_solve(cfg, 5, 0.9, eval_every=32, max_timesteps=128, gate=0.01)
    assert calls == [] and not gated.solved and gated.decisions == 128
    with pytest.raises(ValueError, match="`target`"):
        solve.time_to_solve(cfg, seed=5, target=1.5)


@pytest.mark.torch
def test_success_rate_matches_single_env_episodes_on_the_same_seeds():
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    pytest.importorskip("torch")
    import gymnasium as gym

    import flagellum.envs  # noqa: F401
    from flagellum.agents import common, solve
    from flagellum.envs.baseline import LOSPolicy

    cfg = common.validate({**PATH_CFG, "env_kwargs": {"max_episode_steps": 400}})
    seeds = range(9000, 9004)
    got, n = solve.success_rate(LOSPolicy(), cfg, len(seeds), seeds.start, threads=1)
    assert n == len(seeds)
    wins = 0
    for s in seeds:
        env = gym.make("flagellum/PathFollowing-v1", max_episode_steps=400)
        pol = LOSPolicy(env)
        obs, _ = env.reset(seed=s)
        while True:
            a, _ = pol.predict(obs[None], deterministic=True)
            obs, _, term, trunc, info = env.step(np.asarray(a)[0])
            if term or trunc:
                wins += bool(info["success"])
                break
        env.close()
    assert got == wins / len(seeds)
    assert 0 < wins  # LOS finishes most still-water paths (docs/envs.md): not a vacuous match
    # Staged: target 0.5 of 4 allows 2 failures, so 3 episodes run first; LOS wins some of
    # them, so all 4 run and the rate is the full one.
    assert solve.success_rate(LOSPolicy(), cfg, 4, 9000, 1, target=0.5) == (got, 4)


@pytest.mark.torch
def test_success_rate_rejects_early_and_exactly_when_the_first_episodes_all_fail():
    # Optional: torch comes with the `rl` extra (SB3); the test is marked `torch` too.
    pytest.importorskip("torch")
    from flagellum.agents import common, solve
    from flagellum.policies import RandomPolicy

    # 10-decision episodes cannot reach a waypoint: every episode fails. Target 0.9 of 16
    # allows 1 failure, so 2 episodes are run, both fail, and the other 14 are skipped.
    cfg = common.validate(PATH_CFG)
    pol = RandomPolicy(2)  # the waveform mode: (alpha_w, phi_t)
    assert solve.success_rate(pol, cfg, 16, 9000, 1, target=0.9) == (0.0, 2)
    assert solve.success_rate(pol, cfg, 16, 9000, 1) == (0.0, 16)
