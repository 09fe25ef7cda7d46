"""Writing videos with exact per-frame timestamps (PyAV's bundled libx264).

OpenCV's writer in the pip wheels encodes only MPEG-4 Part 2 and MJPG, and only at a
constant frame rate; phones record H.264/HEVC, often at a variable rate. PyAV bundles
libx264, so test videos, rendered trials and overlays are H.264 with each frame's
presentation time set individually.

Layering: imports only NumPy, OpenCV (colour conversion), PyAV and bayesjump's I/O
helpers, so the renderer (``bayesjump.simulate.render``) may use it.
"""

from __future__ import annotations

import contextlib
import fractions
import queue
import threading
from pathlib import Path

import av
import cv2
import numpy as np

from bayesjump._io import atomic_path

__all__ = ["VideoWriter"]

#: Time base of written streams: 1/90000 s (the MPEG convention), exact for 240 fps.
TIME_BASE = fractions.Fraction(1, 90000)


class VideoWriter:
    """Write BGR frames to an H.264 MP4, each with its own timestamp.

    The file appears at ``path`` only when the writer is closed without an exception
    (written to a temporary name and renamed).

    Parameters
    ----------
    path
        Output ``.mp4``.
    width_px, height_px
        Frame size (even numbers: 4:2:0 chroma).
    fps
        Nominal frame rate written to the header (timestamps are what counts).
    crf
        x264 constant rate factor (lower = better; 18 visually lossless, 23 default).
    preset
        x264 speed preset (``ultrafast`` ... ``veryslow``).
    rotation_deg
        Store a display-rotation tag (counter-clockwise degrees, as PyAV and phones
        write it): frames given here are stored as they are, a player turns them.
    bframes
        Allow B-frames (decode order differs from presentation order, as on phones).
    threaded
        Convert and encode in a background thread (PyAV releases the GIL while
        encoding), so the caller can draw the next frame meanwhile. Frames passed to
        :meth:`write` must not be modified afterwards.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        width_px: int,
        height_px: int,
        fps: float = 240.0,
        crf: int = 23,
        preset: str = "veryfast",
        rotation_deg: int = 0,
        bframes: bool = False,
        threaded: bool = False,
    ):
        if width_px % 2 or height_px % 2:
            msg = f"frame size must be even for H.264 4:2:0, got {width_px} x {height_px}"
            raise ValueError(msg)
        self.width_px, self.height_px = int(width_px), int(height_px)
        self._cm = atomic_path(path)
        self._tmp = self._cm.__enter__()
        self._container = av.open(str(self._tmp), mode="w", format="mp4")
        stream = self._container.add_stream(
            "libx264", rate=fractions.Fraction(fps).limit_denominator(1001)
        )
        stream.width, stream.height = self.width_px, self.height_px
        stream.pix_fmt = "yuv420p"
        stream.time_base = TIME_BASE
        stream.codec_context.time_base = TIME_BASE
        stream.thread_type = "AUTO"
        opts = {"preset": preset, "crf": str(crf)}
        if not bframes:
            opts["bf"] = "0"
        stream.options = opts
        if rotation_deg:
            stream.set_display_rotation(int(rotation_deg))
        self._stream = stream
        self._last_pts = -1
        self._closed = False
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        if threaded:
            self._queue = queue.Queue(maxsize=4)
            self._thread = threading.Thread(target=self._work, name="bayesjump-encode", daemon=True)
            self._thread.start()

    def _work(self) -> None:
        q = self._queue
        while True:
            item = q.get()
            if item is None:
                return
            if self._error is not None:
                continue  # drain after a failure so the producer never blocks
            try:
                self._encode(*item)
            except BaseException as exc:  # passed to the producer at write/close
                self._error = exc

    def write(self, image_bgr: np.ndarray, t_s: float) -> None:
        """Encode one BGR frame (rows, cols, 3; uint8) shown at ``t_s`` seconds."""
        h, w = image_bgr.shape[:2]
        if (w, h) != (self.width_px, self.height_px):
            msg = f"frame is {w} x {h}; the writer expects {self.width_px} x {self.height_px}"
            raise ValueError(msg)
        if self._queue is not None:
            if self._error is not None:
                raise self._error
            self._queue.put((image_bgr, t_s))
            return
        self._encode(image_bgr, t_s)

    def _stop_thread(self) -> None:
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None

    def _encode(self, image_bgr: np.ndarray, t_s: float) -> None:
        pts = round(t_s / TIME_BASE)
        if pts <= self._last_pts:
            pts = self._last_pts + 1  # rounding of near-equal times must not break muxing
        self._last_pts = pts
        yuv = cv2.cvtColor(np.ascontiguousarray(image_bgr), cv2.COLOR_BGR2YUV_I420)
        frame = av.VideoFrame.from_ndarray(yuv, format="yuv420p")
        frame.pts = pts
        frame.time_base = TIME_BASE
        for packet in self._stream.encode(frame):
            self._container.mux(packet)

    def close(self) -> None:
        """Flush the encoder and move the file into place."""
        if self._closed:
            return
        self._stop_thread()
        if self._error is not None:
            self.abort()
            raise self._error
        self._closed = True
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        self._cm.__exit__(None, None, None)

    def abort(self) -> None:
        """Discard the partial file."""
        if self._closed:
            return
        self._stop_thread()
        self._closed = True
        with contextlib.suppress(Exception):  # the file is being thrown away anyway
            self._container.close()
        exc = RuntimeError("video writing aborted")
        self._cm.__exit__(RuntimeError, exc, None)  # removes the temporary file

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
