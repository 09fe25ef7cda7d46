"""Annotated copy of a video: tracked point, standing level, fitted parabolas.

Takes plain numbers (no dependency on :mod:`bayesjump.classic`): the CLI converts each
analysed jump to an :class:`OverlayJump` (:func:`overlay_jumps`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from bayesjump.errors import TrackingError
from bayesjump.track.encode import VideoWriter
from bayesjump.track.video import VideoReader
from bayesjump.trajectory import Trajectory

__all__ = ["OverlayJump", "overlay_jumps", "wrap_text", "write_overlay"]


@dataclass(frozen=True)
class OverlayJump:
    """What to draw for one jump.

    Attributes
    ----------
    label
        Text shown next to the jump (e.g. ``"jump 2: 31.8 cm"``).
    t_start_s, t_end_s
        When to show it (e.g. from the quiet standing before to after the landing).
    standing_row_px
        Standing level (image row), drawn as a horizontal line.
    a_px_per_s2, b_px_per_s, c_px, t_ref_s
        Parabola ``y = a τ² + b τ + c``, ``τ = t − t_ref``, drawn over
        ``[t_fit0_s, t_fit1_s]``.
    flagged
        Drawn in red when the jump was flagged.
    """

    label: str
    t_start_s: float
    t_end_s: float
    standing_row_px: float
    a_px_per_s2: float = math.nan
    b_px_per_s: float = math.nan
    c_px: float = math.nan
    t_ref_s: float = math.nan
    t_fit0_s: float = math.nan
    t_fit1_s: float = math.nan
    flagged: bool = False


def overlay_jumps(results) -> list:
    """Overlay annotations of classic :class:`~bayesjump.classic.JumpResult` s.

    Reads the results' attributes only (this module does not import ``classic``).
    """
    jumps = []
    for r in results:
        t_std = [r.t_takeoff_s, r.t_peak_s]
        t0 = min(v for v in t_std if math.isfinite(v)) - 1.0
        t1 = (r.t_landing_s if math.isfinite(r.t_landing_s) else r.t_peak_s) + 0.6
        label = (
            f"jump {r.jump}: {100 * r.height_m:.1f} cm"
            if r.ok
            else f"jump {r.jump}: flagged ({r.flag})"
        )
        fit0 = r.t_takeoff_s if math.isfinite(r.t_takeoff_s) else math.nan
        fit1 = r.t_landing_s if math.isfinite(r.t_landing_s) else math.nan
        jumps.append(
            OverlayJump(
                label=label,
                t_start_s=t0,
                t_end_s=t1,
                standing_row_px=r.standing_row_px,
                a_px_per_s2=r.a_px_per_s2,
                b_px_per_s=r.b_px_per_s,
                c_px=r.c_px,
                t_ref_s=r.t_ref_s,
                t_fit0_s=fit0,
                t_fit1_s=fit1,
                flagged=not r.ok,
            )
        )
    return jumps


_SHIFT = 4  # fixed-point bits for sub-pixel drawing
_ONE = 1 << _SHIFT


def _fp(x: float, y: float, s: float) -> tuple[int, int]:
    # continuous coordinates -> OpenCV pixel-centre coordinates, scaled, fixed point
    return (round((x * s - 0.5) * _ONE), round((y * s - 0.5) * _ONE))


def write_overlay(
    video: str | Path,
    traj: Trajectory,
    path: str | Path,
    *,
    jumps: Sequence[OverlayJump] = (),
    scale: float = 0.5,
    progress: bool = False,
    crf: int = 26,
) -> Path:
    """Write an annotated H.264 copy of ``video`` (at ``scale`` of its size).

    Draws on each frame the tracked point (green; a short trail; filled on the frames
    a jump's fit used, from take-off to landing), the standing level and fitted
    parabola of the jump in progress, and its label. A pose trajectory (columns
    ``hip_left_x_px`` ... ``shoulder_y_px``) also gets its two hips, joined through the
    pelvis point, and the line up to the shoulders' midpoint. Frames are matched to
    the trajectory by timestamp. A video that stops decoding part-way gives the
    overlay of the frames before the fault.
    """
    out = Path(path)
    t_traj = np.asarray(traj.t_s)
    with VideoReader(video, progress=progress, prefetch=4) as reader:
        w = round(reader.info.width_px * scale / 2) * 2
        h = round(reader.info.height_px * scale / 2) * 2
        s = w / reader.info.width_px
        fps = traj.fps if math.isfinite(traj.fps) else 30.0
        with VideoWriter(
            out, width_px=w, height_px=h, fps=fps, crf=crf, preset="ultrafast", threaded=True
        ) as wr:
            try:
                for frame in reader:
                    img = cv2.resize(frame.image, (w, h), interpolation=cv2.INTER_AREA)
                    i = int(np.searchsorted(t_traj, frame.t_s - 1e-6))
                    i = min(i, t_traj.size - 1)
                    _draw(img, traj, i, frame.t_s, jumps, s)
                    wr.write(img, frame.t_s)
            except TrackingError:
                pass  # a fault part-way (reported by the tracking): keep the frames so far
    return out


_FONT = cv2.FONT_HERSHEY_SIMPLEX


def wrap_text(text: str, width_px: int, *, scale: float, thickness: int) -> list[str]:
    """Split ``text`` at spaces into lines no wider than ``width_px`` when drawn.

    Widths are OpenCV's own (``cv2.getTextSize`` of the overlay's font); a word wider
    than the line on its own is split between characters. A flag's reason is long
    ("rests on too few frames: ..."), and text drawn past the frame's edge is lost.
    """

    def fits(s: str) -> bool:
        return cv2.getTextSize(s, _FONT, scale, thickness)[0][0] <= width_px

    lines: list[str] = []
    line = ""
    for word in text.split():
        cand = f"{line} {word}" if line else word
        if fits(cand):
            line = cand
            continue
        if line:
            lines.append(line)
        while not fits(word) and len(word) > 1:  # hard split of an over-long word
            n = 1
            while n < len(word) and fits(word[: n + 1]):
                n += 1
            lines.append(word[:n])
            word = word[n:]
        line = word
    if line:
        lines.append(line)
    return lines


def _draw(img, traj: Trajectory, i: int, t: float, jumps, s: float) -> None:
    h, w = img.shape[:2]
    lw = max(1, round(2 * s * 2))
    for j in jumps:
        if not (j.t_start_s <= t <= j.t_end_s):
            continue
        colour = (40, 40, 230) if j.flagged else (255, 200, 0)
        if math.isfinite(j.standing_row_px):
            y = j.standing_row_px
            cv2.line(img, _fp(0, y, s), _fp(w / s, y, s), colour, lw, cv2.LINE_AA, _SHIFT)
        if math.isfinite(j.a_px_per_s2) and math.isfinite(j.t_fit0_s):
            ts = np.linspace(j.t_fit0_s, j.t_fit1_s, 60)
            tau = ts - j.t_ref_s
            ys = (j.a_px_per_s2 * tau + j.b_px_per_s) * tau + j.c_px
            # parabola drawn at the tracked column, so it overlays the point's path
            x = float(np.nanmedian(traj.x_px[traj.valid])) if traj.n_valid else w / (2 * s)
            pts = np.array([_fp(x, yy, s) for yy in ys], np.int32)
            cv2.polylines(img, [pts], False, (0, 140, 255), lw, cv2.LINE_AA, _SHIFT)
        scale, thick = 0.6 * s * 2, max(1, lw // 2 + 1)
        line_h = round(24 * s * 2)
        for k, text in enumerate(wrap_text(j.label, w - 20, scale=scale, thickness=thick)):
            org = (10, 30 + line_h * (k + 1))
            cv2.putText(img, text, org, _FONT, scale, colour, thick, cv2.LINE_AA)
    lo = max(0, i - 24)
    trail = [(traj.x_px[k], traj.y_px[k]) for k in range(lo, i + 1) if traj.valid[k]]
    if len(trail) > 1:
        pts = np.array([_fp(x, y, s) for x, y in trail], np.int32)
        cv2.polylines(img, [pts], False, (0, 200, 0), max(1, lw // 2), cv2.LINE_AA, _SHIFT)
    if traj.valid[i]:
        _draw_pose(img, traj, i, s, lw)
        r = max(3.0, 6.0 * s * 2)
        used = any(math.isfinite(j.t_fit0_s) and j.t_fit0_s <= t <= j.t_fit1_s for j in jumps)
        cv2.circle(
            img,
            _fp(traj.x_px[i], traj.y_px[i], s),
            round(r * _ONE),
            (0, 255, 0),
            -1 if used else lw,  # filled: a frame the jump's fit used
            cv2.LINE_AA,
            _SHIFT,
        )
    cv2.putText(
        img,
        f"t = {t:.3f} s",
        (10, h - 14),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5 * s * 2,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )


_POSE_COLUMNS = (
    "hip_left_x_px",
    "hip_left_y_px",
    "hip_right_x_px",
    "hip_right_y_px",
    "shoulder_x_px",
    "shoulder_y_px",
)


def _draw_pose(img, traj: Trajectory, i: int, s: float, lw: int) -> None:
    """The hips (through the pelvis point) and the trunk line of a pose trajectory."""
    if not all(c in traj.extra for c in _POSE_COLUMNS):
        return
    lx, ly, rx, ry, sx, sy = (float(traj.extra[c][i]) for c in _POSE_COLUMNS)
    if not all(math.isfinite(v) for v in (lx, ly, rx, ry, sx, sy)):
        return
    colour = (255, 0, 255)
    cv2.line(img, _fp(lx, ly, s), _fp(rx, ry, s), colour, lw, cv2.LINE_AA, _SHIFT)
    cv2.line(
        img, _fp(traj.x_px[i], traj.y_px[i], s), _fp(sx, sy, s), colour, lw, cv2.LINE_AA, _SHIFT
    )
    r = round(max(2.0, 4.0 * s * 2) * _ONE)
    for x, y in ((lx, ly), (rx, ry)):
        cv2.circle(img, _fp(x, y, s), r, colour, -1, cv2.LINE_AA, _SHIFT)
