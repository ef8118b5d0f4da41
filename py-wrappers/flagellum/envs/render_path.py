"""Top-view rasterizer of the navigation tasks (pure numpy, no display needed).

:func:`draw_navigation` draws, in a fixed world frame with equal aspect, a metric grid,
the waypoint path (segments already passed dimmer), the waypoints (the target
highlighted) with their acceptance circles, the head's trail, the robot (head red, tail
blue, as :mod:`.render`), the vessel's walls with the lumen shaded, and in the top-right
corner a flow panel: an arrow along the flow whose length is the centre-line speed over
the beat's largest speed, the speed in text, and a bar filled to the cardiac phase. A
scale bar (one grid step, labelled) sits bottom-left. The view logic and the scene are
here; the pixels are painted by :mod:`.raster`'s primitives (numpy masks over pixel
bounding boxes, stamps along frame-clipped polylines), so a 640x480 frame takes ~5-10 ms
(docs/render_path.md). :class:`.render.HumanViewer` shows these
frames as is; :class:`NavigationRenderer` keeps an env's trail and view between frames.
"""

from __future__ import annotations

import numpy as np

from .raster import (
    BACKGROUND,
    GRID,
    PixelMap,
    capsule,
    draw_links,
    rect,
    rings,
    segments,
    stroke,
    text,
    text_width,
    triangle,
)

#: The scene's RGB colours (the robot's HEAD and TAIL and the GRID come from :mod:`.raster`).
LUMEN = np.array([222, 234, 248], dtype=np.uint8)
WALL = np.array([150, 70, 70], dtype=np.uint8)
PATH = np.array([70, 70, 70], dtype=np.uint8)
PATH_DONE = np.array([190, 190, 185], dtype=np.uint8)
WAYPOINT = np.array([30, 140, 60], dtype=np.uint8)
WAYPOINT_DONE = np.array([160, 200, 170], dtype=np.uint8)
TARGET = np.array([240, 150, 0], dtype=np.uint8)
ACCEPTANCE = np.array([110, 185, 125], dtype=np.uint8)
TRAIL = np.array([130, 90, 180], dtype=np.uint8)
ARROW = np.array([0, 120, 170], dtype=np.uint8)
PHASE = np.array([200, 60, 140], dtype=np.uint8)
PANEL = np.array([255, 255, 255], dtype=np.uint8)
PANEL_EDGE = np.array([160, 160, 160], dtype=np.uint8)
TEXT = np.array([30, 30, 30], dtype=np.uint8)

_PALETTE = np.stack([BACKGROUND, LUMEN, GRID, WALL])

#: Smallest robot radius drawn, in pixels (the robot stays at least 2 px wide).
MIN_ROBOT_RADIUS_PX = 1.25


# ---------------------------------------------------------------- input checks


def _array(name: str, value, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"invalid input `{name}`: not a numeric array ({exc})") from None
    want = (
        "("
        + ", ".join("n" if s is None else str(s) for s in shape)
        + ("," * (len(shape) == 1))
        + ")"
    )
    if a.ndim != len(shape) or any(
        s is not None and s != d for s, d in zip(shape, a.shape, strict=True)
    ):
        raise ValueError(f"invalid input `{name}`: shape must be {want}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"invalid input `{name}`: every value must be finite")
    return a


def _scalar(name: str, value, lo: float | None = None, strict: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid input `{name}`: must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"invalid input `{name}`: must be finite, got {v}")
    if lo is not None and (v < lo or (strict and v == lo)):
        raise ValueError(f"invalid input `{name}`: must be {'>' if strict else '>='} {lo}, got {v}")
    return v


def _check_vessel(vessel):
    """``vessel`` as (axis point (2,), unit axis direction (2,), radius > 0), or None."""
    if vessel is None:
        return None
    try:
        a, d, radius = vessel
    except (TypeError, ValueError):
        raise ValueError(
            "invalid input `vessel`: must be (axis_point, axis_direction, radius)"
        ) from None
    a = _array("vessel", a, (2,))
    d = _array("vessel", d, (2,))
    nd = float(np.hypot(*d))
    if abs(nd - 1.0) > 1e-6:
        raise ValueError(
            f"invalid input `vessel`: axis_direction must be a unit vector, got norm {nd}"
        )
    return (a, d / nd, _scalar("vessel", radius, 0.0, strict=True))


def nice_step(span: float) -> float:
    """The grid step (m): the smallest 1, 2 or 5 times a power of ten >= ``span`` / 6."""
    raw = span / 6.0
    e = np.floor(np.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10**e >= raw * (1 - 1e-9):
            return float(m * 10**e)
    return float(10 ** (e + 1))  # pragma: no cover (the loop always returns)


# ---------------------------------------------------------------- scene


def default_view(
    poses: np.ndarray,
    lengths: np.ndarray,
    waypoints: np.ndarray,
    acceptance_radius: float,
    trail: np.ndarray | None = None,
    vessel: tuple[np.ndarray, np.ndarray, float] | None = None,
) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) m fitting the waypoints, the robot, the trail and the vessel's
    walls beside them (when the vessel's radius is at most their extent; a wider vessel
    would shrink the scene), plus a margin of 15 % of the larger extent (at least twice
    the acceptance radius and a fifth of a body length)."""
    t = np.stack([np.cos(poses[:, 0]), np.sin(poses[:, 0])], axis=1)
    half = 0.5 * lengths[:, None] * t
    pts = [waypoints, poses[:, 1:3] - half, poses[:, 1:3] + half]
    if trail is not None and len(trail):
        pts.append(trail)
    p = np.concatenate(pts)
    if vessel is not None and vessel[2] <= float(np.ptp(p, axis=0).max()):
        a, d, radius = vessel
        n = np.array([-d[1], d[0]])
        s = (p - a) @ d
        for si in (s.min(), s.max()):
            pts += [(a + si * d + radius * n)[None], (a + si * d - radius * n)[None]]
        p = np.concatenate(pts)
    lo, hi = p.min(axis=0), p.max(axis=0)
    margin = max(0.15 * float((hi - lo).max()), 2 * acceptance_radius, 0.2 * lengths.sum())
    return (lo[0] - margin, hi[0] + margin, lo[1] - margin, hi[1] + margin)


def _flow_panel(img, direction_px, flow, cardiac_phase) -> None:
    """The top-right panel: the flow arrow (anchored at the panel's arrow centre, length
    ``arrow_max_px`` times speed / max speed), the speed text and the cardiac phase bar."""
    h, w = img.shape[:2]
    x0, y0, pw, lmax, pad = _panel_geometry(w, h)
    has_flow = flow is not None
    bar_y = y0 + (2 * lmax + 2 * pad + 8 if has_flow else pad)
    text_y = bar_y + 10
    ph = (text_y + 5 + pad if has_flow else bar_y + 6 + pad) - y0
    rect(img, y0, x0, ph, pw, PANEL_EDGE)
    rect(img, y0 + 1, x0 + 1, ph - 2, pw - 2, PANEL)
    if has_flow:
        speed, vmax = flow
        centre = arrow_anchor_px(w, h)
        frac = 0.0 if vmax <= 0 else float(np.clip(speed / vmax, -1.0, 1.0))
        length = frac * lmax
        capsule(img, centre, centre, 1.5, TEXT)
        if abs(length) >= 1.0:
            u = direction_px * np.sign(length)
            tip = centre + abs(length) * u
            head = min(8.0, abs(length))
            base = tip - head * u
            nrm = np.array([-u[1], u[0]])
            stroke(img, np.array([centre, base]), 1.0, ARROW)
            triangle(img, tip, base + 0.5 * head * nrm, base - 0.5 * head * nrm, ARROW)
        label = f"{speed * 1e3:+.1f} mm/s" if max(vmax, abs(speed)) < 0.1 else f"{speed:+.3f} m/s"
        text(img, text_y, x0 + (pw - text_width(label)) // 2, label, TEXT)
        text(img, y0 + pad - 2, x0 + pad - 2, "flow", TEXT)
    if cardiac_phase is not None:
        lw = text(img, bar_y, x0 + pad, "beat", TEXT) + 3
        bx, bw = x0 + pad + lw, pw - 2 * pad - lw
        rect(img, bar_y - 1, bx, 7, bw, PANEL_EDGE)
        rect(img, bar_y, bx + 1, 5, bw - 2, PANEL)
        rect(img, bar_y, bx + 1, 5, round(cardiac_phase * (bw - 2)), PHASE)


def arrow_max_px(width: int, height: int) -> int:
    """Length (px) of the flow arrow at the beat's largest speed."""
    return max(12, min(width, height) // 10)


def _panel_geometry(width: int, height: int) -> tuple[int, int, int, int, int]:
    """The flow panel's left column, top row, width, arrow length and padding (px)."""
    lmax, pad = arrow_max_px(width, height), 6
    pw = 2 * lmax + 2 * pad + 8
    return width - pw - 8, 8, pw, lmax, pad


def arrow_anchor_px(width: int, height: int) -> np.ndarray:
    """(col, row) of the flow arrow's tail in a ``width`` x ``height`` frame."""
    x0, y0, pw, lmax, pad = _panel_geometry(width, height)
    return np.array([x0 + pw / 2, y0 + pad + lmax + 4], dtype=np.float64)


def draw_navigation(
    poses: np.ndarray,
    lengths: np.ndarray,
    radii: np.ndarray,
    waypoints: np.ndarray,
    target: int,
    acceptance_radius: float,
    trail: np.ndarray | None = None,
    vessel: tuple[np.ndarray, np.ndarray, float] | None = None,
    flow: tuple[float, float] | None = None,
    cardiac_phase: float | None = None,
    width: int = 640,
    height: int = 480,
    view: tuple[float, float, float, float] | None = None,
) -> np.ndarray:
    """Top view of a waypoint-navigation scene as an RGB ``uint8`` array (height, width, 3).

    ``poses`` (N, 3) are the links' (theta rad, x m, y m), index 0 the tail tip, with
    ``lengths`` and ``radii`` (N,) in m; ``waypoints`` (K+1, 2) m, the start first;
    ``target`` the index of the current target (1..K, K+1 once all are reached);
    ``acceptance_radius`` (m) is drawn around every waypoint not yet reached; ``trail``
    (T, 2) past head positions (m); ``vessel`` = (axis point (2,), axis direction (2,),
    radius m) draws both walls and shades the lumen; ``flow`` = (centre-line axial speed
    now, signed, + along the axis direction; the beat's largest |speed|) in m/s draws the
    arrow, ``cardiac_phase`` in [0, 1] the phase bar. ``view`` = (xmin, xmax, ymin, ymax) m
    is widened on one axis to equal aspect (default :func:`default_view`). Bad input raises
    ``ValueError`` naming the argument.
    """
    poses = _array("poses", poses, (None, 3))
    n = len(poses)
    if n == 0:
        raise ValueError("invalid input `poses`: needs at least one link")
    lengths = _array("lengths", lengths, (n,))
    radii = _array("radii", radii, (n,))
    if (lengths <= 0).any():
        raise ValueError("invalid input `lengths`: every link length must be > 0")
    if (radii < 0).any():
        raise ValueError("invalid input `radii`: every radius must be >= 0")
    waypoints = _array("waypoints", waypoints, (None, 2))
    k1 = len(waypoints)
    if k1 < 2:
        raise ValueError(f"invalid input `waypoints`: needs the start and >= 1 waypoint, got {k1}")
    if isinstance(target, bool) or not isinstance(target, (int, np.integer)):
        raise ValueError(f"invalid input `target`: must be an int, got {target!r}")
    target = int(target)
    if not 1 <= target <= k1:
        raise ValueError(f"invalid input `target`: must be in [1, {k1}], got {target}")
    acceptance_radius = _scalar("acceptance_radius", acceptance_radius, 0.0)
    if trail is not None:
        trail = _array("trail", trail, (None, 2))
    vessel = _check_vessel(vessel)
    if flow is not None:
        try:
            speed, vmax = flow
        except (TypeError, ValueError):
            raise ValueError("invalid input `flow`: must be (speed, max_speed)") from None
        flow = (_scalar("flow", speed), _scalar("flow", vmax, 0.0))
    if cardiac_phase is not None:
        cardiac_phase = _scalar("cardiac_phase", cardiac_phase, 0.0)
        if cardiac_phase > 1.0:
            raise ValueError(
                f"invalid input `cardiac_phase`: must be in [0, 1], got {cardiac_phase}"
            )
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 16:
            raise ValueError(f"invalid input `{name}`: must be an int >= 16, got {v!r}")
    width, height = int(width), int(height)
    if view is None:
        view = default_view(poses, lengths, waypoints, acceptance_radius, trail, vessel)
    else:
        v4 = _array("view", view, (4,))
        if not (v4[1] > v4[0] and v4[3] > v4[2]):
            raise ValueError(f"invalid input `view`: needs xmax > xmin and ymax > ymin, got {view}")
        view = tuple(v4.tolist())
    pm = PixelMap.from_view(view, width, height)
    mpp = pm.m_per_px
    xs, ys = pm.xs(), pm.ys()

    # The full-frame layers as one label image (0 background, 1 lumen, 2 grid, 3 wall),
    # turned into colours by a single palette lookup.
    wall_px = 3.0
    if vessel is not None:
        a, d, radius = vessel
        nrm = np.array([-d[1], d[0]])
        across = ((xs - a[0]) * nrm[0]).astype(np.float32)[None, :]
        dist = np.abs(across + ((ys - a[1]) * nrm[1]).astype(np.float32)[:, None])
        labels = (dist < radius).view(np.uint8)  # 1 in the lumen
    else:
        labels = np.zeros((height, width), dtype=np.uint8)
    step = nice_step(width * mpp)
    # One-pixel grid lines on the pixel nearest to every multiple of the step.
    kx = np.arange(np.ceil(xs[0] / step), np.floor(xs[-1] / step) + 1) * step
    ky = np.arange(np.ceil(ys[-1] / step), np.floor(ys[0] / step) + 1) * step
    gcols = np.rint((kx - pm.cx) / mpp + (width - 1) / 2).astype(np.int64)
    grows = np.rint((height - 1) / 2 - (ky - pm.cy) / mpp).astype(np.int64)
    labels[:, gcols[(gcols >= 0) & (gcols < width)]] = 2
    labels[grows[(grows >= 0) & (grows < height)], :] = 2
    if vessel is not None:
        labels[np.abs(dist - radius) <= wall_px * mpp] = 3
    img = np.empty((height, width, 3), dtype=np.uint8)
    np.take(_PALETTE, labels, axis=0, out=img)

    wp_px = pm.to_px(waypoints)
    done = np.arange(1, k1) < target  # segment i ends at waypoint i + 1
    segments(img, wp_px[:-1][done], wp_px[1:][done], 1.0, PATH_DONE)
    segments(img, wp_px[:-1][~done], wp_px[1:][~done], 1.0, PATH)
    rings(img, wp_px[target:], acceptance_radius / mpp, 0.6, ACCEPTANCE)
    if trail is not None and len(trail):
        stroke(img, pm.to_px(trail), 0.6, TRAIL)
    dot = max(3.0, min(width, height) / 160)
    for i in range(k1):
        if i == target:
            continue
        capsule(img, wp_px[i], wp_px[i], dot, WAYPOINT_DONE if i < target else WAYPOINT)
    if target < k1:
        capsule(img, wp_px[target], wp_px[target], 1.6 * dot, TARGET)

    draw_links(img, pm, poses, lengths, radii, MIN_ROBOT_RADIUS_PX, 1.5, joints_from_radius_px=3.0)

    if flow is not None or cardiac_phase is not None:
        dvec = vessel[1] if vessel is not None else np.array([1.0, 0.0])
        _flow_panel(img, np.array([dvec[0], -dvec[1]]), flow, cardiac_phase)

    # Scale bar: one grid step, bottom-left, labelled.
    bar = step / mpp
    label = f"{np.format_float_positional(step, trim='-')} m"
    r_bar, c_bar = height - 12, 12
    if bar + 24 < width:
        rect(img, r_bar - 1, c_bar, 3, round(bar), TEXT)
        rect(img, r_bar - 5, c_bar, 9, 2, TEXT)
        rect(img, r_bar - 5, c_bar + round(bar) - 2, 9, 2, TEXT)
        text(img, r_bar - 18, c_bar + (round(bar) - text_width(label, 2)) // 2, label, TEXT, 2)
    return img


class NavigationRenderer:
    """Per-episode drawing state for an env: the head's trail and a view fixed per episode.

    ``reset`` clears the trail and fits the view to the start (waypoints, robot, vessel);
    ``record`` (e.g. every step) and every ``frame`` append the head link's centre to the
    trail (the last ``trail_length`` kept); ``frame`` refits the view only when the robot
    leaves it, so a video does not zoom from frame to frame. ``lengths`` and ``radii`` (N,)
    are the links' (m).
    """

    def __init__(
        self,
        lengths: np.ndarray,
        radii: np.ndarray,
        width: int = 640,
        height: int = 480,
        trail_length: int = 1000,
    ) -> None:
        self.lengths = _array("lengths", lengths, (None,))
        self.radii = _array("radii", radii, (len(self.lengths),))
        if isinstance(trail_length, bool) or not isinstance(trail_length, (int, np.integer)):
            raise ValueError(f"invalid input `trail_length`: must be an int, got {trail_length!r}")
        if trail_length < 0:
            raise ValueError(f"invalid input `trail_length`: must be >= 0, got {trail_length}")
        self.size = (width, height)
        self.trail_length = int(trail_length)
        self.view: tuple[float, float, float, float] | None = None
        self._trail: list[np.ndarray] = []
        self._scene: dict = {}

    @property
    def trail(self) -> np.ndarray:
        """The head positions recorded since ``reset`` (T, 2) m, oldest first."""
        return np.array(self._trail, dtype=np.float64).reshape(-1, 2)

    def reset(
        self,
        poses: np.ndarray,
        waypoints: np.ndarray,
        acceptance_radius: float,
        vessel: tuple[np.ndarray, np.ndarray, float] | None = None,
    ) -> None:
        """Starts an episode: clears the trail and fits the view to the start."""
        poses = _array("poses", poses, (len(self.lengths), 3))
        waypoints = _array("waypoints", waypoints, (None, 2))
        acceptance_radius = _scalar("acceptance_radius", acceptance_radius, 0.0)
        vessel = _check_vessel(vessel)
        self._trail = []
        self._scene = dict(waypoints=waypoints, acceptance_radius=acceptance_radius, vessel=vessel)
        self.view = default_view(poses, self.lengths, waypoints, acceptance_radius, None, vessel)

    def record(self, poses: np.ndarray) -> np.ndarray:
        """Appends the head link's centre to the trail unless it is already the last point
        (an env may call this every step and render only some); returns ``poses`` checked."""
        if self.view is None:
            raise RuntimeError("NavigationRenderer used before reset()")
        poses = _array("poses", poses, (len(self.lengths), 3))
        head = poses[-1, 1:3].copy()
        if self.trail_length and not (self._trail and np.array_equal(self._trail[-1], head)):
            self._trail.append(head)
            del self._trail[: -self.trail_length]
        return poses

    def frame(
        self,
        poses: np.ndarray,
        target: int,
        flow: tuple[float, float] | None = None,
        cardiac_phase: float | None = None,
    ) -> np.ndarray:
        """Records the head and draws the frame (see :func:`draw_navigation`)."""
        poses = self.record(poses)
        assert self.view is not None  # record() raised before reset()
        xmin, xmax, ymin, ymax = self.view
        t = np.stack([np.cos(poses[:, 0]), np.sin(poses[:, 0])], axis=1)
        half = 0.5 * self.lengths[:, None] * t
        ends = np.concatenate([poses[:, 1:3] - half, poses[:, 1:3] + half])
        inside = (ends >= [xmin, ymin]) & (ends <= [xmax, ymax])
        if not inside.all():
            s = self._scene
            self.view = default_view(
                poses, self.lengths, s["waypoints"], s["acceptance_radius"], self.trail, s["vessel"]
            )
        w, h = self.size
        return draw_navigation(
            poses,
            self.lengths,
            self.radii,
            target=target,
            trail=self.trail if len(self._trail) > 1 else None,
            flow=flow,
            cardiac_phase=cardiac_phase,
            width=w,
            height=h,
            view=self.view,
            **self._scene,
        )
