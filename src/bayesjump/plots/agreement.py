"""Bland–Altman plot in the style of paper 000 (Figs. 4-5): subjects by colour and symbol."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from bayesjump._io import atomic_path

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">", "h", "p")


def bland_altman_figure(
    a,
    b,
    summary: dict,
    *,
    subject=None,
    label_a: str = "A",
    label_b: str = "B",
    scale: float = 1.0,
    unit: str = "",
    title: str | None = None,
    legend_title: str = "subject",
):
    """Differences ``a - b`` against means, with bias and 95 % limits of agreement.

    Parameters
    ----------
    a, b
        The paired measurements.
    summary
        Output of :func:`bayesjump.agreement.summarize` (``bias``, ``loa_low``,
        ``loa_high``, optionally ``*_ci``) in the units of ``a`` and ``b``.
    subject
        Optional labels; each subject gets its own colour and symbol, which shows the
        within-subject clustering paper 000 saw.
    scale, unit
        Display scale (e.g. 100 and "cm" for heights in metres).
    legend_title
        Title of the legend of ``subject`` labels. Grey bands: the 95 % CIs of bias and
        limits.

    Returns
    -------
    matplotlib.figure.Figure
    """
    a = np.asarray(a, dtype=float) * scale
    b = np.asarray(b, dtype=float) * scale
    mean, diff = (a + b) / 2, a - b
    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    if subject is None:
        ax.scatter(mean, diff, s=22, color="C0", marker="o")
    else:
        subject = np.asarray(subject)
        for i, s in enumerate(dict.fromkeys(subject.tolist())):
            sel = subject == s
            ax.scatter(
                mean[sel],
                diff[sel],
                s=26,
                color=f"C{i % 10}",
                marker=_MARKERS[i % len(_MARKERS)],
                label=str(s),
            )
        ax.legend(title=legend_title, fontsize="small", loc="best", ncols=2 if i > 5 else 1)
    u = f" ({unit})" if unit else ""
    bias = summary["bias"] * scale
    lo, hi = summary["loa_low"] * scale, summary["loa_high"] * scale
    ax.axhline(bias, color="k", lw=1.0)
    for y in (lo, hi):
        ax.axhline(y, color="k", lw=1.0, ls=":")
    for key in ("bias_ci", "loa_low_ci", "loa_high_ci"):
        ci = summary.get(key)
        if ci and None not in ci:
            ax.axhspan(ci[0] * scale, ci[1] * scale, color="0.9", lw=0, zorder=0)
    xr = ax.get_xlim()[1]
    for y, text in ((bias, "bias"), (lo, "-1.96 SD"), (hi, "+1.96 SD")):
        ax.annotate(
            f"{text}: {y:+.2f}",
            (xr, y),
            xytext=(-4, 3),
            textcoords="offset points",
            ha="right",
            fontsize="small",
        )
    ax.set_xlabel(f"mean of {label_a} and {label_b}{u}")
    ax.set_ylabel(f"{label_a} - {label_b}{u}")
    if title:
        ax.set_title(title)
    return fig


def save_figure(fig, path: str | Path, *, dpi: int = 150) -> Path:
    """Save atomically (format from the suffix) and close the figure."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
    return path
