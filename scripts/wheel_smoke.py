"""The installed wheel, checked as a user would use it (run by scripts/wheel_smoke.sh inside a
fresh virtual environment, from a directory outside the checkout, with no Rust toolchain on
PATH). Exits non-zero on the first failure, naming it.

``WHEEL_SMOKE_EXTRA`` says what was installed: ``rl`` (the default) runs everything, the
shipped learned policies included; ``envs`` (no torch) runs the benchmark's baselines
(``--no-learned``) and checks the shipped policies' index and files without loading them."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import time
import warnings
from pathlib import Path


def step(what: str) -> float:
    print(f"-- {what}", flush=True)
    return time.perf_counter()


def done(t0: float) -> None:
    print(f"   ok ({time.perf_counter() - t0:.1f} s)", flush=True)


def run(*cmd: str) -> str:
    """A command of the venv; fails with its output if it fails."""
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.exit(f"FAILED: {' '.join(cmd)} (exit {out.returncode})\n{out.stdout}\n{out.stderr}")
    return out.stdout


def main() -> None:
    import flagellum
    from flagellum import _core, resources

    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    t0 = step(f"flagellum {flagellum.__version__} installed from the wheel, Python {sys.version}")
    here = Path(flagellum.__file__).resolve()
    assert site in here.parents, f"flagellum imported from {here}, not from {site}"
    assert Path(_core.__file__).name.endswith(".abi3.so"), _core.__file__
    assert shutil.which("cargo") is None and shutil.which("rustc") is None, "Rust on PATH"
    assert "FLAGELLUM_ROOT" not in os.environ
    for kind in resources.KINDS:
        d = resources.data_dir(kind)
        assert site in d.resolve().parents, f"{kind}: {d} is not package data"
        assert any(d.iterdir()), f"{kind}: {d} is empty"
    assert not Path("configs").exists(), "run from outside the checkout"
    done(t0)

    t0 = step("flagellum swim six_link")
    out = run("flagellum", "swim", "six_link")
    assert "six_link" in out or "speed" in out.lower(), out
    done(t0)

    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from gymnasium.wrappers import PassiveEnvChecker

    import flagellum.envs
    from flagellum.names import DEPRECATED_IDS

    # The current ids (a deprecated alias warns, and makes one of them).
    ids = sorted(i for i in gym.registry if i.startswith("flagellum/") and i not in DEPRECATED_IDS)
    assert len(ids) >= 3, ids
    for env_id in ids:
        t0 = step(f"gymnasium.make({env_id!r}): check_env and the passive checker")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            env = gym.make(env_id, render_mode="rgb_array", disable_env_checker=False)
            w, found = env, False
            while hasattr(w, "env"):
                found = found or isinstance(w, PassiveEnvChecker)
                w = w.env
            assert found, f"{env_id}: no PassiveEnvChecker in {env}"
            obs, _ = env.reset(seed=0)
            for _ in range(3):
                obs, *_ = env.step(env.action_space.sample())
            frame = env.render()
            assert frame is not None and frame.ndim == 3, env_id
            env.close()
            check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)
        done(t0)

    import numpy as np

    for env_id in ids:
        t0 = step(f"the native batch of {env_id}: 4 envs, 5 steps")
        venv = gym.make_vec(env_id, num_envs=4)
        obs, _ = venv.reset(seed=0)
        for _ in range(5):
            obs, rew, *_ = venv.step(venv.action_space.sample())
        assert obs.shape[0] == 4 and np.isfinite(obs).all() and np.isfinite(rew).all()
        assert type(venv.unwrapped).__module__.startswith("flagellum.envs"), type(venv)
        venv.close()
        done(t0)

    extra = os.environ.get("WHEEL_SMOKE_EXTRA", "rl")
    assert extra in ("rl", "envs"), f"WHEEL_SMOKE_EXTRA={extra!r}"
    learned = extra == "rl"
    t0 = step(f"flagellum benchmark --suite sharp --episodes 2{'' if learned else ' --no-learned'}")
    cmd = ["flagellum", "benchmark", "--suite", "sharp", "--episodes", "2", "--no-progress"]
    out = run(*cmd, *([] if learned else ["--no-learned"]))
    print(out, flush=True)
    for row in ("los-thesis", "los-tuned", *(["ppo-sharp-waveform"] if learned else [])):
        assert row in out, f"no {row} row"
    done(t0)

    from flagellum.benchmark.shipped import load_index

    index = load_index()  # checks every entry: fields, files, whole zips with SB3's `data`
    assert len(index) >= 10, f"{len(index)} shipped policies"
    if not learned:
        print(f"   ({len(index)} shipped policies indexed; not loaded: no torch in [{extra}])")
        print("wheel smoke: all passed", flush=True)
        return

    t0 = step("one shipped policy: load it and act on its suite's env")
    from flagellum.benchmark.suites import load_suite

    entry = next(e for e in index if e.name == "ppo-sharp-waveform-s0")
    model = entry.load()
    env = load_suite(entry.suites[0]).make_env(**entry.interface())
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action.astype(env.action_space.dtype)), action
    env.close()
    done(t0)

    t0 = step("flagellum benchmark --policy FILE.zip --mode waveform (a user's own model)")
    out = run(
        "flagellum", "benchmark", "--suite", "sharp", "--episodes", "1", "--modes", "waveform",
        "--policy", str(entry.file), "--mode", "waveform", "--no-progress",
    )  # fmt: skip
    assert entry.file.stem in out, out
    done(t0)
    print("wheel smoke: all passed", flush=True)


if __name__ == "__main__":
    main()
