"""Figures for the HTML report, returned as inline SVG text."""

from __future__ import annotations

import io
import math
import re
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

__all__ = ["bland_altman_svg", "figure_svg", "forest_svg", "jump_svg"]

_XML_HEAD = re.compile(r"^.*?(?=<svg)", re.S)


def figure_svg(fig) -> str:
    """The figure as one ``<svg>`` element (no XML prologue, no DOCTYPE), then closed.

    Text stays text (``svg.fonttype = none``) so the file is small and searchable; ids
    are prefixed per figure by matplotlib's hash salt being fixed, so two figures on
    one page do not share element ids.
    """
    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": f"f{id(fig):x}"}):
        fig.savefig(buf, format="svg", bbox_inches="tight")
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)
    except Exception:  # a Figure() made without pyplot is not registered there
        pass
    return _XML_HEAD.sub("", buf.getvalue(), count=1)


def _num(row: Mapping[str, object], key: str) -> float:
    try:
        return float(str(row.get(key, "")))
    except ValueError:
        return math.nan


def jump_svg(
    t_s: np.ndarray,
    y_px: np.ndarray,
    valid: np.ndarray,
    row: Mapping[str, object],
    *,
    margin_s: float = 1.0,
) -> str:
    """One jump's tracked rows with the frames used, the classic parabola and the interval.

    Drawn from the jump-table row alone (``t_takeoff_s``, ``t_landing_s``,
    ``standing_row_px``, the parabola ``a_px_per_s2, b_px_per_s, c_px, t_ref_s`` and
    the posterior height columns) over the trajectory's rows, ``margin_s`` either side
    of the flight. The posterior's height interval is drawn as a band of rows below the
    standing level, converted with the classic scale ``k_m_per_px``.
    """
    t0, t1 = _num(row, "t_takeoff_s"), _num(row, "t_landing_s")
    if not (math.isfinite(t0) and math.isfinite(t1)):
        t0 = t1 = _num(row, "t_apex_s")
    lo_t, hi_t = t0 - margin_s, t1 + margin_s
    sel = (t_s >= lo_t) & (t_s <= hi_t)
    fig = Figure(figsize=(5.2, 2.9), layout="constrained")
    ax = fig.subplots()
    y = np.where(valid, y_px, np.nan)
    ax.plot(t_s[sel], y[sel], lw=0.9, color="0.4", label="tracked rows")
    ff = sel & valid & (t_s >= t0) & (t_s <= t1)
    ax.plot(t_s[ff], y_px[ff], ".", ms=3, color="tab:blue", label="free-fall frames")
    a, b, c, t_ref = (_num(row, k) for k in ("a_px_per_s2", "b_px_per_s", "c_px", "t_ref_s"))
    if all(math.isfinite(v) for v in (a, b, c, t_ref, t0, t1)) and t1 > t0:
        tau = np.linspace(t0, t1, 80) - t_ref
        ax.plot(
            tau + t_ref,
            (a * tau + b) * tau + c,
            "--",
            color="tab:orange",
            lw=1.2,
            label="classic parabola",
        )
    stand, k = _num(row, "standing_row_px"), _num(row, "k_m_per_px")
    if math.isfinite(stand):
        ax.axhline(stand, color="tab:green", lw=1.2, label="standing level")
        h_lo, h_hi = _num(row, "height_lo_m"), _num(row, "height_hi_m")
        if math.isfinite(h_lo) and math.isfinite(h_hi) and math.isfinite(k) and k > 0:
            ax.axhspan(
                stand - h_hi / k,
                stand - h_lo / k,
                color="tab:purple",
                alpha=0.25,
                label="posterior interval of the apex",
            )
    ax.invert_yaxis()
    ax.set_xlabel("time [s]")
    ax.set_ylabel("image row [px]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="lower right")
    return figure_svg(fig)


def forest_svg(rows: Sequence[Mapping[str, object]]) -> str:
    """Forest plot of the heights (posterior mean and interval, classic), as SVG."""
    from bayesjump.plots.posterior import plot_heights

    shown = [r for r in rows if math.isfinite(_num(r, "height_mean_m"))]
    return figure_svg(plot_heights(shown))


def bland_altman_svg(a, b, summary: Mapping[str, object], *, subject=None, label_b: str) -> str:
    """Bland–Altman plot of the model's heights against a reference column, as SVG (cm)."""
    from bayesjump.plots.agreement import bland_altman_figure

    fig = bland_altman_figure(
        a,
        b,
        dict(summary),
        subject=subject,
        label_a="model",
        label_b=label_b,
        scale=100.0,
        unit="cm",
    )
    return figure_svg(fig)
