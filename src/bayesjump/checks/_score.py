"""One outlier score and a flag with its reason per jump."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bayesjump.checks._loo import pareto_k
from bayesjump.checks._ppc import DISCREPANCIES, ppc, ppc_residuals
from bayesjump.errors import InputError

#: columns the checks add to jumps.csv
CHECK_COLUMNS = (
    "outlier_score",
    "outlier_flag",
    "ppc_p_rmse",
    "ppc_p_max_abs",
    "ppc_p_acf1",
    "ppc_p_asymmetry",
    "pareto_k",
)

_REASONS = {
    "rmse": "residuals larger than the tracking noise",
    "max_abs": "a frame far off the fit (tracking glitch?)",
    "acf1": "residuals run in waves (head nod or marker slip?)",
    "asymmetry": "rise and fall disagree (marker slip or stepping?)",
}

#: default flag threshold on the score (standardised excess of the worst discrepancy);
#: chosen on the injected-artifact study so that <= 5 % of clean jumps are flagged
#: (experiments/artifacts/README.md)
SCORE_THRESHOLD = 4.0
K_THRESHOLD = 0.7


@dataclass(frozen=True)
class JumpCheck:
    """Checks of one jump. ``score`` = largest standardised excess of a discrepancy
    over its posterior predictive distribution (0 = typical, > threshold = flagged);
    ``flag`` is "" or the reasons, separated by "; "."""

    jump: int
    score: float
    flag: str
    p: dict = field(default_factory=dict)
    z: dict = field(default_factory=dict)
    pareto_k: float = math.nan
    n_points: int = 0

    def to_row(self) -> dict:
        """The :data:`CHECK_COLUMNS` values for jumps.csv."""
        return {
            "outlier_score": self.score,
            "outlier_flag": self.flag,
            "ppc_p_rmse": self.p.get("rmse", math.nan),
            "ppc_p_max_abs": self.p.get("max_abs", math.nan),
            "ppc_p_acf1": self.p.get("acf1", math.nan),
            "ppc_p_asymmetry": self.p.get("asymmetry", math.nan),
            "pareto_k": self.pareto_k,
        }


def check_jump(
    t_s,
    y_obs,
    mu=None,
    y_rep=None,
    t_apex_s=None,
    *,
    resid_obs=None,
    resid_rep=None,
    log_lik=None,
    jump: int = 1,
    score_threshold: float = SCORE_THRESHOLD,
    k_threshold: float | None = K_THRESHOLD,
) -> JumpCheck:
    """Score and flag one jump from its posterior (predictive) draws.

    Parameters
    ----------
    t_s, y_obs
        ``(frame,)`` the jump's free-fall frames.
    mu, y_rep
        ``(draw, frame)`` noise-free rows and replicated rows of each draw.
    t_apex_s
        ``(draw,)`` apex time of each draw (a scalar with ``resid_*``).
    resid_obs, resid_rep
        Instead of ``mu``/``y_rep``: least-squares residuals of the data ``(frame,)``
        and of replicated noise ``(draw, frame)`` (:func:`ppc_residuals`).
    log_lik
        Optional ``(draw, frame)`` pointwise log-likelihood; the jump's Pareto k is the
        largest over its frames (a single frame the fit cannot leave out: a glitch).
        For a jump-level k from a hierarchical model use :func:`pareto_k` on the
        ``(chain, draw, jump)`` array and pass ``pareto_k_value`` via the result.

    Returns
    -------
    JumpCheck

    Notes
    -----
    For each discrepancy ``T`` (:data:`DISCREPANCIES`), with realised values
    ``T(y, θ_s)`` and replicated ``T(y_rep_s, θ_s)``: ``p = P(T_rep >= T_obs)`` and
    ``z = mean(T_obs - T_rep) / sd(T_rep)``. score = ``max z``. A jump is flagged when
    score > ``score_threshold`` (naming every discrepancy above it) or Pareto k >
    ``k_threshold``.
    """
    if resid_obs is not None and resid_rep is not None:
        res = ppc_residuals(resid_obs, resid_rep, t_s, float(np.mean(t_apex_s)))
    elif mu is not None and y_rep is not None and t_apex_s is not None:
        res = ppc(y_obs, mu, y_rep, t_s, t_apex_s)
    else:
        raise InputError("check_jump needs mu, y_rep and t_apex_s, or resid_obs and resid_rep")
    p = {d: float(v) for d, v in zip(DISCREPANCIES, res["p"], strict=True)}
    z = {d: float(v) for d, v in zip(DISCREPANCIES, res["z"], strict=True)}
    score = float(np.max(res["z"]))
    reasons = [
        f"{_REASONS[d]} (z = {z[d]:.1f}, p = {p[d]:.3f})"
        for d in DISCREPANCIES
        if z[d] > score_threshold
    ]
    k = math.nan
    if log_lik is not None:
        kk, _ = pareto_k(np.asarray(log_lik)[None])
        k = float(np.max(kk))
        if k_threshold is not None and k > k_threshold:
            reasons.append(f"one frame dominates the fit (Pareto k = {k:.2f})")
    return JumpCheck(
        jump=jump,
        score=score,
        flag="; ".join(reasons),
        p=p,
        z=z,
        pareto_k=k,
        n_points=int(np.size(y_obs)),
    )


def check_trajectory_jumps(
    traj,
    jumps,
    *,
    rng: np.random.Generator,
    n_draws: int = 1000,
    noise: str = "standing",
    noise_frames=None,
    score_threshold: float = SCORE_THRESHOLD,
    k_threshold: float | None = None,
) -> list[JumpCheck]:
    """Check the classic fits of a trajectory's jumps with the fast AR(1) parabola.

    Parameters
    ----------
    traj
        The :class:`~bayesjump.trajectory.Trajectory`.
    jumps
        :class:`~bayesjump.classic.JumpResult` list (its ``standing_idx`` and
        ``freefall_idx`` give the frames).
    rng
        Random generator for the posterior draws.
    noise
        ``"standing"``: replicated noise = segments of the trial's detrended standing
        rows (block bootstrap, keeps the tracker's real spectrum); ``"ar1"``: AR(1)
        noise with the standing frames' SD and lag-1 correlation.
    noise_frames
        Optional ``(t_s, y_px)`` of quiet standing recorded apart (a static trial),
        used for the noise instead of the jumps' standing windows — for drop jumps and
        a standing level given by the user, whose jumps have no quiet window.
    k_threshold
        Frame-level Pareto k is reported; it flags only when a threshold is given
        (leaving one frame out of an autocorrelated series is not what PSIS assumes,
        and clean jumps reach k ~ 1 at 240 fps; the jump-level k of the hierarchical
        model is the meaningful one).

    Returns
    -------
    list of JumpCheck
        One per jump; a jump without free-fall frames gets NaN and the flag
        "not checked".

    Notes
    -----
    The noise SD and correlation are the medians over the trial's quiet-standing
    windows (:func:`~bayesjump.checks.parabola.standing_noise`), then each jump's
    free fall is fitted by :func:`~bayesjump.checks.parabola.fit_parabola_ar1`.
    """
    from bayesjump.checks.parabola import fit_parabola_ar1, standing_noise, standing_residuals

    if noise not in ("standing", "ar1"):
        raise InputError(f"noise must be 'standing' or 'ar1', not {noise!r}")

    t = np.asarray(traj.t_s, float)
    y = np.asarray(traj.y_px, float)
    valid = (
        np.isfinite(y) if traj.valid is None else (np.asarray(traj.valid, bool) & np.isfinite(y))
    )
    stats, pool = [], []
    if noise_frames is not None:
        ts, ys = (np.asarray(v, float) for v in noise_frames)
        stats.append(standing_noise(ts, ys))
        pool.append(standing_residuals(ts, ys))
    for j in jumps if noise_frames is None else ():
        idx = np.asarray(getattr(j, "standing_idx", []), int)
        idx = idx[valid[idx]] if idx.size else idx
        if idx.size >= 5:
            stats.append(standing_noise(t[idx], y[idx]))
            pool.append(standing_residuals(t[idx], y[idx]))
    if not stats:
        raise InputError("no quiet-standing frames in any jump: cannot measure the tracking noise")
    sigma, rho, dt = (float(np.median([n[i] for n in stats])) for i in range(3))
    out = []
    for j in jumps:
        idx = np.asarray(getattr(j, "freefall_idx", []), int)
        idx = idx[valid[idx]] if idx.size else idx
        if idx.size < 5:
            out.append(JumpCheck(jump=j.jump, score=math.nan, flag="not checked (no free fall)"))
            continue
        post = fit_parabola_ar1(
            t[idx],
            y[idx],
            sigma_px=sigma,
            rho=rho,
            dt_s=dt,
            n_draws=n_draws,
            noise_pool=pool if noise == "standing" else None,
            rng=rng,
        )
        out.append(
            check_jump(
                post.t_s,
                post.y_px,
                t_apex_s=post.t_apex_ls_s,
                resid_obs=post.resid_obs,
                resid_rep=post.resid_rep,
                log_lik=post.log_lik,
                jump=j.jump,
                score_threshold=score_threshold,
                k_threshold=k_threshold,
            )
        )
    return out


def check_rows(traj, results, *, seed: int = 0, n_draws: int = 1000) -> list[dict]:
    """Jump-table rows of classic results with the :data:`CHECK_COLUMNS` added.

    For the writers of jumps.csv: never raises for a bad trajectory; when the checks
    cannot run (no quiet standing to measure the noise), the columns are empty and
    ``outlier_flag`` says why. ``seed`` fixes the replicated noise (same input, same
    table).
    """
    rows = [r.row() for r in results]
    try:
        checks = check_trajectory_jumps(
            traj, results, rng=np.random.default_rng(seed), n_draws=n_draws
        )
    except (InputError, ValueError, np.linalg.LinAlgError) as exc:
        for row in rows:
            row.update({c: math.nan for c in CHECK_COLUMNS})
            row["outlier_flag"] = f"not checked: {exc}"
        return rows
    for row, c in zip(rows, checks, strict=True):
        row.update(c.to_row())
    return rows
