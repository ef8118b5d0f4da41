"""``planner``: a sampling-based model-predictive controller, a bound of an action mode.

Not a deployable policy: at every plan (every ``replan`` decisions) it reads the real
robot's whole state (``get_state``), rolls ``samples`` copies of the env forward over
``horizon`` decisions for each of ``iterations`` rounds of the cross-entropy method (CEM),
and applies the best action sequence found until the next plan. Any success it records is a real episode
of the real env in that action mode, so its success count is a constructive lower bound on
what any policy of the mode can solve on those paths (its failures prove nothing).

* **Method**: CEM over the flat sequence of ``horizon`` actions of the mode (Gaussian
  samples clipped to the action box, the ``elites`` best refit mean and spread, spread
  floored at ``sigma_min``). Deterministic physics makes every rollout's return exact, so
  the best sequence ever evaluated at this decision is kept (elitism) and its first action
  is applied. Receding horizon with a warm start: the next plan's mean is the best
  sequence shifted by the decisions since, the tail filled with the actions one beat
  earlier (the gait is periodic over ``cycle`` decisions); the spread restarts at
  ``sigma``. The planner replans every ``replan`` decisions and applies the best sequence
  open-loop in between: the rollouts are exact copies of the deterministic env, so the
  applied actions do what the plan predicted.
* **Objective**: the env's own reward summed over the horizon (progress along the current
  segment, cross-track cost, waypoint bonuses, the corridor penalty; nothing after the
  rollout ends), plus a terminal cost-to-go from an ideal car (the model of
  :mod:`.feasibility`) of turning radius R = ``turn_radius``: from the horizon's last
  state (head position, beat-averaged heading, current segment) the car goes straight
  for some distance s >= 0, then turns at R onto the next segment's direction (the
  current one's on the last segment) and goes straight on; the term is
  ``-terminal_weight * min_s max(0, max |e| - corridor) / L`` over that manoeuvre, e the
  cross-track error under the env's switching rules. A state from which even the ideal
  car must leave the corridor is charged before the horizon reaches the exit (the legs
  take ~100 decisions, the horizon a few tens). ``terminal_weight = 0`` gives the pure
  reward objective.
* **Candidates**: the first round also evaluates gait primitives laid on the beat phase
  (the decisions since :meth:`Planner.reset` modulo ``cycle``): the 4-decision turning
  cycle of issue 20 (0.92 m radius, ``docs/data/turning_cycle.txt``), its mirror (half a
  beat later, phi_t negated) and the straight fast gait (alpha_w 0, phi_t 0), each from
  now and after half the horizon of the warm start (``primitives=False``: none).
* **Copies**: ``samples`` single native envs (``_core.PathEnv.from_state``), each
  restored from the real env's state bytes (``set_state``) before each rollout; the real
  env is never stepped by planning (tested).

:func:`run_planner` steps the real episodes itself (one single env per path seed, the
suite's time limit) and returns the same :class:`~.metrics.EpisodeMetrics` as
:func:`~.runner.run_policy`; :func:`planner_spec` gives the budget and parameters to store
with the results. :class:`PlannerPolicy` has SB3's ``predict`` for callers that bind it to
the real envs (it cannot act from observations alone).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .. import _core
from ..envs.path import INFO_KEYS
from .metrics import EpisodeMetrics, EpisodeRecorder
from .runner import _KEYS
from .suites import Suite

_I = {k: i for i, k in enumerate(INFO_KEYS)}
#: The turning cycle of issue 20 (waveform mode, one beat of 4 decisions from phase 0).
TURN_CYCLE = np.array([[-1.0, 0.88], [0.6, 0.04], [-0.98, 0.97], [-0.83, 1.0]])
#: Observation indices (``_core.obs_table("path")``): cross-track (L), sin/cos heading error.
_OBS_E, _OBS_SIN, _OBS_COS = 0, 2, 3


@dataclass(frozen=True)
class PlannerBudget:
    """The planner's compute per decision and its CEM parameters.

    ``samples`` x ``horizon`` x ``iterations`` env decisions are simulated per plan, one
    plan every ``replan`` decisions. ``turn_radius`` (m) and ``terminal_weight`` set the terminal term (module
    docstring); ``cycle`` is the gait period in decisions (the warm start's tail)."""

    samples: int = 24
    horizon: int = 32
    iterations: int = 2
    elites: int = 5
    sigma: float = 0.5
    sigma_min: float = 0.05
    turn_radius: float = 1.0
    terminal_weight: float = 10.0
    cycle: int = 4
    replan: int = 4
    primitives: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        def bad(name: str, need: str, got: Any) -> ValueError:
            return ValueError(f"invalid planner budget `{name}`: {need}, got {got!r}")

        ints = {
            "samples": 2,
            "horizon": 1,
            "iterations": 1,
            "elites": 1,
            "cycle": 1,
            "replan": 1,
            "seed": 0,
        }
        for name, lo in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise bad(name, f"must be an int >= {lo}", v)
        if self.replan > self.horizon:
            raise bad("replan", f"must be <= horizon ({self.horizon})", self.replan)
        if self.elites > self.samples:
            raise bad("elites", f"must be <= samples ({self.samples})", self.elites)
        if not isinstance(self.primitives, (bool, np.bool_)):
            raise bad("primitives", "must be a bool", self.primitives)
        for name in ("sigma", "sigma_min", "turn_radius", "terminal_weight"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise bad(name, "must be a finite number", v)
        if self.sigma <= 0 or self.sigma_min < 0 or self.sigma_min > self.sigma:
            raise bad("sigma", "need 0 <= sigma_min <= sigma and sigma > 0", self.sigma)
        if self.turn_radius <= 0 or self.terminal_weight < 0:
            raise bad(
                "turn_radius", "need turn_radius > 0 and terminal_weight >= 0", self.turn_radius
            )

    @property
    def env_decisions(self) -> int:
        """Simulated env decisions per plan (samples x horizon x iterations)."""
        return self.samples * self.horizon * self.iterations

    @property
    def env_decisions_per_decision(self) -> float:
        """Simulated env decisions per real decision (one plan every ``replan``)."""
        return self.env_decisions / self.replan


def cem_maximize(
    objective: Callable[[np.ndarray], np.ndarray],
    mean: np.ndarray,
    budget: PlannerBudget,
    rng: np.random.Generator,
    low: float = -1.0,
    high: float = 1.0,
    candidates: np.ndarray | None = None,
) -> tuple[np.ndarray, float, np.ndarray]:
    """CEM on ``objective`` (a batch of points, shape (samples, *mean.shape), to their
    values) from ``mean``: returns the best point evaluated, its value and the final mean.
    ``candidates`` (rows like ``mean``) are evaluated among the first round's samples."""
    mean = np.clip(np.asarray(mean, dtype=np.float64), low, high)
    sigma = np.full_like(mean, budget.sigma)
    best_x, best_v = mean.copy(), -np.inf
    for it in range(budget.iterations):
        x = mean + sigma * rng.standard_normal((budget.samples, *mean.shape))
        x[0] = mean  # the current mean (the warm start in the first round)
        if it == 0 and candidates is not None:
            c = np.asarray(candidates, dtype=np.float64)[: budget.samples - 1]
            x[1 : 1 + len(c)] = c
        x = np.clip(x, low, high)
        v = np.asarray(objective(x), dtype=np.float64)
        v = np.where(np.isfinite(v), v, -np.inf)
        order = np.argsort(-v, kind="stable")
        if v[order[0]] > best_v:
            best_v, best_x = float(v[order[0]]), x[order[0]].copy()
        elite = x[order[: budget.elites]]
        mean = elite.mean(axis=0)
        sigma = np.maximum(elite.std(axis=0), budget.sigma_min)
    return best_x, best_v, mean


class Planner:
    """CEM-MPC for one robot of a path task: :meth:`act` plans from the real env's state
    (a ``_core.PathEnv``, or any env whose ``unwrapped._env`` is one) and returns the
    action to apply; :meth:`reset` forgets the warm start (a new episode)."""

    def __init__(self, env: Any, budget: PlannerBudget | None = None) -> None:
        self.budget = budget if budget is not None else PlannerBudget()
        native = _native(env)
        cfg = _task_config(env)
        self.action_dim = int(native.action_dim)
        self.body_length = float(native.body_length)
        self.corridor = float(cfg["corridor"])
        state = native.get_state()
        self.copies = [_core.PathEnv.from_state(state) for _ in range(self.budget.samples)]
        self.r_accept = float(cfg["acceptance_radius"])
        self.rng = np.random.default_rng(self.budget.seed)
        self.plan: np.ndarray | None = None
        self.t = 0
        self.planned_at = 0
        self.waypoints: np.ndarray | None = None
        self.stats = {"decisions": 0, "plans": 0, "env_decisions": 0, "seconds": 0.0}

    def reset(self) -> None:
        """Forgets the previous plan and restarts the beat count (call at an episode start)."""
        self.plan = None
        self.t = 0
        self.planned_at = 0

    def _terminal(self, ends: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        """The terminal term of each (obs, info values) (module docstring)."""
        if not ends:
            return np.zeros(0)
        assert self.waypoints is not None  # rollout_returns set the path
        obs = np.array([o for o, _ in ends], dtype=np.float64)
        vals = np.array([v for _, v in ends], dtype=np.float64)
        k = np.clip(vals[:, _I["waypoint"]].astype(int) - 1, 0, len(self.dirs) - 1)
        beta = self.beta[k]
        theta = beta + np.arctan2(obs[:, _OBS_SIN], obs[:, _OBS_COS])
        cost = car_excess(
            vals[:, _I["x_position"]],
            vals[:, _I["y_position"]],
            theta,
            k,
            self.waypoints,
            self.budget.turn_radius,
            self.corridor,
            self.r_accept,
        )
        return -self.budget.terminal_weight * cost / self.body_length

    def rollout_returns(self, state: bytes, seqs: np.ndarray) -> np.ndarray:
        """The objective of each action sequence (shape (n, horizon, action_dim), n <=
        samples) from the native state bytes ``state`` (whose path the terminal term uses)."""
        out = np.empty(len(seqs))
        acts = seqs.astype(np.float32)
        ends, alive = [], []
        for k, seq in enumerate(acts):
            c = self.copies[k]
            c.set_state(state)
            if k == 0:
                self._set_path(np.asarray(c.waypoints(), dtype=np.float64))
            total, last, ended = 0.0, None, False
            for a in seq:
                obs, r, term, trunc, values, msg = c.step(a)
                self.stats["env_decisions"] += 1
                total += float(r)
                last = (obs, values)
                if msg is not None or values[_I["failure"]] != 0:
                    total = -np.inf
                    ended = True
                    break
                if term or trunc:
                    ended = True
                    break
            out[k] = total
            if not ended and last is not None:
                ends.append(last)
                alive.append(k)
        if self.budget.terminal_weight > 0 and ends:
            out[alive] += self._terminal(ends)
        return out

    def _candidates(self, mean: np.ndarray) -> np.ndarray | None:
        b = self.budget
        if not b.primitives or self.action_dim != 2:
            return None
        left = TURN_CYCLE
        right = np.roll(TURN_CYCLE * [1.0, -1.0], 2, axis=0)
        straight = np.array([[-1.0, 0.0]] * 4)
        phase = (self.t + np.arange(b.horizon)) % len(left)
        half = b.horizon // 2
        out = []
        for gait in (left, right, straight):
            seq = gait[phase % len(gait)]
            out.append(seq)
            if half > 0:
                out.append(np.concatenate([mean[:half], seq[half:]]))
        return np.array(out)

    def act(self, env: Any) -> np.ndarray:
        """The action to apply now (float32, shape (action_dim,)); the real env is not
        advanced (its state is only read)."""
        t0 = time.perf_counter()
        b = self.budget
        j = self.t - self.planned_at
        if self.plan is not None and j < b.replan:
            self.t += 1
            self.stats["decisions"] += 1
            self.stats["seconds"] += time.perf_counter() - t0
            return self.plan[j].astype(np.float32)
        native = _native(env)
        state = native.get_state()
        self._set_path(np.asarray(native.waypoints(), dtype=np.float64))
        if self.plan is None:
            mean = np.zeros((b.horizon, self.action_dim))
            if self.action_dim == 2 and b.primitives:
                mean[:, 0] = -1.0  # alpha_w = 0, the fast gait
        else:
            mean = np.concatenate([self.plan[j:], np.zeros((j, self.action_dim))], axis=0)
            for i in range(b.horizon - j, b.horizon):  # the tail: one beat earlier
                mean[i] = mean[i - b.cycle] if i >= b.cycle else mean[i - 1]
        best, _, _ = cem_maximize(
            lambda x: self.rollout_returns(state, x),
            mean,
            b,
            self.rng,
            candidates=self._candidates(mean),
        )
        self.plan = best
        self.planned_at = self.t
        self.t += 1
        self.stats["decisions"] += 1
        self.stats["plans"] += 1
        self.stats["seconds"] += time.perf_counter() - t0
        return best[0].astype(np.float32)

    def _set_path(self, waypoints: np.ndarray) -> None:
        if self.waypoints is not None and np.array_equal(waypoints, self.waypoints):
            return
        self.waypoints = waypoints
        seg = np.diff(waypoints, axis=0)
        self.dirs = seg / np.linalg.norm(seg, axis=1)[:, None]
        self.beta = np.arctan2(self.dirs[:, 1], self.dirs[:, 0])


def car_excess(
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    seg: np.ndarray,
    waypoints: np.ndarray,
    radius: float,
    corridor: float,
    r_accept: float,
    ds: float = 0.02,
    tail: float = 0.5,
) -> np.ndarray:
    """For ideal cars at (``x``, ``y``) (m) heading ``theta`` (rad) on segment ``seg`` of
    ``waypoints``: the least, over a straight run s >= 0 before a turn of radius
    ``radius`` onto the next segment's direction (then ``tail`` m straight), of the largest
    excess of |cross-track| over ``corridor`` (m) under the switching rules (the
    half-plane past the waypoint or the acceptance circle ``r_accept``). 0: the car gets
    onto the next segment inside the corridor."""
    w = np.asarray(waypoints, dtype=np.float64)
    d = np.diff(w, axis=0)
    dirs = d / np.linalg.norm(d, axis=1)[:, None]
    n_seg = len(dirs)
    k = np.asarray(seg, dtype=int)
    k1 = np.minimum(k + 1, n_seg - 1)
    target = np.arctan2(dirs[k1, 1], dirs[k1, 0])
    turn = np.mod(target - theta + np.pi, 2 * np.pi) - np.pi
    sign = np.where(turn >= 0, 1.0, -1.0)
    arc = radius * np.abs(turn)
    # Straight runs up to the distance to the next waypoint's half-plane (+ a margin).
    to_go = (w[k + 1, 0] - x) * dirs[k, 0] + (w[k + 1, 1] - y) * dirs[k, 1]
    s_max = np.clip(to_go, 0.0, 2.0) + 0.1
    n_s = 16
    s = np.linspace(0.0, 1.0, n_s)[None, :] * s_max[:, None]  # (n, n_s)
    n_u = int(np.ceil((2.0 + np.pi * radius + tail + 0.1) / ds))
    u = np.arange(n_u) * ds  # arc length along the manoeuvre
    # Positions along the manoeuvre, shape (n, n_s, n_u).
    uu = u[None, None, :] - s[:, :, None]  # length past the straight run
    in_arc = np.clip(uu, 0.0, arc[:, None, None])
    past = np.clip(uu - arc[:, None, None], 0.0, None)
    pre = np.minimum(u[None, None, :], s[:, :, None])
    th, sg = theta[:, None, None], sign[:, None, None]
    th_arc = th + sg * in_arc / radius
    px = x[:, None, None] + pre * np.cos(th)
    py = y[:, None, None] + pre * np.sin(th)
    px = px + sg * radius * (np.sin(th_arc) - np.sin(th)) + past * np.cos(th_arc)
    py = py + sg * radius * (np.cos(th) - np.cos(th_arc)) + past * np.sin(th_arc)
    end = s[:, :, None] + arc[:, None, None] + tail
    valid = u[None, None, :] <= end
    # Switching onto segment k + 1 (once, then it holds).
    kx, ky = w[k + 1, 0][:, None, None], w[k + 1, 1][:, None, None]
    dx, dy = px - kx, py - ky
    cross_plane = dx * dirs[k, 0][:, None, None] + dy * dirs[k, 1][:, None, None] >= 0.0
    inside = dx * dx + dy * dy <= r_accept * r_accept
    crossed = np.logical_or.accumulate(cross_plane | inside, axis=2)
    last = (k + 1 >= n_seg)[:, None, None]
    # On the last segment crossing is success: nothing after it counts.
    valid &= ~(crossed & last)
    a = np.where(crossed & ~last, k1[:, None, None], k[:, None, None])
    e = (px - w[a, 0]) * dirs[a, 1] - (py - w[a, 1]) * dirs[a, 0]
    excess = np.where(valid, np.maximum(np.abs(e) - corridor, 0.0), 0.0).max(axis=2)
    return excess.min(axis=1)


def _native(env: Any) -> Any:
    if isinstance(env, _core.PathEnv):
        return env
    base = getattr(env, "unwrapped", env)
    native = getattr(base, "_env", None)
    if not isinstance(native, _core.PathEnv):
        raise ValueError(
            "invalid input `env`: the planner needs a path-task env (PathFollowing or "
            f"VesselNavigation), got {type(env).__name__}"
        )
    return native


def _task_config(env: Any) -> dict[str, Any]:
    import json

    return json.loads(_native(env).config_json())


class PlannerPolicy:
    """SB3's ``predict`` over real envs bound with :meth:`bind` (one :class:`Planner`
    each): the observations are ignored, the planner reads each env's true state."""

    def __init__(self, budget: PlannerBudget | None = None) -> None:
        self.budget = budget if budget is not None else PlannerBudget()
        self.envs: list[Any] = []
        self.planners: list[Planner] = []

    def bind(self, envs: Sequence[Any]) -> PlannerPolicy:
        """Binds the real envs, in the order of the observation batch."""
        self.envs = list(envs)
        self.planners = [Planner(e, self.budget) for e in self.envs]
        return self

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """One planned action per bound env (``episode_start`` resets its warm start)."""
        n = len(np.atleast_2d(obs))
        if n != len(self.envs):
            raise ValueError(
                f"invalid input `obs`: {n} observations for {len(self.envs)} bound envs"
            )
        out = []
        for i, (env, p) in enumerate(zip(self.envs, self.planners, strict=True)):
            if episode_start is not None and bool(np.asarray(episode_start)[i]):
                p.reset()
            out.append(p.act(env))
        return np.stack(out), None


def planner_spec(budget: PlannerBudget | None = None, mode: str = "waveform") -> dict[str, Any]:
    """The planner's description to store with results: name, mode, budget fields and the
    simulated env decisions per decision."""
    b = budget if budget is not None else PlannerBudget()
    return {
        "name": "planner",
        "mode": mode,
        "method": "CEM-MPC (elitist, warm-started), env reward + terminal term",
        **asdict(b),
        "env_decisions_per_plan": b.env_decisions,
        "env_decisions_per_decision": b.env_decisions_per_decision,
    }


def run_planner(
    suite: Suite,
    seeds: Sequence[int] | None = None,
    budget: PlannerBudget | None = None,
    mode: str = "waveform",
    keep_track: bool = False,
    on_episode: Callable[[EpisodeMetrics, dict[str, Any]], None] | None = None,
) -> list[EpisodeMetrics]:
    """One planned episode per seed (default the suite's evaluation seeds) in ``mode``,
    on the suite's env and time limit. ``on_episode(metrics, cost)`` is called after each
    with its measured cost (``decisions``, ``env_decisions``, ``seconds``, and per decision
    ``seconds_per_decision``, ``env_decisions_per_decision``)."""
    budget = budget if budget is not None else PlannerBudget()
    seeds = list(suite.eval_seeds if seeds is None else seeds)
    env = suite.make_env(action_mode=mode)
    dt = float(env.unwrapped.task_config["control_dt"])
    out = []
    for seed in seeds:
        _, info = env.reset(seed=int(seed))
        planner = Planner(env, budget)
        rec = EpisodeRecorder(
            int(seed),
            {k: info[k] for k in ("x_position", "y_position")},
            env.unwrapped.waypoints,
            suite.time_limit,
            keep_track,
            dt,
        )
        while True:
            action = planner.act(env)
            _, reward, term, trunc, info = env.step(action)
            row = {k: info[k] for k in (*_KEYS, "energy") if k in info}
            rec.step(float(reward), bool(term), bool(trunc), row)
            if term or trunc:
                break
        m = rec.finish()
        st = planner.stats
        cost = {
            **st,
            "seconds_per_decision": st["seconds"] / max(st["decisions"], 1),
            "env_decisions_per_decision": st["env_decisions"] / max(st["decisions"], 1),
        }
        out.append(m)
        if on_episode is not None:
            on_episode(m, cost)
    env.close()
    return out
