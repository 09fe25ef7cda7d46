"""The body term: how a tracked point departs from the centre of mass's parabola.

During the flight the centre of mass (CoM) follows an exact parabola with the local g.
A tracked point on the body (a sacrum marker, the hip-centre midpoint a pose model
reports, the face) does not: pelvis rotation, trunk and arm motion and soft tissue move
it relative to the CoM. Its departure :math:`\\delta(t)` = point − CoM parabola (up to a
constant and a linear trend, which the fitted parabola absorbs) has two parts that matter
differently:

- a **curvature** part, :math:`\\delta(\\tau) = \\varepsilon\\, g \\tau^2 / 2` about the
  apex: the point's apparent g in flight is :math:`g (1 - \\varepsilon)`. Calibrating
  the scale with g on such a point reads every height :math:`1/(1-\\varepsilon)` too
  large, so :math:`\\varepsilon` (not identified by the video itself: only its prior
  says how large it is) is the part that biases heights and must widen their intervals;
- a **wave**: the rest, smooth and orthogonal to a parabola over the flight (a few mm,
  about a fifth of the flight time long), which the model's smooth tracking-noise term
  absorbs and the simulator draws as a Gaussian process in normalised flight time.

The priors are learned from real motion capture (``experiments/body/learn.py``) and
stored as data, one file per tracked point, in ``models/body/POINT.toml``.

Layering: base layer (NumPy, tomllib); read by ``simulate`` and ``bayes``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from bayesjump.errors import ConfigError, InputError

__all__ = [
    "POINTS",
    "BodyPrior",
    "FlightFit",
    "body_dir",
    "body_term",
    "fit_flight",
    "load_body_prior",
]

POINTS = ("sacrum", "hip_centre", "face", "pose")
"""Tracked points with a learned (or, for the face and the pose pelvis, a derived) body prior."""


@dataclass(frozen=True)
class BodyPrior:
    """The body term's prior for one tracked point (``models/body/POINT.toml``).

    Attributes
    ----------
    point
        ``sacrum``, ``hip_centre`` or ``face``.
    curvature_mean, curvature_subject_sd, curvature_jump_sd
        The apparent-g deficit :math:`\\varepsilon` (fraction of g): its mean over
        people, the SD of people's means about it, and the SD of jumps about their
        person's mean.
    wave_sd_m, wave_length_rel, wave_rms_m
        Matérn-3/2 amplitude (m) and length scale (in flight times) of the rest, and
        its RMS once the flight's parabola is projected out of a draw.
    wave_jump_rms_m
        RMS of a jump's wave about its person's mean wave: the wave repeats from jump to
        jump within a person, so this is smaller than ``wave_rms_m`` (equal to it, the
        default when a file does not give it: every jump's wave independent).
    takeoff_offset_mean_m, takeoff_offset_sd_m
        The point's height above standing at take-off (feet leaving the ground).
    apex_mean_m, apex_subject_sd_m, apex_jump_sd_m
        The point's highest position above the vertex of the free-fall window's parabola
        (m): its mean over people, the SD of people's means, the SD of jumps about their
        person's (0 in a file without an ``[apex]`` table: the point's apex is the
        parabola's).
    source
        Where the numbers come from.
    """

    point: str
    curvature_mean: float
    curvature_subject_sd: float
    curvature_jump_sd: float
    wave_sd_m: float
    wave_length_rel: float
    wave_rms_m: float
    takeoff_offset_mean_m: float
    takeoff_offset_sd_m: float
    source: str = ""
    wave_jump_rms_m: float | None = None
    apex_mean_m: float = 0.0
    apex_subject_sd_m: float = 0.0
    apex_jump_sd_m: float = 0.0

    def __post_init__(self) -> None:
        if self.wave_jump_rms_m is None:
            object.__setattr__(self, "wave_jump_rms_m", self.wave_rms_m)

    def takeoff_lognormal(self) -> tuple[float, float]:
        """(loc, scale) of the lognormal with the take-off height's mean and SD."""
        s2 = math.log1p((self.takeoff_offset_sd_m / self.takeoff_offset_mean_m) ** 2)
        return math.log(self.takeoff_offset_mean_m) - 0.5 * s2, math.sqrt(s2)

    @property
    def curvature_sd(self) -> float:
        """SD of one jump's :math:`\\varepsilon` about the population mean."""
        return math.hypot(self.curvature_subject_sd, self.curvature_jump_sd)


def body_dir() -> Path:
    """Folder of the body priors: the repository's ``models/body`` in a checkout, else
    the copy shipped in the wheel (``bayesjump/_models/body``)."""
    repo = Path(__file__).resolve().parents[2] / "models" / "body"
    if repo.is_dir():
        return repo
    return Path(str(resources.files("bayesjump") / "_models" / "body"))


def body_term(value: str | Path) -> str:
    """The body term ``value`` names, checked before any work is done on it.

    ``"none"`` (no term: the tracked point is the centre of mass), a tracked point with
    a shipped prior (:data:`POINTS`), or the path of a body prior file (``*.toml``, the
    form of ``models/body``), which must exist.

    Raises
    ------
    ConfigError
        Anything else; the one-line message lists what is allowed.
    InputError
        A ``.toml`` path with no file there.
    """
    text = str(value)
    if text == "none" or text in POINTS:
        return text
    if text.endswith(".toml"):
        if not Path(text).is_file():
            raise InputError("no body prior file there", path=text)
        return text
    known = ", ".join(POINTS)
    msg = f"body must be none, one of {known} or a body prior file (.toml), not {text!r}"
    raise ConfigError(msg)


def load_body_prior(point: str | Path) -> BodyPrior:
    """The body prior of a tracked point, by name (``sacrum``...) or by path.

    Raises
    ------
    InputError
        Unknown point, or a file without the expected tables.
    """
    p = Path(point)
    path = p if p.suffix == ".toml" else body_dir() / f"{point}.toml"
    if not path.is_file():
        known = ", ".join(POINTS)
        raise InputError(f"no body prior for {point!r} (known: {known})", path=path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
        c, w, t = raw["curvature"], raw["wave"], raw["takeoff"]
        return BodyPrior(
            point=str(raw["point"]),
            curvature_mean=float(c["mean"]),
            curvature_subject_sd=float(c["subject_sd"]),
            curvature_jump_sd=float(c["jump_sd"]),
            wave_sd_m=float(w["sd_m"]),
            wave_length_rel=float(w["length_rel"]),
            wave_rms_m=float(w["rms_m"]),
            takeoff_offset_mean_m=float(t["offset_mean_m"]),
            takeoff_offset_sd_m=float(t["offset_sd_m"]),
            source=str(raw.get("source", "")),
            wave_jump_rms_m=float(w["jump_rms_m"]) if "jump_rms_m" in w else None,
            **_apex(raw.get("apex", {})),
        )
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"not a body prior file ({exc})", path=path) from exc


def _apex(table) -> dict[str, float]:
    keys = ("mean_m", "subject_sd_m", "jump_sd_m")
    return {f"apex_{k}": float(table[k]) for k in keys if k in table}


@dataclass(frozen=True)
class FlightFit:
    """A point's height over one flight, fitted as a parabola with free and with known g.

    ``g_eff`` is the free fit's apparent g, ``curvature = 1 - g_eff / g``; ``wave_m`` the
    free fit's residual at the samples ``t_s`` (``s``: normalised flight time, 0 at
    take-off, 1 at landing); ``rms_known_g_m`` the residual RMS with g known.
    """

    t_s: np.ndarray
    s: np.ndarray
    g_eff: float
    curvature: float
    wave_m: np.ndarray
    rms_known_g_m: float


def fit_flight(t_s, y_m, t_takeoff_s: float, t_landing_s: float, *, g: float) -> FlightFit:
    """Fit a tracked point's height between take-off and landing (e.g. from force plates).

    Parameters
    ----------
    t_s, y_m
        Times and the point's height (world Y up, metres).
    t_takeoff_s, t_landing_s
        The flight (the feet off the ground), e.g. :func:`bayesjump.reference.analyze_force`.
    g
        The local gravitational acceleration (m/s^2).
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_m, float)
    sel = (t >= t_takeoff_s) & (t <= t_landing_s) & np.isfinite(y)
    if sel.sum() < 8:
        raise InputError("fewer than 8 samples in the flight: cannot fit its parabola")
    T = t_landing_s - t_takeoff_s
    tau = t[sel] - (t_takeoff_s + 0.5 * T)
    X = np.stack([np.ones_like(tau), tau, tau**2], axis=1)
    beta, *_ = np.linalg.lstsq(X, y[sel], rcond=None)
    g_eff = -2.0 * float(beta[2])
    lin = X[:, :2]
    b2, *_ = np.linalg.lstsq(lin, y[sel] + 0.5 * g * tau**2, rcond=None)
    r_known = y[sel] + 0.5 * g * tau**2 - lin @ b2
    return FlightFit(
        t_s=t[sel],
        s=(t[sel] - t_takeoff_s) / T,
        g_eff=g_eff,
        curvature=1.0 - g_eff / g,
        wave_m=y[sel] - X @ beta,
        rms_known_g_m=float(np.sqrt(np.mean(r_known**2))),
    )
