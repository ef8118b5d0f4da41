"""Raster primitives shared by the top-view renderers (pure numpy, no display needed).

:class:`PixelMap` maps world metres to pixels (equal aspect, y up); the primitives paint
into an RGB ``uint8`` image in pixel coordinates (column, row), each over its own
bounding box or as disc stamps along a frame-clipped, half-pixel-sampled polyline:
:func:`capsule` (a segment of given radius, or a disc), :func:`segments` and :func:`stroke`
(lines), :func:`rings`, :func:`triangle`, :func:`rect`, and :func:`text` in a 5-row bitmap
font (digits, sign and the few letters the labels use). :func:`draw_links` draws a robot
(tail links blue, head red, joints black) with them. :mod:`.render` (the Swim view) and
:mod:`.render_path` (the navigation scene) are built on this module.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

#: The robot's and the background's RGB colours, shared by every renderer.
BACKGROUND = np.array([245, 245, 240], dtype=np.uint8)
GRID = np.array([215, 215, 210], dtype=np.uint8)
TAIL = np.array([40, 90, 200], dtype=np.uint8)
HEAD = np.array([210, 50, 40], dtype=np.uint8)
JOINT = np.array([20, 20, 20], dtype=np.uint8)


@dataclass(frozen=True)
class PixelMap:
    """World (m) to pixel mapping: column j at x = cx + (j - (W-1)/2) m_per_px, row i at
    y = cy - (i - (H-1)/2) m_per_px (y up in the world, rows down in the image)."""

    cx: float
    cy: float
    m_per_px: float
    width: int
    height: int

    @classmethod
    def from_view(cls, view: tuple[float, float, float, float], width: int, height: int):
        """Equal-aspect map showing at least ``view`` = (xmin, xmax, ymin, ymax), centred on it."""
        xmin, xmax, ymin, ymax = view
        mpp = max((xmax - xmin) / width, (ymax - ymin) / height)
        return cls(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), mpp, width, height)

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) in m to (..., 2) float pixel coordinates (column, row)."""
        xy = np.asarray(xy, dtype=np.float64)
        col = (xy[..., 0] - self.cx) / self.m_per_px + (self.width - 1) / 2
        row = (self.height - 1) / 2 - (xy[..., 1] - self.cy) / self.m_per_px
        return np.stack([col, row], axis=-1)

    def xs(self) -> np.ndarray:
        """World x (m) of every pixel column."""
        return self.cx + (np.arange(self.width) - (self.width - 1) / 2) * self.m_per_px

    def ys(self) -> np.ndarray:
        """World y (m) of every pixel row."""
        return self.cy - (np.arange(self.height) - (self.height - 1) / 2) * self.m_per_px


def fill(img: np.ndarray, r0: int, c0: int, mask: np.ndarray, colour: np.ndarray) -> None:
    """Paints ``colour`` where ``mask`` (a window whose top-left pixel is (r0, c0)) is set."""
    h, w = img.shape[:2]
    rr0, cc0 = max(r0, 0), max(c0, 0)
    rr1, cc1 = min(r0 + mask.shape[0], h), min(c0 + mask.shape[1], w)
    if rr1 <= rr0 or cc1 <= cc0:
        return
    sub = mask[rr0 - r0 : rr1 - r0, cc0 - c0 : cc1 - c0]
    img[rr0:rr1, cc0:cc1][sub] = colour


def capsule(img: np.ndarray, a: np.ndarray, b: np.ndarray, r: float, colour) -> None:
    """Fills the pixels within ``r`` px of segment a-b (pixel coordinates (col, row))."""
    lo = np.floor(np.minimum(a, b) - r).astype(int)
    hi = np.ceil(np.maximum(a, b) + r).astype(int)
    h, w = img.shape[:2]
    if hi[0] < 0 or hi[1] < 0 or lo[0] >= w or lo[1] >= h:
        return
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [w - 1, h - 1])
    cols = np.arange(lo[0], hi[0] + 1, dtype=np.float64)[None, :]
    rows = np.arange(lo[1], hi[1] + 1, dtype=np.float64)[:, None]
    ab = b - a
    den = float(ab @ ab)
    if den > 0:
        s = np.clip(((cols - a[0]) * ab[0] + (rows - a[1]) * ab[1]) / den, 0.0, 1.0)
    else:
        s = np.zeros((1, 1))
    d2 = (cols - a[0] - s * ab[0]) ** 2 + (rows - a[1] - s * ab[1]) ** 2
    fill(img, lo[1], lo[0], d2 <= r * r, colour)


@functools.lru_cache(maxsize=16)
def _stamp(radius: float) -> tuple[np.ndarray, np.ndarray]:
    k = int(np.ceil(radius))
    dr, dc = np.mgrid[-k : k + 1, -k : k + 1]
    keep = dr**2 + dc**2 <= radius * radius + 1e-9
    return dr[keep], dc[keep]


def _clip_segments(p0: np.ndarray, p1: np.ndarray, lo: float, hi_c: float, hi_r: float):
    """Liang-Barsky clipping of segments p0-p1 (M, 2) to the box [lo, hi_c] x [lo, hi_r];
    returns the clipped ends and a mask of the segments with a visible part."""
    d = p1 - p0
    t0 = np.zeros(len(p0))
    t1 = np.ones(len(p0))
    keep = np.ones(len(p0), dtype=bool)
    for axis, hi in ((0, hi_c), (1, hi_r)):
        for p, q in ((-d[:, axis], p0[:, axis] - lo), (d[:, axis], hi - p0[:, axis])):
            par = p == 0
            keep &= ~(par & (q < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(par, 0.0, q / np.where(par, 1.0, p))
            t0 = np.where(~par & (p < 0), np.maximum(t0, t), t0)
            t1 = np.where(~par & (p > 0), np.minimum(t1, t), t1)
    keep &= t0 <= t1
    return p0 + t0[:, None] * d, p0 + t1[:, None] * d, keep


def stroke(img: np.ndarray, pts: np.ndarray, radius: float, colour) -> None:
    """Draws the polyline ``pts`` (M, 2) px as a ~(2 radius + 1) px wide line."""
    pts = np.asarray(pts, dtype=np.float64)
    if len(pts) == 0:
        return
    if len(pts) == 1:
        pts = np.concatenate([pts, pts])
    segments(img, pts[:-1], pts[1:], radius, colour)


def segments(img: np.ndarray, a: np.ndarray, b: np.ndarray, radius: float, colour) -> None:
    """Draws the segments a-b (M, 2) px ~(2 radius + 1) px wide: clips them to the frame,
    samples them every half pixel and stamps a disc at every sample."""
    h, w = img.shape[:2]
    m = radius + 1.0
    a, b, keep = _clip_segments(a, b, -m, w - 1 + m, h - 1 + m)
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return
    counts = np.ceil(np.hypot(*(b - a).T) / 0.5).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(a)), counts)
    first = np.cumsum(counts) - counts
    f = (np.arange(counts.sum()) - first[seg]) / np.maximum(counts[seg] - 1, 1)
    q = a[seg] + f[:, None] * (b - a)[seg]
    c = np.rint(q[:, 0]).astype(np.int64)
    r = np.rint(q[:, 1]).astype(np.int64)
    dr, dc = _stamp(radius)
    rr = (r[:, None] + dr[None, :]).ravel()
    cc = (c[:, None] + dc[None, :]).ravel()
    ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    img[rr[ok], cc[ok]] = colour


def rings(img, centres: np.ndarray, r: float, radius: float, colour) -> None:
    """Circles of ``r`` px around every centre (M, 2) px, as one batch of chords."""
    if r < 1.0 or len(centres) == 0:
        return
    n = int(np.clip(2 * np.pi * r / 2.0, 16, 4096))
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    circle = r * np.stack([np.cos(t), np.sin(t)], axis=1)
    pts = centres[:, None, :] + circle[None, :, :]
    segments(img, pts[:, :-1].reshape(-1, 2), pts[:, 1:].reshape(-1, 2), radius, colour)


def triangle(img, p0, p1, p2, colour) -> None:
    pts = np.array([p0, p1, p2], dtype=np.float64)
    lo = np.floor(pts.min(axis=0)).astype(int)
    hi = np.ceil(pts.max(axis=0)).astype(int)
    cols = np.arange(lo[0], hi[0] + 1, dtype=np.float64)[None, :]
    rows = np.arange(lo[1], hi[1] + 1, dtype=np.float64)[:, None]

    def edge(a, b):
        return (b[0] - a[0]) * (rows - a[1]) - (b[1] - a[1]) * (cols - a[0])

    e = [edge(pts[0], pts[1]), edge(pts[1], pts[2]), edge(pts[2], pts[0])]
    inside = ((e[0] >= 0) & (e[1] >= 0) & (e[2] >= 0)) | ((e[0] <= 0) & (e[1] <= 0) & (e[2] <= 0))
    fill(img, lo[1], lo[0], inside, colour)


def rect(img, r0: int, c0: int, h: int, w: int, colour) -> None:
    fill(img, r0, c0, np.ones((max(h, 0), max(w, 0)), dtype=bool), colour)


# 5-row bitmap glyphs for the labels (digits, sign, units).
_GLYPHS = {
    "0": ["###", "#.#", "#.#", "#.#", "###"],
    "1": [".#.", "##.", ".#.", ".#.", "###"],
    "2": ["###", "..#", "###", "#..", "###"],
    "3": ["###", "..#", "###", "..#", "###"],
    "4": ["#.#", "#.#", "###", "..#", "..#"],
    "5": ["###", "#..", "###", "..#", "###"],
    "6": ["###", "#..", "###", "#.#", "###"],
    "7": ["###", "..#", "..#", "..#", "..#"],
    "8": ["###", "#.#", "###", "#.#", "###"],
    "9": ["###", "#.#", "###", "..#", "###"],
    ".": [".", ".", ".", ".", "#"],
    "-": ["...", "...", "###", "...", "..."],
    "+": ["...", ".#.", "###", ".#.", "..."],
    " ": ["..", "..", "..", "..", ".."],
    "/": ["..#", "..#", ".#.", "#..", "#.."],
    "m": [".....", ".....", "##.#.", "#.#.#", "#.#.#"],
    "s": ["...", ".##", "#..", "..#", "##."],
    "a": ["...", "##.", "..#", "#.#", "###"],
    "b": ["#..", "#..", "##.", "#.#", "##."],
    "e": ["...", ".#.", "#.#", "##.", ".##"],
    "f": [".##", "#..", "##.", "#..", "#.."],
    "l": ["#", "#", "#", "#", "#"],
    "o": ["...", ".#.", "#.#", "#.#", ".#."],
    "t": [".#.", "###", ".#.", ".#.", "..#"],
    "w": [".....", ".....", "#...#", "#.#.#", ".#.#."],
}
_GLYPH_MASKS = {k: np.array([[c == "#" for c in row] for row in v]) for k, v in _GLYPHS.items()}


def text(img, r0: int, c0: int, label: str, colour, scale: int = 1) -> int:
    """Writes ``label`` with its top-left at (r0, c0); returns the width used (px)."""
    gap = np.zeros((5, 1), dtype=bool)
    mask = np.concatenate([m for ch in label for m in (_GLYPH_MASKS[ch], gap)], axis=1)
    if scale > 1:
        mask = np.kron(mask, np.ones((scale, scale), dtype=bool))
    fill(img, r0, c0, mask, colour)
    return mask.shape[1]


def text_width(label: str, scale: int = 1) -> int:
    """Width (px) that :func:`text` takes for ``label``."""
    return sum((_GLYPH_MASKS[ch].shape[1] + 1) * scale for ch in label)


def draw_links(
    img: np.ndarray,
    pm: PixelMap,
    poses: np.ndarray,
    lengths: np.ndarray,
    radii: np.ndarray,
    min_radius_px: float,
    joint_radius_px: float,
    joints_from_radius_px: float = 0.0,
) -> None:
    """Draws links (N, 3) = (theta rad, x m, y m) with ``lengths`` and ``radii`` (N,) m as
    capsules, the tail links blue and the last (the head) red, at least ``min_radius_px``
    wide; then a black dot of ``joint_radius_px`` on every joint when every link is at
    least ``joints_from_radius_px`` px in radius (the dots would hide a thinner robot)."""
    t = np.stack([np.cos(poses[:, 0]), np.sin(poses[:, 0])], axis=1)
    ends_a = pm.to_px(poses[:, 1:3] - 0.5 * lengths[:, None] * t)
    ends_b = pm.to_px(poses[:, 1:3] + 0.5 * lengths[:, None] * t)
    r_px = np.maximum(radii / pm.m_per_px, min_radius_px)
    n = len(poses)
    for i in range(n):
        capsule(img, ends_a[i], ends_b[i], r_px[i], HEAD if i == n - 1 else TAIL)
    if n > 1 and r_px.min() >= joints_from_radius_px:
        for i in range(n - 1):
            capsule(img, ends_b[i], ends_b[i], joint_radius_px, JOINT)
