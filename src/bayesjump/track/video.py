"""Streaming video reading: frames, container timestamps, rotation, edit lists, damage.

Frames are decoded by PyAV (FFmpeg's libavformat/libavcodec) one at a time, so memory
does not grow with the video's length. Each frame's timestamp is its presentation time
in the container, never ``index / fps``: phones record at a variable frame rate, and
the container's frame rate is only an average. A portrait video stored in landscape
with a rotation tag is turned upright; the tag is reported in
:attr:`VideoInfo.rotation_deg`.

Phone edits and damage are normal input, not errors:

- A clip trimmed in the phone's editor keeps every frame in the file and an MP4 edit
  list that says which of them to show. FFmpeg honours it (the frames outside the edit
  are decoded as references and dropped), so fewer frames come out than the container
  announces; :attr:`VideoReader.note` says how many.
- A decoding error in the middle of the stream skips the damaged frames and goes on
  with the next ones that decode; :attr:`VideoReader.damage` lists the stretches of time
  lost, so the analysis can flag the jumps they touch.
- Decoding that stops before the end the container announces (a cut file) keeps the
  frames so far; :attr:`VideoReader.fault` says so.

FFmpeg's own log lines (``moov atom not found``, h264 errors) never reach stderr: PyAV
passes none on by default, and we keep it so; our reports are one line each.
"""

from __future__ import annotations

import math
import queue
import struct
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import av
import av.logging
import cv2
import numpy as np
from tqdm import tqdm

from bayesjump._io import VIDEO_SUFFIXES, looks_like_video
from bayesjump.errors import InputError, TrackingError
from bayesjump.trajectory import META_IMAGE_H, META_IMAGE_W, META_SOURCE

# FFmpeg's log lines (PyAV forwards none at level None) must not reach the user's stderr.
av.logging.set_level(None)
# OpenCV logs a warning on stderr for every file it cannot open; we raise a clear error.
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)

__all__ = ["VIDEO_SUFFIXES", "Frame", "VideoInfo", "VideoReader", "looks_like_video"]

#: A gap this long between two frames is not a recording a jump can come from.
MAX_FRAME_GAP_S = 10.0

#: Decoding that ends more than this many frame intervals (and at least
#: ``_END_TOLERANCE_S``) before the container's stated end is a cut file, not an edit
#: list (whose stated duration is the edit's); the margin covers a long last frame.
_END_TOLERANCE_FRAMES = 2.5
_END_TOLERANCE_S = 0.25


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
        Frame count the container announces (0 when it does not say). An edit list
        (a trim in the phone) shows fewer; see :attr:`VideoReader.note`.
    fps
        Average frame rate the container claims; informative only.
    rotation_deg
        Rotation tag of the video (0, 90, 180, 270); frames are delivered upright.
    codec
        Codec of the video stream (e.g. ``h264``, ``hevc``).
    edit_list
        The video track's MP4/MOV edit list leaves frames out (a trim in the phone;
        :func:`edit_list_trim_s`).
    """

    path: str
    width_px: int
    height_px: int
    n_frames: int
    fps: float
    rotation_deg: int
    codec: str
    edit_list: bool = False

    def to_meta(self) -> dict[str, str]:
        """Trajectory-header entries describing the video."""
        return {
            META_SOURCE: self.path,
            META_IMAGE_W: str(self.width_px),
            META_IMAGE_H: str(self.height_px),
            "rotation_deg": str(self.rotation_deg),
            "codec": self.codec,
        }


@dataclass(frozen=True)
class Frame:
    """One decoded frame: index, container timestamp (s), BGR image (rows, cols, 3).

    ``grey`` is the decoder's own luma plane (rows, cols), upright, when the video is
    8-bit YUV (almost every phone video): a grey image at no conversion cost; None
    otherwise.
    """

    index: int
    t_s: float
    image: np.ndarray
    grey: np.ndarray | None = None


#: Pixel formats whose first plane is 8-bit luma.
_LUMA_FORMATS = frozenset(
    {"yuv420p", "yuvj420p", "yuv422p", "yuvj422p", "yuv444p", "yuvj444p", "nv12", "nv21", "gray"}
)


def _luma(frame) -> np.ndarray | None:
    if frame.format.name not in _LUMA_FORMATS:
        return None
    plane = frame.planes[0]
    rows = np.frombuffer(plane, np.uint8).reshape(-1, plane.line_size)
    return rows[: frame.height, : frame.width]


def _boxes(fh, start: int, end: int) -> Iterator[tuple[bytes, int, int]]:
    """(type, payload start, payload end) of the ISO-BMFF boxes in ``[start, end)``."""
    pos = start
    while pos + 8 <= end:
        fh.seek(pos)
        head = fh.read(16)
        if len(head) < 8:
            return
        size, kind = struct.unpack(">I4s", head[:8])
        body = pos + 8
        if size == 1:
            if len(head) < 16:
                return
            size = struct.unpack(">Q", head[8:16])[0]
            body = pos + 16
        elif size == 0:
            size = end - pos
        if size < body - pos:
            return
        yield kind, body, min(pos + size, end)
        pos += size


def _full_box(fh, start: int) -> tuple[int, bytes]:
    """Version and the next 32 bytes of a full box's payload (after version/flags)."""
    fh.seek(start)
    head = fh.read(36)
    return head[0], head[4:]


def _timescale_duration(fh, start: int) -> tuple[int, int]:
    """(timescale, duration) of an ``mvhd`` or ``mdhd`` box."""
    version, b = _full_box(fh, start)
    if version == 1:
        return struct.unpack(">I", b[16:20])[0], struct.unpack(">Q", b[20:28])[0]
    return struct.unpack(">I", b[8:12])[0], struct.unpack(">I", b[12:16])[0]


def edit_list_trim_s(path: str | Path) -> float:
    """Seconds of the video track's media that its MP4/MOV edit list leaves out.

    A phone's editor trims a clip by writing an edit list (``elst``) that shows only
    part of the recorded media; every frame stays in the file. Encoders also write an
    edit list to shift B-frame timing, which leaves nothing out (0 here). Reads only
    the ``moov`` index (a few kilobytes), never the media. 0.0 for anything else
    (no edit list, not an MP4/MOV, unreadable).

    Notes
    -----
    Left out = media duration (``mdhd``, media time scale) minus the summed durations
    of the non-empty edits (``elst``, movie time scale of ``mvhd``).
    """
    try:
        with open(path, "rb") as fh:
            fh.seek(0, 2)
            size = fh.tell()
            for kind, b0, b1 in _boxes(fh, 0, size):
                if kind != b"moov":
                    continue
                moov = {k: (c0, c1) for k, c0, c1 in _boxes(fh, b0, b1)}
                if b"mvhd" not in moov:
                    return 0.0
                movie_ts, _ = _timescale_duration(fh, moov[b"mvhd"][0])
                for tkind, t0, t1 in _boxes(fh, b0, b1):
                    if tkind != b"trak":
                        continue
                    trak = {k: (c0, c1) for k, c0, c1 in _boxes(fh, t0, t1)}
                    if b"edts" not in trak or b"mdia" not in trak:
                        continue
                    mdia = {k: (c0, c1) for k, c0, c1 in _boxes(fh, *trak[b"mdia"])}
                    if b"hdlr" not in mdia or b"mdhd" not in mdia:
                        continue
                    fh.seek(mdia[b"hdlr"][0] + 8)  # version/flags, pre_defined
                    if fh.read(4) != b"vide":
                        continue
                    media_ts, media_dur = _timescale_duration(fh, mdia[b"mdhd"][0])
                    edts = {k: (c0, c1) for k, c0, c1 in _boxes(fh, *trak[b"edts"])}
                    if b"elst" not in edts or not movie_ts or not media_ts:
                        return 0.0
                    fh.seek(edts[b"elst"][0])
                    version = fh.read(4)[0]
                    (count,) = struct.unpack(">I", fh.read(4))
                    entry = ">QqI" if version == 1 else ">IiI"
                    n = struct.calcsize(entry)
                    shown = 0
                    for _ in range(min(count, 10_000)):
                        seg, media_time, _rate = struct.unpack(entry, fh.read(n))
                        if media_time != -1:  # -1: an empty edit (a delay), no media
                            shown += seg
                    return max(media_dur / media_ts - shown / movie_ts, 0.0)
    except (OSError, struct.error, IndexError):
        return 0.0
    return 0.0


def _rotation(frame) -> int:
    """Display rotation of a decoded frame, counter-clockwise degrees in {0, 90, 180, 270}."""
    try:
        r = frame.rotation
    except AttributeError:  # pragma: no cover - older PyAV
        return 0
    return round(float(r or 0) / 90) * 90 % 360


_UPRIGHT = {90: cv2.ROTATE_90_COUNTERCLOCKWISE, 180: cv2.ROTATE_180, 270: cv2.ROTATE_90_CLOCKWISE}


class VideoReader:
    """Open a video and stream its frames with their container timestamps.

    Parameters
    ----------
    path
        The video file (anything FFmpeg reads: H.264, HEVC, MPEG-4... in MP4, MOV, MKV).
    progress
        Show a tqdm bar on stderr (frames/s and time left).
    prefetch
        Decode this many frames ahead in a background thread (0: decode in the caller's
        thread). PyAV releases the GIL while decoding, so a tracker in the main thread
        and the decoder run on two cores side by side.

    Attributes
    ----------
    info
        What the container says (:class:`VideoInfo`).
    n_decoded
        Frames delivered so far.
    damage
        ``(t0_s, t1_s)`` stretches of the recording whose frames could not be decoded
        (the frames just before and after the damage, or the stream's end), filled in
        while reading.
    n_damaged
        Frames (packets) lost to damage.
    fault
        After reading: why decoding stopped before the end the container announces
        (a cut or damaged file), or None.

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
        try:
            self._container = av.open(self.path)
        except (av.error.FFmpegError, OSError, ValueError, UnicodeDecodeError):
            if head[4:8] in (b"ftyp", b"moov", b"mdat", b"wide", b"free"):
                raise InputError(
                    "looks like an MP4/MOV file but cannot be opened: it is probably "
                    "truncated (an interrupted copy or recording); copy it again from the phone",
                    path=self.path,
                ) from None
            raise InputError(
                "is not a video FFmpeg can read; give an MP4/MOV recording (H.264 or HEVC)",
                path=self.path,
            ) from None
        container = self._container
        if not container.streams.video:
            kinds = sorted({s.type for s in container.streams}) or ["no"]
            container.close()
            raise InputError(
                f"has no video stream (only {', '.join(kinds)} streams); "
                "give the video recording itself",
                path=self.path,
            )
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        self._stream = stream
        self.n_decoded = 0
        self.n_damaged = 0
        self.damage: list[tuple[float, float]] = []
        self.fault: str | None = None
        self._sources: list = []
        self._t0 = stream.start_time or 0
        self._tb = float(stream.time_base) if stream.time_base else 0.0
        self._dt_s = math.nan
        # The first frame gives the rotation and the upright size; it is kept and
        # delivered first.
        self._frames = self._decode()
        self._first = next(self._frames, None)
        rot = _rotation(self._first[3]) if self._first is not None else 0
        w = int(stream.codec_context.width)
        h = int(stream.codec_context.height)
        if self._first is not None:
            h, w = self._first[1].shape[:2]
        rate = stream.average_rate or stream.guessed_rate
        self.info = VideoInfo(
            path=self.path,
            width_px=w,
            height_px=h,
            n_frames=int(stream.frames or 0),
            fps=float(rate) if rate else math.nan,
            rotation_deg=rot,
            codec=stream.codec_context.name or "unknown",
            edit_list=edit_list_trim_s(self.path) > 0.5 / float(rate or 30),
        )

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
        self._frames.close()
        self._container.close()

    # -- reading -----------------------------------------------------------------------
    def _time(self, pts) -> float:
        return math.nan if pts is None else (pts - self._t0) * self._tb

    def _mark_damage(self, t_bad: float) -> None:
        """Record a lost frame at ``t_bad`` (NaN: unknown) as part of a damaged stretch."""
        self.n_damaged += 1
        self._bad_since = getattr(self, "_bad_since", None)
        if self._bad_since is None:
            self._bad_since = self._last_good if math.isfinite(self._last_good) else t_bad

    def _decode(self) -> Iterator[tuple]:
        """(time, upright BGR image, luma or None, frame) for every clean frame.

        A packet that fails to decode, or a frame the decoder marks corrupt, is a lost
        frame: it is counted and its stretch of time recorded in :attr:`damage`, and
        decoding goes on with the next packet. A demuxer that stops with an error ends
        the stream with :attr:`fault` set.
        """
        stream = self._stream
        self._last_good = math.nan
        self._bad_since = None

        def good(frame):
            t = self._time(frame.pts)
            if self._bad_since is not None:
                self.damage.append((self._bad_since, t))
                self._bad_since = None
            if math.isfinite(self._last_good) and t > self._last_good:
                d = t - self._last_good
                self._dt_s = d if not math.isfinite(self._dt_s) else min(self._dt_s, d)
            self._last_good = t
            image = frame.to_ndarray(format="bgr24")
            grey = _luma(frame)
            rot = _rotation(frame)
            if rot:
                image = cv2.rotate(image, _UPRIGHT[rot])
                grey = None if grey is None else cv2.rotate(grey, _UPRIGHT[rot])
            if grey is not None:
                grey = np.ascontiguousarray(grey)  # drops the decoder's row padding
            return t, np.ascontiguousarray(image), grey, frame

        packets = self._container.demux(stream)
        while True:
            try:
                packet = next(packets)
            except StopIteration:
                break
            except (av.error.FFmpegError, OSError) as exc:
                self.fault = f"the container cannot be read past {self._last_good:.3f} s ({exc})"
                break
            try:
                frames = stream.decode(packet)
            except (av.error.FFmpegError, ValueError):
                self._mark_damage(self._time(packet.pts))
                continue
            for frame in frames:
                if frame.is_corrupt:
                    self._mark_damage(self._time(frame.pts))
                    continue
                yield good(frame)
        if self._bad_since is not None:
            self.damage.append((self._bad_since, math.inf))
            self._bad_since = None

    def _raw(self) -> Iterator[tuple]:
        if self._first is not None:
            first, self._first = self._first, None
            yield first[:3]
        for t_s, image, grey, _ in self._frames:
            yield t_s, image, grey

    def _threaded(self) -> Iterator[tuple]:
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

    @property
    def note(self) -> str | None:
        """One line on how many of the announced frames decoded, when not all did.

        For example ``"clip.mp4: 54 of 80 announced frames decoded (edit list)"``; None
        when every announced frame was delivered or the container announces none.
        """
        claimed = self.info.n_frames
        if not claimed or self.n_decoded >= claimed:
            return None
        why = " (edit list)" if self.info.edit_list and self.fault is None else ""
        return f"{self.path}: {self.n_decoded} of {claimed} announced frames decoded{why}"

    @property
    def damage_text(self) -> str | None:
        """The lost stretches in plain words, or None when nothing was lost."""
        if not self.n_damaged and not self.damage:
            return None
        parts = []
        for t0, t1 in self.damage:
            a = f"{t0:.3f} s" if math.isfinite(t0) else "the start"
            b = f"{t1:.3f} s" if math.isfinite(t1) else "the end"
            parts.append(f"{a} to {b}")
        return (
            f"{self.path}: {self.n_damaged} damaged frame(s) could not be decoded "
            f"(between {', '.join(parts)}); jumps there are flagged"
        )

    def _check_end(self, last: float) -> None:
        """Set :attr:`fault` when decoding ended well before the container's stated end."""
        if self.fault is not None:
            return
        stream = self._stream
        dur = stream.duration
        if dur is None or not self._tb or not math.isfinite(last):
            return
        end = (stream.start_time or 0) + dur - self._t0
        end_s = end * self._tb
        dt = self._dt_s if math.isfinite(self._dt_s) else 1.0 / 30.0
        if last + max(_END_TOLERANCE_FRAMES * dt, _END_TOLERANCE_S) < end_s:
            self.fault = (
                f"decoding stopped at {last:.3f} s of the {end_s:.3f} s the container "
                "announces: the file is cut or damaged from there on; copy it again from "
                "the phone"
            )

    def __iter__(self) -> Iterator[Frame]:
        """Frames in presentation order with their container timestamps.

        Fewer frames than the container announces (an edit list, lost frames) are not
        an error: see :attr:`note`, :attr:`damage` and :attr:`fault` afterwards.

        Raises
        ------
        TrackingError
            A timestamp that is not finite, negative, not increasing, or more than
            ``MAX_FRAME_GAP_S`` after the previous frame (raised when that frame is
            reached, so the caller keeps everything before it); or no frame at all.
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
            for t_s, image, grey in source:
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
                yield Frame(i, t_s, image, grey)
        finally:
            bar.close()
            source.close()  # stops and joins the decode thread now, not at garbage collection
        if self.n_decoded == 0:
            raise TrackingError(
                f"{self.path}: holds no decodable video frame; the file is empty or "
                "truncated; copy it again from the phone"
            )
        self._check_end(last)
