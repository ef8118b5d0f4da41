"""flagellum: a fast Rust simulator of flagellum-like swimming robots.

The public API: :class:`Robot` (build from a config, swim under a waveform or gait,
step under joint torques), :func:`load_config` and :func:`builtin_names`, the joint
references :class:`Waveform` and :class:`Gait`, and :func:`read_gait_csv`.
"""

from ._core import Gait, Waveform, __version__
from .config import builtin_names, load_config, resolve_parameters
from .gait import read_gait_csv
from .robot import WAVE_SHAPES, Robot, SwimResult

__all__ = [
    "WAVE_SHAPES",
    "Gait",
    "Robot",
    "SwimResult",
    "Waveform",
    "__version__",
    "builtin_names",
    "load_config",
    "read_gait_csv",
    "resolve_parameters",
]
