"""Checks on the recording behind each jump: lost video frames, camera motion.

The tracker writes what it learned about the video into the trajectory: stretches of
damaged frames (header ``damaged_s``), a decoding fault (``decode_fault``) and the
camera's own motion measured on the background (columns ``camera_dx_px``,
``camera_dy_px``, see :mod:`bayesjump.track.camera`). A jump that these touch keeps its
numbers but carries a flag with the reason, so no height goes out that the recording
cannot vouch for.

May import: numpy, bayesjump.trajectory.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from bayesjump.trajectory import Trajectory

__all__ = ["CAMERA_MOTION_SHARE", "camera_motion_px", "check_recording", "jump_span_s"]

#: A jump is flagged when the camera's vertical motion during it (peak-to-peak of
#: ``camera_dy_px`` from the standing window to the landing) exceeds this share of its
#: rise in pixels (standing row minus apex row; the trajectory's range when the jump
#: has no standing level). The height error is about that share
#: of the height (3 % of 30 cm: 0.9 cm, paper 000's marker SD), so above it the
#: camera, not the jump, decides the number. See docs/decisions.md.
CAMERA_MOTION_SHARE = 0.03

#: Span examined around the peak of a jump whose windows were not found.
_SPAN_BEFORE_S = 1.0
_SPAN_AFTER_S = 0.5


def jump_span_s(result) -> tuple[float, float]:
    """First and last time a jump's measurement rests on: standing window to landing."""
    times = [result.t_peak_s, result.t_takeoff_s, result.t_landing_s]
    return (
        min((v for v in times if math.isfinite(v)), default=math.nan),
        max((v for v in times if math.isfinite(v)), default=math.nan),
    )


def _span(traj: Trajectory, result) -> tuple[float, float]:
    t = traj.t_s
    idx = np.concatenate(
        [np.asarray(result.standing_idx, int), np.asarray(result.freefall_idx, int)]
    )
    lo, hi = jump_span_s(result)
    if idx.size:
        lo = min(lo, float(t[idx.min()])) if math.isfinite(lo) else float(t[idx.min()])
        hi = max(hi, float(t[idx.max()])) if math.isfinite(hi) else float(t[idx.max()])
    if not hi > lo:  # measurement stopped early: the second before the peak and after
        lo, hi = result.t_peak_s - _SPAN_BEFORE_S, result.t_peak_s + _SPAN_AFTER_S
    return lo, hi


def camera_motion_px(traj: Trajectory, t0_s: float, t1_s: float) -> float:
    """Peak-to-peak vertical camera motion (px) over ``[t0_s, t1_s]``; NaN if unmeasured."""
    dy = traj.extra.get("camera_dy_px")
    if dy is None or not (math.isfinite(t0_s) and math.isfinite(t1_s)):
        return math.nan
    sel = (traj.t_s >= t0_s) & (traj.t_s <= t1_s) & np.isfinite(dy)
    if not np.any(sel):
        return math.nan
    return float(np.ptp(dy[sel]))


def _damaged(traj: Trajectory) -> list[tuple[float, float]]:
    out = []
    for part in traj.meta.get("damaged_s", "").split():
        a, _, b = part.partition("-")
        try:
            out.append((float(a), float(b)))
        except ValueError:
            continue
    return out


def _add_flag(result, reason: str):
    flag = f"{result.flag}; {reason}" if result.flag else reason
    return replace(result, flag=flag)


def check_recording(traj: Trajectory, results: list) -> list:
    """Flag jumps that damaged frames, a decoding fault or camera motion touch.

    Parameters
    ----------
    traj
        The trajectory the jumps were measured on.
    results
        :class:`~bayesjump.classic.JumpResult` s of that trajectory.

    Returns
    -------
    list
        The same jumps, with a plain reason added to ``flag`` where the recording
        cannot vouch for the height; numbers unchanged.
    """
    damaged = _damaged(traj)
    fault = traj.meta.get("decode_fault")
    stabilised = traj.meta.get("stabilised", "") == "yes"
    t_last = float(traj.t_s[-1]) if traj.n_frames else math.nan
    y = traj.y_px[traj.valid]
    phi = float(np.ptp(y)) if y.size else math.nan
    out = []
    for r in results:
        lo, hi = _span(traj, r)
        for a, b in damaged:
            if a <= hi and b >= lo:
                end = f"{b:.2f} s" if math.isfinite(b) else "the end"
                r = _add_flag(
                    r,
                    f"video frames were lost to damage between {a:.2f} s and {end}, "
                    "during this jump",
                )
                break
        if fault and not math.isfinite(r.t_landing_s) and hi >= t_last - 1.0:
            r = _add_flag(r, "the video stops (decoding fault) before this jump is complete")
        rise = r.standing_row_px - r.apex_row_px
        what = "its {:.0f} px rise"
        if not (math.isfinite(rise) and rise > 0):
            rise, what = phi, "the trajectory's {:.0f} px range"  # no rise measured
        if not stabilised and math.isfinite(rise) and rise > 0:
            motion = camera_motion_px(traj, lo, hi)
            if math.isfinite(motion) and motion > CAMERA_MOTION_SHARE * rise:
                r = _add_flag(
                    r,
                    f"the camera moved {motion:.0f} px vertically during this jump "
                    f"({100 * motion / rise:.0f} % of {what.format(rise)}, more than "
                    f"{100 * CAMERA_MOTION_SHARE:.0f} %): film from a tripod, or use --stabilise",
                )
        out.append(r)
    return out
