"""Decode-only vs ArUco-tracking frame rate on the same 1080 x 1920 video.

    nice -n 10 .venv/bin/python benchmarks/bench_track.py [--frames 960] [--video PATH]
        [--repeat 2]

Renders (once, cached in a temporary folder unless ``--video`` is given) a 240 fps,
1080 x 1920 H.264 clip of a jump with an 8 cm ArUco marker at 2.5 m, then, in this
process, on the same file, one after the other (the three first ones interleaved and
repeated ``--repeat`` times, best kept):

1. decode only: PyAV reads every frame (``VideoReader``, no thread), nothing else;
2. tracking, serial: decode and ``ArucoTracker.update`` in one thread;
3. tracking, pipelined: a decode thread feeds a queue, detection runs in the main
   thread (``track_video(..., prefetch=8)``, the default, camera motion measured too) -
   the two run side by side on two cores, since PyAV releases the GIL;
4. the same without the camera-motion measurement (``camera_motion=False``), which
   shows what that measurement costs;
5. ArUco on the full frame every frame (no search window), for reference (one run).

Prints frames/s of each, the process's CPU time per frame (core-ms/frame: user + system
time of all threads, the decoder's included), and the ratio tracking / decode (goal
>= 0.8). On a shared machine the frame rates move with the load of other processes; the
CPU time per frame moves much less, and its difference between tracking and decoding is
what tracking costs. Run ``uptime`` next to it and report the load.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from bayesjump.track import ArucoTracker, VideoReader, track_video


def _render(path: Path, n_frames: int) -> Path:
    from bayesjump.simulate.render import cmj_motion, render_trial

    m = cmj_motion((0.30,), lead_s=1.2, pause_s=1.2, tail_s=0.4)
    sl = slice(0, min(n_frames, m.t_s.size))
    render_trial(path, m.t_s[sl], m.X_m[sl], m.Y_m[sl], m.Z_m[sl], rng=np.random.default_rng(0))
    return path


def _timed(fn) -> tuple[int, float, float]:
    """(frames, wall s, CPU s of this process) of ``fn() -> frames``."""
    c0, t0 = time.process_time(), time.perf_counter()
    n = fn()
    return n, time.perf_counter() - t0, time.process_time() - c0


def decode_only(video: Path) -> int:
    n = 0
    with VideoReader(video) as r:
        for _ in r:
            n += 1
    return n


def track_serial(video: Path, *, roi: bool = True) -> int:
    trk = ArucoTracker()
    if not roi:
        trk._roi = lambda h, w: None  # search the whole frame every time
    n = 0
    with VideoReader(video) as r:
        for f in r:
            trk.update(f.image)
            n += 1
    return n


def track_pipelined(video: Path, *, camera_motion: bool = True) -> int:
    return track_video(video, "aruco", prefetch=8, camera_motion=camera_motion).n_frames


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=960, help="frames to render (default 960)")
    ap.add_argument("--video", type=Path, help="use this video instead of rendering one")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each, best kept")
    args = ap.parse_args(argv)
    video = args.video
    if video is None:
        video = Path(tempfile.gettempdir()) / f"bayesjump_bench_track_{args.frames}.mp4"
        if not video.exists():
            print(f"rendering {args.frames} frames to {video} ...")
            _render(video, args.frames)
    with VideoReader(video) as r:
        info = r.info
    print(
        f"video: {video} ({info.width_px} x {info.height_px}, {info.codec}, {info.n_frames} frames)"
    )
    runs = {
        "decode only": lambda: decode_only(video),
        "ArUco, serial (decode + ROI detect)": lambda: track_serial(video),
        "ArUco, pipelined (decode thread + ROI detect)": lambda: track_pipelined(video),
        "same, without camera motion": lambda: track_pipelined(video, camera_motion=False),
        "ArUco, serial, full frame every frame": lambda: track_serial(video, roi=False),
    }
    # Interleaved (decode, serial, pipelined, decode, ...) so that every mode sees the
    # same spells of load from other processes; the best of the repeats is kept. The
    # full-frame reference runs once, in the first round (it is slow, only a reference).
    got: dict[str, list[tuple[int, float, float]]] = {name: [] for name in runs}
    for rep in range(args.repeat):
        for name, fn in runs.items():
            if rep == 0 or "full frame" not in name:
                got[name].append(_timed(fn))
    fps, core_ms = {}, {}
    for name in runs:
        n, wall, _ = min(got[name], key=lambda r: r[1])
        fps[name] = n / wall
        # CPU time per frame: the median over the repeats (the load moves it less)
        core_ms[name] = 1000 * float(np.median([c / k for k, _, c in got[name]]))
        print(
            f"{name:48s} {fps[name]:8.1f} frames/s  {core_ms[name]:5.2f} core-ms/frame  "
            f"({n} frames, {wall:.2f} s)"
        )
    dec, pipe, ser = (
        "decode only",
        "ArUco, pipelined (decode thread + ROI detect)",
        "ArUco, serial (decode + ROI detect)",
    )
    print(f"ratio pipelined tracking / decode: {fps[pipe] / fps[dec]:.2f} (goal >= 0.8)")
    print(f"ratio serial tracking / decode:    {fps[ser] / fps[dec]:.2f}")
    nocam = "same, without camera motion"
    print(
        f"camera motion costs {core_ms[pipe] - core_ms[nocam]:.2f} core-ms/frame "
        f"(pipelined frames/s with / without: {fps[pipe] / fps[nocam]:.2f})"
    )
    print(
        f"CPU time per frame, decode / pipelined tracking: {core_ms[dec] / core_ms[pipe]:.2f} "
        f"(tracking adds {core_ms[pipe] - core_ms[dec]:.2f} core-ms/frame)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
