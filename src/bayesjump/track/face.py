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

__all__ = ["FaceTracker", "HaarFaceDetector", "gate_reason", "load_face_detector", "max_step_px"]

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


#: Fastest a face moves in a jump: the take-off (and landing) speed of an 80 cm jump.
MAX_FACE_SPEED_M_S = 4.0
#: Margin on that speed (head nods, a jump higher than 80 cm).
SPEED_MARGIN = 1.25
#: The least a detector's face box spans in the world (brow to mouth): the box height in
#: pixels over this is an upper bound on the pixels per metre at the face.
MIN_FACE_BOX_M = 0.12
#: Extra step allowed whatever the time, in box heights (detector jitter, the template's
#: centre against the box's, a hand-held camera's shake).
STEP_SLACK_BOXES = 0.5
#: Largest factor by which the face box may grow or shrink between two accepted frames.
MAX_SIZE_RATIO = 1.35
#: A track not seen for this long is forgotten: its position no longer gates detections.
TRACK_MEMORY_S = 1.0
#: Frame interval assumed when the caller gives no timestamps (the slowest phone rate,
#: which gives the widest gate).
DEFAULT_FRAME_S = 1.0 / 30.0
#: Most faces followed at once (the subject and a few look-alikes: posters, patterns).
MAX_TRACKS = 4


def max_step_px(size_px: float, dt_s: float) -> float:
    """Farthest a face of box height ``size_px`` can move in ``dt_s`` (image pixels).

    Notes
    -----
    ``v_max · margin · dt · size_px / MIN_FACE_BOX_M + STEP_SLACK_BOXES · size_px``:
    the box height over its least world size bounds the pixels per metre, so this is
    the image distance of the fastest jump motion plus a fixed slack. With a 100 px box
    at 30 fps: 4 · 1.25 / 30 · 100 / 0.12 + 50 = 189 px.
    """
    return (
        MAX_FACE_SPEED_M_S * SPEED_MARGIN * max(dt_s, 0.0) * size_px / MIN_FACE_BOX_M
        + STEP_SLACK_BOXES * size_px
    )


def gate_reason(last: tuple[float, float, float, float] | None, t_s: float, box: Box) -> str:
    """Why a detector box cannot be the face last seen at ``last``; "" when it can.

    Parameters
    ----------
    last
        ``(t_s, x_px, y_px, size_px)`` of the last accepted frame of the track, or None
        (nothing to compare with: accepted).
    t_s
        Time of the frame the box was found in.
    box
        ``(x, y, w, h)`` of the detection.
    """
    if last is None:
        return ""
    t0, x0, y0, size0 = last
    x, y, w, h = box
    ratio = h / size0
    if not (1.0 / MAX_SIZE_RATIO <= ratio <= MAX_SIZE_RATIO):
        lo = 1 / MAX_SIZE_RATIO
        return f"box {ratio:.2f}x the face's size (allowed {lo:.2f}-{MAX_SIZE_RATIO:g}x)"
    step = math.hypot(x + w / 2 - x0, y + h / 2 - y0)
    reach = max_step_px(size0, t_s - t0)
    if step > reach:
        return f"{step:.0f} px from the face in {t_s - t0:.3f} s (at most {reach:.0f} px)"
    return ""


class _FaceTrack:
    """One face followed by template matching, with its own motion and size gate."""

    def __init__(self, owner: FaceTracker, n_before: int):
        self.o = owner
        self.tpl: np.ndarray | None = None
        self.pos: list[tuple[float, float]] = []  # last two template top-left positions
        self.sizes: list[float] = []
        self.since_confirm = 0
        self.last: tuple[float, float, float, float] | None = None  # t, x, y, size
        self.dets: list[Detection | None] = [None] * n_before
        self.rejected: list[tuple[int, float, float, float, str]] = []  # frame, x, y, h, why
        self.n_seeds = 0
        self.n_confirmed = 0  # times the detector found this face again (see score())
        self.n_ok = 0  # accepted frames, their row range and summed size (for score())
        self.y_min, self.y_max, self.size_sum = math.inf, -math.inf, 0.0

    @property
    def alive(self) -> bool:
        return self.tpl is not None

    def expired(self, t_s: float) -> bool:
        return self.last is None or t_s - self.last[0] > TRACK_MEMORY_S

    def point(self) -> tuple[float, float] | None:
        if self.tpl is None or not self.pos:
            return None
        th, tw = self.tpl.shape
        return self.pos[-1][0] + tw / 2, self.pos[-1][1] + th / 2

    def reject(self, frame: int, box: Box, why: str) -> None:
        x, y, w, h = box
        self.rejected.append((frame, x + w / 2, y + h / 2, float(h), why))

    def seed(self, gray: np.ndarray, box: Box) -> bool:
        x, y, bw, bh = box
        tw, th = max(int(0.8 * bw), 8), max(int(0.8 * bh), 8)
        ix, iy = math.floor(x + (bw - tw) / 2), math.floor(y + (bh - th) / 2)
        h, w = gray.shape
        if ix < 0 or iy < 0 or ix + tw > w or iy + th > h:
            self.tpl = None
            return False
        self.tpl = gray[iy : iy + th, ix : ix + tw].copy()
        self.pos = [(float(ix), float(iy))]
        self.sizes = [*self.sizes[-4:], float(bh)]
        self.since_confirm = 0
        self.n_seeds += 1
        return True

    def match(self, gray: np.ndarray) -> tuple[float, float, float] | None:
        tpl = self.tpl
        th, tw = tpl.shape
        px, py = self.pos[-1]
        if len(self.pos) == 2:
            px, py = 2 * px - self.pos[0][0], 2 * py - self.pos[0][1]
            m = self.o.search_px + int(abs(self.pos[1][1] - self.pos[0][1]) * 2)
        else:
            m = self.o.search_px
        h, w = gray.shape
        x0, y0 = max(0, int(px) - m), max(0, int(py) - m)
        x1, y1 = min(w, int(px) + tw + m), min(h, int(py) + th + m)
        if x1 - x0 <= tw or y1 - y0 <= th:
            return None
        res = cv2.matchTemplate(gray[y0:y1, x0:x1], tpl, cv2.TM_CCOEFF_NORMED)
        mx, my, score = _subpixel_peak(res)
        return x0 + mx, y0 + my, score

    def step(self, gray: np.ndarray, t_s: float, frame: int) -> Detection | None:
        """Follow the template one frame; re-find the face nearby when it is lost."""
        found = self.match(gray)
        if found is None or found[2] < self.o.min_score:
            # lost: look for the face around the last position, else give up the template
            last = self.pos[-1]
            size = float(np.median(self.sizes)) if self.sizes else 80.0
            th, tw = self.tpl.shape
            guess = (
                int(last[0] + tw / 2 - size / 2),
                int(last[1] + th / 2 - size / 2),
                int(size),
                int(size),
            )
            box = self.o._detect_near(gray, guess)
            self.tpl, self.pos = None, []
            if box is None or self.o._taken(box, but=self):
                return None  # none, or a look-alike followed as a track of its own
            why = gate_reason(self.last, t_s, box)
            if why:
                self.reject(frame, box, why)
                return None
            if not self.seed(gray, box):
                return None
            found = self.match(gray)
            if found is None:
                self.tpl = None
                return None
        return self._accept(gray, found, t_s, frame)

    def _accept(self, gray, found, t_s: float, frame: int) -> Detection:
        tx, ty, score = found
        self.pos = [*self.pos[-1:], (tx, ty)]
        th, tw = self.tpl.shape
        cx, cy = tx + tw / 2, ty + th / 2  # continuous coordinates of the patch centre
        self.since_confirm += 1
        if self.since_confirm >= self.o.confirm_every:
            self._confirm(gray, (cx, cy), t_s, frame)
        size = float(np.median(self.sizes))
        self.last = (t_s, cx, cy, size)
        self.n_ok += 1
        self.y_min, self.y_max = min(self.y_min, cy), max(self.y_max, cy)
        self.size_sum += size
        return Detection(x_px=cx, y_px=cy, size_px=size, corners=None, score=score)

    def _confirm(self, gray, point: tuple[float, float], t_s: float, frame: int) -> None:
        self.since_confirm = 0
        size = float(np.median(self.sizes))
        guess = (int(point[0] - size / 2), int(point[1] - size / 2), int(size), int(size))
        box = self.o._detect_near(gray, guess)
        if box is None:
            return  # the template still correlates: keep following it
        x, y, bw, bh = box
        if not (1.0 / MAX_SIZE_RATIO <= bh / size <= MAX_SIZE_RATIO):
            return  # a box of another size is not this face's: ignore it
        off = math.hypot(x + bw / 2 - point[0], y + bh / 2 - point[1])
        self.n_confirmed += 1
        self.sizes = [*self.sizes[-4:], float(bh)]
        if off > 0.35 * bh:  # the template has wandered off the face: start again
            self.seed(gray, box)

    def score(self) -> tuple[bool, int, int]:
        """(moves like a jump, detector confirmations, frames seen), compared in order.

        The subject's face is the one that jumps; of several that do (a patch on the
        clothes followed by its template jumps too), the one the detector keeps finding
        again is a face.
        """
        if self.n_ok < 2:
            return False, self.n_confirmed, self.n_ok
        jumps = self.y_max - self.y_min >= self.size_sum / self.n_ok
        return jumps, self.n_confirmed, self.n_ok


class FaceTracker:
    """Track a face: detector seed, sub-pixel template matching, gated re-detection.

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

    Every face the detector finds (up to :data:`MAX_TRACKS`) is followed as its own
    track: the subject and any look-alike (a poster, a pattern on the wall or the
    clothes). A detection may join a track only if the face could have moved there
    since the track was last seen (:func:`max_step_px`: the speed of a jump, with the
    box height as the scale) and its box is within :data:`MAX_SIZE_RATIO` of the
    track's size; otherwise it is rejected and that frame left invalid (counted in
    ``face_rejected``). At the end (:meth:`finish`) the trajectory is the track that
    jumps (its rows span at least one box height), then the one the detector confirmed
    most often, then the one seen in the most frames.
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
        self.tracks: list[_FaceTrack] = []
        self._frame = -1
        self._search_in = 0  # frames until the next full-frame search for a lost face
        self._next_new_t = -math.inf  # time of the next search for faces not followed
        self._chosen: _FaceTrack | None = None

    # -- helpers ---------------------------------------------------------------------------
    @staticmethod
    def _gray(image: np.ndarray) -> np.ndarray:
        return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)

    def _detect_full(self, gray: np.ndarray) -> list[Box]:
        """Every face in the frame, largest first (refined at full resolution)."""
        h, w = gray.shape
        scale = min(1.0, 960.0 / max(h, w))  # faces >= ~50 px tall at full size
        small = (
            gray
            if scale == 1.0
            else cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        )
        boxes = sorted(self.detector.detect(small), key=lambda b: -b[2] * b[3])
        out = []
        for x, y, bw, bh in boxes[: 2 * MAX_TRACKS]:
            box = (int(x / scale), int(y / scale), int(bw / scale), int(bh / scale))
            # refine at full resolution in a region around the coarse box
            out.append(self._detect_near(gray, box) or box)
        return out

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

    def _taken(self, box: Box, *, but: _FaceTrack | None = None) -> bool:
        """Whether a box lies on a face that another track follows in this frame."""
        cx, cy = box[0] + box[2] / 2, box[1] + box[3] / 2
        return any(
            tr is not but
            and (p := tr.point()) is not None
            and math.hypot(cx - p[0], cy - p[1]) < 0.5 * box[3]
            for tr in self.tracks
        )

    def _search(self, gray: np.ndarray, t_s: float, dets: dict[int, Detection | None]) -> None:
        """Full-frame detection: lost tracks re-found through the gate, new faces added."""
        free = [b for b in self._detect_full(gray) if not self._taken(b)]
        lost = sorted(
            (tr for tr in self.tracks if not tr.alive and not tr.expired(t_s)),
            key=lambda tr: -tr.last[0],  # the most recently seen first
        )
        for tr in lost:
            if not free:
                break
            _, x0, y0, _ = tr.last
            b = min(free, key=lambda b: math.hypot(b[0] + b[2] / 2 - x0, b[1] + b[3] / 2 - y0))
            why = gate_reason(tr.last, t_s, b)
            if why:
                tr.reject(self._frame, b, why)
                continue
            if tr.seed(gray, b) and (found := tr.match(gray)) is not None:
                dets[id(tr)] = tr._accept(gray, found, t_s, self._frame)
                free.remove(b)
            else:
                tr.tpl = None
        # a face not near any remembered track starts its own (a new subject or a
        # look-alike: which one is the jumping face is decided at the end)
        for b in free:
            cx, cy = b[0] + b[2] / 2, b[1] + b[3] / 2
            remembered = any(
                not tr.alive
                and not tr.expired(t_s)
                and math.hypot(cx - tr.last[1], cy - tr.last[2])
                <= max_step_px(tr.last[3], t_s - tr.last[0])
                for tr in self.tracks
            )
            followed = sum(tr.alive or not tr.expired(t_s) for tr in self.tracks)
            if remembered or followed >= MAX_TRACKS or len(self.tracks) >= 4 * MAX_TRACKS:
                continue
            tr = _FaceTrack(self, self._frame)
            if tr.seed(gray, b) and (found := tr.match(gray)) is not None:
                self.tracks.append(tr)
                dets[id(tr)] = tr._accept(gray, found, t_s, self._frame)

    # -- the tracker interface ---------------------------------------------------------------
    def update(self, image: np.ndarray, t_s: float | None = None) -> Detection | None:
        """Track the faces in one frame; the provisional subject's face, None if not found.

        ``t_s`` (the frame's time) scales the motion gate; without it frames are taken
        as :data:`DEFAULT_FRAME_S` apart.
        """
        self._frame += 1
        t = float(t_s) if t_s is not None else self._frame * DEFAULT_FRAME_S
        gray = self._gray(image)
        dets: dict[int, Detection | None] = {}
        for tr in self.tracks:
            if tr.alive:
                dets[id(tr)] = tr.step(gray, t, self._frame)
                if not tr.alive:  # just lost: look for it in the whole frame at once
                    self._search_in = 0
        any_lost = any(not tr.alive and not tr.expired(t) for tr in self.tracks)
        all_gone = all(not tr.alive for tr in self.tracks)
        # A full-frame search is slow: every 6th frame while a face is lost, and once a
        # second (for faces not yet followed) while all are followed.
        self._search_in -= 1
        lost_due = self._search_in <= 0 and (any_lost or all_gone)
        new_due = sum(tr.alive for tr in self.tracks) < MAX_TRACKS and t >= self._next_new_t
        if lost_due or new_due:
            self._search(gray, t, dets)
            self._search_in = 6
            self._next_new_t = t + 1.0
        for tr in self.tracks:
            tr.dets.append(dets.get(id(tr)))
        best = self._best()
        return best.dets[-1] if best is not None else None

    def _best(self) -> _FaceTrack | None:
        if not self.tracks:
            return None
        return max(self.tracks, key=lambda tr: tr.score())

    def finish(self, t_s: list[float], dets: list[Detection | None]) -> list[Detection | None]:
        """The trajectory: the detections of the face that jumps (see the class notes)."""
        best = self._best()
        self._chosen = best
        if best is None:
            return list(dets)
        out = best.dets[: len(dets)]
        return out + [None] * (len(dets) - len(out))

    @property
    def rejected(self) -> list[tuple[int, float, float, float, str]]:
        """Detections the chosen track's gate refused: (frame, x_px, y_px, box_px, why)."""
        tr = self._chosen or self._best()
        return list(tr.rejected) if tr is not None else []

    @property
    def n_rejected(self) -> int:
        """How many detections the chosen track's gate refused (those frames are invalid)."""
        return len(self.rejected)

    @property
    def n_seeds(self) -> int:
        tr = self._chosen or self._best()
        return tr.n_seeds if tr is not None else 0

    def meta(self) -> dict[str, str]:
        """Trajectory-header entries."""
        return {
            "tracker": "face",
            "face_detector": self.detector.name,
            "face_model": self.model or "haarcascade_frontalface_default.xml",
            "face_point": "centre of the face patch (template tracking, sub-pixel)",
            "size": "face box height (px)",
            "face_candidates": str(len(self.tracks)),
            "face_rejected": str(self.n_rejected),
        }

    def not_found_message(self, n_frames: int, samples: list[np.ndarray]) -> str:
        """Why no face was tracked."""
        return (
            f"no face found by the {self.detector.name} detector in any of {n_frames} frames; "
            "the face must look at the camera, be lit and at least ~40 px tall; or use an "
            "ArUco marker (--tracker aruco)"
        )


_ = PIXEL_CENTRE  # template positions are already continuous: top-left index + w/2
