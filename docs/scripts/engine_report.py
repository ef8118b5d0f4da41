"""Regenerate ``docs/engine.md`` and ``docs/img/*.png``: the swimming engine against the thesis.

One idea in one file (over 700 lines on purpose): the page's every table and figure, each
section a function that computes its numbers and writes its rows, so the page and its
provenance are read in one place.

Run from the repository root (about 3-4 minutes on 2 cores; it prints its progress):

    .venv/bin/python docs/scripts/engine_report.py

Every speed labelled "ours" comes from ``flagellum.Robot(...).swim(...)`` (prescribed shape, ideal
joint servos). Numbers labelled "thesis-derived" are the eq. (4.7) values of
``docs/thesis-targets.md`` section 1.2 (computed from the thesis's formula and Table 4.1, not
printed in the thesis). Numbers labelled "eq. (4.7), this script" are the same formula evaluated
here by quadrature (used where the targets file has no value, e.g. alpha_w = 0.5).
"""

from __future__ import annotations

import datetime as _dt
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import flagellum

DOCS = Path(__file__).resolve().parents[1]
IMG = DOCS / "img"
OUT = DOCS / "engine.md"

# Table 4.1 / 5.1 of the thesis.
MU = 0.1  # Pa s
RHO = 964.0  # kg/m^3
RADIUS = 0.0125  # m
LINK = 0.1  # m
C0 = 0.094  # m, tail-end amplitude
WAVELENGTH = 0.6  # m
FREQ = 0.5  # Hz
# Whole-link RFT drag of one 0.1 m link (N s/m): 2 pi mu l / (ln(2 l / r) - 1/2) = 0.02765.
C_PAR_LINK = 2.0 * math.pi * MU * LINK / (math.log(2.0 * LINK / RADIUS) - 0.5)
HEAD_DRAG_THESIS = 6.0 * math.pi * MU * RADIUS  # N s/m, the thesis's head drag 6 pi mu r

# docs/thesis-targets.md section 1.2: eq. (4.7) period-mean speeds (m/s), continuous wave.
THESIS_EQ47: dict[str, float] = {
    "harmonic": 0.0647,
    "fractional 0.1": 0.0567,
    "fractional 0.2": 0.0512,
    "fractional 0.4": 0.0435,
    "quadratic": 0.0434,
    "fractional 0.6": 0.0378,
    "fractional 0.8": 0.0333,
    "linear": 0.0296,
}

T0 = time.perf_counter()


def log(msg: str) -> None:
    """Progress line with the elapsed time."""
    print(f"[{time.perf_counter() - T0:6.1f} s] {msg}", flush=True)


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


def wave_key(shape: str, alpha: float | None = None) -> str:
    """Label of a waveform, e.g. ``fractional 0.2``."""
    return shape if alpha is None else f"{shape} {alpha:g}"


def wave_overrides(shape: str, alpha: float | None) -> dict[str, Any]:
    """Config overrides selecting a waveform."""
    ov: dict[str, Any] = {"waveform.shape": shape}
    if alpha is not None:
        ov["waveform.alpha_w"] = alpha
    return ov


def swim_summary(
    robot: str, overrides: Mapping[str, Any], periods: float = 6.0, transient: float = 1.0
) -> dict[str, Any]:
    """Summary of a prescribed-shape run."""
    return (
        flagellum.Robot(robot, dict(overrides))
        .swim(periods=periods, transient_periods=transient)
        .summary
    )


def eq47_speed(
    amplitude: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    head_drag: float = HEAD_DRAG_THESIS,
    n_s: int = 8001,
    n_t: int = 200,
) -> float:
    """Period-mean speed (m/s, head first) of the thesis's eq. (4.7), continuous wave, n_w = 1.

    ``amplitude(x)`` returns the envelope A(x) and dA/dx on x in [0, lambda]; the wave is
    y = A(x) sin(k (x - V_p t)). Per-unit-length drag c_par = C_PAR_LINK / l, c_perp = 2 c_par.
    The grid x = lambda s^4 resolves the x^(alpha - 1) slope of the fractional envelope at x = 0.
    """
    c_par = C_PAR_LINK / LINK
    c_perp = 2.0 * c_par
    s = np.linspace(0.0, 1.0, n_s)
    x = WAVELENGTH * s**4
    jac = 4.0 * WAVELENGTH * s**3
    a, da = amplitude(x)
    k = 2.0 * math.pi / WAVELENGTH
    vp = WAVELENGTH * FREQ
    speeds = []
    for t in np.arange(n_t) / (n_t * FREQ):
        ph = k * (x - vp * t)
        yp = da * np.sin(ph) + a * k * np.cos(ph)
        yd = -a * k * vp * np.cos(ph)
        root = np.sqrt(1.0 + yp**2)
        num = (c_perp - c_par) * np.trapezoid(yd * yp / root * jac, s)
        den = head_drag + np.trapezoid((c_par + c_perp * yp**2) / root * jac, s)
        speeds.append(-num / den)
    return float(np.mean(speeds))


def fractional_envelope(alpha: float) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """A(x) = c0 (x / lambda)^alpha and its derivative (0 at x = 0 taken as 0)."""

    def env(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = x / WAVELENGTH
        a = C0 * u**alpha
        if alpha == 0.0:
            return a, np.zeros_like(x)
        da = np.zeros_like(x)
        pos = x > 0
        da[pos] = alpha * C0 * u[pos] ** (alpha - 1.0) / WAVELENGTH
        return a, da

    return env


def quadratic_envelope(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic Carangiform with n_q = 0.9, m_q = 1: c1 = 2.111 c0/lambda, c2 = -1.111 c0/lambda^2."""
    c1 = (1.0 + 1.0 / 0.9) * C0 / WAVELENGTH
    c2 = -(1.0 / 0.9) * C0 / WAVELENGTH**2
    return c1 * x + c2 * x**2, c1 + 2.0 * c2 * x


def eq47_for(shape: str, alpha: float | None = None, head_drag: float = HEAD_DRAG_THESIS) -> float:
    """eq. (4.7) speed for a named waveform."""
    if shape == "harmonic":
        return eq47_speed(fractional_envelope(0.0), head_drag)
    if shape == "linear":
        return eq47_speed(fractional_envelope(1.0), head_drag)
    if shape == "quadratic":
        return eq47_speed(quadratic_envelope, head_drag)
    assert alpha is not None
    return eq47_speed(fractional_envelope(alpha), head_drag)


def save_plot(
    fig: Any, ax: Any, name: str, xlabel: str, ylabel: str, title: str, **legend: Any
) -> None:
    """Labels ``ax``, grids it, draws its legend (font size 7, ``legend`` more keywords),
    writes ``fig`` to IMG/``name`` at 120 dpi and closes it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, **legend)
    fig.tight_layout()
    fig.savefig(IMG / name, dpi=120)
    plt.close(fig)


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def f4(v: float) -> str:
    """Four decimals."""
    return f"{v:.4f}"


def pct(v: float) -> str:
    """A ratio as a percentage."""
    return f"{100.0 * v:.0f} %"


# --------------------------------------------------------------------------------------------
# 1. Waveform table, 6-link robot
# --------------------------------------------------------------------------------------------

SEC1_WAVES: list[tuple[str, float | None]] = [
    ("harmonic", None),
    ("fractional", 0.2),
    ("fractional", 0.4),
    ("fractional", 0.5),
    ("quadratic", None),
    ("fractional", 0.6),
    ("fractional", 0.8),
    ("linear", None),
]


@dataclass
class Sec1:
    speeds: dict[tuple[str, str], dict[str, Any]]  # (key, discretization) -> summary
    eq47_here: dict[str, float]
    eq47_head_link: dict[str, float]


def section1() -> Sec1:
    """6-link robot, every waveform, fitting and projection."""
    speeds: dict[tuple[str, str], dict[str, Any]] = {}
    eq_here: dict[str, float] = {}
    eq_head: dict[str, float] = {}
    for shape, alpha in SEC1_WAVES:
        key = wave_key(shape, alpha)
        for disc in ("fitting", "projection"):
            ov = wave_overrides(shape, alpha) | {"waveform.discretization": disc}
            speeds[(key, disc)] = swim_summary("six_link", ov)
        eq_here[key] = eq47_for(shape, alpha)
        eq_head[key] = eq47_for(shape, alpha, head_drag=C_PAR_LINK)
        log(
            f"1. six_link {key:15s} fitting {speeds[(key, 'fitting')]['forward_speed']:.4f}"
            f"  projection {speeds[(key, 'projection')]['forward_speed']:.4f} m/s"
        )
    return Sec1(speeds, eq_here, eq_head)


def section1_md(s: Sec1) -> str:
    rows = []
    for shape, alpha in SEC1_WAVES:
        key = wave_key(shape, alpha)
        fit = s.speeds[(key, "fitting")]["forward_speed"]
        prj = s.speeds[(key, "projection")]["forward_speed"]
        ref = THESIS_EQ47.get(key)
        here = s.eq47_here[key]
        ref_str = f4(ref) if ref is not None else "–"
        base = ref if ref is not None else here
        rows.append(
            [
                key,
                f4(fit),
                f4(prj),
                ref_str,
                f4(here),
                f"{fit / base:.2f}",
                f"{prj / base:.2f}",
                f"{prj / fit:.2f}",
            ]
        )
    table = md_table(
        [
            "waveform",
            "ours, fitting (m/s)",
            "ours, projection (m/s)",
            "thesis-derived eq. (4.7) (m/s)",
            "eq. (4.7), this script (m/s)",
            "fitting / continuous",
            "projection / continuous",
            "projection / fitting",
        ],
        rows,
    )
    fit_h = s.speeds[("harmonic", "fitting")]["forward_speed"]
    ratios = [
        s.speeds[(wave_key(sh, a), "fitting")]["forward_speed"]
        / THESIS_EQ47.get(wave_key(sh, a), s.eq47_here[wave_key(sh, a)])
        for sh, a in SEC1_WAVES
    ]
    head_gain = s.eq47_head_link["harmonic"] / s.eq47_here["harmonic"]
    mean_speed_h = s.speeds[("harmonic", "fitting")]["mean_speed"]
    return f"""## 1. Six-link robot: speed per waveform

Prescribed shape (ideal joint servos), low-Re model, `six_link` config (6 tail links of 0.1 m plus
a 0.1 m head, c_par = {C_PAR_LINK:.5f} N s/m per link, c_perp = 2 c_par), 6 periods with the
first discarded. "Ours" is `summary["forward_speed"]` (m/s along the mean heading, head first);
`mean_speed` (net displacement / time) agrees with it to < 1 % at low Re (harmonic:
{mean_speed_h:.4f} m/s). "Continuous" is the thesis-derived eq. (4.7) value of
`docs/thesis-targets.md` §1.2 where it exists, otherwise (alpha_w = 0.5) the eq. (4.7) value
computed by this script. The ratio columns divide by that value.

{table}

- **Ours vs thesis-derived**: the fitting-discretized 6-link robot reaches
  {pct(min(ratios))}-{pct(max(ratios))} of the continuous-wave eq. (4.7) speed (harmonic
  {pct(fit_h / THESIS_EQ47["harmonic"])}). The thesis says its discretized/simulated 6-link robot is
  "30 - 40%" slower than the continuous wave, i.e. 60-70 % of it. Our harmonic and low-alpha_w
  waves sit at or just below the low end of that band, the Carangiform-like waves (whose tail-end
  amplitude is concentrated on the last links) inside or above it.
- **Why slower than eq. (4.7)**: eq. (4.7) balances only the x force of a continuous wave whose head
  stays on the axis (no sway, no yaw) and charges the head 6 pi mu r = {HEAD_DRAG_THESIS:.5f} N s/m.
  Our head is a free 0.1 m link (c_par = {C_PAR_LINK:.5f}, c_perp = {2 * C_PAR_LINK:.5f} N s/m)
  that recoils laterally and in yaw, which steals stroke amplitude from the tail, and the tail is
  six chords instead of a smooth curve. The head drag alone explains little: eq. (4.7) with the
  head's drag set to our head link's c_par gives {s.eq47_head_link["harmonic"]:.4f} m/s for the
  harmonic wave ({pct(head_gain)} of {s.eq47_here["harmonic"]:.4f}). Recoil and discretization
  dominate (section 2 separates the discretization part).
- **Projection vs fitting**: projection is slower for every wave (ratio column), as the thesis says
  (§4.1.3.2: fitting "implies a higher velocity"); projection shortens the chord amplitude.
- The order harmonic > fractional (falling with alpha_w) > linear holds for both methods; the
  quadratic Carangiform lands next to fractional alpha_w ≈ 0.4-0.5, as in eq. (4.7).
- **eq. (4.7) check**: this script's quadrature of eq. (4.7) reproduces the targets file to 3
  digits except at small alpha_w: alpha_w = 0.2 gives {s.eq47_here["fractional 0.2"]:.4f} against
  the file's 0.0512 (and 0.1: {eq47_for("fractional", 0.1):.4f} vs 0.0567). The slope of
  x^alpha_w is singular at the head; our grid is graded (x = lambda s^4) and converged to 4 digits,
  so the file's small-alpha_w values are probably 1-4 % high. The ratios above use the file's
  values as instructed.
"""


# --------------------------------------------------------------------------------------------
# 2. Speed vs number of tail links
# --------------------------------------------------------------------------------------------

N_US = [2, 3, 4, 5, 6, 8, 12, 16, 24, 32]
SEC2_WAVES: list[tuple[str, float | None]] = [
    ("harmonic", None),
    ("fractional", 0.5),
    ("linear", None),
]


def chain_overrides(n_u: int) -> dict[str, Any]:
    """The 0.6 m tail in n_u equal links plus the 0.1 m head, same drag per unit length."""
    l_tail = 0.6 / n_u
    c_par = [C_PAR_LINK * l_tail / LINK] * n_u + [C_PAR_LINK]
    return {
        "body.n_links": n_u + 1,
        "body.length": l_tail,
        "body.head_length": LINK,
        "body.c_par": c_par,
    }


def section2() -> dict[str, dict[int, float]]:
    """Forward speed (m/s) per waveform and N_u."""
    out: dict[str, dict[int, float]] = {}
    for shape, alpha in SEC2_WAVES:
        key = wave_key(shape, alpha)
        out[key] = {}
        for n_u in N_US:
            ov = chain_overrides(n_u) | wave_overrides(shape, alpha)
            out[key][n_u] = swim_summary("six_link", ov)["forward_speed"]
            log(f"2. {key:15s} N_u = {n_u:2d}: {out[key][n_u]:.4f} m/s")
    return out


def section2_md(sp: dict[str, dict[int, float]], eq_here: dict[str, float]) -> str:
    refs = {key: THESIS_EQ47.get(key, eq_here[key]) for key in sp}
    header = ["N_u", "tail link (m)"]
    for key in sp:
        header += [f"{key} (m/s)", "/ N_u=32", "/ continuous"]
    rows = []
    for n_u in N_US:
        row = [str(n_u), f"{0.6 / n_u:.4f}"]
        for key, d in sp.items():
            row += [f4(d[n_u]), pct(d[n_u] / d[32]), pct(d[n_u] / refs[key])]
        rows.append(row)
    ref_line = ", ".join(
        f"{key} {refs[key]:.4f} m/s" + ("" if key in THESIS_EQ47 else " (eq. (4.7), this script)")
        for key in sp
    )
    h = sp["harmonic"]
    conv = abs(h[32] - h[24]) / h[32]
    band = {
        key: (d[4] / d[32], d[8] / d[32]) for key, d in sp.items()
    }  # thesis: 4 -> ~70 %, 8 -> ~90 %
    band_txt = "; ".join(f"{k}: {pct(a)} at 4, {pct(b)} at 8" for k, (a, b) in band.items())
    return f"""## 2. Speed vs number of tail links

The same 0.6 m tail cut into N_u equal links (fitting discretization) plus the 0.1 m head, the
per-unit-length drag of the thesis robot kept: tail link c_par = {C_PAR_LINK:.5f} (l_tail / 0.1 m)
N s/m, head c_par = {C_PAR_LINK:.5f} N s/m, c_perp = 2 c_par, c_rot = c_perp l^2 / 12. Overrides:
`body.n_links = N_u + 1`, `body.length = 0.6 / N_u`, `body.head_length = 0.1`, `body.c_par` as a
list. N_u = 6 is exactly the `six_link` robot. "/ N_u=32" is the fraction of our own N_u = 32 value
(our model's continuum limit: N_u = 24 and 32 differ by {100 * conv:.1f} % for the harmonic wave);
"/ continuous" the fraction of the continuous-wave eq. (4.7) speed ({ref_line}).

![speed vs links](img/speed_vs_links.png)

{md_table(header, rows)}

- More links swim faster for every wave, as the thesis states (Fig. 6.4a), and the curve saturates.
- Relative to our own continuum limit: {band_txt}. The thesis quotes "about 70 - 90% of the ideal
  velocity with a set between four and eight links". Our 8-link numbers match that; at 4 links we
  are higher (harmonic, fractional) or lower (linear) than 70 %, depending on the wave.
- The thesis also says the fractional wave "requires a higher number of links to achieve a velocity
  closer to the ideal"; in our runs the linear wave converges slowest and the fractional
  alpha_w = 0.5 wave lies between harmonic and linear.
- N_u = 2 barely swims: two 0.3 m chords across one 0.6 m wavelength are nearly a reciprocal
  stroke.
- Even our continuum limit stays at {pct(h[32] / refs["harmonic"])} (harmonic) of eq. (4.7): the
  remaining gap is the free head's recoil (sway and yaw, absent from eq. (4.7)) and its larger drag,
  not discretization.
"""


def plot_section2(sp: dict[str, dict[int, float]], eq_here: dict[str, float]) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, (key, d) in enumerate(sp.items()):
        color = f"C{i}"
        ax.plot(N_US, [d[n] for n in N_US], "o-", color=color, label=f"{key} (ours)")
        ref = THESIS_EQ47.get(key, eq_here[key])
        ax.axhline(ref, color=color, ls="--", lw=1, label=f"{key}, eq. (4.7) continuous")
    ax.set_xscale("log", base=2)
    ax.set_xticks(N_US, [str(n) for n in N_US])
    save_plot(
        fig,
        ax,
        "speed_vs_links.png",
        "tail links N_u (0.6 m tail, fitting)",
        "forward speed (m/s)",
        "Speed vs number of tail links (low Re, prescribed shape)",
        ncol=2,
    )


# --------------------------------------------------------------------------------------------
# 3. Speed vs alpha_w
# --------------------------------------------------------------------------------------------

ALPHAS = [round(0.1 * i, 1) for i in range(11)]


def section3() -> dict[str, Any]:
    """6-link fractional speed vs alpha_w, both discretizations; harmonic and linear lines."""
    out: dict[str, Any] = {"fitting": [], "projection": [], "eq47": [], "lines": {}}
    for a in ALPHAS:
        for disc in ("fitting", "projection"):
            ov = wave_overrides("fractional", a) | {"waveform.discretization": disc}
            out[disc].append(swim_summary("six_link", ov)["forward_speed"])
        out["eq47"].append(eq47_for("fractional", a))
        log(
            f"3. alpha_w = {a:.1f}: fitting {out['fitting'][-1]:.4f}, "
            f"projection {out['projection'][-1]:.4f} m/s"
        )
    for shape in ("harmonic", "linear"):
        for disc in ("fitting", "projection"):
            ov = wave_overrides(shape, None) | {"waveform.discretization": disc}
            out["lines"][(shape, disc)] = swim_summary("six_link", ov)["forward_speed"]
    return out


def section3_md(s3: dict[str, Any]) -> str:
    rows = []
    for i, a in enumerate(ALPHAS):
        rows.append(
            [
                f"{a:.1f}",
                f4(s3["fitting"][i]),
                f4(s3["projection"][i]),
                f4(s3["eq47"][i]),
                f"{s3['fitting'][i] / s3['eq47'][i]:.2f}",
            ]
        )
    lines = s3["lines"]
    mono = all(b < a for a, b in zip(s3["fitting"], s3["fitting"][1:], strict=False))
    mono_p = all(b < a for a, b in zip(s3["projection"], s3["projection"][1:], strict=False))
    same0 = abs(s3["fitting"][0] - lines[("harmonic", "fitting")])
    same1 = abs(s3["fitting"][-1] - lines[("linear", "fitting")])
    return f"""## 3. Speed vs alpha_w (six-link robot)

Fractional wave, alpha_w = 0, 0.1, ..., 1, 6 periods (first discarded), low Re. Horizontal lines in
the plot: the harmonic and linear Carangiform waves of the same robot (ours). The dashed curve is
the continuous-wave eq. (4.7) computed by this script (thesis formula, Table 4.1).

![speed vs alpha](img/speed_vs_alpha.png)

{
        md_table(
            [
                "alpha_w",
                "ours, fitting (m/s)",
                "ours, projection (m/s)",
                "eq. (4.7), this script (m/s)",
                "fitting / eq. (4.7)",
            ],
            rows,
        )
    }

Harmonic (ours): fitting {lines[("harmonic", "fitting")]:.4f}, projection
{lines[("harmonic", "projection")]:.4f} m/s; linear Carangiform (ours): fitting
{lines[("linear", "fitting")]:.4f}, projection {lines[("linear", "projection")]:.4f} m/s.

- Speed falls monotonically with alpha_w: fitting {"yes" if mono else "**no**"}, projection
  {"yes" if mono_p else "**no**"}. The end points coincide with the classical waves
  (|alpha_w = 0 - harmonic| = {same0:.1e}, |alpha_w = 1 - linear| = {same1:.1e} m/s), so the
  fractional wave spans the harmonic-linear range as the thesis states (Fig. 4.1).
- The fraction of eq. (4.7) reached rises with alpha_w: the Carangiform-like envelopes put their
  amplitude on the last links, far from the head, so the head recoils less.
"""


def plot_section3(s3: dict[str, Any]) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(ALPHAS, s3["fitting"], "o-", color="C0", label="fractional, fitting (ours)")
    ax.plot(ALPHAS, s3["projection"], "s-", color="C1", label="fractional, projection (ours)")
    ax.plot(ALPHAS, s3["eq47"], "k--", lw=1, label="continuous, eq. (4.7) (this script)")
    lines = s3["lines"]
    for shape, ls in (("harmonic", "-"), ("linear", ":")):
        for disc, color in (("fitting", "C0"), ("projection", "C1")):
            ax.axhline(
                lines[(shape, disc)],
                color=color,
                ls=ls,
                lw=0.8,
                alpha=0.7,
                label=f"{shape}, {disc} (ours)",
            )
    save_plot(
        fig,
        ax,
        "speed_vs_alpha.png",
        "alpha_w",
        "forward speed (m/s)",
        "Six-link robot: speed vs fractional order alpha_w",
    )


# --------------------------------------------------------------------------------------------
# 4. Trajectory plot
# --------------------------------------------------------------------------------------------


def section4() -> dict[str, Any]:
    """Harmonic wave, 3 periods from rest pose, head path and body snapshots."""
    robot = flagellum.Robot("six_link", {"waveform.shape": "harmonic"})
    res = robot.swim(periods=3, transient_periods=0, samples_per_period=50)
    traj = res.trajectory
    lengths = np.asarray(robot.links["length"])
    fig, ax = plt.subplots(figsize=(8.0, 3.8))
    head = traj["head_pose"]
    ax.plot(head[:, 1], head[:, 2], "k-", lw=1.2, label="head centre")
    n_s = len(traj["time"])
    snaps = np.linspace(0, n_s - 1, 7).round().astype(int)
    cmap = plt.get_cmap("viridis")
    for j, idx in enumerate(snaps):
        pose = traj["link_pose"][idx]
        color = cmap(j / (len(snaps) - 1))
        for i in range(pose.shape[0]):
            th, x, y = pose[i]
            dx = 0.5 * lengths[i] * math.cos(th)
            dy = 0.5 * lengths[i] * math.sin(th)
            lw = 4.0 if i == pose.shape[0] - 1 else 2.0
            ax.plot([x - dx, x + dx], [y - dy, y + dy], "-", color=color, lw=lw)
        ax.plot([], [], "-", color=color, lw=2, label=f"t = {traj['time'][idx]:.2f} s")
    ax.set_aspect("equal")
    save_plot(
        fig,
        ax,
        "six_link_trajectory.png",
        "x (m)",
        "y (m)",
        "Six-link robot, harmonic wave, 3 periods (head drawn thick)",
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    log("4. trajectory plot written")
    return res.summary


def section4_md(summary: Mapping[str, Any]) -> str:
    dx, dy = summary["net_displacement"]
    return f"""## 4. Six-link trajectory (harmonic wave)

Three periods from the initial pose (no transient discarded), fitting discretization, low Re. The
black line is the head's centre; the coloured bodies are 7 snapshots (each link drawn as a segment
of its length along (cos theta, sin theta) through its centre; head thick). The head swims toward
+x (head first) and sways and yaws with the beat. Over these 3 periods: net displacement
({dx:.3f}, {dy:.3f}) m, forward speed {summary["forward_speed"]:.4f} m/s (includes the start-up
period).

![six-link trajectory](img/six_link_trajectory.png)
"""


# --------------------------------------------------------------------------------------------
# 5. Purcell swimmer
# --------------------------------------------------------------------------------------------

EPS = [0.02, 0.05, 0.1, 0.2, 0.4, 0.6]
PURCELL_PERIOD = 2.0
N_SAMPLES = 200


def loop_area(gait: Any) -> float:
    """Signed area (rad^2) of the spline loop traced by the two joint angles."""
    ts = np.linspace(0.0, PURCELL_PERIOD, 4001)[:-1]
    pts = np.array([gait.eval(float(t))[0] for t in ts])
    x, y = pts[:, 0], pts[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def purcell_run(robot: flagellum.Robot, angles: np.ndarray) -> tuple[float, float, float, float]:
    """(dx per cycle / L, signed dx per cycle / L, net rotation per cycle, loop area)."""
    times = np.arange(N_SAMPLES) * PURCELL_PERIOD / N_SAMPLES
    gait = robot.gait(times, angles, PURCELL_PERIOD)
    s = robot.swim(gait, periods=3, transient_periods=1).summary
    n = s["periods_measured"]
    disp = np.asarray(s["net_displacement"]) / n
    length = robot.body_length
    return (
        float(np.hypot(*disp) / length),
        float(disp[0] / length),
        float(s["net_rotation"] / n),
        loop_area(gait),
    )


def section5() -> dict[str, Any]:
    robot = flagellum.Robot("purcell")
    ratio_r = robot.links["c_perp"][0] / robot.links["c_par"][0]
    law = (ratio_r - 1.0) * 5.0 / 243.0
    w = 2.0 * math.pi / PURCELL_PERIOD
    times = np.arange(N_SAMPLES) * PURCELL_PERIOD / N_SAMPLES
    rows = []
    for eps in EPS:
        angles = np.column_stack([eps * np.cos(w * times), eps * np.sin(w * times)])
        dxl, sdx, rot, area = purcell_run(robot, angles)
        rows.append((eps, dxl, sdx, rot, area, law * math.pi * eps**2))
        log(f"5. Purcell circle eps = {eps}: |dx|/L = {dxl:.3e} (law {law * math.pi * eps**2:.3e})")
    # Square stroke, half-side 0.5 rad, joint 1 first then joint 2 (counter-clockwise).
    h = 0.5
    u = (np.arange(N_SAMPLES) / N_SAMPLES) * 4.0
    side = np.floor(u).astype(int)
    frac = u - side
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
    sq = corners[side] + (corners[side + 1] - corners[side]) * frac[:, None]
    sq_res = purcell_run(robot, sq)
    log(f"5. Purcell square: |dx|/L = {sq_res[0]:.3e}")
    return {"r": ratio_r, "law": law, "rows": rows, "square": sq_res, "L": robot.body_length}


def section5_md(s5: dict[str, Any]) -> str:
    law = s5["law"]
    rows = [
        [
            f"{eps:g}",
            f"{area:.4g}",
            f"{dxl:.4e}",
            f"{pred:.4e}",
            f"{dxl / pred:.3f}",
            f"{rot:.1e}",
        ]
        for eps, dxl, _sdx, rot, area, pred in s5["rows"]
    ]
    sq_abs, sq_sdx, sq_rot, sq_area = s5["square"]
    sign = "-x" if s5["rows"][0][2] < 0 else "+x"
    small = s5["rows"][0][1] / s5["rows"][0][5]
    return f"""## 5. Purcell's three-link swimmer

Built-in `purcell` config: three equal 0.1 m links (L = {s5["L"]:.1f} m), no head drag beyond the
links' own, r = c_perp / c_par = {s5["r"]:.2f}. Gait: alpha = eps (cos wt, sin wt), a periodic cubic
spline through {N_SAMPLES} samples over the {PURCELL_PERIOD:g} s period; 3 cycles, the first
discarded. Small-loop law (MODEL.md §5, exact RFT asymptote): |dx| / L = (r - 1) (5/243) A with
A = pi eps^2 (the loop area in rad^2), i.e. {law:.5f} A. Both columns are ours: simulated, and the
law evaluated for our r.

![Purcell ratio](img/purcell_ratio.png)

{
        md_table(
            [
                "eps (rad)",
                "loop area A (rad^2)",
                "|dx| / L per cycle (simulated)",
                "(r-1)(5/243) A (law)",
                "simulated / law",
                "net rotation per cycle (rad)",
            ],
            rows,
        )
    }

Square stroke of half-side 0.5 rad (Purcell's stroke, joint 1 then joint 2; spline-traced area
{sq_area:.3f} rad^2): |dx| / L = {sq_abs:.4e} per cycle against the small-loop law
{law * abs(sq_area):.4e} for its area, ratio {sq_abs / (law * abs(sq_area)):.3f}; net rotation
{sq_rot:.1e} rad per cycle.

- The small-loop limit is reproduced: simulated / law = {small:.4f} at eps = 0.02, falling
  below 1 for larger loops as MODEL.md says ("larger strokes fall below this small-loop law").
- The swimmer moves toward {sign}, i.e. toward the link-1 end, the end whose joint (joint 1, the
  cos wt one) leads; no net rotation (symmetric stroke).
"""


def plot_section5(s5: dict[str, Any]) -> None:
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    eps = [r[0] for r in s5["rows"]]
    ratio = [r[1] / r[5] for r in s5["rows"]]
    ax.plot(eps, ratio, "o-", label="circular loop (ours)")
    sq_abs, _, _, sq_area = s5["square"]
    ax.plot(
        [math.sqrt(abs(sq_area) / math.pi)],
        [sq_abs / (s5["law"] * abs(sq_area))],
        "s",
        color="C3",
        label="square, half-side 0.5 rad (at eps of equal area)",
    )
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="small-loop law")
    ax.set_xscale("log")
    save_plot(
        fig,
        ax,
        "purcell_ratio.png",
        "loop radius eps (rad)",
        "|dx|/L per cycle / ((r-1)(5/243) A)",
        "Purcell swimmer vs small-loop law",
    )


# --------------------------------------------------------------------------------------------
# 6. Medium Re
# --------------------------------------------------------------------------------------------


def per_period_speeds(traj: Mapping[str, np.ndarray], spp: int) -> np.ndarray:
    """Head displacement per period / period (m/s), magnitude, one value per period."""
    t = traj["time"]
    xy = traj["head_pose"][:, 1:3]
    idx = np.arange(0, len(t), spp)
    d = np.diff(xy[idx], axis=0)
    return np.hypot(d[:, 0], d[:, 1]) / np.diff(t[idx])


def section6() -> dict[str, Any]:
    out: dict[str, Any] = {}
    # IPMC robot.
    ipmc = flagellum.Robot("ipmc_3link")
    res = ipmc.swim(periods=20, transient_periods=10)
    s = res.summary
    fl = ipmc.config["fluid"]
    nu = fl["viscosity"] / fl["density"]
    wf = ipmc.config["waveform"]
    out["ipmc"] = {
        "summary": s,
        "nu": nu,
        "Re": s["forward_speed"] * s["body_length"] / nu,
        "wave": wf,
        "per_period": per_period_speeds(res.trajectory, 50),
    }
    log(f"6. IPMC: {s['forward_speed']:.4e} m/s")
    # Six-link, low vs medium Re, harmonic wave; 30 periods to check settling.
    for model in ("low_re", "medium_re"):
        robot = flagellum.Robot("six_link", {"model": model, "waveform.shape": "harmonic"})
        r = robot.swim(periods=30, transient_periods=10)
        pp = per_period_speeds(r.trajectory, 50)
        sm = r.summary
        out[model] = {
            "summary": sm,
            "per_period": pp,
            "speed_10_20": float(np.mean(pp[10:20])),
            "speed_20_30": float(np.mean(pp[20:30])),
            "heading_0": float(r.trajectory["head_pose"][0, 0]),
            "heading_10": float(r.trajectory["head_pose"][500, 0]),
            "heading_end": float(r.trajectory["head_pose"][-1, 0]),
        }
        log(f"6. six_link {model}: {sm['forward_speed']:.4f} m/s")
    return out


def section6_md(s6: dict[str, Any]) -> str:
    ip = s6["ipmc"]
    s = ip["summary"]
    wf = ip["wave"]
    vp = wf["wavelength"] * wf["frequency"]
    pp = ip["per_period"]
    rows6 = []
    for model in ("low_re", "medium_re"):
        d = s6[model]
        u = d["speed_10_20"]
        rows6.append(
            [
                model,
                f4(u),
                f4(d["speed_20_30"]),
                f4(d["per_period"][0]),
                f"{RHO * u * 0.7 / MU:.0f}",
                f"{RHO * u * LINK / MU:.0f}",
                f"{d['heading_10'] - d['heading_0']:.3f}",
                f"{d['heading_end'] - d['heading_10']:.1e}",
            ]
        )
    lo = s6["low_re"]["speed_10_20"]
    me = s6["medium_re"]["speed_10_20"]
    return f"""## 6. Medium Reynolds number

### 6.1 IPMC three-link robot (`ipmc_3link`, medium-Re model)

Three 10 mm flat links in water (mu = {1000 * ip["nu"] * 1000:.1f} mPa s, nu = {
        ip["nu"]:.1e} m^2/s),
linear Carangiform wave with the config's amplitude {1000 * wf["amplitude"]:.1f} mm, wavelength
{1000 * wf["wavelength"]:.0f} mm, f = {wf["frequency"]:g} Hz (V_p = {1000 * vp:.0f} mm/s), fitting
discretization; 20 periods, the first 10 discarded.

{
        md_table(
            ["quantity", "value (ours)"],
            [
                ["forward speed", f"{s['forward_speed'] * 1000:.2f} mm/s"],
                ["mean speed (net displacement / time)", f"{s['mean_speed'] * 1000:.2f} mm/s"],
                ["body length L", f"{s['body_length'] * 1000:.0f} mm"],
                ["speed", f"{s['speed_body_lengths']:.3f} BL/s"],
                ["speed / V_p", f"{s['forward_speed'] / vp:.2f}"],
                ["Reynolds number U L / nu", f"{ip['Re']:.0f}"],
                [
                    "per-period speed, periods 11-20 (min..max)",
                    f"{1000 * pp[10:].min():.2f}..{1000 * pp[10:].max():.2f} mm/s",
                ],
                ["net rotation over the 10 measured periods", f"{s['net_rotation']:.1e} rad"],
            ],
        )
    }

- **No thesis number to compare**: the thesis reports no IPMC swimming speed (docs/thesis-targets.md
  §0: only link deflections were identified and tracked; propulsion was never simulated or
  measured). Its own IPMC wave (Table 6.5) is f = 0.01 Hz, lambda = 32 mm, V_p = 0.32 mm/s, which
  bounds an RFT speed at about 0.01 BL/s; the config here uses a faster 1 Hz, 20 mm wave, so our
  number is a model prediction only, not a check.
- At Re ≈ {ip["Re"]:.0f} the RFT drag plus Morison added mass is a rough model; the added mass
  (reactive thrust) makes the speed a large fraction of V_p.

### 6.2 Six-link robot, low vs medium Re (harmonic wave)

Same robot and fluid (mu = 0.1 Pa s, rho = 964 kg/m^3), `model` overridden; medium Re adds the
link masses and added mass ca_perp = rho pi r^2 l (ca_par = 0). 30 periods; speed averaged over
periods 11-20 (as for the IPMC robot) and 21-30 (settling check). Re = rho U L / mu with
L = 0.7 m (whole body) and with l = 0.1 m (one link); docs/thesis-targets.md notes Re ≈ 440 for
the 0.7 m body at the eq. (4.7) speed.

{
        md_table(
            [
                "model",
                "speed, periods 11-20 (m/s)",
                "speed, periods 21-30 (m/s)",
                "speed, 1st period (m/s)",
                "Re (L = 0.7 m)",
                "Re (l = 0.1 m)",
                "heading change, periods 1-10 (rad)",
                "heading change, periods 11-30 (rad)",
            ],
            rows6,
        )
    }

- With inertia and added mass the 6-link robot swims {me / lo:.2f}x as fast as at low Re. The
  reactive (added-mass) force adds thrust that RFT lacks; at Re of several hundred the low-Re
  model the thesis uses in Ch. 4 (and eq. (4.7)) is not self-consistent (thesis-targets §6 item 3).
- Started from rest, the medium-Re robot turns through about
  {s6["medium_re"]["heading_10"] - s6["medium_re"]["heading_0"]:.1f} rad during the first
  periods (the impulsive start gives it an angular momentum that the fluid damps only slowly) and
  then swims straight; the low-Re robot has no such transient.
"""


# --------------------------------------------------------------------------------------------
# Assembly
# --------------------------------------------------------------------------------------------


def summary_md(
    s1: Sec1, s2: dict[str, dict[int, float]], s3: dict[str, Any], s5: dict[str, Any], s6: Any
) -> str:
    fit_h = s1.speeds[("harmonic", "fitting")]["forward_speed"]
    fit_l = s1.speeds[("linear", "fitting")]["forward_speed"]
    h = s2["harmonic"]
    small = s5["rows"][0][1] / s5["rows"][0][5]
    lo = s6["low_re"]["speed_10_20"]
    me = s6["medium_re"]["speed_10_20"]
    return f"""## Summary

1. **Agrees**: order harmonic > fractional (falling monotonically with alpha_w) > quadratic ≈
   fractional 0.4-0.5 > linear, fitting faster than projection, more links faster, matching every
   qualitative statement of the thesis (Figs. 4.1, 6.3, 6.4).
2. **Partly misses**: the 6-link robot (fitting) reaches {pct(fit_h / THESIS_EQ47["harmonic"])}
   (harmonic, {fit_h:.4f} m/s) to {pct(fit_l / THESIS_EQ47["linear"])} (linear, {fit_l:.4f} m/s)
   of the thesis-derived eq. (4.7) speed, against the thesis's "30-40 % slower" (60-70 %); the
   harmonic wave is slightly slower than claimed, the Carangiform waves faster.
3. **Why**: eq. (4.7) holds the head on the axis and charges it 6 pi mu r; our free head recoils (sway,
   yaw). Even with 32 tail links we reach only {pct(h[32] / THESIS_EQ47["harmonic"])} of eq. (4.7) for
   the harmonic wave, so recoil, not discretization, is most of the gap.
4. **Links**: relative to our 32-link limit, 4 links give {pct(h[4] / h[32])} and 8 links
   {pct(h[8] / h[32])} (harmonic), close to the thesis's 70-90 % at 8 links, above it at 4.
   Purcell's swimmer matches the exact small-loop law to {abs(1 - small) * 100:.2f} %.
5. **Medium Re**: the 6-link robot swims {me / lo:.1f}x faster with inertia and added mass
   ({me:.4f} vs {lo:.4f} m/s, Re ≈ {RHO * me * 0.7 / MU:.0f}); the IPMC robot swims
   {s6["ipmc"]["summary"]["forward_speed"] * 1000:.1f} mm/s (Re ≈ {s6["ipmc"]["Re"]:.0f}), for which the
   thesis has no number to compare.
"""


def main() -> int:
    IMG.mkdir(parents=True, exist_ok=True)
    log("1. six-link waveform table")
    s1 = section1()
    log("2. speed vs number of links")
    s2 = section2()
    eq_here = {wave_key(sh, a): eq47_for(sh, a) for sh, a in SEC2_WAVES}
    plot_section2(s2, eq_here)
    log("3. speed vs alpha_w")
    s3 = section3()
    plot_section3(s3)
    log("4. trajectory")
    s4 = section4()
    log("5. Purcell")
    s5 = section5()
    plot_section5(s5)
    log("6. medium Re")
    s6 = section6()

    header = f"""# The swimming engine against the thesis

Generated by `docs/scripts/engine_report.py` on {_dt.date.today().isoformat()}; regenerate with

    .venv/bin/python docs/scripts/engine_report.py

(from the repository root, about {time.perf_counter() - T0:.0f} s here). It rewrites this file and
`docs/img/*.png`. **Ours** = simulated by this repository (`flagellum.Robot(...).swim(...)`,
prescribed shape, ideal joint servos). **Thesis-derived** = the eq. (4.7) speeds in
`docs/thesis-targets.md` §1.2 (computed from the thesis's formula and Table 4.1; the thesis itself
prints no swimming speed). Speeds are in m/s unless stated.
"""
    parts = [
        header,
        summary_md(s1, s2, s3, s5, s6),
        section1_md(s1),
        section2_md(s2, eq_here),
        section3_md(s3),
        section4_md(s4),
        section5_md(s5),
        section6_md(s6),
    ]
    OUT.write_text("\n".join(p.rstrip() + "\n" for p in parts))
    log(f"wrote {OUT.relative_to(DOCS.parent)} and {len(list(IMG.glob('*.png')))} plots")
    return 0


if __name__ == "__main__":
    sys.exit(main())
