"""Reference measurements: force plates and marker motion capture.

Readers for vertical ground reaction force (plain text, CSV, European CSV, Excel
``.xlsx``, OpenSim ``.mot``, Vicon Nexus CSV, C3D analog channels) and marker
trajectories (OpenSim ``.trc``, Vicon Nexus CSV, C3D), and the reference jump heights
computed from them: flight time and impulse-momentum from the force, apex-minus-standing
from a marker the way paper 000 did it. Every unreadable file raises
:class:`~bayesjump.errors.InputError` with one line that names it.

May import: numpy, scipy, bayesjump.errors, bayesjump.classic (segmentation of the
marker trajectory), bayesjump.body (``body_prior``: the body term's priors learned from
motion capture, not re-exported here), openpyxl (xlsx, imported when needed),
optionally ezc3d.
"""

from bayesjump.reference._force import ForceJump as ForceJump
from bayesjump.reference._force import ForceRecord as ForceRecord
from bayesjump.reference._force import analyze_force as analyze_force
from bayesjump.reference._force import body_weight as body_weight
from bayesjump.reference._force import flight_threshold as flight_threshold
from bayesjump.reference._force import read_force as read_force
from bayesjump.reference._force import tare_offset as tare_offset
from bayesjump.reference._mocap import MarkerData as MarkerData
from bayesjump.reference._mocap import MarkerJump as MarkerJump
from bayesjump.reference._mocap import marker_jump_heights as marker_jump_heights
from bayesjump.reference._mocap import read_c3d as read_c3d
from bayesjump.reference._mocap import read_markers as read_markers
from bayesjump.reference._mocap import read_trc as read_trc
from bayesjump.reference._mocap import read_vicon_trajectories as read_vicon_trajectories

__all__ = [
    "ForceJump",
    "ForceRecord",
    "MarkerData",
    "MarkerJump",
    "analyze_force",
    "body_weight",
    "flight_threshold",
    "marker_jump_heights",
    "read_c3d",
    "read_force",
    "read_markers",
    "read_trc",
    "read_vicon_trajectories",
    "tare_offset",
]
