"""ArUco marker tracking with OpenCV's ArucoDetector and sub-pixel corners.

Coordinates follow :mod:`bayesjump.camera`: continuous pixel coordinates in which pixel
``i`` spans ``[i, i + 1)``, i.e. OpenCV's pixel-centre coordinates plus 0.5.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from bayesjump.errors import InputError

__all__ = [
    "DEFAULT_DICTIONARY",
    "DICTIONARIES",
    "ArucoTracker",
    "Detection",
    "dictionary_name",
    "marker_centre",
    "probe_dictionaries",
]

DEFAULT_DICTIONARY = "DICT_4X4_50"

#: Predefined dictionaries by canonical (upper-case) name.
DICTIONARIES: dict[str, int] = {
    name.upper(): getattr(cv2.aruco, name) for name in dir(cv2.aruco) if name.startswith("DICT_")
}

#: Size buckets of the search-window detector: its parameters are recomputed when the
#: marker's side changes by more than this factor (about 8 %).
SIZE_STEP = 1.08

#: Marker perimeters accepted in the search window, as fractions of the last one.
PERIMETER_RANGE = (0.6, 1.6)

#: The one adaptive-threshold window (px) used in the search window. OpenCV's full-frame
#: default tries three (3, 13, 23 px). Measured in the search window on every frame of
#: rendered clips with 25, 35 and 52 px markers: 23 px found the marker in all of them,
#: 3 px missed 0-12 frames, 5-17 px 0-3; the centre error was the same (within 0.001 px).
ROI_THRESHOLD_WIN_PX = 23

# OpenCV's pixel centres sit on integer coordinates; bayesjump's camera model puts pixel
# i on [i, i + 1). Adding this converts the former to the latter.
PIXEL_CENTRE = 0.5


def dictionary_name(name: str) -> str:
    """Canonical dictionary name (``4x4_50``, ``dict_4x4_50`` -> ``DICT_4X4_50``).

    Raises
    ------
    InputError
        Unknown name; the message lists the predefined dictionaries.
    """
    key = name.strip().upper()
    if not key.startswith("DICT_"):
        key = "DICT_" + key
    if key not in DICTIONARIES:
        known = ", ".join(sorted(DICTIONARIES))
        raise InputError(f"unknown ArUco dictionary {name!r}; choose one of: {known}")
    return key


@dataclass(frozen=True)
class Detection:
    """A tracked point in one frame.

    Attributes
    ----------
    x_px, y_px
        Tracked point (column, row; continuous coordinates, rows grow downward).
    size_px
        Apparent size: marker side length, or face-box height.
    corners
        Marker corners (4, 2) in the same coordinates, clockwise from the marker's
        top-left; None for trackers without corners.
    score
        Tracker-specific confidence (1 for a decoded marker).
    extra
        Further per-frame numbers, written as trajectory columns of these names (the
        pose tracker's hips, shoulders and visibility); None: none.
    """

    x_px: float
    y_px: float
    size_px: float
    corners: np.ndarray | None = None
    score: float = 1.0
    extra: dict[str, float] | None = None


def marker_centre(corners: np.ndarray) -> tuple[float, float]:
    """Intersection of the diagonals of a quadrilateral (4, 2).

    The image of a square's centre under any perspective projection is the intersection
    of the images of its diagonals (a projective invariant); the mean of the four corners
    is not, once the marker is tilted.

    Notes
    -----
    Solve :math:`p_0 + s (p_2 - p_0) = p_1 + u (p_3 - p_1)` for ``s``.
    """
    return _centre(np.asarray(corners, dtype=float).tolist())


def _centre(q: list[list[float]]) -> tuple[float, float]:
    # plain floats: a tenth of the time of the same arithmetic on numpy scalars
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = q
    d1x, d1y, d2x, d2y = x2 - x0, y2 - y0, x3 - x1, y3 - y1
    den = d1x * d2y - d1y * d2x
    if abs(den) < 1e-12:
        return (x0 + x1 + x2 + x3) / 4.0, (y0 + y1 + y2 + y3) / 4.0
    s = ((x1 - x0) * d2y - (y1 - y0) * d2x) / den
    return x0 + s * d1x, y0 + s * d1y


def _side(q: list[list[float]]) -> float:
    """Mean side length of a quadrilateral given as four [x, y] lists."""
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = q
    h = math.hypot
    return (
        h(x1 - x0, y1 - y0) + h(x2 - x1, y2 - y1) + h(x3 - x2, y3 - y2) + h(x0 - x3, y0 - y3)
    ) / 4.0


def _params(*, subpix: bool) -> cv2.aruco.DetectorParameters:
    params = cv2.aruco.DetectorParameters()
    if subpix:
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.cornerRefinementMaxIterations = 50
        params.cornerRefinementMinAccuracy = 0.01
        # Window half-size = min(5 px, 0.5 module). Measured on rendered markers
        # (centre RMS error, px; 0.3 is OpenCV's default): 20-33 px markers 0.52 (0.3),
        # 0.10 (0.5), 2.3 (1.0: the window reaches the white card's corners); 52 px
        # markers 0.05, 0.04, 0.04.
        params.cornerRefinementWinSize = 5
        params.relativeCornerRefinmentWinSize = 0.5
    return params


def _detector(dictionary: str, *, subpix: bool) -> cv2.aruco.ArucoDetector:
    d = cv2.aruco.getPredefinedDictionary(DICTIONARIES[dictionary])
    return cv2.aruco.ArucoDetector(d, _params(subpix=subpix))


class ArucoTracker:
    """Track one ArUco marker from frame to frame.

    Each frame is searched first in a window around the position predicted from the last
    two detections (constant velocity; ``roi_sizes`` marker sizes either side), then, if
    the marker is not there, in the whole frame. Corners are refined to sub-pixel
    accuracy (``CORNER_REFINE_SUBPIX``).

    Only the search window is converted to grey, and its detector is tuned to the marker
    it expects: one adaptive-threshold window (``ROI_THRESHOLD_WIN_PX``) instead of
    OpenCV's three, and only contours whose perimeter is within ``PERIMETER_RANGE`` of
    the last marker's. When that misses, the window is searched once more with OpenCV's
    general defaults (which the full-frame search uses too). After a full-frame search
    the velocity is forgotten: the marker was not where it was predicted.

    Parameters
    ----------
    dictionary
        Predefined dictionary name (default ``DICT_4X4_50``).
    marker_id
        The marker to follow; None follows the first marker seen (lowest id).
    roi_sizes
        Half-width of the search window in marker sizes.
    min_roi_half_px
        Smallest half-width of the search window.
    subpix
        Refine corners to sub-pixel accuracy.
    """

    name = "aruco"

    def __init__(
        self,
        dictionary: str = DEFAULT_DICTIONARY,
        marker_id: int | None = None,
        *,
        roi_sizes: float = 2.0,
        min_roi_half_px: int = 48,
        subpix: bool = True,
    ):
        self.dictionary = dictionary_name(dictionary)
        if marker_id is not None and marker_id < 0:
            raise InputError(f"marker id must be 0 or more, got {marker_id}")
        self.marker_id = marker_id
        self.requested_id = marker_id
        self.roi_sizes = float(roi_sizes)
        self.min_roi_half_px = int(min_roi_half_px)
        self.subpix = subpix
        self._det = _detector(self.dictionary, subpix=subpix)
        d = cv2.aruco.getPredefinedDictionary(DICTIONARIES[self.dictionary])
        self._roi_params = _params(subpix=subpix)
        self._roi_det = cv2.aruco.ArucoDetector(d, self._roi_params)
        self._roi_key: tuple[int, int] | None = None
        self._last: list[tuple[float, float, float]] = []  # last two (x, y, size), OpenCV coords
        self.n_roi_hits = 0
        self.n_roi_retries = 0
        self.n_full_searches = 0
        self.ids_seen: set[int] = set()

    # -- detection -----------------------------------------------------------------------
    def _detect(
        self, det: cv2.aruco.ArucoDetector, image: np.ndarray, x0: int = 0, y0: int = 0
    ) -> np.ndarray | None:
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = det.detectMarkers(gray)
        if ids is None or len(ids) == 0:
            return None
        ids = ids.ravel().tolist()
        self.ids_seen.update(ids)
        if self.marker_id is None:
            self.marker_id = min(ids)
        try:
            k = ids.index(self.marker_id)
        except ValueError:
            return None
        c = corners[k].reshape(4, 2).astype(float)
        if x0 or y0:
            c += (x0, y0)
        return c

    def _roi(self, h: int, w: int) -> tuple[int, int, int, int] | None:
        """Search window (x0, y0, x1, y1) around the predicted centre; None: none yet."""
        if not self._last:
            return None
        x, y, size = self._last[-1]
        if len(self._last) == 2:  # constant-velocity prediction
            x, y = 2 * x - self._last[0][0], 2 * y - self._last[0][1]
        # the side rounded to a SIZE_STEP bucket, so the window's detector parameters
        # change only when the marker's size does
        bucket = round(math.log(max(size, 1.0)) / math.log(SIZE_STEP))
        size_q = SIZE_STEP**bucket
        half = max(self.min_roi_half_px, int(self.roi_sizes * size_q))
        x0, y0 = max(0, int(x) - half), max(0, int(y) - half)
        x1, y1 = min(w, int(x) + half), min(h, int(y) + half)
        if x1 - x0 < 16 or y1 - y0 < 16:
            return None
        key = (bucket, max(x1 - x0, y1 - y0))
        if key != self._roi_key:
            self._tune_roi(size_q, key[1])
            self._roi_key = key
        return x0, y0, x1, y1

    def _tune_roi(self, size_px: float, roi_px: int) -> None:
        p = self._roi_params
        p.adaptiveThreshWinSizeMin = p.adaptiveThreshWinSizeMax = ROI_THRESHOLD_WIN_PX
        # OpenCV scales the perimeter limits by the longer side of the searched image
        lo, hi = PERIMETER_RANGE
        p.minMarkerPerimeterRate = lo * 4.0 * size_px / roi_px
        p.maxMarkerPerimeterRate = hi * 4.0 * size_px / roi_px
        self._roi_det.setDetectorParameters(p)

    def update(self, image: np.ndarray) -> Detection | None:
        """Find the marker in one BGR (or grey) frame; None when it is not there."""
        h, w = image.shape[:2]
        c = None
        roi = self._roi(h, w)
        if roi is not None:
            x0, y0, x1, y1 = roi
            patch = image[y0:y1, x0:x1]
            gray = patch if patch.ndim == 2 else cv2.cvtColor(patch, cv2.COLOR_BGR2GRAY)
            c = self._detect(self._roi_det, gray, x0, y0)
            if c is None:
                # OpenCV's general parameters in the same window (a few per cent of
                # the cost of a full-frame search) before giving up on it
                self.n_roi_retries += 1
                c = self._detect(self._det, gray, x0, y0)
            if c is not None:
                self.n_roi_hits += 1
        if c is None:
            self.n_full_searches += 1
            c = self._detect(self._det, image)
            # found far from the prediction (or anew): no velocity to extrapolate
            self._last = []
        if c is None:
            return None
        q = c.tolist()
        cx, cy = _centre(q)
        size = _side(q)
        self._last = [*self._last[-1:], (cx, cy, size)]
        return Detection(
            x_px=cx + PIXEL_CENTRE,
            y_px=cy + PIXEL_CENTRE,
            size_px=size,
            corners=c + PIXEL_CENTRE,
        )

    # -- reporting -----------------------------------------------------------------------
    def meta(self) -> dict[str, str]:
        """Trajectory-header entries."""
        return {
            "tracker": "aruco",
            "dictionary": self.dictionary,
            "marker_id": "first seen" if self.marker_id is None else str(self.marker_id),
            "corner_refinement": "subpix" if self.subpix else "none",
        }

    def not_found_message(self, n_frames: int, samples: Sequence[np.ndarray]) -> str:
        """Why nothing was tracked, with the dictionaries and ids found in ``samples``."""
        what = (
            f"ArUco marker id {self.requested_id}"
            if self.requested_id is not None
            else "ArUco marker"
        )
        msg = f"no {what} of dictionary {self.dictionary} found in any of {n_frames} frames"
        others = sorted(self.ids_seen - {self.requested_id})
        if others:
            ids = ", ".join(str(i) for i in others[:10])
            return f"{msg}; this dictionary's marker(s) {ids} are visible: try --marker-id " + str(
                others[0]
            )
        found = probe_dictionaries(samples, exclude=self.dictionary)
        if found:
            hint = "; ".join(f"{d} (ids {', '.join(map(str, ids))})" for d, ids in found[:3])
            return (
                f"{msg}; markers of another dictionary are visible: {hint}: "
                f"try --dictionary {found[0][0]}"
            )
        return (
            f"{msg}, nor of any other predefined dictionary in sampled frames; check that the "
            "marker is in view, printed large enough (>= 20 px a side) and lit evenly, or "
            "try --tracker face"
        )


def probe_dictionaries(
    images: Sequence[np.ndarray], *, exclude: str | None = None
) -> list[tuple[str, list[int]]]:
    """Which predefined dictionaries find markers in ``images``, smallest first.

    A marker of ``DICT_4X4_50`` is also a member of ``DICT_4X4_100/250/1000``; the
    smallest dictionary containing it is listed first.
    """
    order = sorted(DICTIONARIES, key=lambda n: (_family(n), _count(n)))
    found: list[tuple[str, list[int]]] = []
    families: set[str] = set()
    for name in order:
        if name == exclude or _family(name) in families:
            continue
        det = _detector(name, subpix=False)
        ids: set[int] = set()
        for image in images:
            gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
            _, got, _ = det.detectMarkers(gray)
            if got is not None:
                ids.update(int(i) for i in got.ravel())
        if ids:
            found.append((name, sorted(ids)))
            families.add(_family(name))
    return found


def _family(name: str) -> str:
    # DICT_4X4_50 is the first 50 codes of DICT_4X4_100, ...: one family, nested.
    head, _, last = name.rpartition("_")
    return head if last.isdigit() else name


def _count(name: str) -> float:
    last = name.rsplit("_", 1)[-1]
    return float(last) if last.isdigit() else math.inf
