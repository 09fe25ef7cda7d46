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

__all__ = [
    "DEFAULT_ALTITUDE_M",
    "DEFAULT_LATITUDE_DEG",
    "FREE_AIR_GRADIENT",
    "G_EQUATOR",
    "G_RANGE",
    "G_STANDARD",
    "gravity",
    "gravity_with_source",
    "resolve_gravity",
    "trial_gravity",
]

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
        g in m s⁻² (9.780327 at the equator, 9.832186 at the poles, 9.81231 at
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


DEFAULT_LATITUDE_DEG = 52.0
"""Latitude of paper 000's site, used when none is given."""

DEFAULT_ALTITUDE_M = 55.0
"""Altitude of paper 000's site, used when none is given."""

G_RANGE = (9.7, 9.9)
"""Plausible g on Earth's surface [m s⁻²]; an explicit value outside is a typo."""


def _explicit_g(g: object, *, what: str) -> float:
    try:
        gv = float(g)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what} {g!r} is not a number") from None
    if not math.isfinite(gv) or not G_RANGE[0] <= gv <= G_RANGE[1]:
        raise InputError(
            f"{what} must be between {G_RANGE[0]} and {G_RANGE[1]} m/s^2 on Earth's surface, "
            f"got {g!r}"
        )
    return gv


def gravity_with_source(
    g: float | None = None,
    latitude_deg: float | None = None,
    altitude_m: float | None = None,
    *,
    header_g: str | float | None = None,
) -> tuple[float, str]:
    """g from what the user gave, and where it came from in words.

    The one rule every command follows:

    1. an explicit ``g`` (it cannot be combined with a latitude or altitude);
    2. else a latitude and/or an altitude: a missing one takes the default site's
       value (:data:`DEFAULT_LATITUDE_DEG`, :data:`DEFAULT_ALTITUDE_M`);
    3. else the g recorded in the file's header (``header_g``; the simulator writes
       it), when it is a plausible number;
    4. else paper 000's site, 52° N and 55 m.

    Raises
    ------
    InputError
        ``g`` together with a latitude or altitude, or a value out of range.
    """
    if g is not None:
        if latitude_deg is not None or altitude_m is not None:
            raise InputError("give either --g or --latitude/--altitude, not both")
        return _explicit_g(g, what="g"), "given"
    if latitude_deg is not None or altitude_m is not None:
        lat = DEFAULT_LATITUDE_DEG if latitude_deg is None else latitude_deg
        alt = DEFAULT_ALTITUDE_M if altitude_m is None else altitude_m
        return gravity(lat, alt), f"{float(lat):g}° latitude, {float(alt):g} m"
    if header_g is not None:
        try:
            return _explicit_g(header_g, what="header g"), "from the file's header"
        except InputError:
            pass  # an unusable header value falls back to the default site
    return (
        gravity(DEFAULT_LATITUDE_DEG, DEFAULT_ALTITUDE_M),
        f"default site, {DEFAULT_LATITUDE_DEG:g}° N, {DEFAULT_ALTITUDE_M:g} m",
    )


def resolve_gravity(
    g: float | None = None,
    latitude_deg: float | None = None,
    altitude_m: float | None = None,
    *,
    header_g: str | float | None = None,
) -> float:
    """g by the rule of :func:`gravity_with_source` (without the words)."""
    return gravity_with_source(g, latitude_deg, altitude_m, header_g=header_g)[0]


def trial_gravity(
    g: float | None = None,
    latitude_deg: float | None = None,
    altitude_m: float | None = None,
    *,
    header_g: str | float | None = None,
    row: object | None = None,
) -> tuple[float, str]:
    """g of one recording, and where it came from in words.

    A manifest ``row`` that gives its own site (attributes ``latitude_deg`` /
    ``altitude_m``, or ``g``) wins for that trial; then the user's ``g`` / site; then
    the file header's g; then the default site (:func:`gravity_with_source`).
    """
    if row is not None:
        rg = getattr(row, "g", None)
        rlat = getattr(row, "latitude_deg", None)
        ralt = getattr(row, "altitude_m", None)
        if rg is not None or rlat is not None or ralt is not None:
            value, where = gravity_with_source(rg, rlat, ralt)
            return value, f"manifest, {where}"
    return gravity_with_source(g, latitude_deg, altitude_m, header_g=header_g)
