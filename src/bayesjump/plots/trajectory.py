"""Figure of a tracked trajectory with what the classic analysis measured on it."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from bayesjump._io import atomic_path
from bayesjump.classic import JumpResult
from bayesjump.trajectory import Trajectory

__all__ = ["plot_trajectory"]


def plot_trajectory(
    traj: Trajectory,
    jumps: Sequence[JumpResult] = (),
    *,
    truth_heights_m: Sequence[float] | None = None,
    path: str | Path | None = None,
    title: str | None = None,
) -> Figure:
    """Image row over time, with standing levels, free-fall fits and apexes.

    The row axis is inverted so that up in the image is up in the figure. Gaps
    (frames without a detection) are left blank. Each jump's standing level (x in
    paper 000's Fig. 1) is a short horizontal line, its free-fall frames are
    highlighted, the fitted parabola is drawn over them and the apex is marked (+);
    the label gives the height (and the true height when given). A second panel shows
    ``size_px`` (marker side or face height) when the trajectory has it.

    Parameters
    ----------
    traj
        The trajectory.
    jumps
        Results of :func:`bayesjump.classic.analyze_trajectory`.
    truth_heights_m
        True heights, one per jump, for labels.
    path
        Save the figure here (PNG/PDF/SVG by suffix), atomically.
    title
        Figure title (default: the trajectory's name).
    """
    has_size = traj.size_px is not None and np.any(np.isfinite(traj.size_px))
    fig = Figure(figsize=(10, 6.5 if has_size else 4.8), layout="constrained")
    if has_size:
        ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    else:
        ax, ax2 = fig.subplots(1, 1), None
    t = traj.t_s
    y = np.where(traj.valid, traj.y_px, np.nan)
    ax.plot(t, y, lw=0.8, color="0.35", label="tracked point")
    for r in jumps:
        colour = "tab:red" if not r.ok else "tab:blue"
        if r.freefall_idx.size:
            idx = r.freefall_idx
            ax.plot(t[idx], y[idx], ".", ms=2.5, color=colour, alpha=0.6)
        if math.isfinite(r.standing_row_px):
            t0 = t[r.standing_idx[0]] if r.standing_idx.size else r.t_peak_s - 1.5
            t1 = t[r.standing_idx[-1]] if r.standing_idx.size else r.t_peak_s - 0.5
            ax.plot([t0, t1], [r.standing_row_px] * 2, color="tab:green", lw=2)
            ax.plot([(t0 + t1) / 2], [r.standing_row_px], "x", color="tab:green", ms=8)
        par = r.parabola
        if par is not None and math.isfinite(r.t_takeoff_s) and math.isfinite(r.t_landing_s):
            tt = np.linspace(r.t_takeoff_s, r.t_landing_s, 100)
            ax.plot(tt, par(tt), "--", color="tab:orange", lw=1.2)
        if math.isfinite(r.apex_row_px):
            ax.plot([r.t_apex_s], [r.apex_row_px], "+", color="k", ms=10, mew=1.5)
        label = f"{r.jump}: {100 * r.height_m:.1f} cm" if r.ok else f"{r.jump}: {r.flag[:30]}"
        if truth_heights_m is not None and r.jump - 1 < len(truth_heights_m):
            label += f"\n(true {100 * truth_heights_m[r.jump - 1]:.1f})"
        ya = r.apex_row_px if math.isfinite(r.apex_row_px) else np.nanmin(y)
        ax.annotate(
            label,
            (r.t_apex_s if math.isfinite(r.t_apex_s) else r.t_peak_s, ya),
            xytext=(8, -4),
            textcoords="offset points",
            fontsize=8,
            va="bottom",
            color=colour,
        )
    ax.invert_yaxis()
    ax.set_ylabel("image row y [px] (up is up)")
    ax.grid(alpha=0.3)
    ax.set_title(title or traj.name, fontsize=10)
    ax.plot([], [], color="tab:green", lw=2, label="standing level")
    ax.plot([], [], "--", color="tab:orange", label="free-fall parabola")
    ax.legend(loc="lower right", fontsize=8)
    if ax2 is not None:
        ax2.plot(t, np.where(traj.valid, traj.size_px, np.nan), lw=0.8, color="tab:purple")
        ax2.set_ylabel("size [px]")
        ax2.grid(alpha=0.3)
        ax2.set_xlabel("time [s]")
    else:
        ax.set_xlabel("time [s]")
    if path is not None:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format=Path(path).suffix.lstrip(".") or "png")
    return fig
