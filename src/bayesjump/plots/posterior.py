"""Figures of a Bayesian fit: per-jump posterior heights next to the classic ones."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt

__all__ = ["plot_heights"]


def plot_heights(
    rows: Sequence[Mapping[str, object]],
    *,
    truth_m: Sequence[float] | None = None,
    ax=None,
    title: str | None = None,
):
    """Forest plot of jump heights: posterior mean and interval, classic estimate, truth.

    Parameters
    ----------
    rows
        Jump-table rows of a Bayesian fit (``height_mean_m``, ``height_lo_m``,
        ``height_hi_m``, ``height_m``, ``subject``, ``jump``); rows without a posterior
        (left-out jumps) are skipped.
    truth_m
        Optional true heights, one per shown row (simulations).

    Returns
    -------
    matplotlib.figure.Figure
    """
    shown = [r for r in rows if _finite(r.get("height_mean_m"))]
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.0, 0.25 * len(shown) + 1.2))
    else:
        fig = ax.figure
    for i, r in enumerate(shown):
        lo, hi = 100 * float(r["height_lo_m"]), 100 * float(r["height_hi_m"])
        ax.plot([lo, hi], [i, i], color="C0", lw=2, label="credible interval" if i == 0 else None)
        ax.plot(
            100 * float(r["height_mean_m"]),
            i,
            "o",
            color="C0",
            label="posterior mean" if i == 0 else None,
        )
        if _finite(r.get("height_m")):
            ax.plot(
                100 * float(r["height_m"]), i, "x", color="C1", label="classic" if i == 0 else None
            )
        if truth_m is not None:
            ax.plot(100 * truth_m[i], i, "|", color="k", ms=10, label="truth" if i == 0 else None)
    ax.set_yticks(range(len(shown)))
    ax.set_yticklabels([f"{r.get('subject', '')}/{r.get('jump', '')}" for r in shown])
    ax.invert_yaxis()
    ax.set_xlabel("jump height [cm]")
    ax.set_ylabel("subject/jump")
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    return fig


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False
