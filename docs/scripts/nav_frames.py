"""Renders one frame of each path task mid-episode under the LOS baseline
(docs/img/path_following_frame.png, docs/img/vessel_navigation_frame.png)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flagellum.envs  # noqa: F401
from flagellum.envs.baseline import LOSPolicy

OUT = Path(__file__).resolve().parents[1] / "img"


def frame(env_id: str, steps: int, name: str, **kwargs) -> None:
    env = gym.make(env_id, render_mode="rgb_array", width=800, height=500, **kwargs)
    policy = LOSPolicy()
    obs, _ = env.reset(seed=3)
    state, start = None, np.ones(1, dtype=bool)
    for _ in range(steps):
        action, state = policy.predict(obs[None], state, start)
        start[:] = False
        obs, _, term, trunc, _ = env.step(action[0])
        if term or trunc:
            break
    plt.imsave(OUT / name, env.render())
    env.close()


if __name__ == "__main__":
    frame("flagellum/PathFollowing-v1", 120, "path_following_frame.png")
    frame(
        "flagellum/VesselNavigation-v1",
        90,
        "vessel_navigation_frame.png",
        vessel={"direction": "upstream"},
    )
    print("wrote", OUT / "path_following_frame.png", OUT / "vessel_navigation_frame.png")
