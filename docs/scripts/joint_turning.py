"""How tightly can a free gait turn? The joint action mode's best turning cycle.

Searches (scipy's differential evolution, seeded) a periodic joint-mode gait of 4
decisions (2 s, one beat period; 4 x 6 joint references in [-1, 1]) on PathFollowing-v1
(corridor opened wide) for the largest heading change per cycle, measured over the 2nd
and 3rd cycles, and reports it with the cycle's displacement and the implied turning
radius, against the waveform mode's tightest turn (alpha_w = 0, phi_t = phi_max:
`docs/scripts/turning_radius.py`). The `sharp` analysis of docs/benchmark.md uses it.

    .venv/bin/python docs/scripts/joint_turning.py   # ~2 minutes
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from scipy.optimize import differential_evolution

import flagellum.envs  # noqa: F401

DECISIONS = 4  # per cycle: 4 x 0.5 s = one 2 s beat


def cycle_turn(env: gym.Env, p: np.ndarray, cycles: int = 3) -> tuple[float, float]:
    """(heading change rad, displacement m) per cycle of the gait ``p``, after the first."""
    env.reset(seed=0)
    acts = np.clip(p.reshape(DECISIONS, -1), -1, 1).astype(np.float32)
    pos, theta = [], []
    for _ in range(cycles):
        for a in acts:
            _, _, _, _, info = env.step(a)
        pos.append((info["x_position"], info["y_position"]))
        theta.append(info["theta_head"])
    pos, theta = np.array(pos), np.unwrap(np.array(theta))
    return abs(theta[-1] - theta[0]) / (cycles - 1), float(
        np.linalg.norm(pos[-1] - pos[0]) / (cycles - 1)
    )


def main() -> None:
    env = gym.make("flagellum/PathFollowing-v1", action_mode="joint", corridor=100.0)
    dim = DECISIONS * env.action_space.shape[0]
    res = differential_evolution(
        lambda p: -cycle_turn(env, p)[0],
        [(-1.0, 1.0)] * dim,
        maxiter=40,
        popsize=10,
        seed=0,
        polish=False,
    )
    dth, d = cycle_turn(env, res.x)
    # The chord of an arc of radius R turning dth: d = 2 R sin(dth / 2).
    radius = d / (2 * np.sin(dth / 2))
    print("| gait | heading change per 2 s | displacement per 2 s | turning radius |")
    print("| --- | ---: | ---: | ---: |")
    print(
        f"| best joint-mode cycle (DE, {res.nfev} gaits) | {np.degrees(dth):.1f} deg "
        f"| {d * 1e3:.0f} mm | {radius:.2f} m |"
    )
    print("| waveform, alpha_w = 0, phi_t = phi_max | 3.0 deg | 64 mm | 1.23 m |")
    print("gait (4 decisions x joint references):")
    print(np.array2string(np.clip(res.x.reshape(DECISIONS, -1), -1, 1), precision=3))


if __name__ == "__main__":
    main()
