"""The figure a user needs to judge a jump: the fit and its predictive band over the data."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


def jump_check_figure(
    t_s,
    y_px,
    mu,
    y_rep,
    *,
    check=None,
    level: float = 0.95,
    title: str | None = None,
):
    """Observed rows, posterior mean fit, credible band of the fit and predictive band.

    Parameters
    ----------
    t_s, y_px
        The jump's free-fall frames.
    mu, y_rep
        ``(draw, frame)`` noise-free rows and posterior predictive rows.
    check
        Optional :class:`bayesjump.checks.JumpCheck`; its score and flag go into the
        title, and the residual panel shows what the discrepancies saw.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: rows (image rows grow downward, so the axis is inverted: up is up)
        and residuals against the fit with the predictive band of the noise.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    mu = np.atleast_2d(mu)
    y_rep = np.atleast_2d(y_rep)
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]
    m = mu.mean(axis=0)
    mu_lo, mu_hi = np.percentile(mu, q, axis=0)
    rep_lo, rep_hi = np.percentile(y_rep, q, axis=0)
    fig, (ax, axr) = plt.subplots(
        2, 1, figsize=(6.4, 5.6), sharex=True, height_ratios=(2, 1), layout="constrained"
    )
    ax.fill_between(
        t, rep_lo, rep_hi, color="C0", alpha=0.18, lw=0, label=f"{level:.0%} predictive"
    )
    ax.fill_between(t, mu_lo, mu_hi, color="C0", alpha=0.45, lw=0, label="fit (credible band)")
    ax.plot(t, m, color="C0", lw=1.2)
    ax.plot(t, y, ".", color="k", ms=3, label="tracked rows")
    ax.invert_yaxis()
    ax.set_ylabel("image row (px, up is up)")
    ax.legend(fontsize="small", loc="lower center")
    axr.fill_between(t, rep_lo - m, rep_hi - m, color="C0", alpha=0.18, lw=0)
    axr.axhline(0, color="C0", lw=1)
    axr.plot(t, y - m, ".-", color="k", ms=3, lw=0.5)
    axr.invert_yaxis()
    axr.set_xlabel("time (s)")
    axr.set_ylabel("residual (px)")
    head = title or ""
    if check is not None:
        state = f"FLAGGED: {check.flag}" if check.flag else "ok"
        basis = f" vs {check.basis}" if getattr(check, "basis", "") else ""
        head = f"{head}  score {check.score:.1f}{basis}  {state}".strip()
    if head:
        ax.set_title(head, fontsize="small", wrap=True)
    return fig


def _roc(pos, neg):
    s = np.concatenate([pos, neg])
    lab = np.concatenate([np.ones(pos.size), np.zeros(neg.size)])
    order = np.argsort(-s, kind="stable")
    lab = lab[order]
    tpr = np.concatenate([[0.0], np.cumsum(lab) / max(pos.size, 1)])
    fpr = np.concatenate([[0.0], np.cumsum(1 - lab) / max(neg.size, 1)])
    return fpr, tpr


def roc_figure(curves: dict, *, title: str | None = None):
    """ROC curves: ``curves[artifact][score_name] = (scores_of_artifacts, scores_of_clean)``.

    Solid lines: the first score name of each artifact (ours); dashed: the others.
    """
    fig, ax = plt.subplots(figsize=(5.2, 5.0), layout="constrained")
    for i, (art, by_score) in enumerate(curves.items()):
        for j, (name, (pos, neg)) in enumerate(by_score.items()):
            fpr, tpr = _roc(np.asarray(pos, float), np.asarray(neg, float))
            ax.plot(
                fpr, tpr, color=f"C{i}", ls="-" if j == 0 else "--", lw=1.3, label=f"{art} ({name})"
            )
    ax.plot([0, 1], [0, 1], color="0.7", lw=0.8)
    ax.axvline(0.05, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("false-flag rate (clean jumps)")
    ax.set_ylabel("true-flag rate (jumps with the artifact)")
    ax.legend(fontsize="x-small", loc="lower right")
    if title:
        ax.set_title(title, fontsize="small")
    return fig
