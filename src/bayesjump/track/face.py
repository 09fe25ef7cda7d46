"""Face tracking: a detector seeds a sub-pixel template tracker.

Raw detector boxes are poor trajectories: Haar boxes jitter by pixels and change size
in 10 % steps (DESIGN.md §6), which paper 000's segmentation turns into spurious jumps.
So the detector only *seeds* the track: the face patch found in the seed frame is
followed by normalised cross-correlation (``cv2.matchTemplate``) with a parabolic
sub-pixel peak, in a window around the position predicted from the last two frames.
Every few frames the detector is run in a small region around the face to confirm it
(and to update the face size, ``size_px`` = box height); when the correlation drops or
the detector disagrees, the template is re-seeded.

Detectors: OpenCV's Haar frontal-face cascade (default, ships with
``opencv-contrib-python-headless``), or a DNN model file given by the user: YuNet ONNX
(``cv2.FaceDetectorYN``) or the res10 SSD Caffe model of paper 000 (needs its
``deploy.prototxt`` next to it and an OpenCV build that still reads Caffe).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from bayesjump.errors import InputError
from bayesjump.track.aruco import PIXEL_CENTRE, Detection

__all__ = ["FaceTracker", "HaarFaceDetector", "load_face_detector"]

Box = tuple[int, int, int, int]  # x, y, w, h in OpenCV pixel coordinates


class HaarFaceDetector:
    """OpenCV's Haar frontal-face cascade (``haarcascade_frontalface_default.xml``)."""

    name = "haar"

    def __init__(self) -> None:
        path = Path(cv2.data.haarcascades) / "haarcascade_frontalface_default.xml"
        self._cc = cv2.CascadeClassifier(str(path))
        if self._cc.empty():  # pragma: no cover - broken OpenCV install
            raise InputError(
                f"cannot load OpenCV's Haar face cascade from {path}; reinstall "
                "opencv-contrib-python-headless"
            )

    def detect(self, image: np.ndarray, *, size_hint: float | None = None) -> list[Box]:
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        if size_hint:
            lo, hi = max(int(0.7 * size_hint), 20), int(1.45 * size_hint) + 1
            boxes = self._cc.detectMultiScale(
                gray, scaleFactor=1.06, minNeighbors=4, minSize=(lo, lo), maxSize=(hi, hi)
            )
        else:
            boxes = self._cc.detectMultiScale(
                gray, scaleFactor=1.1, minNeighbors=5, minSize=(24, 24)
            )
        return [tuple(int(v) for v in b) for b in boxes]


class YuNetFaceDetector:
    """OpenCV's YuNet face detector (``cv2.FaceDetectorYN``) from an ONNX file."""

    name = "yunet"

    def __init__(self, path: Path, *, score_threshold: float = 0.6):
        try:
            self._det = cv2.FaceDetectorYN.create(str(path), "", (320, 320), score_threshold)
        except cv2.error as exc:
            first = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else "error"
            raise InputError(
                f"is not a YuNet ONNX face model OpenCV can load ({first}); download "
                "face_detection_yunet_2023mar.onnx from the OpenCV model zoo, or leave out "
                "--face-model to use the built-in Haar detector",
                path=path,
            ) from None

    def detect(self, image: np.ndarray, *, size_hint: float | None = None) -> list[Box]:
        bgr = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        h, w = bgr.shape[:2]
        self._det.setInputSize((w, h))
        _, faces = self._det.detect(bgr)
        if faces is None:
            return []
        return [tuple(round(float(v)) for v in f[:4]) for f in faces]


class CaffeSSDFaceDetector:
    """The res10 300x300 SSD face detector (Caffe) used by paper 000."""

    name = "res10-ssd"

    def __init__(self, path: Path, *, score_threshold: float = 0.5):
        proto = _find_prototxt(path)
        reader = getattr(cv2.dnn, "readNetFromCaffe", None)
        if reader is None:
            raise InputError(
                f"this OpenCV ({cv2.__version__}) cannot read Caffe models; use the YuNet "
                "ONNX model (face_detection_yunet_2023mar.onnx) or the built-in Haar detector",
                path=path,
            )
        try:  # pragma: no cover - needs an OpenCV 4 build and the model file
            self._net = reader(str(proto), str(path))
        except cv2.error as exc:  # pragma: no cover
            raise InputError(
                f"cannot load the Caffe face model with {proto.name} ({exc}); check both files",
                path=path,
            ) from None
        self.score_threshold = score_threshold

    def detect(self, image: np.ndarray, *, size_hint: float | None = None) -> list[Box]:
        bgr = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        h, w = bgr.shape[:2]
        blob = cv2.dnn.blobFromImage(
            cv2.resize(bgr, (300, 300)), 1.0, (300, 300), (104.0, 177.0, 123.0)
        )
        self._net.setInput(blob)
        out = self._net.forward().reshape(-1, 7)
        boxes = []
        for row in out:
            if row[2] < self.score_threshold:
                continue
            x0, y0, x1, y1 = row[3] * w, row[4] * h, row[5] * w, row[6] * h
            boxes.append((int(x0), int(y0), int(x1 - x0), int(y1 - y0)))
        return boxes


def _find_prototxt(model: Path) -> Path:
    for cand in (model.with_suffix(".prototxt"), model.parent / "deploy.prototxt"):
        if cand.is_file():
            return cand
    raise InputError(
        f"the Caffe model needs its network description: put deploy.prototxt (or "
        f"{model.with_suffix('.prototxt').name}) next to it",
        path=model,
    )


def load_face_detector(model: str | Path | None = None):
    """The Haar detector (``model=None``) or a DNN detector from a model file.

    Raises
    ------
    InputError
        Missing file, unsupported kind, or a file OpenCV cannot load as a face model.
    """
    if model is None:
        return HaarFaceDetector()
    p = Path(model)
    if not p.exists():
        raise InputError(
            "no such face model file; check the path (or leave out --face-model for the "
            "built-in Haar detector)",
            path=p,
        )
    if p.is_dir():
        raise InputError("is a folder; give the face model file itself", path=p)
    suffix = p.suffix.lower()
    if suffix == ".onnx":
        return YuNetFaceDetector(p)
    if suffix == ".caffemodel":
        return CaffeSSDFaceDetector(p)
    raise InputError(
        f"unsupported face model type {suffix or '(no suffix)'!r}; give a YuNet .onnx file or "
        "the res10 SSD .caffemodel (with deploy.prototxt beside it)",
        path=p,
    )


def _subpixel_peak(res: np.ndarray) -> tuple[float, float, float]:
    """Location (x, y) and value of the correlation maximum, refined by parabolas."""
    _, vmax, _, (mx, my) = cv2.minMaxLoc(res)
    dx = dy = 0.0
    h, w = res.shape
    if 0 < mx < w - 1:
        l, c, r = res[my, mx - 1], res[my, mx], res[my, mx + 1]
        den = l - 2 * c + r
        if den < 0:
            dx = float(np.clip(0.5 * (l - r) / den, -0.5, 0.5))
    if 0 < my < h - 1:
        u, c, d = res[my - 1, mx], res[my, mx], res[my + 1, mx]
        den = u - 2 * c + d
        if den < 0:
            dy = float(np.clip(0.5 * (u - d) / den, -0.5, 0.5))
    return mx + dx, my + dy, float(vmax)


class FaceTracker:
    """Track a face: detector seed, sub-pixel template matching, periodic re-detection.

    Parameters
    ----------
    model
        DNN face model file (YuNet ``.onnx`` or res10 ``.caffemodel``); None: Haar.
    confirm_every
        Run the detector around the face every this many frames.
    min_score
        Correlation below which the template is considered lost.
    search_px
        Extra search margin around the predicted position.

    Notes
    -----
    The tracked point is the centre of the template patch (the seed box shrunk to 80 %,
    so that little background enters it); ``size_px`` is the median height of the last
    five detector boxes.
    """

    name = "face"

    def __init__(
        self,
        model: str | Path | None = None,
        *,
        confirm_every: int = 12,
        min_score: float = 0.55,
        search_px: int = 24,
    ):
        self.detector = load_face_detector(model)
        self.model = None if model is None else str(model)
        self.confirm_every = int(confirm_every)
        self.min_score = float(min_score)
        self.search_px = int(search_px)
        self._tpl: np.ndarray | None = None
        self._pos: list[tuple[float, float]] = []  # last two template top-left positions
        self._sizes: list[float] = []
        self._since_confirm = 0
        self._lost_for = 0
        self.n_seeds = 0

    # -- helpers ---------------------------------------------------------------------------
    @staticmethod
    def _gray(image: np.ndarray) -> np.ndarray:
        return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)

    def _detect_full(self, gray: np.ndarray) -> Box | None:
        h, w = gray.shape
        scale = min(1.0, 960.0 / max(h, w))  # faces >= ~50 px tall at full size
        small = (
            gray
            if scale == 1.0
            else cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        )
        boxes = self.detector.detect(small)
        if not boxes:
            return None
        x, y, bw, bh = max(boxes, key=lambda b: b[2] * b[3])
        box = (int(x / scale), int(y / scale), int(bw / scale), int(bh / scale))
        # refine at full resolution in a region around the coarse box
        return self._detect_near(gray, box) or box

    def _detect_near(self, gray: np.ndarray, box: Box) -> Box | None:
        x, y, bw, bh = box
        m = int(0.6 * max(bw, bh)) + 8
        h, w = gray.shape
        x0, y0 = max(0, x - m), max(0, y - m)
        x1, y1 = min(w, x + bw + m), min(h, y + bh + m)
        boxes = self.detector.detect(gray[y0:y1, x0:x1], size_hint=float(bh))
        if not boxes:
            return None
        cx, cy = x + bw / 2, y + bh / 2
        bx, by, bbw, bbh = min(
            boxes, key=lambda b: (x0 + b[0] + b[2] / 2 - cx) ** 2 + (y0 + b[1] + b[3] / 2 - cy) ** 2
        )
        return (x0 + bx, y0 + by, bbw, bbh)

    def _seed(self, gray: np.ndarray, box: Box, *, keep_point: tuple[float, float] | None) -> None:
        x, y, bw, bh = box
        tw, th = max(int(0.8 * bw), 8), max(int(0.8 * bh), 8)
        if keep_point is None:  # template centred on the box centre
            tx, ty = x + (bw - tw) / 2, y + (bh - th) / 2
        else:  # keep the tracked point where it is (no jump when re-seeding)
            tx, ty = keep_point[0] - tw / 2, keep_point[1] - th / 2
        ix, iy = math.floor(tx), math.floor(ty)
        h, w = gray.shape
        if ix < 0 or iy < 0 or ix + tw > w or iy + th > h:
            return
        if keep_point is not None and (ix != tx or iy != ty):
            # sub-pixel shift so the template's centre is exactly the tracked point
            M = np.float32([[1, 0, tx - ix], [0, 1, ty - iy]])
            patch = cv2.warpAffine(
                gray[iy : iy + th + 1, ix : ix + tw + 1],
                M,
                (tw, th),
                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            )
            self._pos = [(tx, ty)]
        else:
            patch = gray[iy : iy + th, ix : ix + tw]
            self._pos = [(float(ix), float(iy))]
        self._tpl = patch.copy()
        self._sizes = [*self._sizes[-4:], float(bh)]
        self._since_confirm = 0
        self.n_seeds += 1

    def _match(self, gray: np.ndarray) -> tuple[float, float, float] | None:
        tpl = self._tpl
        th, tw = tpl.shape
        px, py = self._pos[-1]
        if len(self._pos) == 2:
            px, py = 2 * px - self._pos[0][0], 2 * py - self._pos[0][1]
            m = self.search_px + int(abs(self._pos[1][1] - self._pos[0][1]) * 2)
        else:
            m = self.search_px
        h, w = gray.shape
        x0, y0 = max(0, int(px) - m), max(0, int(py) - m)
        x1, y1 = min(w, int(px) + tw + m), min(h, int(py) + th + m)
        if x1 - x0 <= tw or y1 - y0 <= th:
            return None
        res = cv2.matchTemplate(gray[y0:y1, x0:x1], tpl, cv2.TM_CCOEFF_NORMED)
        mx, my, score = _subpixel_peak(res)
        return x0 + mx, y0 + my, score

    # -- the tracker interface ---------------------------------------------------------------
    def update(self, image: np.ndarray) -> Detection | None:
        """Track the face in one frame; None when it is not found."""
        gray = self._gray(image)
        if self._tpl is None:
            self._lost_for += 1
            if self._lost_for % 6 != 1:  # a full-frame search is slow: not every frame
                return None
            box = self._detect_full(gray)
            if box is None:
                return None
            self._seed(gray, box, keep_point=None)
            if self._tpl is None:
                return None
        found = self._match(gray)
        if found is None or found[2] < self.min_score:
            # lost: look for the face around the last position, else give up the template
            last = self._pos[-1]
            size = float(np.median(self._sizes)) if self._sizes else 80.0
            th, tw = self._tpl.shape
            guess = (
                int(last[0] + tw / 2 - size / 2),
                int(last[1] + th / 2 - size / 2),
                int(size),
                int(size),
            )
            box = self._detect_near(gray, guess)
            self._tpl, self._pos = None, []
            self._lost_for = 0
            if box is None:
                return None
            self._seed(gray, box, keep_point=None)
            if self._tpl is None:
                return None
            found = self._match(gray)
            if found is None:
                return None
        tx, ty, score = found
        self._pos = [*self._pos[-1:], (tx, ty)]
        th, tw = self._tpl.shape
        cx, cy = tx + tw / 2, ty + th / 2  # continuous coordinates of the patch centre
        self._since_confirm += 1
        if self._since_confirm >= self.confirm_every:
            self._confirm(gray, (cx, cy))
        size = float(np.median(self._sizes))
        return Detection(x_px=cx, y_px=cy, size_px=size, corners=None, score=score)

    def _confirm(self, gray: np.ndarray, point: tuple[float, float]) -> None:
        self._since_confirm = 0
        size = float(np.median(self._sizes))
        guess = (int(point[0] - size / 2), int(point[1] - size / 2), int(size), int(size))
        box = self._detect_near(gray, guess)
        if box is None:
            return  # the template still correlates: keep following it
        x, y, bw, bh = box
        off = math.hypot(x + bw / 2 - point[0], y + bh / 2 - point[1])
        self._sizes = [*self._sizes[-4:], float(bh)]
        if off > 0.35 * bh:  # the template has wandered off the face: start again
            self._seed(gray, box, keep_point=None)

    def meta(self) -> dict[str, str]:
        """Trajectory-header entries."""
        return {
            "tracker": "face",
            "face_detector": self.detector.name,
            "face_model": self.model or "haarcascade_frontalface_default.xml",
            "face_point": "centre of the face patch (template tracking, sub-pixel)",
            "size": "face box height (px)",
        }

    def not_found_message(self, n_frames: int, samples: list[np.ndarray]) -> str:
        """Why no face was tracked."""
        return (
            f"no face found by the {self.detector.name} detector in any of {n_frames} frames; "
            "the face must look at the camera, be lit and at least ~40 px tall; or use an "
            "ArUco marker (--tracker aruco)"
        )


_ = PIXEL_CENTRE  # template positions are already continuous: top-left index + w/2
