"""The docs site's env cards (``make docs`` runs this before ``mkdocs build``): for every
registered ``flagellum/...`` id but the deprecated aliases, ``docs/gen/envs/<name>.md`` (a
summary table from the env itself, then its docstring, which follows Gymnasium's template:
description, action and observation spaces with their tables, rewards, episode end,
arguments, version history) and ``<name>.gif``, an animation the env renders itself
(``render_mode="rgb_array"``) under a simple policy: a travelling torque wave for Swim, the
zero heading offset (the env's own LOS law) in the heading mode for the path tasks.
Generated, git-ignored."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import flagellum.envs  # noqa: F401  (registers the ids)
from flagellum.names import DEPRECATED_IDS

OUT = Path(__file__).resolve().parents[1] / "gen" / "envs"
#: Frames per animation, and the width they are scaled to (px).
FRAMES, WIDTH = 48, 360


def _policy(env_id: str, env: gym.Env):
    """(make kwargs, action of step t) of the animation."""
    if env_id.endswith("Swim-v0"):
        n = env.action_space.shape[0]
        return lambda t: np.sin(2 * np.pi * t / 25 - np.arange(n) * np.pi / 2).astype(np.float32)
    return lambda t: np.zeros(env.action_space.shape, dtype=np.float32)


def _kwargs(env_id: str) -> dict:
    return {} if env_id.endswith("Swim-v0") else {"action_mode": "heading"}


def animate(env_id: str, path: Path) -> None:
    """Renders FRAMES frames of ``env_id`` into the GIF ``path``."""
    env = gym.make(env_id, render_mode="rgb_array", **_kwargs(env_id))
    act = _policy(env_id, env)
    env.reset(seed=0)
    frames = []
    for t in range(FRAMES):
        frame = env.render()
        img = Image.fromarray(frame)
        h = round(img.height * WIDTH / img.width)
        frames.append(img.resize((WIDTH, h), Image.Resampling.LANCZOS).quantize(64))
        _, _, term, trunc, _ = env.step(act(t))
        if term or trunc:
            env.reset()
    fps = env.metadata.get("render_fps", 10)
    env.close()
    frames[0].save(
        path, save_all=True, append_images=frames[1:], duration=int(1000 / min(fps, 10)), loop=0
    )


def card(env_id: str) -> str:
    """The Markdown card of ``env_id``."""
    spec = gym.spec(env_id)
    env = gym.make(env_id)
    cls = type(env.unwrapped)
    doc = inspect.cleandoc(cls.__doc__ or "")
    summary, _, body = doc.partition("\n")
    name = env_id.split("/", 1)[1]
    vec = spec.vector_entry_point or "-"
    rows = [
        ("Id", f"`{env_id}`"),
        ("Make", f'`gymnasium.make("{env_id}")`'),
        ("Class", f"`{cls.__module__}.{cls.__name__}`"),
        ("Native batch", f'`gymnasium.make_vec("{env_id}", num_envs=M)`: `{vec}`'),
        ("Action space (default mode)", f"`{env.action_space}`"),
        (
            "Observation space",
            f"`Box(low, high, {env.observation_space.shape}, {env.observation_space.dtype})`",
        ),
        ("Max episode steps", str(spec.max_episode_steps)),
        ("Render modes", ", ".join(f"`{m}`" for m in env.metadata["render_modes"])),
    ]
    env.close()
    table = "\n".join(["| | |", "| --- | --- |", *(f"| {k} | {v} |" for k, v in rows)])
    return (
        f"# {name}\n\n{summary.strip()}\n\n"
        f"![{name}, rendered by the env itself]({name}.gif)\n\n{table}\n\n"
        f"{inspect.cleandoc(body)}\n"
    )


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    ids = sorted(i for i in gym.registry if i.startswith("flagellum/") and i not in DEPRECATED_IDS)
    for env_id in ids:
        name = env_id.split("/", 1)[1]
        (OUT / f"{name}.md").write_text(card(env_id))
        animate(env_id, OUT / f"{name}.gif")
        print(f"env card {name}: {(OUT / f'{name}.gif').stat().st_size / 1e3:.0f} kB GIF")
    return 0


if __name__ == "__main__":
    sys.exit(main())
