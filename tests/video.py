"""``assert_records_video``: the check the render tests share, that gymnasium's RecordVideo
writes an MP4 of an env's frames (skipped without moviepy)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest


def assert_records_video(env: Any, folder: Path, steps: int) -> None:
    """Records one episode of ``env`` (reset with seed 0, then ``steps`` random actions) with
    RecordVideo into ``folder``, closes it and asserts an MP4 is there."""
    # Optional: moviepy is the `envs` extra (only gymnasium's RecordVideo uses it).
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(env, str(folder), episode_trigger=lambda e: True)
    env.reset(seed=0)
    for _ in range(steps):
        env.step(env.action_space.sample())
    env.close()
    assert list(folder.glob("*.mp4"))
