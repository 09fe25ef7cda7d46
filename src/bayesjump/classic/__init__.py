"""Paper 000's classic algorithm (NumPy/SciPy only; ``batched`` adds a JAX version).

May import: numpy, scipy, bayesjump.trajectory, bayesjump.errors, bayesjump.gravity.
"""

from bayesjump.classic.analyze import JumpResult as JumpResult
from bayesjump.classic.analyze import analyze_trajectory as analyze_trajectory
from bayesjump.classic.config import PROTOCOLS as PROTOCOLS
from bayesjump.classic.config import ClassicConfig as ClassicConfig
from bayesjump.classic.fit import Parabola as Parabola
from bayesjump.classic.fit import fit_parabola as fit_parabola
from bayesjump.classic.fit import flight_time_height_m as flight_time_height_m
from bayesjump.classic.fit import jump_height_m as jump_height_m
from bayesjump.classic.fit import scale_m_per_px as scale_m_per_px
from bayesjump.classic.segment import amplitude_px as amplitude_px
from bayesjump.classic.segment import find_jumps as find_jumps
from bayesjump.classic.segment import free_fall_indices as free_fall_indices
from bayesjump.classic.segment import quiet_window as quiet_window
from bayesjump.classic.segment import standing_level as standing_level
from bayesjump.classic.segment import still_stretch as still_stretch

__all__ = [
    "PROTOCOLS",
    "ClassicConfig",
    "JumpResult",
    "Parabola",
    "amplitude_px",
    "analyze_trajectory",
    "find_jumps",
    "fit_parabola",
    "flight_time_height_m",
    "free_fall_indices",
    "jump_height_m",
    "quiet_window",
    "scale_m_per_px",
    "standing_level",
    "still_stretch",
]
