"""One outlier score and a flag with its reason per jump."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from bayesjump.checks._loo import pareto_k
from bayesjump.checks._ppc import DISCREPANCIES, ppc, ppc_residuals
from bayesjump.errors import ConfigError, InputError

#: columns the checks add to jumps.csv. No Pareto k: leaving one frame out of an
#: autocorrelated series is not what PSIS assumes (clean jumps reach k ~ 1), and leaving a
#: whole jump out of the model is too far from the full posterior (k 7-50 on every real
#: jump); either read as a failure where there is none (docs/decisions.md).
#: :attr:`JumpCheck.pareto_k` keeps the frame-level value for those who want it.
CHECK_COLUMNS = (
    "outlier_score",
    "outlier_flag",
    "ppc_p_rmse",
    "ppc_p_max_abs",
    "ppc_p_acf1",
    "ppc_p_asymmetry",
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
#: Legendre degrees 3..SMOOTH_DEGREE fitted with the parabola (2 = none: degree 4 hid
#: stepping drift in the artifact study, AUC 0.60)
SMOOTH_DEGREE = 2
#: fewest other jumps for the session stage (template + reference level)
MIN_REFERENCE = 2
#: Savitzky-Golay window of the session template, frames (~60 ms at 240 fps)
TEMPLATE_SMOOTH = 15
#: the session stage needs the other jumps' residual curves to correlate this much
#: (real opencap-dj sessions: >= 0.96; simulated ballistic trials: 0.25 % reach 0.9,
#: 6 % reach 0.7, where it hid artifacts)
MIN_SHARED = 0.9


@dataclass(frozen=True)
class JumpCheck:
    """Checks of one jump. ``score`` = largest standardised excess of a discrepancy
    over its posterior predictive distribution (0 = typical, > threshold = flagged),
    relative to the session's other jumps where the session stage ran
    (:func:`check_flights`); ``score_abs`` = the same against tracking noise alone;
    ``basis`` says which ("tracking noise" or "N other jumps (template)");
    ``flag`` is "" or the reasons, separated by "; "."""

    jump: int
    score: float
    flag: str
    p: dict = field(default_factory=dict)
    z: dict = field(default_factory=dict)
    pareto_k: float = math.nan
    n_points: int = 0
    score_abs: float = math.nan
    basis: str = ""

    def to_row(self) -> dict:
        """The :data:`CHECK_COLUMNS` values for jumps.csv."""
        return {
            "outlier_score": self.score,
            "outlier_flag": self.flag,
            "ppc_p_rmse": self.p.get("rmse", math.nan),
            "ppc_p_max_abs": self.p.get("max_abs", math.nan),
            "ppc_p_acf1": self.p.get("acf1", math.nan),
            "ppc_p_asymmetry": self.p.get("asymmetry", math.nan),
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


def _window_u(t):
    """Time rescaled to [-1, 1] over the checked window (take-off to landing)."""
    span = t[-1] - t[0]
    return 2.0 * (t - t[0]) / (span if span > 0 else 1.0) - 1.0


def _parabola_residual(t, y):
    X = np.column_stack([np.ones_like(t), t - t.mean(), (t - t.mean()) ** 2])
    return y - X @ np.linalg.lstsq(X, y, rcond=None)[0]


def _template(u, refs):
    """Pointwise median of the reference jumps' parabola residuals at ``u``."""
    vals = np.array([np.interp(u, ur, er, left=np.nan, right=np.nan) for ur, er in refs])
    ok = np.isfinite(vals).sum(axis=0) > 0
    out = np.zeros(u.size)
    if ok.any():
        out[ok] = np.nanmedian(vals[:, ok], axis=0)
    if u.size > 2 * TEMPLATE_SMOOTH:
        from scipy.signal import savgol_filter

        # the median of a few noisy curves still carries their tracking noise; a cubic
        # Savitzky-Golay filter keeps the slow shape (real sacrum: ~4-5 Hz) and drops it
        out = savgol_filter(out, 2 * (TEMPLATE_SMOOTH // 2) + 1, 3)
    return out


def _shared_shape(refs) -> float:
    """How much the reference jumps share one residual shape: the median over them of
    the correlation of each one's parabola residual curve with the pointwise median of
    the others' (window time). Robust to a minority of jumps with their own artifacts;
    with two jumps, their correlation."""
    if len(refs) < 2:
        return 0.0
    grid = np.linspace(-0.9, 0.9, 50)
    c = np.array([np.interp(grid, ur, er) for ur, er in refs])
    c = c - c.mean(axis=1, keepdims=True)
    r = []
    for i in range(len(c)):
        m = np.median(np.delete(c, i, axis=0), axis=0)
        den = np.linalg.norm(c[i]) * np.linalg.norm(m)
        r.append(float(c[i] @ m / den) if den > 0 else 0.0)
    return float(np.median(r))


def _noise_model(noise_frames):
    from bayesjump.checks.parabola import standing_noise, standing_residuals

    stats, pool = [], []
    for ts, ys in noise_frames:
        ts = np.asarray(ts, float)
        ys = np.asarray(ys, float)
        ok = np.isfinite(ys)
        if ok.sum() >= 5:
            stats.append(standing_noise(ts[ok], ys[ok]))
            pool.append(standing_residuals(ts[ok], ys[ok]))
    if not stats:
        raise InputError("no quiet-standing frames in any jump: cannot measure the tracking noise")
    sigma, rho, dt = (float(np.median([n[i] for n in stats])) for i in range(3))
    return sigma, rho, dt, pool


def check_flights(
    flights,
    noise_frames,
    *,
    rng: np.random.Generator,
    jumps=None,
    n_draws: int = 1000,
    noise: str = "standing",
    session: bool | Literal["template", "level"] = True,
    smooth_degree: int = SMOOTH_DEGREE,
    min_reference: int = MIN_REFERENCE,
    min_shared: float = MIN_SHARED,
    score_threshold: float = SCORE_THRESHOLD,
    k_threshold: float | None = None,
    frame_pareto_k: bool = False,
) -> list[JumpCheck]:
    """Check a session's jumps together: each against tracking noise and the others.

    Parameters
    ----------
    flights
        One ``(t_s, y_px)`` pair per jump (its free-fall frames, valid only), or
        ``None`` for a jump without free fall. All jumps of one subject filmed with one
        set-up (one trial, or several trials of a session).
    noise_frames
        ``(t_s, y_px)`` pairs of quiet standing (the trial's standing windows or a
        static trial): the tracking noise.
    rng
        Random generator for the replicated noise.
    jumps
        Optional jump numbers (default 1, 2, ...).
    noise
        ``"standing"`` (block bootstrap of the standing rows) or ``"ar1"``.
    session
        ``True``: use the other jumps, their median non-ballistic residual shape as a
        template regressor and their scores as the reference level of the score.
        ``False``: tracking noise alone. ``"template"`` / ``"level"``: only that half
        (for measurements). Anything else is a :class:`~bayesjump.errors.ConfigError`.
    smooth_degree
        Legendre terms of degree 3..``smooth_degree`` (in window time) fitted with the
        parabola: smooth, slow non-ballistic motion (soft tissue, pelvis rotation).
        2 = the plain parabola.
    min_reference
        Fewest other checked jumps for the session stage (template and reference
        level); with fewer, the jump is checked against tracking noise alone.
    score_threshold, k_threshold
        Flag thresholds (score; frame-level Pareto k, off by default).
    frame_pareto_k
        Compute :attr:`JumpCheck.pareto_k` (PSIS-LOO over each jump's frames) even
        without ``k_threshold``: about 0.5 s a jump, so off by default (NaN).

    Returns
    -------
    list of JumpCheck
        In the order of ``flights``.

    Notes
    -----
    Real markers are not ballistic points: on opencap-dj sacrum motion a parabola
    leaves 4-6 mm of smooth residual, a ~4-5 Hz wave that repeats from jump to jump
    (experiments/realdata). So each jump's free fall is fitted by least squares with
    ``X = [1, tau, tau^2, P_3(u), ..., P_d(u), m(u)]`` where ``u`` is the window time
    in [-1, 1] and ``m(u)`` the pointwise median of the other jumps' parabola
    residuals (leave-one-out template, its amplitude fitted). The residual discrepancies
    are compared with replicated standing noise refitted by the same ``X`` (exact for a
    linear model), giving ``z_abs`` per discrepancy. Session stage: with ``R`` = the other
    jumps' ``z_abs``, ``z = (z_abs - max(0, median R)) / max(1, s_n)``, so a session
    whose clean jumps all exceed white-noise expectations sets its own level, while a
    ballistic session keeps the absolute scale. score = ``max z``. ``s_n`` is the
    predictive scale of a new jump against ``n`` others (:func:`session_scale`): with the
    plain 1.4826 MAD of 5 other jumps, a clean jump of a Gaussian session scores above 4
    on 4.9 % of discrepancies (the MAD of 5 is low by 18 % on average and the median off
    by its own error), which is most of the 11 % false flags once seen on real jumps.
    """
    if session not in (True, False, "template", "level"):
        raise ConfigError(f"session must be True, False, 'template' or 'level', got {session!r}")
    from bayesjump.checks.parabola import fit_parabola_ar1

    if noise not in ("standing", "ar1"):
        raise InputError(f"noise must be 'standing' or 'ar1', not {noise!r}")
    sigma, rho, dt, pool = _noise_model(noise_frames)
    n_j = len(flights)
    jumps = list(range(1, n_j + 1)) if jumps is None else list(jumps)
    curves = {}
    for i, f in enumerate(flights):
        if f is not None and np.size(f[0]) >= 5:
            t = np.asarray(f[0], float)
            curves[i] = (_window_u(t), _parabola_residual(t, np.asarray(f[1], float)))
    first = []
    for i, f in enumerate(flights):
        if i not in curves:
            first.append(None)
            continue
        t, y = (np.asarray(v, float) for v in f)
        u = curves[i][0]
        cols = [
            np.polynomial.legendre.legval(u, np.eye(d + 1)[d]) for d in range(3, smooth_degree + 1)
        ]
        refs = [curves[k] for k in curves if k != i]
        # the session stage only where the other jumps share a non-ballistic shape:
        # a ballistic session (or one of unrelated artifacts) keeps the absolute check
        templated = (
            bool(session) and len(refs) >= min_reference and _shared_shape(refs) >= min_shared
        )
        if templated and session != "level":
            cols.append(_template(u, refs))
        post = fit_parabola_ar1(
            t,
            y,
            sigma_px=sigma,
            rho=rho,
            dt_s=dt,
            n_draws=n_draws,
            noise_pool=pool if noise == "standing" else None,
            extra_columns=np.column_stack(cols) if cols else None,
            rng=rng,
        )
        c = check_jump(
            post.t_s,
            post.y_px,
            t_apex_s=post.t_apex_ls_s,
            resid_obs=post.resid_obs,
            resid_rep=post.resid_rep,
            log_lik=post.log_lik if (frame_pareto_k or k_threshold is not None) else None,
            jump=jumps[i],
            score_threshold=score_threshold,
            k_threshold=k_threshold,
        )
        first.append((c, templated))
    zs = {i: np.array([f[0].z[d] for d in DISCREPANCIES]) for i, f in enumerate(first) if f}
    out = []
    for i, f in enumerate(first):
        if f is None:
            out.append(JumpCheck(jump=jumps[i], score=math.nan, flag="not checked (no free fall)"))
            continue
        c, templated = f
        ref = np.array([zs[k] for k in zs if k != i])
        if not templated or session == "template":
            basis = f"tracking noise ({len(ref)} other jumps' template)" if templated else ""
            out.append(dataclasses.replace(c, score_abs=c.score, basis=basis or "tracking noise"))
            continue
        med = np.median(ref, axis=0)
        scale = np.maximum(session_scale(ref, med), 1.0)
        zr = (zs[i] - np.maximum(med, 0.0)) / scale
        z = {d: float(v) for d, v in zip(DISCREPANCIES, zr, strict=True)}
        reasons = [
            f"{_REASONS[d]}, unlike the other {len(ref)} jumps (z = {z[d]:.1f}, p = {c.p[d]:.3f})"
            for d in DISCREPANCIES
            if z[d] > score_threshold
        ]
        reasons += [r for r in c.flag.split("; ") if r.startswith("one frame dominates")]
        out.append(
            dataclasses.replace(
                c,
                score=float(np.max(zr)),
                flag="; ".join(reasons),
                z=z,
                score_abs=c.score,
                basis=f"{len(ref)} other jumps" + (" (template)" if templated else ""),
            )
        )
    return out


_MAD_SMALL_SAMPLE = (math.nan, math.nan, 1.196, 1.495, 1.363, 1.206, 1.200, 1.140, 1.129, 1.107)
"""Croux and Rousseeuw's factors that make 1.4826 MAD of ``n`` normal draws unbiased for
their SD, ``n`` = 2..9 (``n / (n - 0.8)`` beyond)."""


def session_scale(ref: np.ndarray, med: np.ndarray) -> np.ndarray:
    """Predictive scale of a new value against ``n`` reference values (rows of ``ref``).

    :math:`s_n = b_n \\cdot 1.4826\\,\\mathrm{MAD} \\cdot \\sqrt{1 + \\pi / (2 n)}`: the
    MAD made unbiased for the SD of normal values (:data:`_MAD_SMALL_SAMPLE`), inflated by
    the variance of the reference median (:math:`\\approx \\pi \\sigma^2 / 2n`) that the new
    value's difference from it carries.

    References
    ----------
    C. Croux and P. J. Rousseeuw, "Time-efficient algorithms for two highly robust
    estimators of scale", Computational Statistics 1, 411-428, 1992 (the factors b_n).
    """
    ref = np.asarray(ref, float)
    n = ref.shape[0]
    b = _MAD_SMALL_SAMPLE[n] if n < len(_MAD_SMALL_SAMPLE) else n / (n - 0.8)
    mad = 1.4826 * np.median(np.abs(ref - med), axis=0)
    return b * mad * math.sqrt(1.0 + math.pi / (2.0 * n))


def check_session(items, *, rng: np.random.Generator, noise_frames=None, **kw) -> list:
    """:func:`check_flights` over several trajectories of one subject and set-up.

    Parameters
    ----------
    items
        ``(traj, jumps)`` pairs (:class:`~bayesjump.classic.JumpResult` lists).
    noise_frames
        Optional ``(t_s, y_px)`` of quiet standing recorded apart (a static trial);
        by default every jump's quiet-standing window.
    **kw
        Passed to :func:`check_flights`.

    Returns
    -------
    list of list of JumpCheck
        One list per item, in its jumps' order.
    """
    flights, numbers, stand, sizes = [], [], [], []
    for traj, jumps in items:
        t = np.asarray(traj.t_s, float)
        y = np.asarray(traj.y_px, float)
        valid = (
            np.isfinite(y)
            if traj.valid is None
            else (np.asarray(traj.valid, bool) & np.isfinite(y))
        )
        for j in jumps:
            idx = np.asarray(getattr(j, "freefall_idx", []), int)
            idx = idx[valid[idx]] if idx.size else idx
            flights.append((t[idx], y[idx]) if idx.size >= 5 else None)
            numbers.append(j.jump)
            sidx = np.asarray(getattr(j, "standing_idx", []), int)
            sidx = sidx[valid[sidx]] if sidx.size else sidx
            if noise_frames is None and sidx.size >= 5:
                stand.append((t[sidx], y[sidx]))
        sizes.append(len(jumps))
    if noise_frames is not None:
        stand = [tuple(np.asarray(v, float) for v in noise_frames)]
    checks = check_flights(flights, stand, rng=rng, jumps=numbers, **kw)
    out, k = [], 0
    for n in sizes:
        out.append(checks[k : k + n])
        k += n
    return out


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
    frame_pareto_k: bool = False,
    session: bool | Literal["template", "level"] = True,
) -> list[JumpCheck]:
    """Check the classic fits of one trajectory's jumps (:func:`check_flights`).

    Parameters
    ----------
    traj
        The :class:`~bayesjump.trajectory.Trajectory`.
    jumps
        :class:`~bayesjump.classic.JumpResult` list (its ``standing_idx`` and
        ``freefall_idx`` give the frames); together they are the session.
    rng
        Random generator for the replicated noise.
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
        and clean jumps reach k ~ 1 at 240 fps); ``frame_pareto_k`` computes it
        without flagging (see :func:`check_flights`).
    session
        Compare the jumps with each other (:func:`check_flights`); needs at least
        :data:`MIN_REFERENCE` + 1 checked jumps, else each is checked against the
        tracking noise alone.

    Returns
    -------
    list of JumpCheck
        One per jump; a jump without free-fall frames gets NaN and the flag
        "not checked".
    """
    return check_session(
        [(traj, jumps)],
        rng=rng,
        noise_frames=noise_frames,
        n_draws=n_draws,
        noise=noise,
        score_threshold=score_threshold,
        k_threshold=k_threshold,
        frame_pareto_k=frame_pareto_k,
        session=session,
    )[0]


def check_rows(traj, results, *, seed: int = 0, n_draws: int = 1000) -> list[dict]:
    """Jump-table rows of classic results with the :data:`CHECK_COLUMNS` added.

    For the writers of jumps.csv: never raises for a bad trajectory; when the checks
    cannot run (no quiet standing to measure the noise), the columns are empty and
    ``outlier_flag`` says why. ``seed`` fixes the replicated noise (same input, same
    table). The trajectory's jumps are checked as one session (:func:`check_flights`):
    with 3 or more jumps that share a non-ballistic shape, each is scored against the
    others.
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
