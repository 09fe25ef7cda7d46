"""Tracking noise on pixel coordinates (pure JAX, explicit ``key``).

Three kinds, each scaled by one amplitude ``A`` in pixels (paper 001, section 3):

``"uniform"``
    White, independent per frame, uniform on ``[−A, A]``.
``"gaussian"``
    White Gaussian with ``σ = A / 1.96``, so 95 % of the samples lie within ``±A``.
``"fractal"``
    Fractal value noise: a sum of octaves ``o = 0, 1, ...`` of 1-D value noise. Octave
    ``o`` has knots every ``1 / (f0 · 2^o)`` seconds (random phase) holding values
    drawn uniformly from ``[−A p^o, A p^o]``, interpolated with Perlin's quintic fade
    ``6u⁵ − 15u⁴ + 10u³``; persistence ``p = 0.5``, lacunarity 2. The **lowest octave**
    (o = 0, frequency ``f0``) **has amplitude A**: it never leaves ``[−A, A]``; the sum
    stays within ``±A / (1 − p) = ±2A``. Octaves are added up to the Nyquist frequency
    (``f0 · 2^o <= fps / 2``). Paper 001 does not state ``f0``; the default,
    ``f0 = 5 Hz`` (knots every 0.2 s, roughly two per flight), is our choice: see
    experiments/paper001/README.md for the LOA at other ``f0``.

References
----------
K. Perlin, "Improving noise", ACM Trans. Graph. 21 (3), 681-682, 2002 (the quintic
fade). F. K. Musgrave, in Ebert et al., *Texturing and Modeling: A Procedural
Approach*, 3rd ed., 2003, ch. 16 (fractal sums of octaves: persistence, lacunarity).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump.errors import ConfigError

__all__ = [
    "NOISE_KINDS",
    "fractal_covariance",
    "fractal_noise",
    "fractal_noise_grid",
    "kernel_autocorrelation",
    "pixel_noise",
]

NOISE_KINDS = ("none", "uniform", "gaussian", "fractal")


def _fade(u):
    return u * u * u * (u * (u * 6.0 - 15.0) + 10.0)


def _octaves_to_nyquist(fps: float, base_hz: float) -> int:
    """Octaves ``base_hz * 2^o`` up to the Nyquist frequency (at least one)."""
    return max(1, math.floor(math.log2((fps / 2.0) / base_hz)) + 1)


def fractal_noise(
    key,
    t_s,
    amplitude_px,
    *,
    duration_s: float,
    fps: float,
    base_hz: float = 5.0,
    persistence: float = 0.5,
    n_octaves: int | None = None,
):
    """Fractal value noise at times ``t_s`` (definition in the module docstring).

    Parameters
    ----------
    key
        JAX random key.
    t_s
        Times, shape ``(..., frame)``, within ``[0, duration_s]``.
    amplitude_px
        A, the lowest octave's amplitude; broadcasts against ``t_s[..., 0]``.
    duration_s, fps
        Static sizes: the span the knots must cover and the frame rate (for Nyquist).
    base_hz
        Frequency f0 of the lowest octave (knots per second).
    n_octaves
        Number of octaves; default: up to the Nyquist frequency ``fps / 2``.
    """
    t = jnp.asarray(t_s, dtype=float)
    if n_octaves is None:
        n_octaves = _octaves_to_nyquist(fps, base_hz)
    batch = t.shape[:-1]
    out = jnp.zeros_like(t)
    keys = jax.random.split(key, 2 * n_octaves)
    for o in range(n_octaves):
        f = base_hz * 2.0**o
        n_knots = math.ceil(duration_s * f) + 3
        vals = jax.random.uniform(keys[2 * o], (*batch, n_knots), minval=-1.0, maxval=1.0)
        phase = jax.random.uniform(keys[2 * o + 1], (*batch, 1))
        pos = t * f + phase
        i = jnp.clip(jnp.floor(pos).astype(int), 0, n_knots - 2)
        u = _fade(pos - i)
        v0 = jnp.take_along_axis(vals, i, axis=-1)
        v1 = jnp.take_along_axis(vals, i + 1, axis=-1)
        out = out + persistence**o * (v0 + (v1 - v0) * u)
    return jnp.asarray(amplitude_px, dtype=float)[..., None] * out


def pixel_noise(
    key,
    t_s,
    kind: str,
    amplitude_px,
    *,
    duration_s: float,
    fps: float,
    base_hz: float = 5.0,
    persistence: float = 0.5,
):
    """Noise of one kind (``NOISE_KINDS``) at times ``t_s``, shape of ``t_s``."""
    t = jnp.asarray(t_s, dtype=float)
    A = jnp.asarray(amplitude_px, dtype=float)[..., None]
    if kind == "none":
        return jnp.zeros_like(t)
    if kind == "uniform":
        return A * jax.random.uniform(key, t.shape, minval=-1.0, maxval=1.0)
    if kind == "gaussian":
        return A / 1.96 * jax.random.normal(key, t.shape)
    if kind == "fractal":
        return fractal_noise(
            key,
            t,
            amplitude_px,
            duration_s=duration_s,
            fps=fps,
            base_hz=base_hz,
            persistence=persistence,
        )
    raise ConfigError(f"noise kind must be one of {NOISE_KINDS}, got {kind!r}")


def fractal_noise_grid(
    key,
    t_s,
    amplitude_px,
    *,
    duration_s: float,
    fps: float,
    base_hz: float = 5.0,
    persistence: float = 0.5,
    n_octaves: int | None = None,
):
    """:func:`fractal_noise` for a batch on one shared time grid, about 2x faster.

    Same octaves, knot values (independent per batch row) and fade; the only
    difference is that each octave's random knot phase is shared by the whole batch,
    so the interpolation weights are computed once per frame, not per row (one
    gather along the knot axis instead of a per-row gather). With jumps whose timing
    differs from row to row, knots still fall at different phases of each jump.

    Parameters
    ----------
    t_s
        Shared times, shape ``(frame,)``.
    amplitude_px
        A per row, shape ``(batch,)`` (the batch shape).

    Returns
    -------
    Noise of shape ``(batch, frame)``.
    """
    t = jnp.asarray(t_s, dtype=float)
    A = jnp.asarray(amplitude_px, dtype=float)
    if n_octaves is None:
        n_octaves = _octaves_to_nyquist(fps, base_hz)
    keys = jax.random.split(key, 2 * n_octaves)
    out = jnp.zeros((*A.shape, t.shape[0]))
    for o in range(n_octaves):
        f = base_hz * 2.0**o
        n_knots = math.ceil(duration_s * f) + 3
        vals = jax.random.uniform(keys[2 * o], (*A.shape, n_knots), minval=-1.0, maxval=1.0)
        pos = t * f + jax.random.uniform(keys[2 * o + 1], ())
        i = jnp.clip(jnp.floor(pos).astype(int), 0, n_knots - 2)
        u = _fade(pos - i)
        v0, v1 = vals[..., i], vals[..., i + 1]
        out = out + persistence**o * (v0 + (v1 - v0) * u)
    return A[..., None] * out


def kernel_autocorrelation(x):
    """``R(x) = integral phi(y) phi(y + x) dy`` of the value-noise kernel
    ``phi(u) = 1 - fade(|u|)`` on ``|u| <= 1`` (NumPy, by quadrature on 20001 points)."""
    u = np.linspace(-1.0, 1.0, 20001)
    du = u[1] - u[0]
    a = np.abs(u)
    phi = 1.0 - _fade(a)
    out = np.zeros(np.size(x))
    for i, xi in enumerate(np.abs(np.atleast_1d(x))):
        if xi < 2.0:
            out[i] = np.sum(phi * np.interp(u + xi, u, phi, left=0.0, right=0.0)) * du
    return out


def fractal_covariance(lags_s, *, amplitude_px, fps, base_hz=5.0, persistence=0.5):
    """Covariance (px^2) of the ``"fractal"`` noise at the lags ``lags_s`` (s), exact.

    Octave ``o`` holds i.i.d. uniform knots on ``[-A p^o, A p^o]`` (variance
    ``(A p^o)^2 / 3``) every ``1 / f_o`` seconds with a uniformly random phase, so its
    covariance at lag ``tau`` is ``(A p^o)^2 / 3 * R(tau f_o)``
    (:func:`kernel_autocorrelation`); the octaves are independent and summed, up to the
    Nyquist frequency as :func:`fractal_noise` adds them.
    """
    n_octaves = _octaves_to_nyquist(fps, base_hz)
    c = np.zeros(np.size(lags_s))
    for o in range(n_octaves):
        amp = amplitude_px * persistence**o
        c += amp * amp / 3.0 * kernel_autocorrelation(np.asarray(lags_s) * base_hz * 2.0**o)
    return c
