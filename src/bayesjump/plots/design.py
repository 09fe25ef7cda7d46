"""Figures of a design sweep: each metric against each varied factor."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from bayesjump._io import atomic_path

__all__ = ["design_figure", "design_figures", "design_svgs"]

_METHOD_LABEL = {"classic": "classic", "map": "model (MAP)", "nuts": "model (NUTS)"}


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _marginal(rows: Sequence[Mapping], factor: str, method: str, metric: str):
    """Levels of ``factor`` in sweep order and the metric's mean over the other factors."""
    levels = list(dict.fromkeys(r[factor] for r in rows))
    out = []
    for lv in levels:
        v = [_f(r[metric]) for r in rows if r[factor] == lv and r["method"] == method]
        v = [x for x in v if math.isfinite(x)]
        out.append(float(np.mean(v)) if v else math.nan)
    return levels, np.array(out)


def design_figure(rows: Sequence[Mapping], factor: str, *, what: str = "", n_factors: int = 1):
    """Panels against ``factor``: bias ± LoA, ICC(3,1), interval width and coverage
    (the last two only when a method gives intervals)."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    levels = list(dict.fromkeys(r[factor] for r in rows))
    numeric = all(isinstance(v, int | float) for v in levels)
    x = np.array(levels, float) if numeric else np.arange(len(levels), dtype=float)
    has_interval = any(math.isfinite(_f(r.get("interval_width_cm"))) for r in rows)
    n_panels = 4 if has_interval else 2
    fig = Figure(figsize=(3.5 * n_panels, 3.4))
    axes = list(fig.subplots(1, n_panels))
    for k, m in enumerate(methods):
        c = f"C{k}"
        lab = _METHOD_LABEL.get(m, m)
        _, b = _marginal(rows, factor, m, "bias_cm")
        _, lo = _marginal(rows, factor, m, "loa_cm")
        _, qlo = _marginal(rows, factor, m, "loa_high_q025_cm")
        _, qhi = _marginal(rows, factor, m, "loa_high_q975_cm")
        ax = axes[0]
        ax.plot(x, b, "o-", color=c, label=f"{lab}: bias")
        ax.plot(x, b + lo, "--", color=c, lw=0.9, label=f"{lab}: 95 % LoA")
        ax.plot(x, b - lo, "--", color=c, lw=0.9)
        ax.fill_between(x, qlo, qhi, color=c, alpha=0.18, lw=0)
        _, icc3 = _marginal(rows, factor, m, "icc3_1")
        axes[1].plot(x, icc3, "o-", color=c, label=lab)
        _, w = _marginal(rows, factor, m, "interval_width_cm")
        _, cov = _marginal(rows, factor, m, "interval_coverage")
        if has_interval and np.isfinite(w).any():
            axes[2].plot(x, w, "o-", color=c, label=lab)
            axes[3].plot(x, cov, "o-", color=c, label=lab)
    axes[0].axhline(0.0, color="0.5", lw=0.5)
    axes[0].set_ylabel("height error [cm]")
    axes[0].set_title("bias and 95 % LoA (band: one study's upper LoA)", fontsize=9)
    axes[1].set_title("ICC(3,1) vs truth", fontsize=9)
    if has_interval:
        axes[2].set_title("95 % interval width [cm]", fontsize=9)
        axes[3].set_title("95 % interval coverage", fontsize=9)
        axes[3].axhline(0.95, color="0.5", lw=0.6, ls=":")
        axes[3].set_ylim(0.0, 1.02)
    xlabel = factor if not what else f"{factor}: {what}"
    if n_factors > 1:
        xlabel += " (mean over the other factors)"
    for ax in axes:
        ax.grid(alpha=0.3)
        if not numeric:
            ax.set_xticks(x, [str(v) for v in levels])
        ax.set_xlabel(factor)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(xlabel, fontsize=10)
    fig.tight_layout()
    return fig


def _errors_figure(jumps: Sequence[Mapping], methods: Sequence[str]):
    """Without a varied factor: the height errors of every simulated jump, per method."""
    fig = Figure(figsize=(5.5, 3.4))
    ax = fig.subplots()
    for k, m in enumerate(methods):
        col = "classic_m" if m == "classic" else "model_m"
        e = np.array([100 * (_f(r[col]) - _f(r["height_true_m"])) for r in jumps])
        e = e[np.isfinite(e)]
        if e.size:
            ax.hist(e, bins=40, alpha=0.5, color=f"C{k}", label=_METHOD_LABEL.get(m, m))
    ax.set_xlabel("height error [cm]")
    ax.set_ylabel("jumps")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def _figures(result):
    what = result.settings.get("factor_meaning", {})
    methods = list(dict.fromkeys(r["method"] for r in result.rows))
    if not result.factors:
        return [("errors", _errors_figure(result.jumps, methods))]
    return [
        (
            f,
            design_figure(result.rows, f, what=what.get(f, ""), n_factors=len(result.factors)),
        )
        for f in result.factors
    ]


def design_figures(result, out_dir: str | Path) -> list[Path]:
    """``fig_<factor>.png`` per varied factor (``fig_errors.png`` when none); paths."""
    out = []
    for name, fig in _figures(result):
        path = Path(out_dir) / f"fig_{name}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        out.append(path)
    return out


def design_svgs(result) -> list[tuple[str, str]]:
    """The same figures as inline SVG text: ``[(factor, svg)]``."""
    from bayesjump.plots.report import figure_svg

    return [(name, figure_svg(fig)) for name, fig in _figures(result)]
