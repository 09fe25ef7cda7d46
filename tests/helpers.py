"""Hand-built test problems with known truth (independent of the code under test).

One core, written out from first principles, serves every synthetic jump in the tests:

- :class:`Flight`: a jump's free fall, an exact ballistic parabola about its apex, and
  its take-off and landing where the CoM crosses the take-off height (standing plus the
  extended feet's offset);
- :func:`pinhole_row_px` and :func:`pinhole_size_px`: a pinhole camera pitched up by
  ``a``, in which a point at height ``Y`` (relative to the camera) and horizontal
  distance ``Z`` lies on row ``cy - f tan(atan(Y / Z) - a)`` and a marker of side ``s``
  measures ``f s / (Y sin a + Z cos a)`` pixels (upright, ``a = 0``: ``cy - f Y / Z``,
  for which paper 000's method is exact).

Two levels are built on it: :func:`hand_trial` here, a whole trial's trajectory (cubic
Hermite pieces for the countermovement, push-off and landing, so position and velocity
are continuous, around each :class:`Flight`), and ``tests/bayes/synth.py``'s
``make_study``, the model's inputs (standing and flight frames) of a small study.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bayesjump.trajectory import Trajectory

G = 9.81


@dataclass(frozen=True)
class Flight:
    """A jump's free fall: the CoM at ``standing_Y_m + height_m`` at ``apex_t_s``.

    The feet leave the ground (and touch it again) where the CoM is ``takeoff_offset_m``
    above standing, so the flight lasts ``2 sqrt(2 (height - offset) / g)``.
    """

    apex_t_s: float
    standing_Y_m: float
    height_m: float
    takeoff_offset_m: float = 0.03
    g: float = G

    @classmethod
    def taking_off(cls, t_s, standing_Y_m, height_m, takeoff_offset_m=0.03, g=G) -> Flight:
        """The flight whose feet leave the ground at ``t_s``."""
        half = cls(0.0, standing_Y_m, height_m, takeoff_offset_m, g).half_s
        return cls(t_s + half, standing_Y_m, height_m, takeoff_offset_m, g)

    @property
    def half_s(self) -> float:
        """Take-off to apex (= apex to landing), seconds."""
        return math.sqrt(2 * (self.height_m - self.takeoff_offset_m) / self.g)

    @property
    def takeoff_t_s(self) -> float:
        return self.apex_t_s - self.half_s

    @property
    def landing_t_s(self) -> float:
        return self.apex_t_s + self.half_s

    @property
    def takeoff_Y_m(self) -> float:
        return self.standing_Y_m + self.takeoff_offset_m

    @property
    def takeoff_speed_m_s(self) -> float:
        """Upward speed at take-off, ``sqrt(2 g (height - offset))``."""
        return math.sqrt(2 * self.g * (self.height_m - self.takeoff_offset_m))

    def Y_m(self, t_s):
        """The CoM's height at ``t_s`` on the parabola (world Y up, metres)."""
        return self.standing_Y_m + self.height_m - self.g / 2 * (t_s - self.apex_t_s) ** 2


def pinhole_row_px(Y_m, Z_m, *, focal_px, cy_px, pitch_deg=0.0):
    """Row of a point ``Y_m`` above the camera at horizontal distance ``Z_m``."""
    a = math.radians(pitch_deg)
    return cy_px - focal_px * np.tan(np.arctan(Y_m / Z_m) - a)


def pinhole_size_px(Y_m, Z_m, *, side_m, focal_px, pitch_deg=0.0):
    """Apparent size of a marker of side ``side_m`` at that point (its depth ``Y sin a +
    Z cos a`` along the optical axis)."""
    a = math.radians(pitch_deg)
    return focal_px * side_m / (Y_m * math.sin(a) + Z_m * math.cos(a))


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
        t_bot, t_to = t + 0.35, t + 0.65
        fl = Flight.taking_off(t_to, Y0, H, takeoff_offset_m, g)
        Yto, v0 = fl.takeoff_Y_m, fl.takeoff_speed_m_s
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
        t_land = fl.landing_t_s
        pieces.append((t_to, t_land, fl.Y_m))
        apex_t.append(fl.apex_t_s)
        flights.append(2 * fl.half_s)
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
    y_px = pinhole_row_px(Y - camera_height_m, distance_m, focal_px=focal_px, cy_px=cy_px)
    return HandTrial(ts, Y, y_px, list(heights_m), apex_t, flights, Y0, focal_px, distance_m)


def as_trajectory(trial: HandTrial, valid=None) -> Trajectory:
    y = trial.y_px.copy()
    if valid is not None:
        y = np.where(valid, y, np.nan)
    return Trajectory(
        t_s=trial.t_s, x_px=np.full_like(y, 540.0), y_px=y, valid=valid, source="hand-trial"
    )


def window_parabola(t_s, y_m, threshold_m, i_apex, *, g):
    """Paper 000's free-fall window by hand: the frames around ``i_apex`` higher than
    ``threshold_m``, and a parabola over them. Returns ``(first, last)`` frame indices,
    the apparent-g deficit ``1 - g_eff / g`` and the top frame's height above the
    parabola's vertex."""
    lo, hi = i_apex, i_apex
    while y_m[lo - 1] > threshold_m:
        lo -= 1
    while y_m[hi + 1] > threshold_m:
        hi += 1
    c = np.polyfit(t_s[lo : hi + 1], y_m[lo : hi + 1], 2)
    vertex = c[2] - c[1] ** 2 / (4 * c[0])
    return (lo, hi), 1 + 2 * c[0] / g, float(np.max(y_m[lo : hi + 1])) - vertex
