"""Reference measurements: force plates and marker motion capture (NumPy/SciPy only).

Readers for vertical ground reaction force (plain text, CSV, OpenSim ``.mot``) and
marker trajectories (OpenSim ``.trc``; C3D through ezc3d when it is installed), and the
reference jump heights computed from them: flight time and impulse-momentum from the
force, apex-minus-standing from a marker the way paper 000 did it.

May import: numpy, scipy, bayesjump.errors, bayesjump.classic (segmentation of the
marker trajectory), optionally ezc3d.
"""

from bayesjump.reference._force import ForceJump as ForceJump
from bayesjump.reference._force import ForceRecord as ForceRecord
from bayesjump.reference._force import analyze_force as analyze_force
from bayesjump.reference._force import body_weight as body_weight
from bayesjump.reference._force import read_force as read_force
from bayesjump.reference._mocap import MarkerData as MarkerData
from bayesjump.reference._mocap import MarkerJump as MarkerJump
from bayesjump.reference._mocap import marker_jump_heights as marker_jump_heights
from bayesjump.reference._mocap import read_c3d as read_c3d
from bayesjump.reference._mocap import read_trc as read_trc

__all__ = [
    "ForceJump",
    "ForceRecord",
    "MarkerData",
    "MarkerJump",
    "analyze_force",
    "body_weight",
    "marker_jump_heights",
    "read_c3d",
    "read_force",
    "read_trc",
]
