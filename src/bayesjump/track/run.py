"""Run a tracker over a video and collect a :class:`~bayesjump.trajectory.Trajectory`."""

from __future__ import annotations

import inspect
import math
from pathlib import Path
from typing import Protocol

import numpy as np

from bayesjump.errors import TrackingError
from bayesjump.track.aruco import DEFAULT_DICTIONARY, ArucoTracker, Detection
from bayesjump.track.camera import CameraMotion
from bayesjump.track.video import VideoReader
from bayesjump.trajectory import Trajectory

__all__ = ["TRACKER_NAMES", "Tracker", "decode_meta", "make_tracker", "track_video"]

#: Trackers by name: an ArUco marker, the face, the pelvis of a pose model (optional extra).
TRACKER_NAMES = ("aruco", "face", "pose")

#: The camera's motion is measured at most this often (Hz) and interpolated between:
#: a hand's sway and tremor are below 15 Hz, and at 240 fps measuring every frame would
#: cost as much as decoding it.
CAMERA_RATE_HZ = 120.0

#: Frames kept (spread over the video) to explain a marker that was never found.
N_SAMPLE_FRAMES = 4
SAMPLE_EVERY = 97


class Tracker(Protocol):
    """What :func:`track_video` needs from a tracker.

    Optional: an ``update`` that takes ``t_s`` (the frame's time) gets it, and a
    ``finish(t_s, detections)`` method may replace the collected detections at the end
    (the face tracker follows several faces and returns the one that jumps).
    """

    name: str

    def update(self, image: np.ndarray) -> Detection | None: ...

    def meta(self) -> dict[str, str]: ...

    def not_found_message(self, n_frames: int, samples: list[np.ndarray]) -> str: ...


def make_tracker(
    tracker: str = "aruco",
    *,
    dictionary: str = DEFAULT_DICTIONARY,
    marker_id: int | None = None,
    face_model: str | Path | None = None,
) -> Tracker:
    """Build a tracker by name (``aruco``, ``face`` or ``pose``).

    Raises
    ------
    InputError
        Unknown name; ``pose`` without the optional extra (the message says how to
        install it).
    """
    if tracker == "aruco":
        return ArucoTracker(dictionary, marker_id)
    if tracker == "face":
        from bayesjump.track.face import FaceTracker

        return FaceTracker(model=face_model)
    if tracker == "pose":
        from bayesjump.track.pose import PoseTracker

        return PoseTracker()
    from bayesjump.errors import InputError

    raise InputError(f"unknown tracker {tracker!r}; choose {', '.join(TRACKER_NAMES)}")


def _assemble(
    t: list[float],
    det: list[Detection | None],
    *,
    meta: dict[str, str],
    source: str,
    camera: list[tuple[float, float]] | None = None,
) -> Trajectory:
    n = len(t)
    x = np.full(n, math.nan)
    y = np.full(n, math.nan)
    size = np.full(n, math.nan)
    corners = np.full((n, 8), math.nan)
    has_corners = False
    extra: dict[str, np.ndarray] = {}
    for i, d in enumerate(det):
        if d is None:
            continue
        x[i], y[i], size[i] = d.x_px, d.y_px, d.size_px
        if d.corners is not None:
            has_corners = True
            corners[i] = np.asarray(d.corners, dtype=float).ravel()
        for k, v in (d.extra or {}).items():
            extra.setdefault(k, np.full(n, math.nan))[i] = v
    valid = np.isfinite(x) & np.isfinite(y)
    if has_corners:
        for k in range(4):
            extra[f"corner{k}_x_px"] = corners[:, 2 * k]
            extra[f"corner{k}_y_px"] = corners[:, 2 * k + 1]
    if camera is not None and len(camera) == n:
        shift = _fill_camera(np.asarray(t, dtype=float), camera)
        extra["camera_dx_px"], extra["camera_dy_px"] = shift[:, 0], shift[:, 1]
    meta = dict(meta)
    meta["n_frames"] = str(n)
    meta["n_missing"] = str(int(n - np.count_nonzero(valid)))
    meta["n_gaps"] = str(_count_gaps(valid))
    if n > 1:
        meta["fps"] = f"{1.0 / float(np.median(np.diff(t))):.6g}"
    return Trajectory(
        t_s=np.asarray(t, dtype=float),
        x_px=x,
        y_px=y,
        size_px=size,
        valid=valid,
        meta=meta,
        extra=extra,
        source=source,
    )


def decode_meta(video: VideoReader, *, fault: str | None = None) -> dict[str, str]:
    """Header entries that say what decoding left out (none when nothing was).

    ``n_frames_announced`` and ``edit_list`` when fewer frames decoded than the
    container announces; ``damaged_s`` (``t0-t1`` stretches, space separated) when
    damaged frames were skipped; ``decode_fault`` when decoding stopped early.
    """
    meta: dict[str, str] = {}
    if video.note is not None:
        meta["n_frames_announced"] = str(video.info.n_frames)
        meta["edit_list"] = "yes" if video.info.edit_list else "no"
    if video.damage:
        meta["damaged_s"] = " ".join(f"{a:.6f}-{b:.6f}" for a, b in video.damage)
    fault = fault or (f"{video.path}: {video.fault}" if video.fault else None)
    if video.n_damaged:
        meta["n_frames_damaged"] = str(video.n_damaged)
    if fault:
        meta["decode_fault"] = fault
    return meta


def _fill_camera(t: np.ndarray, camera: list) -> np.ndarray:
    """Camera shifts per frame, (frame, 2): frames not measured (None) interpolated in time.

    A frame whose measurement failed (NaN) stays NaN, and so do the frames between it
    and its measured neighbours.
    """
    n = t.size
    out = np.full((n, 2), np.nan)
    measured = np.array([c is not None for c in camera], dtype=bool)
    if not measured.any():
        return out
    vals = np.array([c for c in camera if c is not None], dtype=float).reshape(-1, 2)
    for k in range(2):
        out[:, k] = np.interp(t, t[measured], vals[:, k])
    return out


def _count_gaps(valid: np.ndarray) -> int:
    """Runs of missing frames after the first detection and before the last one."""
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return 0
    inner = ~valid[idx[0] : idx[-1] + 1]
    return int(np.count_nonzero(np.diff(inner.astype(int)) == 1) + (inner[0] if inner.size else 0))


def track_video(
    path: str | Path,
    tracker: str | Tracker = "aruco",
    *,
    dictionary: str = DEFAULT_DICTIONARY,
    marker_id: int | None = None,
    face_model: str | Path | None = None,
    progress: bool = False,
    prefetch: int = 8,
    max_frames: int | None = None,
    camera_motion: bool = True,
) -> Trajectory:
    """Track a marker or face through a video; one trajectory row per frame.

    Parameters
    ----------
    path
        The video.
    tracker
        ``"aruco"`` (default), ``"face"``, ``"pose"`` (optional extra), or a tracker
        object.
    dictionary, marker_id
        ArUco dictionary and marker (None: the first marker seen).
    face_model
        OpenCV DNN face detector file for the face tracker (None: Haar cascade).
    progress
        Show a progress bar on stderr.
    prefetch
        Frames decoded ahead in a background thread (0: no thread).
    max_frames
        Stop after this many frames (for previews and tests).
    camera_motion
        Measure the camera's own motion on the background
        (:class:`~bayesjump.track.camera.CameraMotion`; at most ``CAMERA_RATE_HZ``
        times a second, interpolated between) as columns ``camera_dx_px,
        camera_dy_px``.

    Returns
    -------
    Trajectory
        Container timestamps, tracked point (NaN and ``valid = 0`` where nothing was
        found), ``size_px``; ArUco corners and the camera motion as extra columns;
        header with the source, frame size, rotation, tracker, dictionary and marker
        id, frame and gap counts, and what decoding left out (:func:`decode_meta`).

    Raises
    ------
    TrackingError
        Unreadable timestamps, or nothing found in any frame. The exception's
        ``partial`` attribute holds the trajectory tracked before the fault (or None),
        so callers can keep it; its header's ``decode_fault`` says what happened.

    Notes
    -----
    Fewer frames than announced (an edit list), damaged frames skipped in the middle,
    and decoding that stops early are not errors: the trajectory holds the frames that
    decoded and its header says what was left out (:func:`decode_meta`).
    InputError
        Missing file or not a video.
    """
    trk = (
        make_tracker(tracker, dictionary=dictionary, marker_id=marker_id, face_model=face_model)
        if isinstance(tracker, str)
        else tracker
    )
    # trackers whose update takes the frame's time (the face tracker's motion gate) get it
    timed = "t_s" in inspect.signature(trk.update).parameters
    t: list[float] = []
    det: list[Detection | None] = []
    samples: list[np.ndarray] = []
    cam = CameraMotion() if camera_motion else None
    shifts: list[tuple[float, float] | None] = []
    where = (math.nan, math.nan)  # the subject's last column and size, for the camera
    # the camera's band is sized in marker sides; a tracker whose size_px is another
    # body length (the pose's torso) says how many marker sides one size_px is
    band_scale = float(getattr(trk, "size_in_marker_sides", 1.0))
    t_cam = -math.inf  # when the camera was last measured
    with VideoReader(path, progress=progress, prefetch=prefetch) as video:
        info = video.info
        meta = info.to_meta()

        def build() -> Trajectory:
            # a tracker that follows several candidates picks its trajectory at the end
            finish = getattr(trk, "finish", None)
            return _assemble(
                t,
                finish(t, det) if finish is not None else det,
                meta={**meta, **trk.meta()},
                source=str(path),
                camera=shifts if cam is not None else None,
            )

        try:
            for frame in video:
                t.append(frame.t_s)
                d = trk.update(frame.image, t_s=frame.t_s) if timed else trk.update(frame.image)
                det.append(d)
                if cam is not None:
                    if d is not None:
                        where = (d.x_px, d.size_px * band_scale)
                    if frame.t_s - t_cam >= 1.0 / CAMERA_RATE_HZ - 1e-6:
                        grey = frame.grey if frame.grey is not None else frame.image
                        shifts.append(cam.update(grey, *where))
                        t_cam = frame.t_s
                    else:
                        shifts.append(None)  # between measurements: interpolated
                if d is None and frame.index % SAMPLE_EVERY == 0 and len(samples) < N_SAMPLE_FRAMES:
                    samples.append(frame.image.copy())
                if max_frames is not None and len(t) >= max_frames:
                    break
        except TrackingError as exc:
            exc.partial = build() if t else None
            if exc.partial is not None:
                exc.partial.meta.update(decode_meta(video, fault=str(exc)))
            raise
        finally:
            close = getattr(trk, "close", None)
            if close is not None and isinstance(tracker, str):
                close()  # a tracker built here (the pose graph) is freed here
        traj = build()
        traj.meta.update(decode_meta(video))
    if traj.n_valid == 0:
        exc = TrackingError(f"{path}: " + trk.not_found_message(traj.n_frames, samples))
        exc.partial = traj
        raise exc
    return traj
