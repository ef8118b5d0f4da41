"""The steady turning radius of a waveform-mode action cycle against the constant full turn.

    .venv/bin/python docs/scripts/turning_cycle.py > docs/data/turning_cycle.txt

Swims the 6-link robot (PathFollowing-v1, waveform mode, no start noise, a corridor wide
enough never to end the episode) for 60 beats under (a) the 4-decision cycle of (a[0], a[1])
``[[-1, .88], [.6, .04], [-.98, .97], [-.83, 1]]`` (issue 20, found by differential
evolution), (b) its mirror (phi_t negated, half a beat later) and (c) the constant full turn (-1, 1) (alpha_w = 0, phi_t = phi_max: the
1.23 m of ``docs/scripts/turning_radius.py``), and fits a circle to the head's position
once per beat after the first 10 beats (least squares): the radius and the largest
residual.
"""

from __future__ import annotations

import numpy as np

from flagellum.benchmark.suites import load_suite

CYCLE = [[-1.0, 0.88], [0.6, 0.04], [-0.98, 0.97], [-0.83, 1.0]]
#: Its mirror: phi_t negated, half a beat (2 decisions) later (the planner's candidate).
MIRROR = [[-0.98, -0.97], [-0.83, -1.0], [-1.0, -0.88], [0.6, -0.04]]
CONSTANT = [[-1.0, 1.0]]


def radius(actions: list[list[float]], beats: int = 60, skip: int = 10) -> tuple[float, float, str]:
    """(radius, largest residual) (m) of the circle through the once-per-beat head
    positions, and the sense of the turn."""
    env = load_suite("sharp").make_env(
        action_mode="waveform",
        corridor=100.0,
        path={"waypoints": [[0.0, 0.0], [50.0, 0.0]]},
        reset_noise_scale=0.0,
    )
    env.reset(seed=0)
    acts = np.asarray(actions, np.float32)
    xy = []
    for n in range(4 * beats):
        _, _, term, trunc, info = env.step(acts[n % len(acts)])
        if n % 4 == 3:
            xy.append((info["x_position"], info["y_position"]))
        if term or trunc:
            raise RuntimeError(f"the episode ended after {n + 1} decisions")
    p = np.asarray(xy[skip:])
    a = np.c_[2 * p, np.ones(len(p))]
    cx, cy, c = np.linalg.lstsq(a, (p**2).sum(1), rcond=None)[0]
    r = float(np.sqrt(c + cx**2 + cy**2))
    v1, v2 = p[1] - p[0], p[2] - p[1]
    sense = "counter-clockwise" if v1[0] * v2[1] - v1[1] * v2[0] > 0 else "clockwise"
    return r, float(np.abs(np.hypot(p[:, 0] - cx, p[:, 1] - cy) - r).max()), sense


def main() -> None:
    for name, acts in (("cycle", CYCLE), ("mirror", MIRROR), ("constant (-1, 1)", CONSTANT)):
        r, res, sense = radius(acts)
        print(f"{name:17s} radius {r:.3f} m {sense:17s} (residual {res * 1000:.1f} mm) {acts}")


if __name__ == "__main__":
    main()
