"""Parabola fit and height of paper 000 (sections V-E, V-F), NumPy only."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bayesjump.errors import ConfigError


@dataclass(frozen=True)
class Parabola:
    """Least-squares parabola ``y = a τ² + b τ + c`` with ``τ = t − t_ref_s``.

    Centring the time keeps the normal equations well conditioned at any absolute time.
    """

    a_px_per_s2: float
    b_px_per_s: float
    c_px: float
    t_ref_s: float
    rmse_px: float
    n_points: int

    @property
    def t_apex_s(self) -> float:
        """Time of the vertex (the apex of the jump)."""
        return self.t_ref_s - self.b_px_per_s / (2.0 * self.a_px_per_s2)

    @property
    def apex_row_px(self) -> float:
        """Row of the vertex, ``c − b² / 4a`` (paper 000 eq. 7)."""
        return self.c_px - self.b_px_per_s**2 / (4.0 * self.a_px_per_s2)

    def __call__(self, t_s: np.ndarray) -> np.ndarray:
        tau = np.asarray(t_s, float) - self.t_ref_s
        return (self.a_px_per_s2 * tau + self.b_px_per_s) * tau + self.c_px


def fit_parabola(t_s: np.ndarray, y_px: np.ndarray) -> Parabola:
    """Least-squares parabola through the free-fall frames.

    Parameters
    ----------
    t_s, y_px
        Timestamps and rows of at least three frames.

    Notes
    -----
    Solves ``min Σ (a τ² + b τ + c − y)²`` by QR (``numpy.linalg.lstsq``); RMSE is
    ``sqrt(mean(residual²))`` as in paper 000 V-G.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    if t.size < 3:
        raise ConfigError("a parabola needs at least three points")
    t_ref = float(np.mean(t))
    tau = t - t_ref
    design = np.stack([tau**2, tau, np.ones_like(tau)], axis=1)
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = design @ coef - y
    return Parabola(
        a_px_per_s2=float(coef[0]),
        b_px_per_s=float(coef[1]),
        c_px=float(coef[2]),
        t_ref_s=t_ref,
        rmse_px=float(np.sqrt(np.mean(resid**2))),
        n_points=int(t.size),
    )


def scale_m_per_px(a_px_per_s2: float, g: float) -> float:
    """Calibration k = g / (2a) in metres per pixel (paper 000 eq. 4, rows downward)."""
    return g / (2.0 * a_px_per_s2)


def jump_height_m(k_m_per_px: float, standing_row_px: float, apex_row_px: float) -> float:
    """H = k (standing row − apex row) (paper 000 eq. 6; rows grow downward)."""
    return k_m_per_px * (standing_row_px - apex_row_px)


def flight_time_height_m(flight_time_s: float, g: float) -> float:
    """Height from flight time, H = g T² / 8 (what flight-time apps report)."""
    return g * flight_time_s**2 / 8.0
