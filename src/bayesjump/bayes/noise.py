"""The tracking-noise kernels of the model: Matérn-3/2 conditionals and octaves.

The smooth part of the tracking noise is a sum of Matérn-3/2 components (``octaves``
of them, each ``ratio`` apart in length scale) plus white noise; the likelihood of a
jump's rows is the product of each frame's Gaussian conditional on the
:data:`~bayesjump.bayes.data.NOISE_NEIGHBOURS` frames before it. Used by
:func:`bayesjump.bayes.model.jump_model`; pure functions of arrays.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpyro.distributions as dist

from bayesjump.bayes.data import NOISE_NEIGHBOURS
from bayesjump.bayes.spec import ModelSpec

__all__ = [
    "innovation_dist",
    "matern32_conditional",
    "matern32_from_lags",
    "noise_coordinates",
    "octave_gain",
    "octave_sd_gain",
    "shift_frames",
]


def shift_frames(x, a: int, fill: float):
    """``x`` moved ``a`` frames later along the last axis (``fill`` in front)."""
    if a == 0:
        return x
    pad = jnp.full((*x.shape[:-1], a), fill, dtype=x.dtype)
    return jnp.concatenate([pad, x[..., :-a]], axis=-1)


def matern32_conditional(
    dt_s, sigma_px, length_s, white_px, ratio=0.0, *, order: int = NOISE_NEIGHBOURS, octaves=1
):
    """Weights and SD of a residual given the ``order`` before it: Matérn-3/2 plus white.

    Parameters
    ----------
    dt_s
        Time since the previous kept frame, ``(..., frame)``; a huge value (1e6 s) marks
        a break (the first frame of a segment): nothing before it is a neighbour.
    sigma_px, length_s, white_px
        SD and length scale of the smooth component, SD of the white component;
        broadcast against ``dt_s``.
    ratio, octaves
        More smooth components (:func:`matern32_from_lags`); one by default.
    order
        Number of previous frames conditioned on.

    Returns
    -------
    weights, sd
        ``weights[a - 1]`` multiplies the residual ``a`` frames back:
        :math:`E[e_i \\mid e_{i-1}, \\ldots, e_{i-m}] = \\sum_a w_a e_{i-a}`; ``sd`` is the
        conditional SD. All of shape ``dt_s.shape``.

    Notes
    -----
    :math:`k(\\Delta) = \\sigma^2 (1 + a) e^{-a}`, :math:`a = \\sqrt{3}\\,\\Delta/\\ell`,
    plus :math:`\\sigma_w^2` on the diagonal. With :math:`A` the covariance of the
    neighbours, :math:`b` their covariance with frame *i* and :math:`c` its variance,
    :math:`w = A^{-1} b` and :math:`\\mathrm{sd}^2 = c - b^\\top A^{-1} b` (the Gaussian
    conditional), computed elementwise by an unrolled Cholesky factorisation
    :math:`A = L L^\\top`. Lags come from sums of ``dt_s``, so a break makes the kernel
    vanish; the conditional itself is :func:`matern32_from_lags`'s (the model calls that
    once per lag pattern of the study; this per-frame form serves the tests and users
    with their own time grids).

    The product of these conditionals over a jump's frames is Vecchia's approximation
    of the Gaussian-process likelihood: a proper density, O(frames), no matrix
    factorisation of the whole jump; irregular timestamps and gaps are allowed.

    References
    ----------
    A. V. Vecchia, "Estimation and model identification for continuous spatial
    processes", J. R. Stat. Soc. B 50 (2), 297-312, 1988. C. E. Rasmussen and
    C. K. I. Williams, *Gaussian Processes for Machine Learning*, MIT Press, 2006,
    section 4.2 (the Matérn class).
    """
    dt = jnp.asarray(dt_s)
    # lag[a - 1](i) = t_i - t_{i-a}: the sum of the last a gaps (>= 1e6 across a break)
    lags = jnp.cumsum(jnp.stack([shift_frames(dt, a, 1e6) for a in range(order)], axis=-1), axis=-1)
    return matern32_from_lags(lags, sigma_px, length_s, white_px, ratio, octaves=octaves)


def _gaussian_conditional(cov, diag, m: int):
    """Weights and SD of frame *i* given frames *i-1 ... i-m* (unrolled Cholesky).

    ``cov(p, q)``, ``p < q``: covariance of frames *i-p* and *i-q* (arrays); ``diag``:
    every frame's variance.
    """
    # neighbours ordered i-1, ..., i-m; A[p][q] = cov(i-p-1, i-q-1)
    L = [[None] * m for _ in range(m)]
    for p in range(m):
        for q in range(p + 1):
            a_pq = diag if p == q else cov(q + 1, p + 1)
            acc = a_pq - sum((L[p][j] * L[q][j] for j in range(q)), 0.0)
            if p == q:
                L[p][p] = jnp.sqrt(jnp.maximum(acc, 1e-12 * diag))
            else:
                L[p][q] = acc / L[q][q]
    b = [cov(0, p + 1) for p in range(m)]
    u = []  # u = L^-1 b
    for p in range(m):
        u.append((b[p] - sum((L[p][j] * u[j] for j in range(p)), 0.0)) / L[p][p])
    w = [None] * m  # w = L^-T u
    for p in reversed(range(m)):
        w[p] = (u[p] - sum((L[j][p] * w[j] for j in range(p + 1, m)), 0.0)) / L[p][p]
    v = diag - sum((x * x for x in u), 0.0)
    return w, jnp.sqrt(jnp.maximum(v, 1e-12 * diag))


def _octave_factors(ratio, octaves: int):
    """``(SD factor, length factor)`` of each Matérn-3/2 octave: ``(r^o, 2^-o)``."""
    return [(ratio**o, 0.5**o) for o in range(octaves)]


def octave_gain(ratio, octaves: int):
    """RMS derivative of the summed octaves over that of the first alone:
    :math:`\\sqrt{\\sum_o (r^o / 2^{-o})^2}` (each term :math:`\\sqrt3\\,sd/\\ell`)."""
    return jnp.sqrt(sum((a / b) ** 2 for a, b in _octave_factors(ratio, octaves)))


def octave_sd_gain(ratio, octaves: int):
    """Total SD of the summed octaves over that of the first alone:
    :math:`\\sqrt{\\sum_o r^{2o}}`."""
    return jnp.sqrt(sum(a * a for a, _ in _octave_factors(ratio, octaves)))


def noise_coordinates(sigma_px, length_s, ratio=0.0, *, octaves: int = 1) -> dict:
    r"""The sampler's coordinates of a Matérn-3/2 noise (see :func:`jump_model`).

    ``noise_log_slope`` = :math:`\log(\sigma g(r) / \ell)` (the RMS derivative over
    :math:`\sqrt3`) and, with octaves, ``noise_log_sd`` = :math:`\log(\sigma m(r))`
    (the total smooth SD); the model maps them back to ``noise_px`` and
    ``noise_length_s``. Without octaves the length is sampled itself.
    """
    sigma = jnp.asarray(sigma_px, dtype=float)
    length = jnp.asarray(length_s, dtype=float)
    out = {"noise_log_slope": jnp.log(sigma * octave_gain(ratio, octaves) / length)}
    if octaves > 1:
        out["noise_log_sd"] = jnp.log(sigma * octave_sd_gain(ratio, octaves))
    return out


def matern32_from_lags(lag_s, sigma_px, length_s, white_px, ratio=0.0, *, octaves: int = 1):
    """Weights and SD of a residual given its neighbours, from the lags to them.

    The same Gaussian conditional as :func:`matern32_conditional`, for residuals whose
    neighbours are given by their lags ``t_i - t_{i-a}``, ``lag_s[..., a - 1]`` (a lag of
    1e6 s or more: no link). The model evaluates it once per lag pattern of the study
    (:attr:`bayesjump.bayes.data.StudyData.lag_pattern_s`), not once per frame.

    With ``octaves`` K > 1 the smooth part is a sum of K independent Matérn-3/2
    components, component *o* with length ``length_s / 2**o`` and SD
    ``sigma_px * ratio**o``: a fractal (1/f-like) wobble whose slow part is not tied to
    its fast part by a single length scale.

    Returns
    -------
    weights, sd
        ``weights[a - 1]`` multiplies the residual ``a`` frames back; shapes
        ``lag_s.shape[:-1]`` broadcast against the noise terms.
    """
    lag = jnp.asarray(lag_s)
    m = lag.shape[-1]
    c = math.sqrt(3.0) / length_s
    comps = [(sigma_px * sigma_px * a * a, c / b) for a, b in _octave_factors(ratio, octaves)]
    diag = sum(v for v, _ in comps) + white_px * white_px
    lg = [jnp.zeros(lag.shape[:-1])] + [lag[..., a] for a in range(m)]  # lg[0]: frame i

    def k(p, q):  # covariance of frames i-p and i-q, p != q
        lag_pq = jnp.abs(lg[q] - lg[p])
        return sum(v * (1.0 + co * lag_pq) * jnp.exp(-co * lag_pq) for v, co in comps)

    return _gaussian_conditional(k, diag, m)


def innovation_dist(spec: ModelSpec, loc, scale) -> dist.Distribution:
    """A frame's innovation: Normal, or Student t scaled so its SD is ``scale``."""
    if spec.family == "student_t":
        # scaled so that the innovation SD is `scale`, whatever the degrees of freedom
        return dist.StudentT(spec.df, loc, scale * math.sqrt((spec.df - 2.0) / spec.df))
    return dist.Normal(loc, scale)
