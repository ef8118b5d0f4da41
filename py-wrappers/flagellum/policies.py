"""Baseline policies with Stable-Baselines3's ``predict`` signature.

:class:`RandomPolicy` samples uniform actions (any task: the benchmark's floor too); :class:`TravellingWavePolicy` is an
open-loop travelling torque wave a_j = A sin(2 pi f t - j lag) (t counted per episode in the
policy's state, reset by ``episode_start``), the kind of stroke the env tests show swims.
PathFollowing's baseline is :class:`flagellum.envs.baseline.LOSPolicy`.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class RandomPolicy:
    """Uniform actions in [-1, 1]^``action_dim``, from a seeded generator."""

    def __init__(self, action_dim: int, seed: int = 0) -> None:
        if action_dim < 1:
            raise ValueError(f"invalid input `action_dim`: must be >= 1, got {action_dim}")
        self.action_dim = int(action_dim)
        self.rng = np.random.default_rng(seed)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Random actions shaped like the observation's batch."""
        batch = np.shape(observation)[:-1]
        a = self.rng.uniform(-1.0, 1.0, (*batch, self.action_dim)).astype(np.float32)
        return a, state


class TravellingWavePolicy:
    """Open-loop torque wave a_j = amplitude sin(2 pi frequency t - j phase_lag).

    ``action_dim`` joints, ``control_dt`` the env's decision time (s); ``frequency`` (Hz)
    > 0, ``amplitude`` in (0, 1], ``phase_lag`` (rad). The state is the decision count per
    env since the episode started.
    """

    def __init__(
        self,
        action_dim: int,
        control_dt: float = 0.04,
        frequency: float = 1.0,
        amplitude: float = 1.0,
        phase_lag: float = -1.2,
    ) -> None:
        if action_dim < 1:
            raise ValueError(f"invalid input `action_dim`: must be >= 1, got {action_dim}")
        if not control_dt > 0:
            raise ValueError(f"invalid input `control_dt`: must be > 0, got {control_dt}")
        if not frequency > 0:
            raise ValueError(f"invalid input `frequency`: must be > 0, got {frequency}")
        if not 0 < amplitude <= 1:
            raise ValueError(f"invalid input `amplitude`: must be in (0, 1], got {amplitude}")
        self.action_dim, self.control_dt = int(action_dim), float(control_dt)
        self.frequency, self.amplitude, self.phase_lag = frequency, amplitude, float(phase_lag)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The wave's torques at the current decision; returns the advanced counters."""
        batch = np.shape(observation)[:-1]
        k = np.zeros(batch, dtype=np.int64) if state is None else np.asarray(state).copy()
        if episode_start is not None:
            k = np.where(np.asarray(episode_start, dtype=bool), 0, k)
        t = k * self.control_dt
        j = np.arange(self.action_dim)
        phase = 2 * np.pi * self.frequency * t[..., None] - j * self.phase_lag
        a = (self.amplitude * np.sin(phase)).astype(np.float32)
        return a, k + 1
