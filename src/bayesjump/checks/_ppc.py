"""Residual discrepancies and their posterior predictive p-values."""

from __future__ import annotations

import numpy as np

#: the discrepancy statistics, in the order of every array here
DISCREPANCIES = ("rmse", "max_abs", "acf1", "asymmetry")


def discrepancies(resid: np.ndarray, t_s: np.ndarray, t_apex_s: np.ndarray) -> np.ndarray:
    """Discrepancy statistics of residuals, batched over draws.

    Parameters
    ----------
    resid
        ``(draw, frame)`` residuals (observed or replicated rows minus the draw's
        noise-free rows), frames in time order.
    t_s
        ``(frame,)`` times.
    t_apex_s
        ``(draw,)`` apex time of each draw.

    Returns
    -------
    numpy.ndarray
        ``(draw, 4)``: RMSE; largest absolute residual; lag-1 autocorrelation
        ``sum r_i r_{i-1} / sum r_i^2``; rise/fall asymmetry
        ``|mean(r | t < apex) - mean(r | t >= apex)|``.

    Notes
    -----
    A smooth bump (head nod), a step (marker slip) or drift leave long runs of
    same-signed residuals: high lag-1 autocorrelation and, unless centred on the
    apex, a different mean on the way up and down. A glitch is one large residual.
    """
    r = np.atleast_2d(np.asarray(resid, float))
    t = np.asarray(t_s, float)
    ta = np.reshape(np.asarray(t_apex_s, float), (-1, 1))
    rmse = np.sqrt(np.mean(r**2, axis=1))
    mx = np.max(np.abs(r), axis=1)
    den = np.sum(r**2, axis=1)
    acf = np.where(den > 0, np.sum(r[:, 1:] * r[:, :-1], axis=1) / np.where(den > 0, den, 1), 0)
    rise = t[None, :] < ta
    n_r = rise.sum(axis=1)
    n_f = (~rise).sum(axis=1)
    m_r = np.where(n_r > 0, np.sum(np.where(rise, r, 0), axis=1) / np.maximum(n_r, 1), 0.0)
    m_f = np.where(n_f > 0, np.sum(np.where(~rise, r, 0), axis=1) / np.maximum(n_f, 1), 0.0)
    asym = np.where((n_r > 0) & (n_f > 0), np.abs(m_r - m_f), 0.0)
    return np.column_stack([rmse, mx, acf, asym])


def ppc(y_obs, mu, y_rep, t_s, t_apex_s) -> dict[str, np.ndarray]:
    """Posterior predictive check of one jump with realised discrepancies.

    Parameters
    ----------
    y_obs
        ``(frame,)`` observed rows.
    mu
        ``(draw, frame)`` noise-free rows of each posterior draw.
    y_rep
        ``(draw, frame)`` replicated rows (``mu`` plus simulated tracking noise).
    t_s, t_apex_s
        Frame times and each draw's apex time.

    Returns
    -------
    dict
        ``observed`` and ``replicated`` (``(draw, 4)`` discrepancies), ``p`` (``(4,)``
        posterior predictive p-values ``P(T(y_rep, θ) >= T(y, θ))``) and ``z`` (``(4,)``
        standardised excess ``mean(T(y) - T(y_rep)) / sd(T(y_rep))``), in the order of
        :data:`DISCREPANCIES`.

    References
    ----------
    Gelman A, Meng XL, Stern H (1996). Posterior predictive assessment of model
    fitness via realized discrepancies. Statistica Sinica 6:733-807.
    """
    y = np.asarray(y_obs, float)
    mu = np.atleast_2d(np.asarray(mu, float))
    y_rep = np.atleast_2d(np.asarray(y_rep, float))
    obs = discrepancies(y[None, :] - mu, t_s, t_apex_s)
    rep = discrepancies(y_rep - mu, t_s, t_apex_s)
    p = np.mean(rep >= obs, axis=0)
    sd = np.std(rep, axis=0)
    z = np.mean(obs - rep, axis=0) / np.where(sd > 0, sd, np.inf)
    return {"observed": obs, "replicated": rep, "p": p, "z": z}


def ppc_residuals(resid_obs, resid_rep, t_s, t_apex_s: float) -> dict[str, np.ndarray]:
    """Like :func:`ppc`, on least-squares residuals of the data and of replicated noise.

    For a model linear in its coefficients under a flat prior, the residuals
    ``(I - H) y`` have a distribution free of the coefficients, so this check is
    exact rather than conservative: ``p`` is uniform on clean jumps when the
    replicated noise has the real noise's distribution.
    """
    obs = discrepancies(np.asarray(resid_obs, float)[None, :], t_s, np.array([t_apex_s]))
    rep = discrepancies(resid_rep, t_s, np.full(np.shape(resid_rep)[0], t_apex_s))
    p = np.mean(rep >= obs, axis=0)
    sd = np.std(rep, axis=0)
    z = (obs[0] - np.mean(rep, axis=0)) / np.where(sd > 0, sd, np.inf)
    return {"observed": obs, "replicated": rep, "p": p, "z": z}
