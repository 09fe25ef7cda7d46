"""Where NUTS's chains start: the MAP moved to the sampler's coordinates.

:func:`nuts_start` finds the joint mode (:func:`~bayesjump.bayes.laplace.find_mode`),
moves the hierarchy's scatter terms to the mode of their Laplace marginal
(:func:`scatter_marginal_mode`, from :func:`conditional_mode`), picks the drift
coordinates, and draws one start per chain from the Laplace approximation there, whose
variances are the first inverse mass matrix.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from bayesjump.bayes import sites as site
from bayesjump.bayes._potential import PotentialFunctions, potential_functions, real_index
from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.laplace import drifts_pinned, eig_abs, find_mode, gaussian_at, gaussian_draws
from bayesjump.bayes.model import BayesModel
from bayesjump.errors import FitError

__all__ = ["SCATTER_SITES", "NutsStart", "conditional_mode", "nuts_start", "scatter_marginal_mode"]


@dataclass(frozen=True)
class NutsStart:
    """The sampler's model, its compiled functions and where its chains start."""

    model: BayesModel  # in the chosen drift coordinates
    fns: PotentialFunctions  # of that model (:func:`potential_functions`)
    starts: np.ndarray  # (chain, dim): one flat unconstrained start per chain
    inverse_mass: jax.Array  # the start's variances (dense: the covariance)


SCATTER_SITES = (site.DISTANCE_SCATTER_REL, site.STANDING_SCATTER_M, site.DRIFT_SCATTER_M)
"""The hierarchy's scatter terms: the joint mode puts them at their prior scales."""


def _site_index(fns: PotentialFunctions, dim: int) -> dict[str, np.ndarray]:
    """Indices of every site's coordinates in the flat unconstrained vector."""
    return {k: np.atleast_1d(v) for k, v in fns.index.items()}


def conditional_mode(
    fns: PotentialFunctions, x, theta, th, rest, data, *, max_iter: int = 30, max_hessians: int = 20
):
    """Mode of the other coordinates with the coordinates ``th`` held at ``theta``, by
    damped Newton steps from ``x``; returns ``(x, log Laplace marginal of theta)``:
    :math:`-U(\\hat x_\\theta) - \\tfrac12 \\log\\det H_{rr}` (``-inf`` if it failed).

    The Hessian (the expensive part: ~64 ms on 66 jumps, against ~1 ms for a gradient) is
    kept for the next steps while they converge, a full step at least quartering the
    Newton decrement (the chord method), and computed afresh otherwise and at the end, so
    the log-determinant is the one at the mode found."""
    x = np.array(x, float)
    x[th] = theta
    L = None  # Cholesky factor of the Hessian, kept while its steps converge
    fresh = False  # the factor is that of the Hessian at x
    dec_prev, n_hess = np.inf, 0
    for _ in range(max_iter):
        if L is None:
            if n_hess == max_hessians:
                break
            Hr = np.asarray(fns.hess(x, data))[np.ix_(rest, rest)]
            fresh, n_hess = True, n_hess + 1
            try:
                L = np.linalg.cholesky(0.5 * (Hr + Hr.T))
            except np.linalg.LinAlgError:
                L = None
        g = np.asarray(fns.grad(x, data))[rest]
        if L is None:  # not positive definite: a step along |H|, refreshed every time
            _, U, lam = eig_abs(Hr)
            step = -(U @ ((U.T @ g) / lam))
        else:
            step = -np.linalg.solve(L.T, np.linalg.solve(L, g))
        dec = -float(g @ step)
        if not np.isfinite(dec):
            return x, -np.inf
        if dec < 1e-6 and L is not None:
            if fresh:
                return x, -float(fns.f(x, data)) - float(np.sum(np.log(np.diag(L))))
            L = None  # converged with an older Hessian: check with the one here
            continue
        f0, a = float(fns.f(x, data)), 1.0
        while a > 1e-4:
            xn = x.copy()
            xn[rest] += a * step
            fx = float(fns.f(xn, data))
            if np.isfinite(fx) and fx <= f0 - 1e-4 * a * dec:
                break
            a *= 0.5
        else:
            if fresh:
                return x, -np.inf
            L = None  # an older Hessian's step failed: try the one here
            continue
        if a < 1.0 or not (fresh or dec <= 0.25 * dec_prev):
            L = None
        else:
            fresh = False
        dec_prev = dec
        x = xn
    return x, -np.inf


def scatter_marginal_mode(fns: PotentialFunctions, x0, data, *, max_iter: int = 4, h: float = 0.5):
    """The joint mode moved to the mode of the scatter terms' Laplace marginal.

    At the joint mode (non-centred offsets) every scatter term sits at its prior scale
    whatever the data (the offsets absorb it); the Laplace marginal
    :math:`p(\\theta \\mid y)` of the log scatter terms :math:`\\theta` (the others at
    their conditional mode, :func:`conditional_mode`) sees how much the jumps really
    scatter. A few Newton steps on it, by central differences of step ``h`` per axis.
    Started there, NUTS's first warm-up window no longer runs trees of 255-1023 steps
    (66 jumps: the posterior variances of the standing offsets were ~100x the joint
    Laplace's, the scatter terms 6-8 of its SDs below the joint mode).

    Returns the flat point and the variance of each scatter term's coordinate (by name)
    from the marginal's curvature.
    """
    x0 = np.asarray(x0, float)
    index = _site_index(fns, x0.size)
    names = [k for k in SCATTER_SITES if k in index and index[k].size == 1]
    if not names:
        return x0, {}
    th = np.array([int(index[k][0]) for k in names])
    rest = np.setdiff1d(np.arange(x0.size), th)
    theta = x0[th].copy()
    x, L0 = conditional_mode(fns, x0, theta, th, rest, data)
    if not np.isfinite(L0):
        return x0, {}
    curv = np.ones(theta.size)

    for _ in range(max_iter):
        # start every evaluation where the implicit derivative dx/dtheta points
        H = np.asarray(fns.hess(x, data))
        J = -np.linalg.lstsq(H[np.ix_(rest, rest)], H[np.ix_(rest, th)], rcond=None)[0]

        def start(d, x=x, J=J):
            xs = x.copy()
            xs[rest] += J @ d
            return xs

        grad = np.zeros(theta.size)
        for i in range(theta.size):
            e = np.zeros(theta.size)
            e[i] = h
            lp = conditional_mode(fns, start(e), theta + e, th, rest, data)[1]
            lm = conditional_mode(fns, start(-e), theta - e, th, rest, data)[1]
            if not (np.isfinite(lp) and np.isfinite(lm)):
                return x, {}
            grad[i] = (lp - lm) / (2 * h)
            curv[i] = -(lp + lm - 2 * L0) / h**2
        step = np.where(curv > 0.1, grad / np.maximum(curv, 0.1), 2.0 * np.sign(grad))
        step = np.clip(step, -4.0, 4.0)
        for _ in range(3):
            xn, Ln = conditional_mode(fns, start(step), theta + step, th, rest, data)
            if Ln > L0:
                break
            step = 0.5 * step
        else:
            break
        gain, (x, L0, theta) = Ln - L0, (xn, Ln, theta + step)
        if gain < 0.1 or np.max(np.abs(step)) < 0.1:  # a start, not an estimate
            break
    var = np.clip(1.0 / np.maximum(curv, 1e-12), 0.05, 4.0)
    return x, dict(zip(names, var, strict=True))


def nuts_start(model: BayesModel, data: StudyData, cfg: InferenceConfig, *, key) -> NutsStart:
    """MAP mode moved to the sampler's coordinates; Laplace draws and variances there.

    Also picks the drift coordinates (``drift_coordinates="auto"``): centred when the
    rows and sizes pin each jump's drift down more tightly than the jumps scatter
    around their subject's mean (median Laplace SD of a jump's drift below the SD of the
    drifts around their subject means, both at the start: the scatter terms at their
    marginal mode, :func:`scatter_marginal_mode`), non-centred otherwise (e.g. a study without
    drift: scatter -> 0 and the centred posterior is a funnel; 8 simulated jumps without
    drift: 31 leapfrog steps per iteration non-centred, 127 centred; with 5 cm drift
    scatter the centred coordinates took 44).
    """
    k_draw = jax.random.split(key, 3)[2]  # the third of three (a seed keeps its starts)
    nc = dataclasses.replace(model, for_sampling=False)
    mode = find_mode(nc, data, cfg)
    x_mode, converged, fns_nc = mode.x, mode.converged, mode.fns
    H = np.asarray(mode.hessian)
    if not (converged and np.all(np.isfinite(H)) and np.linalg.eigvalsh(0.5 * (H + H.T))[0] > 0):
        # e.g. a degenerate mode at extreme precision: starting every chain there would
        # trap them; the classic start is the safer one
        raise FitError("the MAP is not a clean local optimum")
    spec = model.spec
    # the scatter terms at their marginal mode instead of their prior scales
    x_start, var_scatter = scatter_marginal_mode(fns_nc, x_mode, data)
    # the drift test at the moved start: at the joint mode the drift scatter's prior
    # scale inflates every drift's Laplace SD (8 jumps with 5 cm drift scatter judged
    # not pinned there: 74 leapfrog steps per iteration non-centred, 31 centred)
    H_start = np.asarray(fns_nc.hess(jnp.asarray(x_start), data))
    index = real_index(fns_nc.index, data)
    lap = gaussian_at(fns_nc.constrain, x_start, H_start, data, k_draw, 200, index=index)
    at_start = lap.at_full
    if spec.drift and spec.pool_drift and cfg.drift_coordinates != "noncentred":
        centred = cfg.drift_coordinates == "centred" or drifts_pinned(lap, data)
        model = dataclasses.replace(model, for_sampling=centred)
    else:
        model = dataclasses.replace(model, for_sampling=False)
    init = {
        k: jnp.asarray(at_start[k]) if k in at_start else v
        for k, v in model.init_values(data).items()
    }
    if site.DRIFT_REL in init:
        rel = at_start[site.DRIFT_M] / at_start[site.DISTANCE_M]
        if data.jump_real is not None:  # a padded jump's coordinates start at 0
            rel = np.where(data.jump_real, rel, 0.0)
        init[site.DRIFT_REL] = jnp.asarray(rel)
    if not all(bool(jnp.all(jnp.isfinite(v))) for v in init.values()):
        raise FitError("the MAP mode is not finite")
    if model.for_sampling:  # centred drifts: other coordinates, their own Hessian
        flat0, fns = potential_functions(model, data, cfg, init=init)
        H = np.asarray(fns.hess(flat0, data))
    else:  # the coordinates of the marginal-mode search: its start and Hessian
        flat0, fns, H = jnp.asarray(x_start), fns_nc, H_start
    if not np.all(np.isfinite(H)):
        raise FitError("the Hessian at the MAP mode is not finite")
    starts, _, cov_half = gaussian_draws(flat0, H, k_draw, cfg.num_chains)
    cov = cov_half @ cov_half.T
    if var_scatter:  # the marginal's variances, not the conditional Hessian's
        index = _site_index(fns, flat0.size)
        for k, v in var_scatter.items():
            i = int(index[k][0])
            cov[i, :] = cov[:, i] = 0.0
            cov[i, i] = v
            starts[:, i] = np.asarray(flat0)[i] + np.sqrt(v) * np.asarray(
                jax.random.normal(jax.random.fold_in(k_draw, i), (cfg.num_chains,))
            )
    inv_mass = jnp.asarray(cov if cfg.dense_mass else np.diag(cov))
    return NutsStart(model=model, fns=fns, starts=starts, inverse_mass=inv_mass)
