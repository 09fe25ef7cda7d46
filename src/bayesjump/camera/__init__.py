"""Camera model: pinhole with pitch and Brown–Conrady radial distortion, in pure JAX.

World frame: ``X_m`` lateral (towards the image's right), ``Y_m`` height above the
floor (up), ``Z_m`` horizontal distance from the camera along its unpitched optical
axis; the camera centre is at ``(0, camera_height_m, 0)``. Pitch positive = looking up.
Image rows grow downward; the principal point is the image centre.

Layering: imports only ``bayesjump._jax``, ``bayesjump.errors``, JAX and the standard
library (DESIGN.md §3). Every function is jit-, vmap- and grad-able.
"""

from bayesjump.camera._projection import camera_frame as camera_frame
from bayesjump.camera._projection import distort as distort
from bayesjump.camera._projection import focal_from_vfov as focal_from_vfov
from bayesjump.camera._projection import metres_per_px as metres_per_px
from bayesjump.camera._projection import project as project
from bayesjump.camera._projection import undistort as undistort
from bayesjump.camera._projection import unproject as unproject
from bayesjump.camera._spec import META_KEYS as META_KEYS
from bayesjump.camera._spec import CameraSpec as CameraSpec

__all__ = [
    "META_KEYS",
    "CameraSpec",
    "camera_frame",
    "distort",
    "focal_from_vfov",
    "metres_per_px",
    "project",
    "undistort",
    "unproject",
]
