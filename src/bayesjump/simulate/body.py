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
  the wave that is the jump's own (``(wave_jump_rms_m / wave_rms_m)^2``). With an
  the CoM's path given, the deficit is matched through paper 000's free-fall window,
  where the prior was learned: the point leaves the ground at its learned height
  (:func:`draw_takeoff`), so the window starts and ends in contact, as on real jumps;
  and the point's apex is put the ``[apex]`` table's amount above that window's vertex
  (real points sit above or below it by an amount of their own: 11 mm apart for the
  sacrum of the data's two people), which the wave alone gives too little of.

NumPy only; the draws take an explicit generator.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from bayesjump.body import BodyPrior
from bayesjump.classic.segment import free_fall_indices
from bayesjump.reference.body_prior import matern32

__all__ = ["APEX_BUMP_REL", "WAVE_FADE_S", "BodyDraw", "draw_body", "draw_takeoff"]

WAVE_FADE_S = 0.05
"""Time (s) over which the wave fades to zero before take-off and after landing."""

_GRID = 65  # knots of the wave draw over the flight

APEX_BUMP_REL = 0.12
"""Width (SD, in flight times) of the bump that puts a simulated point's apex where the
``[apex]`` prior draws it above its window's parabola (:func:`draw_body` with ``com_m``)."""


@dataclass(frozen=True)
class BodyDraw:
    """One trial's body departure: ``delta_m`` per frame (add it to the CoM height) and
    per jump the curvature deficit, the point's rise from standing to its apex and the
    drawn apex term."""

    delta_m: np.ndarray
    curvature: np.ndarray
    point_height_m: np.ndarray
    apex_m: np.ndarray | None = None
    """Per jump, the drawn apex above the window's parabola (None: not drawn)."""


@functools.cache
def _wave_basis(length_rel: float) -> tuple[np.ndarray, np.ndarray, float]:
    """For a Matérn length: the grid covariance's Cholesky factor, the projection that
    removes the parabola, and the RMS of a projected unit-SD draw (once per length)."""
    s = np.linspace(0.0, 1.0, _GRID)
    K = matern32(s[:, None] - s[None, :], 1.0, length_rel) + 1e-9 * np.eye(_GRID)
    X = np.stack([np.ones_like(s), s, s * s], axis=1)
    P = np.eye(_GRID) - X @ np.linalg.pinv(X)
    return np.linalg.cholesky(K), P, math.sqrt(np.trace(P @ K @ P) / _GRID)


def _wave(rng: np.random.Generator, prior: BodyPrior) -> np.ndarray:
    """A wave on the normalised-time grid, parabola projected out, at the prior's RMS."""
    L, P, unit = _wave_basis(float(prior.wave_length_rel))
    f = L @ rng.standard_normal(_GRID)
    # scale the process so that projected draws have the learned RMS on average (each
    # draw's own RMS varies, as the real jumps' do)
    return (P @ f) * prior.wave_rms_m / unit


def draw_takeoff(rng: np.random.Generator, prior: BodyPrior, heights_m) -> np.ndarray:
    """Per jump, the point's height above standing at take-off: lognormal with the prior's
    mean and SD (the model's take-off prior, :func:`bayesjump.bayes.spec.with_body`),
    capped at half the jump's rise."""
    h = np.asarray(heights_m, float)
    loc, scale = prior.takeoff_lognormal()
    off = np.exp(loc + scale * rng.standard_normal(h.size))
    return np.minimum(off, 0.5 * h)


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
    com_m: np.ndarray | None = None,
    freefall_frac: float = 0.1,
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
    com_m
        The CoM's height above standing at ``t_s``. Given, each jump's departure is
        matched through paper 000's free-fall window (frames above standing plus
        ``freefall_frac`` of the trial's range), as the prior was learned
        (:func:`bayesjump.reference.body_prior.window_fit`): the parabola fitted to the
        point over that window has the drawn deficit, and the point's apex sits the drawn
        ``[apex]`` amount above its vertex (a person part and a jump part). The window
        starts in contact when the point leaves the ground above its threshold.
        Without it the deficit acts over the flight (zero at take-off and landing).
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
    apexes = np.full(n, np.nan)
    own = 1.0
    if person_seed is not None and prior.wave_rms_m > 0:
        own = min(1.0, (prior.wave_jump_rms_m / prior.wave_rms_m) ** 2)
        w_person = _wave(np.random.default_rng(person_seed), prior)
    # the point's apex above its window's parabola ([apex]): a person part, shared like
    # the person's wave, and each jump's own
    apex_sd = prior.apex_subject_sd_m > 0.0 or prior.apex_jump_sd_m > 0.0
    z_person = None
    if apex_sd and person_seed is not None:
        z_person = float(np.random.default_rng([person_seed, 1]).standard_normal())
    thr = None if com_m is None else freefall_frac * float(np.ptp(com_m))
    for j in range(n):
        t2, t3, ta = (float(np.asarray(phases[k])[j]) for k in ("t2", "t3", "t_apex"))
        w = _wave(rng, prior)
        if own < 1.0:
            w = math.sqrt(1.0 - own) * w_person + math.sqrt(own) * w
        jump = _Jump(t, t2, t3, ta, g, prior)
        if thr is None:
            d = jump.departure(eps[j], w)
        else:
            a = None
            if apex_sd:
                zp = rng.standard_normal() if z_person is None else z_person
                a = prior.apex_mean_m + prior.apex_subject_sd_m * zp
                a += prior.apex_jump_sd_m * rng.standard_normal()
                apexes[j] = a
            d = jump.matched(com_m, thr, eps[j], w, a)
        delta += d
        # the point's apex: the CoM plus the departure, on a fine grid over the flight
        point_h[j] = jump.apex(heights_m[j], d)
    drawn = apexes if np.isfinite(apexes).any() else None
    return BodyDraw(delta_m=delta, curvature=eps, point_height_m=point_h, apex_m=drawn)


class _Jump:
    """One jump's departure as a function of its deficit and wave."""

    def __init__(self, t, t2, t3, ta, g, prior):
        self.t, self.t2, self.t3, self.ta, self.g, self.prior = t, t2, t3, ta, g, prior
        self.T = t3 - t2
        self.s_apex = (ta - t2) / self.T

    def departure(self, eps, w):
        t, t2, t3, T = self.t, self.t2, self.t3, self.T
        s = (t - t2) / T
        inside = (s >= 0.0) & (s <= 1.0)
        tau = t - self.ta
        d = np.where(inside, 0.5 * eps * self.g * (tau * tau - 0.25 * T * T), 0.0)
        d += np.where(inside, np.interp(s, np.linspace(0.0, 1.0, _GRID), w), 0.0)
        d += np.where(t < t2, w[0] * np.exp(-(((t2 - t) / WAVE_FADE_S) ** 2)), 0.0)
        d += np.where(t > t3, w[-1] * np.exp(-(((t - t3) / WAVE_FADE_S) ** 2)), 0.0)
        return d

    def apex(self, height_m, d):
        tf = np.linspace(self.t2, self.t3, 2001)
        com = height_m - 0.5 * self.g * (tf - self.ta) ** 2
        return float(np.max(com + np.interp(tf, self.t, d)))

    def _window(self, y, thr) -> slice:
        """Paper 000's free-fall window of ``y``: the frames around the apex above ``thr``
        (the classic method's :func:`~bayesjump.classic.segment.free_fall_indices`, on
        heights: rows are their negatives)."""
        i = int(np.argmin(np.abs(self.t - self.ta)))
        ff = free_fall_indices(-y, np.ones(y.size, bool), i, threshold_row_px=-thr)
        return slice(int(ff[0]), int(ff[-1]) + 1)

    def _fit(self, y, win: slice) -> tuple[float, float]:
        """(deficit, apex above the vertex) of the parabola fitted to ``y`` over ``win``."""
        c = np.polyfit(self.t[win] - self.ta, y[win], 2)  # about the apex: well conditioned
        vertex = c[2] - c[1] ** 2 / (4.0 * c[0])
        return 1.0 + 2.0 * c[0] / self.g, float(np.max(y[win])) - vertex

    def matched(self, com, thr, eps, w, apex_m=None):
        """The departure whose window fit has the deficit ``eps`` and (given) the point's
        apex ``apex_m`` above the fitted vertex.

        Over a fixed window the fit's deficit is linear in the flight's, so one step
        solves it; the apex is set by a narrow bump at the apex (:data:`APEX_BUMP_REL`
        of the flight, its amplitude by secant steps); the window is then found again
        from the new path (its edges move by frames).
        """
        bump = np.exp(-0.5 * ((self.t - self.ta) / (APEX_BUMP_REL * self.T)) ** 2)
        e_f, amp = eps, 0.0
        # the departure is linear in the deficit: its two parts once
        wave = com + self.departure(0.0, w)
        per_eps = self.departure(1.0, np.zeros_like(w))

        def path(e, A):
            return wave + e * per_eps + A * bump

        for _ in range(3):
            win = self._window(path(e_f, amp), thr)
            if apex_m is not None:
                a0 = self._fit(path(e_f, amp), win)[1]
                a1 = self._fit(path(e_f, amp + 1e-3), win)[1]
                if abs(a1 - a0) > 1e-6:
                    amp = float(np.clip(amp + (apex_m - a0) * 1e-3 / (a1 - a0), -0.05, 0.05))
            e0 = self._fit(path(e_f, amp), win)[0]
            e1 = self._fit(path(e_f + 0.01, amp), win)[0]
            e_f += (eps - e0) * 0.01 / (e1 - e0)
        return path(e_f, amp) - com
