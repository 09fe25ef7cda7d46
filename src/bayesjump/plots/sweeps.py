"""Paper 001-style sweep figures: bias line and shaded 95 % limits of agreement."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from bayesjump.plots.agreement import save_figure as save_figure

__all__ = ["save_figure", "sweep_figure"]


def sweep_figure(panels: Sequence[dict], *, ylabel: str = "height error [cm]"):
    """One panel per perturbation, as in paper 001 Figs. 3 and 4.

    Parameters
    ----------
    panels
        Each a dict with ``title``, ``xlabel`` and ``series``: a list of dicts with
        ``x``, ``bias`` (mean error), ``loa`` (half-width of the 95 % limits of
        agreement, 1.96 SD) and ``label``. The solid line is the bias, the dashed
        lines and the shaded band bias ± LOA.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.4), squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=True):
        for k, s in enumerate(panel["series"]):
            x = np.asarray(s["x"], float)
            b = np.asarray(s["bias"], float)
            lo = np.asarray(s["loa"], float)
            color = f"C{k}"
            ax.plot(x, b, "-", color=color, label=s["label"])
            ax.plot(x, b + lo, "--", color=color, lw=0.8)
            ax.plot(x, b - lo, "--", color=color, lw=0.8)
            ax.fill_between(x, b - lo, b + lo, color=color, alpha=0.18, lw=0)
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_title(panel["title"], fontsize=10)
        ax.set_xlabel(panel["xlabel"])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel(ylabel)
    fig.tight_layout()
    return fig
