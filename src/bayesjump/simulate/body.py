"""The body term in the simulator: a tracked point that is not the centre of mass.

The simulated CoM flies an exact parabola; a real tracked point departs from it
(:mod:`bayesjump.body`). Per jump this draws, from a tracked point's learned prior,

- the curvature deficit :math:`\\varepsilon_j = \\mu + s_p z_{person} + s_j z_j`: during
  the flight (take-off :math:`t_2`, landing :math:`t_3`, apex :math:`t_a`) the point
  moves by :math:`\\varepsilon_j\\, g\\, ((t - t_a)^2 - (T/2)^2) / 2` relative to the CoM,
  zero at take-off and landing, so its apparent g is :math:`g (1 - \\varepsilon_j)` and
  its rise from take-off to apex is the CoM's times :math:`1 - \\varepsilon_j`;
- a wave: a Matérn-3/2 draw in normalised flight time with the flight's parabola
  projected out (the learned amplitude and length), faded to zero over
  :data:`WAVE_FADE_S` outside the flight so that the point's path stays continuous.
  Real waves repeat within a person: with a person seed, each jump's wave is
  :math:`\\sqrt{1 - q}\\, w_{person} + \\sqrt{q}\\, w_j`, :math:`q` the prior's share of
  the wave that is the jump's own (``(wave_jump_rms_m / wave_rms_m)^2``).

NumPy only; the draws take an explicit generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bayesjump.body import BodyPrior

__all__ = ["WAVE_FADE_S", "BodyDraw", "draw_body"]

WAVE_FADE_S = 0.05
"""Time (s) over which the wave fades to zero before take-off and after landing."""

_GRID = 65  # knots of the wave draw over the flight


@dataclass(frozen=True)
class BodyDraw:
    """One trial's body departure: ``delta_m`` per frame (add it to the CoM height) and
    per jump the curvature deficit and the point's rise from standing to its apex."""

    delta_m: np.ndarray
    curvature: np.ndarray
    point_height_m: np.ndarray


def _matern32(ds, length):
    c = math.sqrt(3.0) * np.abs(ds) / length
    return (1.0 + c) * np.exp(-c)


def _wave(rng: np.random.Generator, prior: BodyPrior) -> np.ndarray:
    """A wave on the normalised-time grid, parabola projected out, at the prior's RMS."""
    s = np.linspace(0.0, 1.0, _GRID)
    K = _matern32(s[:, None] - s[None, :], prior.wave_length_rel) + 1e-9 * np.eye(_GRID)
    f = np.linalg.cholesky(K) @ rng.standard_normal(_GRID)
    X = np.stack([np.ones_like(s), s, s * s], axis=1)
    P = np.eye(_GRID) - X @ np.linalg.pinv(X)
    # scale the process so that projected draws have the learned RMS on average (each
    # draw's own RMS varies, as the real jumps' do)
    unit = math.sqrt(np.trace(P @ K @ P) / _GRID)
    return (P @ f) * prior.wave_rms_m / unit


def draw_body(
    rng: np.random.Generator,
    t_s: np.ndarray,
    phases: dict[str, np.ndarray],
    heights_m: np.ndarray,
    *,
    g: float,
    prior: BodyPrior,
    person_z: float,
    person_seed: int | None = None,
) -> BodyDraw:
    """Draw one trial's body departure from ``prior`` (see the module docstring).

    Parameters
    ----------
    t_s
        Frame times.
    phases
        :meth:`bayesjump.simulate.motion.JumpEvents.phases` (``t2``, ``t3``, ``t_apex``).
    heights_m
        Per jump: the CoM's rise from standing to the apex.
    person_z
        The person's standard-normal curvature offset (shared by the person's trials).
    person_seed
        Seed of the person's wave (shared by the person's trials); None: every jump's
        wave is its own.
    """
    t = np.asarray(t_s, float)
    n = np.asarray(heights_m, float).size
    eps = (
        prior.curvature_mean
        + prior.curvature_subject_sd * person_z
        + prior.curvature_jump_sd * rng.standard_normal(n)
    )
    delta = np.zeros_like(t)
    point_h = np.zeros(n)
    s_grid = np.linspace(0.0, 1.0, _GRID)
    own = 1.0
    if person_seed is not None and prior.wave_rms_m > 0:
        own = min(1.0, (prior.wave_jump_rms_m / prior.wave_rms_m) ** 2)
        w_person = _wave(np.random.default_rng(person_seed), prior)
    for j in range(n):
        t2, t3, ta = (float(np.asarray(phases[k])[j]) for k in ("t2", "t3", "t_apex"))
        T = t3 - t2
        w = _wave(rng, prior)
        if own < 1.0:
            w = math.sqrt(1.0 - own) * w_person + math.sqrt(own) * w
        s = (t - t2) / T
        inside = (s >= 0.0) & (s <= 1.0)
        tau = t - ta
        d = np.where(inside, 0.5 * eps[j] * g * (tau * tau - 0.25 * T * T), 0.0)
        d += np.where(inside, np.interp(s, s_grid, w), 0.0)
        before, after = t < t2, t > t3
        d += np.where(before, w[0] * np.exp(-(((t2 - t) / WAVE_FADE_S) ** 2)), 0.0)
        d += np.where(after, w[-1] * np.exp(-(((t - t3) / WAVE_FADE_S) ** 2)), 0.0)
        delta += d
        # the point's apex: the CoM's parabola plus the departure, on a fine grid
        tf = np.linspace(t2, t3, 2001)
        taf = tf - ta
        com = heights_m[j] - 0.5 * g * taf * taf
        dep = 0.5 * eps[j] * g * (taf * taf - 0.25 * T * T) + np.interp((tf - t2) / T, s_grid, w)
        point_h[j] = float(np.max(com + dep))
    return BodyDraw(delta_m=delta, curvature=eps, point_height_m=point_h)
