"""The MAP and its Laplace approximation.

:func:`find_mode`: BFGS (optimistix's algorithm, :func:`~bayesjump.bayes._potential.bfgs`)
in coordinates scaled by the Hessian's diagonal, polished by damped Newton steps with
the structured Hessian (:func:`~bayesjump.bayes._potential.structured_hessian`, central
differences of the compiled gradient); :func:`laplace` adds draws of
the Gaussian :math:`N(\\hat z, |H|^{-1})` there, mapped to the constrained sites
(:func:`gaussian_at`). :func:`eig_abs` is the positive-definite stand-in for an
indefinite Hessian that the Newton steps, the draws and the NUTS start share.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import numpy as np

from bayesjump.bayes import sites as site
from bayesjump.bayes._potential import (
    LOG_LIK_ROWS,
    PotentialFunctions,
    constrain_draws,
    potential_functions,
    real_index,
    unpad_sites,
)
from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.model import BayesModel

__all__ = [
    "Laplace",
    "Mode",
    "drifts_pinned",
    "eig_abs",
    "find_mode",
    "gaussian_at",
    "gaussian_draws",
    "laplace",
    "newton_polish",
]


@dataclass(frozen=True)
class Mode:
    """A posterior mode in the flat unconstrained space (:func:`find_mode`)."""

    x: jax.Array  # the mode
    hessian: np.ndarray  # of the potential at x
    converged: bool  # BFGS succeeded, or the Newton polish did
    steps: int  # BFGS steps
    fns: PotentialFunctions  # the compiled functions it was found with


@dataclass(frozen=True)
class Laplace:
    """The mode, the Laplace approximation there and its draws (constrained)."""

    converged: bool
    steps: int
    finite: bool  # the Hessian
    evals: np.ndarray
    samples: dict  # (1, draw, ...), the real jumps' (a padded study's padding left out)
    ok: np.ndarray  # finite draws
    at_mode: dict  # the mode's constrained values (the real jumps')
    at_full: dict | None = None  # the same with a padded study's padded jumps


def eig_abs(H):
    """Eigen-decomposition of the symmetrised ``H`` with |eigenvalues| floored at 1e-8 of
    the largest: ``(eigenvalues, eigenvectors, clamped)``; the clamped form is a positive
    definite stand-in (Newton steps, Laplace draws) that keeps the curvature's scale."""
    ev, U = np.linalg.eigh(0.5 * (H + H.T))
    # each eigenvector's sign fixed (largest component positive): LAPACK's is arbitrary,
    # so a Hessian that changed by rounding alone could flip one and move the draws
    U = U * np.where(U[np.abs(U).argmax(axis=0), np.arange(U.shape[1])] < 0, -1.0, 1.0)
    lam = np.maximum(np.abs(ev), 1e-8 * max(np.abs(ev).max(), 1.0))
    return ev, U, lam


def gaussian_draws(x, H, key, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` draws of N(x, |H|^-1) with :func:`eig_abs`'s positive-definite stand-in
    for ``H``: ``(draws, eigenvalues of H, covariance factor)``."""
    evals, evecs, lam = eig_abs(H)
    cov_half = evecs / np.sqrt(lam)[None, :]
    eps = np.asarray(jax.random.normal(key, (n, np.shape(x)[0])))
    return np.asarray(x)[None, :] + eps @ cov_half.T, evals, cov_half


def _newton_step(H, gr) -> tuple[np.ndarray, bool]:
    """The Newton step ``-H^-1 gr`` and whether ``H`` is positive definite: by Cholesky
    where it is (n^3 / 3 operations), else along :func:`eig_abs`'s stand-in (an
    eigen-decomposition, ~25x the work: 0.33 s against ~10 ms for the 66-jump study's
    450 coordinates on a loaded core)."""
    try:
        L = np.linalg.cholesky(0.5 * (H + H.T))
    except np.linalg.LinAlgError:
        ev, U, lam = eig_abs(H)
        return -(U @ ((U.T @ gr) / lam)), bool(ev.min() > 0)
    return -np.linalg.solve(L.T, np.linalg.solve(L, gr)), True


def newton_polish(fns: PotentialFunctions, x, data, *, scale=None, max_iter: int = 6, tol=1e-6):
    """Damped Newton steps from near the mode; returns (x, Hessian at x, converged).

    ``scale``: each coordinate's rough SD, the Hessian's difference steps
    (:func:`~bayesjump.bayes._potential.structured_hessian`)."""
    H = np.asarray(fns.hess(x, data, scale))
    for _ in range(max_iter):
        gr = fns.grad(x, data)
        if not np.all(np.isfinite(H)):
            return x, H, False
        step, definite = _newton_step(H, gr)
        dec = -float(gr @ step)  # Newton decrement squared (positive)
        if dec < tol:
            return x, H, definite
        f0, a = fns.f(x, data), 1.0
        while a > 1e-3:
            fx = fns.f(x + a * step, data)
            if np.isfinite(fx) and fx <= f0 - 1e-4 * a * dec:
                break
            a *= 0.5
        else:
            return x, H, False
        x = x + a * step
        H = np.asarray(fns.hess(x, data, scale))
    return x, H, False


def find_mode(
    model: BayesModel, data: StudyData, config: InferenceConfig, *, init: dict | None = None
) -> Mode:
    """BFGS in coordinates scaled by the Hessian's diagonal at the start, then Newton.

    The scaling makes every coordinate's curvature one at the classic start (the rows
    pin the per-jump terms down far more tightly than the noise terms): BFGS converged in
    ~1000 steps on 66 simulated jumps where it had not in 2400 unscaled. Newton steps
    with the exact (structured) Hessian then polish the mode, and that Hessian is the
    Laplace approximation's. ``init``: the start's constrained values (default: the
    classic fits).
    """
    flat0, fns = potential_functions(model, data, config, init=init)
    flat0 = np.asarray(flat0)
    data = jax.device_put(data)  # once, not at every call of the compiled functions
    h0 = np.abs(np.diag(np.asarray(fns.hess(flat0, data))))
    scale = 1.0 / np.sqrt(np.where(np.isfinite(h0) & (h0 > 1e-8), h0, 1.0))
    sol = fns.solve(flat0, scale, data)
    x = flat0 + scale * sol.value
    x, H, newton_ok = newton_polish(fns, x, data, scale=scale)
    converged = sol.converged or newton_ok
    return Mode(x=x, hessian=H, converged=converged, steps=sol.steps, fns=fns)


def gaussian_at(
    constrain,
    x,
    hess,
    data,
    key,
    n_draws: int,
    converged: bool = True,
    steps: int = 0,
    *,
    index=None,
) -> Laplace:
    """``n_draws`` draws of N(x, |H|^-1), constrained, and the constrained values at x.

    ``index``: for a padded study (:func:`~bayesjump.bayes.data.pad_study`), the real
    coordinates (:func:`~bayesjump.bayes._potential.real_index`). The padded ones are
    coupled to nothing, so the real ones' Gaussian is the block of ``H`` at ``index``:
    drawn from it alone (the same draws, by the same key, as the unpadded study's), the
    padded coordinates held at the mode, and the padded jumps left out of the result.
    """
    hess = np.asarray(hess)
    finite = bool(np.all(np.isfinite(hess)))
    hess = np.where(np.isfinite(hess), hess, 0.0)
    x = np.asarray(x, float)
    # the same positive-definite stand-in as the NUTS start: |eigenvalues|, floored
    if index is None:
        z, evals, _ = gaussian_draws(x, hess, key, n_draws)
    else:
        zr, evals, _ = gaussian_draws(x[index], hess[np.ix_(index, index)], key, n_draws)
        z = np.repeat(x[None], n_draws, axis=0)
        z[:, index] = zr
    samples = unpad_sites(constrain_draws(constrain, z[None], data), data, axis=2)
    # Laplace draws far out in a flat direction (e.g. the noise correlation time) can
    # overflow; run_map drops them, and a warning says how many.
    ok = np.ones(n_draws, bool)
    for k, v in samples.items():
        if k != LOG_LIK_ROWS:
            ok &= np.all(np.isfinite(v.reshape(v.shape[1], -1)), axis=1)
    at_x = constrain_draws(constrain, np.asarray(x)[None, None], data)  # one compiled shape
    at_x = {k: v[0, 0] for k, v in at_x.items() if k != LOG_LIK_ROWS}
    return Laplace(converged, steps, finite, evals, samples, ok, unpad_sites(at_x, data), at_x)


def laplace(
    model: BayesModel, data: StudyData, config: InferenceConfig, *, key, n_draws: int
) -> Laplace:
    """Mode by :func:`find_mode`, ``n_draws`` draws of N(mode, |H|^-1) by ``key``."""
    m = find_mode(model, data, config)
    index = real_index(m.fns.index, data)
    return gaussian_at(
        m.fns.constrain, m.x, m.hessian, data, key, n_draws, m.converged, m.steps, index=index
    )


def drifts_pinned(lap: Laplace, data: StudyData) -> bool:
    """Whether the data pin each jump's drift down more tightly than the jumps scatter
    around their subject's mean: the median SD of a jump's drift over the (finite)
    Laplace draws against the SD of the mode's drifts around their subject means.

    The scatter term itself is no guide: it is prior-dominated (~0.1 m with or without
    drift). At a centred mode that fell into the funnel's neck the drifts sit on their
    subject means, so the answer is no.
    """
    se = float(np.median(np.std(lap.samples[site.DRIFT_M][0][lap.ok], axis=0)))
    jt = np.asarray(data.jump_trial)
    if data.jump_real is not None:  # the Laplace's results are the real jumps'
        jt = jt[np.asarray(data.jump_real, bool)]
    subj = np.asarray(data.trial_subject)[jt]
    spread = float(np.std(lap.at_mode[site.DRIFT_M] - lap.at_mode[site.DRIFT_MEAN_M][subj]))
    return se < spread
