"""The nested LOS controller (MODEL.md section 6) as a policy with Stable-Baselines3's
``predict`` signature, acting in the path tasks' ``waveform`` action mode.

From the observation alone (one or a batch of envs):

* heading loop: the observation carries sin/cos of theta_bar - theta_LOS (the
  beat-averaged head angle against the LOS heading beta + atan(-e_w / Delta) [4.53]), and
  the law [4.54] sets ``phi_t = clip(-k_ph (theta_bar - theta_LOS), -phi_max, phi_max)``;
* speed loop: the speed PI [4.47] (the engine's ``SpeedPi``, with its anti-windup) sets
  alpha_w from the forward speed averaged over the last beat of decisions (observation 6
  times the body length), toward ``v_ref``.

Its per-env loop state (the PI integrators and the speed windows) travels in ``state``
like an SB3 recurrent policy's, and ``episode_start`` resets it, so one evaluation loop
(``stable_baselines3.common.evaluation.evaluate_policy`` included) runs it and any SB3
model alike; a caller that ignores ``state`` gets the policy's own copy (``reset()``
forgets it). With ``speed=False`` alpha_w stays at ``alpha_w``.
"""

from __future__ import annotations

import json
from collections import deque
from typing import Any

import numpy as np

from .. import _core


class LOSPolicy:
    """LOS heading law + speed PI on path-task observations (single or batched).

    ``k_ph``: heading gain (rad of phi_t per rad of heading error), > 0. Default 3: the
    thesis's 2 L = 1.4 turns the 6-link robot too slowly at the speed loop's gait
    (``flagellum baseline``: 18/20 default paths, mean |e_w| 9.5 cm, against 19/20 and
    6.5 cm at 3); ``alpha_w``: the fractional order held without the
    speed loop and the PI's bias, in [0, 1]; ``phi_max``: the env's phi_max (rad, 0.8);
    ``speed``: use the speed PI; ``v_ref`` (m/s), ``kp``, ``ki``: its set-point and gains;
    ``body_length`` (m, 0.7) and ``control_dt`` (s, 0.5): the env's, to turn observation
    6 into m/s; ``window``: decisions per beat averaged (4 = 2 s / 0.5 s).
    """

    def __init__(
        self,
        k_ph: float = 3.0,
        alpha_w: float = 0.2,
        phi_max: float = 0.8,
        speed: bool = True,
        v_ref: float = 0.025,
        kp: float = 10.0,
        ki: float = 4.0,
        body_length: float = 0.7,
        control_dt: float = 0.5,
        window: int = 4,
    ) -> None:
        if not (np.isfinite(k_ph) and k_ph > 0):
            raise ValueError(f"invalid input `k_ph`: must be > 0, got {k_ph}")
        if not (0.0 <= alpha_w <= 1.0):
            raise ValueError(f"invalid input `alpha_w`: must be in [0, 1], got {alpha_w}")
        if not (0.0 < phi_max <= np.pi / 2):
            raise ValueError(f"invalid input `phi_max`: must be in (0, pi/2], got {phi_max}")
        if not (body_length > 0 and control_dt > 0):
            raise ValueError("invalid input `body_length`/`control_dt`: must be > 0")
        if int(window) < 1:
            raise ValueError(f"invalid input `window`: must be >= 1, got {window}")
        self.k_ph, self.alpha_w, self.phi_max = float(k_ph), float(alpha_w), float(phi_max)
        self.speed = bool(speed)
        self.body_length, self.control_dt, self.window = (
            float(body_length),
            float(control_dt),
            int(window),
        )
        self._pi_json = json.dumps(
            {"v_ref": v_ref, "kp": kp, "ki": ki, "alpha_w0": alpha_w, "enabled": True}
        )
        _core.SpeedPi(self._pi_json)  # validates the speed fields now
        self._loops: list[tuple[Any, deque[float]]] | None = None

    def reset(self) -> None:
        """Forgets the loop state kept for callers that do not pass ``state`` back."""
        self._loops = None

    def _fresh(self) -> tuple[Any, deque[float]]:
        return _core.SpeedPi(self._pi_json), deque(maxlen=self.window)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions (..., 2) float32 in [-1, 1] for observations (..., >= 16); returns the state."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[-1] < 16:
            raise ValueError(
                "invalid input `observation`: expected a path-task observation "
                f"(>= 16 values per env), got shape {obs.shape}"
            )
        batch = obs.reshape(-1, obs.shape[-1])
        m = batch.shape[0]
        err = np.arctan2(batch[:, 4], batch[:, 5])
        phi = np.clip(-self.k_ph * err, -self.phi_max, self.phi_max)
        alpha = np.full(m, self.alpha_w)
        if self.speed:
            kept = self._loops if state is None else state
            loops = list(kept) if kept is not None and len(kept) == m else None
            starts = (
                np.ones(m, dtype=bool)
                if episode_start is None and loops is None
                else np.asarray(
                    episode_start if episode_start is not None else np.zeros(m), dtype=bool
                ).reshape(-1)
            )
            if loops is None:
                loops = [self._fresh() for _ in range(m)]
            for i in range(m):
                if starts[i]:
                    loops[i] = self._fresh()
                pi, speeds = loops[i]
                speeds.append(batch[i, 6] * self.body_length)
                if len(speeds) == self.window:
                    alpha[i] = pi.update(float(np.mean(speeds)), self.control_dt)
                else:
                    alpha[i] = pi.output
            state = loops
            self._loops = loops
        action = np.empty((m, 2), dtype=np.float32)
        action[:, 0] = 2.0 * alpha - 1.0
        action[:, 1] = phi / self.phi_max
        return action.reshape(*obs.shape[:-1], 2), state
