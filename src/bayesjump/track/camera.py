"""The camera's own motion, measured on the background away from the subject.

A handheld phone moves: the whole picture shifts by tens of pixels during a jump, and
the tracked point moves with it, so the parabola fits the jump plus the hand. The
background is still in the world, so its image shift is the camera's motion.
:class:`CameraMotion` follows corner features of the background (Shi-Tomasi corners,
pyramidal Lucas-Kanade optical flow) from a key frame to every later frame, outside a
vertical band around the subject, and reports their median shift relative to the
first frame: ``camera_dx_px, camera_dy_px`` (image columns and rows; positive ``dy``
means the background moved down the image). A pure image translation is assumed: for
a phone turning by a small angle (or moving sideways) the background shifts almost
uniformly, and that shift is added to everything the tracker sees. :func:`stabilise`
subtracts it.

May import: numpy, cv2, bayesjump.errors, bayesjump.trajectory.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from bayesjump.errors import InputError
from bayesjump.trajectory import Trajectory

__all__ = ["CameraMotion", "stabilise"]

#: Features are sought on a copy scaled to at most this many rows (speed; LK is
#: sub-pixel, so the shift stays accurate to a fraction of a full-size pixel).
_WORK_ROWS = 480
#: Keep at least this many background features; re-detect below it.
_MIN_FEATURES = 15
_MAX_FEATURES = 100
#: A feature whose shift differs from the median by more than this (working px) is
#: dropped.
_OUTLIER_PX = 0.75
#: Half-width of the band around the subject kept free of features: this many of the
#: tracked point's ``size_px`` (an 8 cm marker: +-0.4 m, a body's half-width with room),
#: and at least this share of the frame width.
_BAND_SIZES = 5.0
_BAND_MIN_FRAC = 0.12
#: Frame margin (share of each side) without features: shifted frames have blank edges.
_EDGE_FRAC = 0.06


class CameraMotion:
    """Follow the background's shift through a video, frame by frame.

    Call :meth:`update` with every frame (and where the subject is), in order; it
    returns the cumulative background shift ``(dx_px, dy_px)`` relative to the first
    frame, in full-frame pixels, or NaNs when too little background is visible.

    Notes
    -----
    Features are found in a key frame, outside the subject's band, and followed from
    the key frame itself to every later frame (the previous frame's positions are
    only the starting guess), so errors do not add up frame after frame. The shift is
    the key frame's own shift plus the median motion of the features away from the
    subject; a feature that strays from that median by more than ``_OUTLIER_PX`` (it
    slid along an edge, or sits on something that moves) is dropped. When fewer than
    ``_MIN_FEATURES`` remain, the current frame becomes the key frame.
    """

    def __init__(self) -> None:
        self._key: np.ndarray | None = None
        self._key_pts = np.zeros((0, 1, 2), np.float32)
        self._cur_pts = np.zeros((0, 1, 2), np.float32)
        self._key_shift = np.zeros(2)
        self._scale = 1.0
        self._lk = {
            "winSize": (21, 21),
            "maxLevel": 3,
            "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01),
        }

    def _grey(self, image: np.ndarray) -> np.ndarray:
        h = image.shape[0]
        grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
        if h > _WORK_ROWS:
            self._scale = _WORK_ROWS / h
            grey = cv2.resize(
                grey, None, fx=self._scale, fy=self._scale, interpolation=cv2.INTER_AREA
            )
        return grey

    def _band(self, grey: np.ndarray, x_px: float, size_px: float) -> tuple[float, float]:
        w = grey.shape[1]
        half = _BAND_MIN_FRAC * w
        if math.isfinite(size_px) and size_px > 0:
            half = max(half, _BAND_SIZES * size_px * self._scale)
        xc = x_px * self._scale if math.isfinite(x_px) else w / 2
        return xc - half, xc + half

    def _new_key(self, grey: np.ndarray, band: tuple[float, float], shift: np.ndarray) -> None:
        h, w = grey.shape
        mask = np.zeros_like(grey)
        ex, ey = round(_EDGE_FRAC * w), round(_EDGE_FRAC * h)
        mask[ey : h - ey, ex : w - ex] = 255
        lo, hi = max(round(band[0]), 0), min(round(band[1]), w)
        if hi > lo:
            mask[:, lo:hi] = 0
        pts = cv2.goodFeaturesToTrack(
            grey,
            maxCorners=_MAX_FEATURES,
            qualityLevel=0.001,
            minDistance=8,
            mask=mask,
            blockSize=7,
        )
        pts = np.zeros((0, 1, 2), np.float32) if pts is None else pts.astype(np.float32)
        self._key, self._key_pts, self._cur_pts = grey, pts, pts.copy()
        self._key_shift = np.asarray(shift, float).copy()

    def update(
        self, image: np.ndarray, x_px: float = math.nan, size_px: float = math.nan
    ) -> tuple[float, float]:
        """Background shift of this frame relative to the first one (px); NaN if lost.

        Parameters
        ----------
        image
            The frame (BGR or grey).
        x_px, size_px
            Where the subject is (image column) and the tracked point's size; a band
            around it is ignored. NaN: the middle of the frame.
        """
        grey = self._grey(image)
        band = self._band(grey, x_px, size_px)
        if self._key is None:
            self._new_key(grey, band, np.zeros(2))
            return 0.0, 0.0
        shift = None
        if len(self._key_pts):
            nxt, st, _ = cv2.calcOpticalFlowPyrLK(
                self._key,
                grey,
                self._key_pts,
                self._cur_pts.copy(),
                flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
                **self._lk,
            )
            h, w = grey.shape
            xs, ys = nxt.reshape(-1, 2).T
            ex, ey = 0.5 * _EDGE_FRAC * w, 0.5 * _EDGE_FRAC * h
            keep = (
                (st.ravel() == 1)
                & ((xs < band[0]) | (xs > band[1]))
                & (xs >= ex)
                & (xs < w - ex)
                & (ys >= ey)
                & (ys < h - ey)
            )
            d = (nxt - self._key_pts).reshape(-1, 2)
            if np.count_nonzero(keep) >= 5:
                # a feature that disagrees with the median is on something that moves,
                # or slid along an edge: dropped for good
                med = np.median(d[keep], axis=0)
                keep &= np.linalg.norm(d - med, axis=1) < _OUTLIER_PX
            if np.count_nonzero(keep) >= 5:
                shift = self._key_shift + np.median(d[keep], axis=0)
            self._key_pts, self._cur_pts = self._key_pts[keep], nxt[keep]
        if len(self._key_pts) < _MIN_FEATURES:
            # re-anchor on this frame (its shift is the best known, or the key's)
            self._new_key(grey, band, shift if shift is not None else self._key_shift)
        if shift is None:
            return math.nan, math.nan
        s = shift / self._scale
        return float(s[0]), float(s[1])


def stabilise(traj: Trajectory) -> Trajectory:
    """Subtract the measured camera motion from the tracked point (and marker corners).

    Frames whose camera motion is unknown (``camera_dy_px`` NaN) become gaps
    (``valid = 0``); the header gets ``stabilised: yes`` (and a trajectory that has it
    is returned as it is).

    Raises
    ------
    InputError
        The trajectory has no ``camera_dx_px, camera_dy_px`` columns.
    """
    if traj.meta.get("stabilised") == "yes":
        return traj  # already done (a CSV written with --stabilise)
    if "camera_dy_px" not in traj.extra or "camera_dx_px" not in traj.extra:
        raise InputError(
            "has no camera_dx_px, camera_dy_px columns to stabilise with; track the video "
            "with `bayesjump track` (it measures them), or leave out --stabilise",
            path=traj.source or traj.name,
        )
    dx = np.asarray(traj.extra["camera_dx_px"], float)
    dy = np.asarray(traj.extra["camera_dy_px"], float)
    extra = dict(traj.extra)
    for k in range(4):
        if f"corner{k}_x_px" in extra:
            extra[f"corner{k}_x_px"] = extra[f"corner{k}_x_px"] - dx
            extra[f"corner{k}_y_px"] = extra[f"corner{k}_y_px"] - dy
    valid = np.asarray(traj.valid, bool) & np.isfinite(dx) & np.isfinite(dy)
    meta = {**traj.meta, "stabilised": "yes"}
    return traj.replace(
        x_px=traj.x_px - dx, y_px=traj.y_px - dy, valid=valid, extra=extra, meta=meta
    )
