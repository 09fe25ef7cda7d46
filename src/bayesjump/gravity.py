"""Local gravitational acceleration (NumPy only).

Notes
-----
International Gravity Formula 1980 (GRS80 normal gravity, closed form of Somigliana),
as published by Moritz (2000), with the series truncated as in the usual textbook form:

    g(φ) = 9.780327 (1 + 0.0053024 sin²φ − 0.0000058 sin²2φ)   [m s⁻²]

and the free-air correction for altitude h above sea level,

    g(φ, h) = g(φ) − 3.086e-6 h.

References
----------
H. Moritz, "Geodetic reference system 1980", Journal of Geodesy 74 (2000) 128–133.
"""

from __future__ import annotations

import math

from bayesjump.errors import InputError

G_EQUATOR = 9.780327
"""Normal gravity at the equator in GRS80 [m s⁻²]."""

FREE_AIR_GRADIENT = 3.086e-6
"""Free-air gradient of gravity [s⁻² per metre of altitude]."""

G_STANDARD = 9.80665
"""Standard gravity (CGPM 1901), used only when the user asks for it."""


def gravity(latitude_deg: float, altitude_m: float = 0.0) -> float:
    """Gravitational acceleration at a latitude and altitude, in m s⁻².

    Parameters
    ----------
    latitude_deg
        Geodetic latitude in degrees, −90..90 (south negative; the formula is symmetric).
    altitude_m
        Height above sea level in metres.

    Returns
    -------
    float
        g in m s⁻² (9.780327 at the equator, 9.832186 at the poles, about 9.8125 at
        52° N and 55 m, where paper 000 was recorded).
    """
    lat = float(latitude_deg)
    alt = float(altitude_m)
    if not math.isfinite(lat) or not -90.0 <= lat <= 90.0:
        raise InputError(f"latitude must be between -90 and 90 degrees, got {latitude_deg!r}")
    if not math.isfinite(alt) or not -500.0 <= alt <= 9000.0:
        raise InputError(f"altitude must be between -500 and 9000 m, got {altitude_m!r}")
    phi = math.radians(lat)
    s2 = math.sin(phi) ** 2
    s22 = math.sin(2.0 * phi) ** 2
    return G_EQUATOR * (1.0 + 0.0053024 * s2 - 0.0000058 * s22) - FREE_AIR_GRADIENT * alt


def resolve_gravity(
    g: float | None = None, latitude_deg: float | None = None, altitude_m: float | None = None
) -> float:
    """g from the user's options: an explicit value wins, else latitude/altitude.

    With neither, paper 000's site (52° N, 55 m) is used.
    """
    if g is not None:
        if latitude_deg is not None:
            raise InputError("give either --g or --latitude/--altitude, not both")
        gv = float(g)
        if not math.isfinite(gv) or not 9.7 <= gv <= 9.9:
            raise InputError(f"g must be between 9.7 and 9.9 m/s^2 on Earth's surface, got {g!r}")
        return gv
    return gravity(52.0 if latitude_deg is None else latitude_deg, altitude_m or 0.0)
