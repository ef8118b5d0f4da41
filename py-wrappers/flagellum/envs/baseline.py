"""The nested LOS controller (MODEL.md section 6) as policies with Stable-Baselines3's
``predict`` signature, for the path tasks' ``waveform`` and ``heading`` action modes.

:class:`LOSPolicy` (waveform mode), from the observation alone (one or a batch of envs):

* heading loop: the core's LOS law (``_core.los_phi_t``, the one the heading mode and
  ``flagellum follow`` run): theta_LOS = beta + atan(-e_w / Delta) [4.53] and [4.54]
  ``phi_t = clip(-k_ph (theta_bar - theta_LOS), -phi_max, phi_max)``. With the env's
  look-ahead Delta the error is the observation's sin/cos of theta_bar - theta_LOS; with a
  look-ahead of its own it is rebuilt from the cross-track error (observation 0 times L)
  and theta_bar - beta (observations 2, 3);
* speed loop: the speed PI [4.47] (the engine's ``SpeedPi``, with its anti-windup) sets
  alpha_w from the forward speed averaged over the last beat of decisions (observation 6
  times L), toward ``v_ref``.

Everything physical comes from the env it is built for (``env.unwrapped``: the body length
L, ``control_dt``, ``phi_max``, the look-ahead, the speed loop's ``v_ref``, gains and bias,
the beat period): pass the env (any wrapper of a path task) or its ``task_config``. Without
either, the default PathFollowing task is assumed.

Its per-env loop state (the PI integrators and the speed windows) travels in ``state``
like an SB3 recurrent policy's, and ``episode_start`` resets it, so one evaluation loop
(``stable_baselines3.common.evaluation.evaluate_policy`` included) runs it and any SB3
model alike; a caller that ignores ``state`` gets the policy's own copy (``reset()``
forgets it). With ``speed=False`` alpha_w stays at ``alpha_w``.

:class:`HeadingLOSPolicy` (heading mode): the LOS correction as the heading offset. The
heading mode's reference is beta + offset (the offset is relative to the segment, ENVS.md),
so a zero offset holds the segment's direction with no cross-track correction; the LOS law
is the offset atan(-e_w / Delta), which with the env's look-ahead is exactly the env's
theta_LOS - beta (observations 2-5). The env's heading law and speed PI then steer (their
gains are the env's ``k_ph`` and ``speed`` keywords). Until issue 20 this policy returned
zero offsets, which BENCHMARK.md had taken for "the env's own LOS law": the heading-mode
LOS rows before then were heading-hold, weaker than LOS.

Both take turn anticipation (:mod:`flagellum.envs.anticipate`: ``radius`` > 0, ``shrink``
< 1), the benchmark's ``los-anticipate``.
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import _core
from .anticipate import reference_offset

#: Observation size of the path tasks without joints (the joint block follows).
_MIN_OBS = 16


def task_config_of(env: Any) -> dict[str, Any]:
    """The resolved task config of a path-task env (any wrapper) or vector env."""
    for obj in (env, getattr(env, "unwrapped", None)):
        cfg = getattr(obj, "task_config", None)
        if isinstance(cfg, Mapping):
            return dict(cfg)
    raise ValueError(
        "invalid input `env`: not a path-task env (no `task_config`); pass "
        "gymnasium.make('flagellum/PathFollowing-v1') or similar"
    )


def _default_task_config() -> dict[str, Any]:
    """The default PathFollowing task config (every field, the robot resolved)."""
    return json.loads(_core.path_default_config("path_following"))


def body_length_of(task_config: Mapping[str, Any]) -> float:
    """Total chain length L (m) of a task config's robot."""
    from ..config import resolve_parameters

    links, _ = resolve_parameters(task_config["robot"])
    return float(np.sum(links["length"]))


def beat_period_of(task_config: Mapping[str, Any]) -> float:
    """The waveform's beat period (s) of a task config's robot."""
    return 1.0 / float(task_config["robot"]["waveform"]["frequency"])


def action_mode_of(env: Any) -> str:
    """The env's action mode (``waveform``, ``heading``, ``joint`` or ``torque``)."""
    return str(task_config_of(env)["action_mode"])


def _path_obs_batch(observation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The observation as float64 and as its (M, obs_dim) batch of rows; a ValueError when
    it has fewer values per env than a path-task observation."""
    obs = np.asarray(observation, dtype=np.float64)
    if obs.shape[-1] < _MIN_OBS:
        raise ValueError(
            "invalid input `observation`: expected a path-task observation "
            f"(>= {_MIN_OBS} values per env), got shape {obs.shape}"
        )
    return obs, obs.reshape(-1, obs.shape[-1])


def _check_mode(cfg: Mapping[str, Any], mode: str, cls: str) -> None:
    got = cfg.get("action_mode", "waveform")
    if got != mode:
        raise ValueError(
            f"invalid input `env`: {cls} acts in the {mode!r} action mode, the env is in {got!r}"
        )


def _speed_field(speed: Mapping[str, Any], name: str) -> Any:
    """A field of the task config's ``speed`` table (the core fills every one)."""
    if name not in speed:
        raise ValueError(
            f"invalid input `task_config.speed.{name}`: missing (pass the env's resolved task "
            f"config, e.g. env.unwrapped.task_config, or give `{name}`)"
        )
    return speed[name]


class LOSPolicy:
    """LOS heading law + speed PI on path-task observations (single or batched), waveform mode.

    ``env``: the path-task env (or ``task_config``: its config dict) the policy acts on;
    ``k_ph``: heading gain (rad of phi_t per rad of heading error), > 0, default 3 (the
    thesis's 2 L = 1.4 turns the 6-link robot too slowly: :meth:`thesis` builds that one);
    ``lookahead``: Delta (m), default the env's; ``alpha_w``: the PI's bias and the value
    held without the speed loop, in [0, 1], default 0.2; ``speed``: use the speed PI;
    ``v_ref`` (m/s), ``kp``, ``ki``: its set-point and gains, default the env's ``speed``
    config. The decisions per beat averaged by the speed loop are the beat period over
    ``control_dt`` (4 = 2 s / 0.5 s by default). ``radius`` (m, > 0: anticipate turns as a
    vehicle of that turning radius would), ``shrink`` (the look-ahead's fraction left at
    the virtual switch) and ``corridor_use`` (the fraction of the env's corridor an
    anticipated turn may use): :mod:`flagellum.envs.anticipate`.
    """

    def __init__(
        self,
        env: Any = None,
        *,
        task_config: Mapping[str, Any] | None = None,
        k_ph: float = 3.0,
        lookahead: float | None = None,
        alpha_w: float = 0.2,
        speed: bool = True,
        v_ref: float | None = None,
        kp: float | None = None,
        ki: float | None = None,
        radius: float = 0.0,
        shrink: float = 1.0,
        corridor_use: float = 0.8,
    ) -> None:
        if task_config is None:
            task_config = _default_task_config() if env is None else task_config_of(env)
        cfg = dict(task_config)
        _check_mode(cfg, "waveform", "LOSPolicy")
        self.anticipation = _anticipation(cfg, radius, shrink, corridor_use)
        if not (np.isfinite(k_ph) and k_ph > 0):
            raise ValueError(f"invalid input `k_ph`: must be > 0, got {k_ph}")
        if not (0.0 <= alpha_w <= 1.0):
            raise ValueError(f"invalid input `alpha_w`: must be in [0, 1], got {alpha_w}")
        if lookahead is not None and not (np.isfinite(lookahead) and lookahead > 0):
            raise ValueError(f"invalid input `lookahead`: must be > 0, got {lookahead}")
        self.task_config = cfg
        self.body_length = body_length_of(cfg)
        self.control_dt = float(cfg["control_dt"])
        self.phi_max = float(cfg["phi_max"])
        self.env_lookahead = float(cfg["lookahead"])
        self.lookahead = self.env_lookahead if lookahead is None else float(lookahead)
        self._own_lookahead = lookahead is not None and float(lookahead) != self.env_lookahead
        self.window = max(1, round(beat_period_of(cfg) / self.control_dt))
        # The speed loop's defaults are the core's (its resolved task config holds them).
        sp = dict(cfg.get("speed") or {})
        self.k_ph, self.alpha_w, self.speed = float(k_ph), float(alpha_w), bool(speed)
        self.v_ref = float(_speed_field(sp, "v_ref") if v_ref is None else v_ref)
        self.kp = float(_speed_field(sp, "kp") if kp is None else kp)
        self.ki = float(_speed_field(sp, "ki") if ki is None else ki)
        pi_cfg = {k: sp[k] for k in ("alpha_min", "alpha_max") if k in sp}
        pi_cfg.update(v_ref=self.v_ref, kp=self.kp, ki=self.ki, alpha_w0=alpha_w, enabled=True)
        self._pi_json = json.dumps(pi_cfg)
        _core.SpeedPi(self._pi_json)  # validates the speed fields now
        self._loops: list[tuple[Any, deque[float]]] | None = None

    @classmethod
    def thesis(cls, env: Any = None, **kw: Any) -> LOSPolicy:
        """The thesis's gains: K_ph = 2 L, speed PI to 25 mm/s (``los-thesis``)."""
        cfg = _default_task_config() if env is None else task_config_of(env)
        kw.setdefault("v_ref", 0.025)
        return cls(task_config=cfg, k_ph=2.0 * body_length_of(cfg), **kw)

    def params(self) -> dict[str, float]:
        """The gains in force (for tables and JSON)."""
        return {
            "k_ph": self.k_ph,
            "lookahead": self.lookahead,
            "v_ref": self.v_ref,
            "kp": self.kp,
            "ki": self.ki,
            "alpha_w": self.alpha_w,
            **{k: v for k, v in self.anticipation.items() if k != "corridor"},
        }

    def reset(self) -> None:
        """Forgets the loop state kept for callers that do not pass ``state`` back."""
        self._loops = None

    def _fresh(self) -> tuple[Any, deque[float]]:
        return _core.SpeedPi(self._pi_json), deque(maxlen=self.window)

    def heading_error(self, batch: np.ndarray) -> np.ndarray:
        """theta_bar - theta_LOS (rad) per row of (M, >= 16) observations."""
        if not self._own_lookahead:
            return np.arctan2(batch[:, 4], batch[:, 5])
        e = batch[:, 0] * self.body_length
        rel = np.arctan2(batch[:, 2], batch[:, 3])  # theta_bar - beta
        err = rel - np.arctan(-e / self.lookahead)
        return np.arctan2(np.sin(err), np.cos(err))

    def phi_t(self, batch: np.ndarray) -> np.ndarray:
        """The heading loop's phi_t (rad) per row of (M, >= 16) observations: the core's LOS
        law [4.53]-[4.54] (``_core.los_phi_t``), in the frame of the current segment
        (beta = 0) with the env's look-ahead folded into observations 4-5, or with this
        policy's own from the cross-track error and theta_bar - beta."""
        m = batch.shape[0]
        zeros = np.zeros(m)
        if self.anticipation["radius"] > 0 or self.anticipation["shrink"] < 1:
            ref = reference_offset(
                batch, self.body_length, self.lookahead, **_ref_kw(self.anticipation)
            )
            rel = np.arctan2(batch[:, 2], batch[:, 3])  # theta_bar - beta
            err = np.arctan2(np.sin(rel - ref), np.cos(rel - ref))  # theta_bar - theta_ref
            return _core.los_phi_t(zeros, zeros, err, 1.0, self.k_ph, self.phi_max)
        if not self._own_lookahead:
            err = np.arctan2(batch[:, 4], batch[:, 5])  # theta_bar - theta_LOS
            return _core.los_phi_t(zeros, zeros, err, 1.0, self.k_ph, self.phi_max)
        e = np.ascontiguousarray(batch[:, 0] * self.body_length)
        rel = np.arctan2(batch[:, 2], batch[:, 3])  # theta_bar - beta
        return _core.los_phi_t(zeros, e, rel, self.lookahead, self.k_ph, self.phi_max)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions (..., 2) float32 in [-1, 1] for observations (..., >= 16); returns the state."""
        obs, batch = _path_obs_batch(observation)
        m = batch.shape[0]
        phi = self.phi_t(batch)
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


def _anticipation(
    cfg: Mapping[str, Any], radius: float, shrink: float, corridor_use: float
) -> dict[str, float]:
    """Checked anticipation parameters (the corridor from the env's config)."""
    if not (np.isfinite(radius) and 0 <= radius <= 10):
        raise ValueError(f"invalid input `radius`: must be in [0, 10] m, got {radius}")
    if not (np.isfinite(shrink) and 0 < shrink <= 1):
        raise ValueError(f"invalid input `shrink`: must be in (0, 1], got {shrink}")
    if not (np.isfinite(corridor_use) and 0 < corridor_use <= 1):
        raise ValueError(f"invalid input `corridor_use`: must be in (0, 1], got {corridor_use}")
    corridor = cfg.get("corridor")
    return {
        "radius": float(radius),
        "shrink": float(shrink),
        "corridor_use": float(corridor_use),
        "corridor": float("inf") if corridor is None else float(corridor),
    }


def _ref_kw(a: Mapping[str, float]) -> dict[str, Any]:
    c = a["corridor"] * a["corridor_use"]
    return {
        "radius": a["radius"],
        "shrink": a["shrink"],
        "corridor": c if np.isfinite(c) else None,
    }


class HeadingLOSPolicy:
    """Heading mode's classical policy: the LOS offset atan(-e_w / Delta) on the segment
    (module docstring; Delta the env's look-ahead unless ``lookahead``), with turn
    anticipation if ``radius`` > 0 or ``shrink`` < 1; the env's heading law [4.54] (its
    ``k_ph``, default 2 L) and speed PI [4.47] (its ``speed`` config) steer. ``env`` or
    ``task_config`` is checked to be in the heading mode."""

    def __init__(
        self,
        env: Any = None,
        *,
        task_config: Mapping[str, Any] | None = None,
        lookahead: float | None = None,
        radius: float = 0.0,
        shrink: float = 1.0,
        corridor_use: float = 0.8,
    ) -> None:
        if task_config is None:
            if env is None:
                raise ValueError(
                    "invalid input `env`: HeadingLOSPolicy needs the env or its config"
                )
            task_config = task_config_of(env)
        cfg = dict(task_config)
        _check_mode(cfg, "heading", "HeadingLOSPolicy")
        if lookahead is not None and not (np.isfinite(lookahead) and lookahead > 0):
            raise ValueError(f"invalid input `lookahead`: must be > 0, got {lookahead}")
        self.task_config = cfg
        self.body_length = body_length_of(cfg)
        self.lookahead = float(cfg["lookahead"] if lookahead is None else lookahead)
        self.heading_max = float(cfg["heading_max"])
        self.anticipation = _anticipation(cfg, radius, shrink, corridor_use)

    def params(self) -> dict[str, float]:
        """The gains in force (k_ph None means 2 L)."""
        k = self.task_config.get("k_ph")
        sp = self.task_config.get("speed") or {}
        return {
            "k_ph": 2.0 * self.body_length if k is None else float(k),
            "lookahead": self.lookahead,
            "v_ref": float(sp.get("v_ref", float("nan"))),
            **{k: v for k, v in self.anticipation.items() if k != "corridor"},
        }

    def offset(self, observation: np.ndarray) -> np.ndarray:
        """theta_ref - beta (rad) per row of (M, >= 16) observations, before clipping."""
        return reference_offset(
            observation, self.body_length, self.lookahead, **_ref_kw(self.anticipation)
        )

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Offsets over ``heading_max``, clipped to [-1, 1], shape (..., 1)."""
        obs, batch = _path_obs_batch(observation)
        a = np.clip(self.offset(batch) / self.heading_max, -1.0, 1.0).astype(np.float32)
        return a.reshape(*obs.shape[:-1], 1), state
