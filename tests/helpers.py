"""Hand-built test problems with known truth (independent of the code under test).

The trajectory is written out from first principles: cubic Hermite pieces for the
countermovement, push-off and landing (so position and velocity are continuous), an exact
ballistic parabola for the flight, and a linear upright pinhole camera,
``y_px = cy - f (Y - H_cam) / d``, for which paper 000's method is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bayesjump.trajectory import Trajectory

G = 9.81


def _hermite(t0, t1, p0, v0, p1, v1, t):
    T = t1 - t0
    s = (t - t0) / T
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * p0 + h10 * T * v0 + h01 * p1 + h11 * T * v1


@dataclass
class HandTrial:
    t_s: np.ndarray
    Y_m: np.ndarray
    y_px: np.ndarray
    heights_m: list[float]
    apex_t_s: list[float]
    flight_s: list[float]  # time spent above the take-off height
    standing_Y_m: float
    focal_px: float
    distance_m: float


def hand_trial(
    heights_m=(0.30, 0.25, 0.35),
    *,
    fps=240.0,
    standing_Y_m=1.0,
    takeoff_offset_m=0.03,
    cm_depth_m=0.25,
    land_depth_m=0.20,
    pause_s=2.5,
    lead_s=2.2,
    g=G,
    focal_px=1663.0,
    distance_m=2.5,
    camera_height_m=1.0,
    cy_px=960.0,
    jitter_s=0.0,
    rng=None,
) -> HandTrial:
    """A trial of several countermovement jumps with quiet standing between them."""
    pieces = []  # (t0, t1, function)
    t = 0.0
    Y0 = standing_Y_m
    apex_t, flights = [], []
    pieces.append((t, t + lead_s, lambda tt: np.full_like(tt, Y0)))
    t += lead_s
    for H in heights_m:
        Yto = Y0 + takeoff_offset_m
        v0 = float(np.sqrt(2 * g * (Y0 + H - Yto)))
        t_bot, t_to = t + 0.35, t + 0.65
        pieces.append(
            (t, t_bot, lambda tt, a=t, b=t_bot: _hermite(a, b, Y0, 0, Y0 - cm_depth_m, 0, tt))
        )
        pieces.append(
            (
                t_bot,
                t_to,
                lambda tt, a=t_bot, b=t_to, y1=Yto, v=v0: _hermite(
                    a, b, Y0 - cm_depth_m, 0, y1, v, tt
                ),
            )
        )
        tf = 2 * v0 / g
        pieces.append(
            (
                t_to,
                t_to + tf,
                lambda tt, a=t_to, v=v0, y0=Yto: y0 + v * (tt - a) - 0.5 * g * (tt - a) ** 2,
            )
        )
        apex_t.append(t_to + v0 / g)
        flights.append(tf)
        t_land = t_to + tf
        t_low = t_land + 0.25
        pieces.append(
            (
                t_land,
                t_low,
                lambda tt, a=t_land, b=t_low, y0=Yto, v=v0: _hermite(
                    a, b, y0, -v, Y0 - land_depth_m, 0, tt
                ),
            )
        )
        t_up = t_low + 0.5
        pieces.append(
            (
                t_low,
                t_up,
                lambda tt, a=t_low, b=t_up: _hermite(a, b, Y0 - land_depth_m, 0, Y0, 0, tt),
            )
        )
        pieces.append((t_up, t_up + pause_s, lambda tt: np.full_like(tt, Y0)))
        t = t_up + pause_s
    n = int(np.floor(t * fps))
    ts = np.arange(n) / fps
    if jitter_s:
        rng = rng or np.random.default_rng(0)
        # Phone-like variable frame rate: each interior stamp moved by up to jitter_s
        # (less than half a frame, so the order is kept); the ends stay put.
        ts[1:-1] += rng.uniform(-jitter_s, jitter_s, n - 2)
    Y = np.full(n, np.nan)
    for a, b, f in pieces:
        m = (ts >= a) & (ts < b)
        Y[m] = f(ts[m])
    assert np.all(np.isfinite(Y))
    y_px = cy_px - focal_px * (Y - camera_height_m) / distance_m
    return HandTrial(ts, Y, y_px, list(heights_m), apex_t, flights, Y0, focal_px, distance_m)


def as_trajectory(trial: HandTrial, valid=None) -> Trajectory:
    y = trial.y_px.copy()
    if valid is not None:
        y = np.where(valid, y, np.nan)
    return Trajectory(
        t_s=trial.t_s, x_px=np.full_like(y, 540.0), y_px=y, valid=valid, source="hand-trial"
    )
