"""The LOS heading law [4.53-4.54] as a policy with Stable-Baselines3's ``predict`` signature.

It acts in ``PathFollowing``'s waveform action mode from the observation alone: the
observation carries sin/cos of theta_bar - theta_LOS (the beat-averaged head angle against
the LOS heading beta + atan(-e_w / Delta)), and the law sets
``phi_t = clip(-k_ph * (theta_bar - theta_LOS), -phi_max, phi_max)`` with a constant
``alpha_w``. It is the heading loop of the nested controller (MODEL.md section 6) without its
speed PI, so any SB3 model and this baseline run through one evaluation loop
(``stable_baselines3.common.evaluation.evaluate_policy`` included).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class LOSPolicy:
    """LOS heading law on ``PathFollowing-v0`` observations (single or batched).

    ``k_ph``: heading gain (rad of phi_t per rad of heading error), > 0; ``alpha_w``: the
    fractional order held, in [0, 1]; ``phi_max``: the env's phi_max (rad) for the action
    scaling (0.8 by default, as the env).
    """

    def __init__(self, k_ph: float = 3.0, alpha_w: float = 0.2, phi_max: float = 0.8) -> None:
        if not (np.isfinite(k_ph) and k_ph > 0):
            raise ValueError(f"invalid input `k_ph`: must be > 0, got {k_ph}")
        if not (0.0 <= alpha_w <= 1.0):
            raise ValueError(f"invalid input `alpha_w`: must be in [0, 1], got {alpha_w}")
        if not (0.0 < phi_max <= np.pi / 2):
            raise ValueError(f"invalid input `phi_max`: must be in (0, pi/2], got {phi_max}")
        self.k_ph, self.alpha_w, self.phi_max = float(k_ph), float(alpha_w), float(phi_max)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions (…, 2) float32 in [-1, 1] for observations (…, 14); the state is unused."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[-1] != 14:
            raise ValueError(
                f"invalid input `observation`: expected 14 values per env, got shape {obs.shape}"
            )
        err = np.arctan2(obs[..., 4], obs[..., 5])
        phi = np.clip(-self.k_ph * err, -self.phi_max, self.phi_max)
        action = np.empty((*obs.shape[:-1], 2), dtype=np.float32)
        action[..., 0] = 2.0 * self.alpha_w - 1.0
        action[..., 1] = phi / self.phi_max
        return action, state
