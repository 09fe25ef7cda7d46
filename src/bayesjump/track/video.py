"""Streaming video reading: frames, container timestamps, rotation, progress.

Frames are decoded by OpenCV (FFmpeg back end) one at a time, so memory does not grow
with the video's length. Each frame's timestamp is the container's presentation time
(``CAP_PROP_POS_MSEC``), never ``index / fps``: phones record at a variable frame
rate, and ``CAP_PROP_FPS`` is only an average. A portrait video stored in landscape
with a rotation tag is turned upright by OpenCV; the tag is reported in
:attr:`VideoInfo.rotation_deg`.
"""

from __future__ import annotations

import math
import queue
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from bayesjump.errors import InputError, TrackingError

# OpenCV logs a warning on stderr for every file it cannot open; we raise a clear error.
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)

__all__ = ["VIDEO_SUFFIXES", "Frame", "VideoInfo", "VideoReader", "looks_like_video"]

#: File name endings treated as video by ``bayesjump analyze``.
VIDEO_SUFFIXES = (".mp4", ".mov", ".m4v", ".avi", ".mkv", ".webm", ".3gp", ".mts", ".mpg")

#: A gap this long between two frames is not a recording a jump can come from.
MAX_FRAME_GAP_S = 10.0

# Magic bytes of common containers, for "is this a video at all" before OpenCV.
_MAGIC = (b"ftyp", b"RIFF", b"\x1a\x45\xdf\xa3", b"\x00\x00\x01\xba", b"\x47")


def looks_like_video(path: str | Path) -> bool:
    """True when ``path`` has a video suffix or starts like an MP4/MOV/AVI/MKV file.

    Used to route a file to the tracker instead of the CSV reader; cheap (reads 12 bytes).
    """
    p = Path(path)
    if p.suffix.lower() in VIDEO_SUFFIXES:
        return True
    try:
        with p.open("rb") as fh:
            head = fh.read(12)
    except OSError:
        return False
    return head[4:8] == b"ftyp" or head[:4] in (b"RIFF", b"\x1a\x45\xdf\xa3")


@dataclass(frozen=True)
class VideoInfo:
    """What the container says about a video (before decoding it).

    Attributes
    ----------
    path
        The file.
    width_px, height_px
        Size of the decoded frames, upright (after the rotation tag is applied).
    n_frames
        Frame count the container claims (0 when it does not say).
    fps
        Average frame rate the container claims; informative only.
    rotation_deg
        Rotation tag of the video (0, 90, 180, 270); frames are delivered upright.
    codec
        FourCC of the video stream (e.g. ``h264``, ``hevc``).
    """

    path: str
    width_px: int
    height_px: int
    n_frames: int
    fps: float
    rotation_deg: int
    codec: str

    def to_meta(self) -> dict[str, str]:
        """Trajectory-header entries describing the video."""
        return {
            "source": self.path,
            "frame_w_px": str(self.width_px),
            "frame_h_px": str(self.height_px),
            "rotation_deg": str(self.rotation_deg),
            "codec": self.codec,
        }


@dataclass(frozen=True)
class Frame:
    """One decoded frame: index, container timestamp (s), BGR image (rows, cols, 3)."""

    index: int
    t_s: float
    image: np.ndarray


def _probe_failure(path: str) -> str | None:
    """Why OpenCV could not open a file, as far as PyAV can tell (None: no idea)."""
    import av

    try:
        with av.open(path) as container:
            if not container.streams.video:
                kinds = sorted({s.type for s in container.streams}) or ["no"]
                return (
                    f"has no video stream (only {', '.join(kinds)} streams); "
                    "give the video recording itself"
                )
            if container.streams.video[0].frames == 0:
                return "holds no video frames; the recording is empty or truncated"
    except (av.error.FFmpegError, OSError, ValueError):
        return None
    return None


def _fourcc(value: float) -> str:
    code = int(value)
    text = "".join(chr((code >> (8 * i)) & 0xFF) for i in range(4))
    return text.strip("\x00 ").lower() or "unknown"


class VideoReader:
    """Open a video and stream its frames with their container timestamps.

    Parameters
    ----------
    path
        The video file (anything OpenCV's FFmpeg back end reads: H.264, HEVC, MPEG-4...).
    progress
        Show a tqdm bar on stderr (frames/s and time left).
    prefetch
        Decode this many frames ahead in a background thread (0: decode in the caller's
        thread). OpenCV releases the GIL while decoding, so a tracker in the main thread
        and the decoder run on two cores side by side.

    Raises
    ------
    InputError
        Missing file, a folder, or a file that is not a readable video (the message
        says whether it looks truncated).

    Examples
    --------
    >>> with VideoReader("clip.mp4") as video:  # doctest: +SKIP
    ...     for frame in video:
    ...         print(frame.index, frame.t_s, frame.image.shape)
    """

    def __init__(self, path: str | Path, *, progress: bool = False, prefetch: int = 0):
        self.path = str(path)
        self.progress = progress
        self.prefetch = int(prefetch)
        p = Path(path)
        if not p.exists():
            raise InputError("no such file; check the path", path=self.path)
        if p.is_dir():
            raise InputError("is a folder, not a video file", path=self.path)
        if p.stat().st_size == 0:
            raise InputError("is empty (0 bytes); copy the video again", path=self.path)
        with p.open("rb") as fh:
            head = fh.read(12)
        self._cap = cv2.VideoCapture(self.path, cv2.CAP_FFMPEG)
        if not self._cap.isOpened():
            self._cap.release()
            why = _probe_failure(self.path)
            if why:
                raise InputError(why, path=self.path)
            if head[4:8] in (b"ftyp", b"moov", b"mdat", b"wide", b"free"):
                raise InputError(
                    "looks like an MP4/MOV file but cannot be opened: it is probably "
                    "truncated (an interrupted copy or recording); copy it again from the phone",
                    path=self.path,
                )
            raise InputError(
                "is not a video OpenCV can read; give an MP4/MOV recording (H.264 or HEVC)",
                path=self.path,
            )
        cap = self._cap
        w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        rot = round(cap.get(cv2.CAP_PROP_ORIENTATION_META)) % 360
        # With CAP_PROP_ORIENTATION_AUTO (the default) OpenCV turns frames upright and
        # reports the upright size, so width and height need no swapping here.
        n = cap.get(cv2.CAP_PROP_FRAME_COUNT)
        fps = cap.get(cv2.CAP_PROP_FPS)
        self.info = VideoInfo(
            path=self.path,
            width_px=w,
            height_px=h,
            n_frames=int(n) if math.isfinite(n) and n > 0 else 0,
            fps=float(fps) if math.isfinite(fps) else float("nan"),
            rotation_deg=rot,
            codec=_fourcc(cap.get(cv2.CAP_PROP_FOURCC)),
        )
        self.n_decoded = 0
        self._sources: list = []

    # -- context manager -------------------------------------------------------------
    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop any decode thread, then release the decoder."""
        for source in self._sources:
            source.close()
        self._sources.clear()
        self._cap.release()

    # -- reading -----------------------------------------------------------------------
    def _raw(self) -> Iterator[tuple[float, np.ndarray]]:
        cap = self._cap
        while True:
            ok, image = cap.read()
            if not ok or image is None:
                return
            yield cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0, image

    def _threaded(self) -> Iterator[tuple[float, np.ndarray]]:
        q: queue.Queue = queue.Queue(maxsize=max(self.prefetch, 1))
        stop = threading.Event()
        done = object()

        def put(item) -> bool:
            # never block for good: the consumer may have stopped listening
            while not stop.is_set():
                try:
                    q.put(item, timeout=0.05)
                    return True
                except queue.Full:
                    continue
            return False

        def work() -> None:
            try:
                for item in self._raw():
                    if not put(item):
                        return
            except BaseException as exc:  # pragma: no cover - passed to the consumer
                put(exc)
                return
            put(done)

        thread = threading.Thread(target=work, name="bayesjump-decode", daemon=True)
        thread.start()
        try:
            while True:
                item = q.get()
                if item is done:
                    return
                if isinstance(item, BaseException):  # pragma: no cover
                    raise item
                yield item
        finally:
            stop.set()
            thread.join()

    def __iter__(self) -> Iterator[Frame]:
        """Frames in presentation order with their container timestamps.

        Raises
        ------
        TrackingError
            A timestamp that is not finite, negative, not increasing, or more than
            ``MAX_FRAME_GAP_S`` after the previous frame (raised when that frame is
            reached, so the caller keeps everything before it); no frame at all; or far
            fewer frames than the container claims (a truncated file), raised at the end.
        """
        source = self._threaded() if self.prefetch > 0 else self._raw()
        self._sources.append(source)
        bar = tqdm(
            total=self.info.n_frames or None,
            unit="frame",
            desc=Path(self.path).name,
            disable=not self.progress,
            file=sys.stderr,
            dynamic_ncols=True,
            leave=False,
        )
        last = -math.inf
        try:
            for t_s, image in source:
                i = self.n_decoded
                if not math.isfinite(t_s) or t_s < -1.0:
                    raise TrackingError(
                        f"{self.path}: frame {i} has an impossible timestamp ({t_s!r} s); "
                        "the container is damaged; re-export the video"
                    )
                if t_s <= last:
                    raise TrackingError(
                        f"{self.path}: frame {i} has timestamp {t_s:.6f} s, not after the "
                        f"previous frame ({last:.6f} s); the container's timing is broken; "
                        "re-export the video (e.g. ffmpeg -i in.mp4 -c copy out.mp4)"
                    )
                if i > 0 and t_s - last > MAX_FRAME_GAP_S:
                    raise TrackingError(
                        f"{self.path}: {t_s - last:.1f} s pass between frames {i - 1} and {i} "
                        f"({last:.3f} s -> {t_s:.3f} s); that is not one recording; "
                        "check the file or cut it into parts"
                    )
                last = t_s
                self.n_decoded += 1
                bar.update(1)
                yield Frame(i, t_s, image)
        finally:
            bar.close()
            source.close()  # stops and joins the decode thread now, not at garbage collection
        if self.n_decoded == 0:
            raise TrackingError(
                f"{self.path}: holds no decodable video frame; the file is empty or "
                "truncated; copy it again from the phone"
            )
        claimed = self.info.n_frames
        if claimed and self.n_decoded < 0.98 * claimed - 2:
            raise TrackingError(
                f"{self.path}: decoding stopped after {self.n_decoded} of the {claimed} "
                "frames the container announces; the file is probably truncated or damaged"
            )
