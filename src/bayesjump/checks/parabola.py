"""A fast per-jump posterior: the free-fall parabola with AR(1) tracking noise.

Conjugate and NumPy-only, so a whole study's jumps are checked in milliseconds. The
noise level and correlation come from the quiet-standing frames (pooled over a trial),
not from the flight itself, so an artifact in the flight cannot explain itself away
as "noisier tracking".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bayesjump.errors import InputError


def _detrended(t_s, y_px) -> tuple[np.ndarray, np.ndarray]:
    """The finite quiet-standing frames' times, and their rows minus a straight line."""
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 5:
        raise InputError("fewer than 5 quiet-standing frames to measure the tracking noise")
    c = np.polyfit(t - t.mean(), y, 1)
    return t, y - np.polyval(c, t - t.mean())


def standing_residuals(t_s, y_px) -> np.ndarray:
    """Quiet-standing rows minus a straight line (slow sway): samples of tracking noise."""
    return _detrended(t_s, y_px)[1]


def standing_noise(t_s, y_px) -> tuple[float, float, float]:
    """Tracking-noise SD, lag-1 correlation and frame interval from quiet standing.

    A straight line is removed first (slow sway, :func:`standing_residuals`). Returns
    ``(sigma_px, rho, dt_s)`` with ``rho`` clipped to ``[0, 0.98]``.
    """
    t, r = _detrended(t_s, y_px)
    sigma = float(np.std(r, ddof=2))
    den = float(np.sum(r**2))
    rho = float(np.sum(r[1:] * r[:-1]) / den) if den > 0 else 0.0
    return max(sigma, 1e-3), float(np.clip(rho, 0.0, 0.98)), float(np.median(np.diff(t)))


@dataclass(frozen=True, eq=False)
class ParabolaPosterior:
    """Posterior draws of one jump's parabola ``y = a tau^2 + b tau + c``.

    ``mu``, ``y_rep`` and ``log_lik`` are ``(draw, frame)``; ``coef`` is ``(draw, 3)``
    (a, b, c, with ``tau = t - t_ref_s``); ``t_apex_s`` is ``(draw,)``.
    """

    t_s: np.ndarray
    y_px: np.ndarray
    t_ref_s: float
    coef: np.ndarray
    mu: np.ndarray
    y_rep: np.ndarray
    log_lik: np.ndarray
    t_apex_s: np.ndarray
    sigma_px: float
    rho: float
    resid_obs: np.ndarray
    resid_rep: np.ndarray
    t_apex_ls_s: float


def _rhos(t, rho, dt_s):
    gaps = np.diff(t) / dt_s
    return rho ** np.maximum(gaps, 0.0)


def fit_parabola_ar1(
    t_s,
    y_px,
    *,
    sigma_px: float,
    rho: float,
    dt_s: float,
    n_draws: int = 1000,
    noise_pool=None,
    extra_columns=None,
    rng: np.random.Generator,
) -> ParabolaPosterior:
    """Posterior of the free-fall parabola under AR(1) noise of known level.

    Parameters
    ----------
    t_s, y_px
        The free-fall frames (time order; gaps allowed: the correlation decays as
        ``rho ** (gap / dt_s)``).
    sigma_px, rho, dt_s
        Tracking-noise SD, lag-1 correlation at frame interval ``dt_s``
        (:func:`standing_noise`).
    n_draws
        Posterior draws.
    noise_pool
        Optional list of 1-D arrays of measured tracking noise (detrended standing
        rows, :func:`standing_residuals`). The replicated residuals ``resid_rep`` are
        then random contiguous segments of them (a block bootstrap that keeps the real
        noise's spectrum) instead of AR(1) draws; segments shorter than the flight are
        skipped.
    extra_columns
        Optional ``(frame, m)`` further regressors fitted with the parabola (the
        session's non-ballistic template and smooth polynomial terms of
        :func:`bayesjump.checks.check_flights`). ``mu`` and ``coef`` stay the
        parabola's; the residuals (``resid_obs``, ``resid_rep``) are of the extended
        fit, so the check asks what the extended model cannot explain.
    rng
        Random generator (explicit seed).

    Notes
    -----
    With ``e_i = rho_i e_{i-1} + sqrt(1 - rho_i^2) sigma eps_i`` the whitened rows
    ``w_0 = e_0 / sigma``, ``w_i = (e_i - rho_i e_{i-1}) / (sigma sqrt(1 - rho_i^2))`` are
    iid N(0, 1). Under a flat prior the coefficients are then Gaussian:
    ``beta | y ~ N((X'X)^-1 X'y, (X'X)^-1)`` on the whitened design (generalised least
    squares). The pointwise log-likelihood is the conditional density of each frame
    given the one before.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    if t.size < 5 or t.shape != y.shape:
        raise InputError(f"a parabola needs at least 5 free-fall frames, got {t.size}")
    t_ref = float(t.mean())
    tau = t - t_ref
    X = np.column_stack([tau**2, tau, np.ones_like(tau)])
    rh = _rhos(t, rho, dt_s)
    sc = np.sqrt(1 - rh**2)

    def whiten(v):
        out = np.empty_like(v)
        out[0] = v[0] / sigma_px
        out[1:] = (v[1:] - rh.reshape((-1,) + (1,) * (v.ndim - 1)) * v[:-1]) / (
            sigma_px * sc.reshape((-1,) + (1,) * (v.ndim - 1))
        )
        return out

    Xw, yw = whiten(X), whiten(y)
    cov = np.linalg.inv(Xw.T @ Xw)
    beta_hat = cov @ Xw.T @ yw
    coef = rng.multivariate_normal(beta_hat, cov, size=n_draws, method="cholesky")
    mu = coef @ X.T
    # AR(1) replicates of the noise
    eps = rng.standard_normal((n_draws, t.size))
    e = np.empty_like(eps)
    e[:, 0] = sigma_px * eps[:, 0]
    for i in range(1, t.size):
        e[:, i] = rh[i - 1] * e[:, i - 1] + sc[i - 1] * sigma_px * eps[:, i]
    y_rep = mu + e
    res = y[None, :] - mu
    cond_mean = np.concatenate([np.zeros((n_draws, 1)), rh[None, :] * res[:, :-1]], axis=1)
    cond_sd = sigma_px * np.concatenate([[1.0], sc])
    z = (res - cond_mean) / cond_sd
    log_lik = -0.5 * z**2 - np.log(cond_sd) - 0.5 * np.log(2 * np.pi)
    a, b = coef[:, 0], coef[:, 1]
    t_apex = t_ref - b / (2 * np.where(a != 0, a, np.nan))
    # least-squares residuals: observed, and of replicated noise refitted alike
    Xe = X if extra_columns is None else np.column_stack([X, np.asarray(extra_columns, float)])
    # pinv: a template column can be (nearly) collinear with the parabola
    H = Xe @ np.linalg.pinv(Xe)
    resid_obs = y - H @ y
    n = t.size
    pool = [np.asarray(p, float) for p in (noise_pool or []) if np.size(p) >= n]
    if pool:
        which = rng.integers(0, len(pool), n_draws)
        reps = np.empty((n_draws, n))
        for w, seg in enumerate(pool):
            sel = np.flatnonzero(which == w)
            starts = rng.integers(0, seg.size - n + 1, sel.size)
            reps[sel] = seg[starts[:, None] + np.arange(n)[None, :]]
    else:
        reps = e
    resid_rep = reps - reps @ H.T
    beta_ls = np.linalg.solve(X.T @ X, X.T @ y)
    t_apex_ls = t_ref - beta_ls[1] / (2 * beta_ls[0]) if beta_ls[0] != 0 else t_ref
    return ParabolaPosterior(
        t_s=t,
        y_px=y,
        t_ref_s=t_ref,
        coef=coef,
        mu=mu,
        y_rep=y_rep,
        log_lik=log_lik,
        t_apex_s=t_apex,
        sigma_px=float(sigma_px),
        rho=float(rho),
        resid_obs=resid_obs,
        resid_rep=resid_rep,
        t_apex_ls_s=float(t_apex_ls),
    )
