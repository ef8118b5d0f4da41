"""Fractional-order tools from the Rust core: the Mittag-Leffler function, the
Grunwald-Letnikov derivative (batch and streaming) and Oustaloup's approximation of
s^gamma (continuous, and as a Tustin-discretized streaming filter)."""

from ._core import (
    GlDerivative,
    OustaloupFilter,
    gl_derivative,
    mittag_leffler,
    mittag_leffler_complex,
    oustaloup,
)

__all__ = [
    "GlDerivative",
    "OustaloupFilter",
    "gl_derivative",
    "mittag_leffler",
    "mittag_leffler_complex",
    "oustaloup",
]
