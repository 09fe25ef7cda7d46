"""Video to trajectory: reading videos, ArUco, face and pose tracking, overlays.

The only package that imports OpenCV and PyAV (besides the renderer
``bayesjump.simulate.render``, which draws with OpenCV and writes through
:mod:`bayesjump.track.encode`). May import: numpy, cv2, av, tqdm, bayesjump.errors,
bayesjump._io, bayesjump.trajectory; mediapipe (the optional pose extra) only inside
:mod:`bayesjump.track.pose`, imported when a pose tracker is built. Pixel coordinates
are continuous (pixel ``i`` spans ``[i, i + 1)``), as in :mod:`bayesjump.camera`.
"""

from bayesjump.track.aruco import DEFAULT_DICTIONARY as DEFAULT_DICTIONARY
from bayesjump.track.aruco import DICTIONARIES as DICTIONARIES
from bayesjump.track.aruco import ArucoTracker as ArucoTracker
from bayesjump.track.aruco import Detection as Detection
from bayesjump.track.aruco import marker_centre as marker_centre
from bayesjump.track.encode import VideoWriter as VideoWriter
from bayesjump.track.face import FaceTracker as FaceTracker
from bayesjump.track.face import load_face_detector as load_face_detector
from bayesjump.track.overlay import OverlayJump as OverlayJump
from bayesjump.track.overlay import overlay_jumps as overlay_jumps
from bayesjump.track.overlay import write_overlay as write_overlay
from bayesjump.track.pose import PoseTracker as PoseTracker
from bayesjump.track.pose import pose_available as pose_available
from bayesjump.track.run import TRACKER_NAMES as TRACKER_NAMES
from bayesjump.track.run import make_tracker as make_tracker
from bayesjump.track.run import track_video as track_video
from bayesjump.track.video import VIDEO_SUFFIXES as VIDEO_SUFFIXES
from bayesjump.track.video import Frame as Frame
from bayesjump.track.video import VideoInfo as VideoInfo
from bayesjump.track.video import VideoReader as VideoReader
from bayesjump.track.video import looks_like_video as looks_like_video

__all__ = [
    "DEFAULT_DICTIONARY",
    "DICTIONARIES",
    "TRACKER_NAMES",
    "VIDEO_SUFFIXES",
    "ArucoTracker",
    "Detection",
    "FaceTracker",
    "Frame",
    "OverlayJump",
    "PoseTracker",
    "VideoInfo",
    "VideoReader",
    "VideoWriter",
    "load_face_detector",
    "looks_like_video",
    "make_tracker",
    "marker_centre",
    "pose_available",
    "track_video",
    "write_overlay",
]
