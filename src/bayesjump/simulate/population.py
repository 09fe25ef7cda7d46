"""Random persons and jump heights (NumPy, explicit ``rng``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bayesjump.errors import ConfigError

__all__ = ["PopulationConfig", "sample_jump_heights", "sample_persons"]


@dataclass(frozen=True)
class PopulationConfig:
    """Distributions persons and jump heights are drawn from.

    Attributes
    ----------
    stature_mean_m, stature_sd_m
        Body height of men and women (pairs: male, female). Defaults 1.78 +- 0.07 m and
        1.65 +- 0.07 m: young European adults in NCD-RisC (2016), whose per-country means
        for people born in 1996 lie around 1.76-1.83 m (men) and 1.63-1.70 m (women);
        the within-country SD of adult stature is about 7 cm (Visscher 2008).
    female_fraction
        Share of women (0.5).
    com_fraction
        Standing centre-of-mass height as a fraction of stature: 0.55 (Winter 2009,
        table 4.1 segment data give the whole-body CoM at about 55-57 % of stature;
        Dempster 1955).
    com_fraction_sd
        Between-person spread of that fraction (0.01).
    jump_kind
        ``"squat"`` or ``"cmj"``: which height distribution jumps are drawn from.
    squat_mean_m, squat_sd_m
        Squat-jump height, 0.30 +- 0.06 m: a round summary of recreationally active
        adults (Markovic et al. 2004, physically active men, SJ ~0.38 m; mixed-sex
        samples lie near 0.25-0.32 m, e.g. Bosco et al. 1983). Paper 001 drew from the
        squat-jump distribution of its ref. [6], which it does not state numerically.
    cmj_mean_m, cmj_sd_m
        Countermovement-jump height, 0.34 +- 0.07 m (CMJ is ~10 % above SJ, Bobbert et
        al. 1996; Markovic et al. 2004).
    height_min_m, height_max_m
        Truncation of the jump-height distribution (0.10 - 0.60 m).

    References
    ----------
    NCD Risk Factor Collaboration, "A century of trends in adult human height", eLife 5,
    e13410, 2016. P. M. Visscher, "Sizing up human height variation", Nature Genetics 40,
    489-490, 2008. D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th
    ed., Wiley, 2009. W. T. Dempster, "Space requirements of the seated operator", WADC
    TR 55-159, 1955. G. Markovic et al., "Reliability and factorial validity of squat and
    countermovement jump tests", J. Strength Cond. Res. 18 (3), 551-555, 2004.
    C. Bosco, P. Luhtanen, P. V. Komi, "A simple method for measurement of mechanical
    power in jumping", Eur. J. Appl. Physiol. 50, 273-282, 1983. M. F. Bobbert et al.,
    "Why is countermovement jump height greater than squat jump height?", Med. Sci.
    Sports Exerc. 28 (11), 1402-1412, 1996.
    """

    stature_mean_m: tuple[float, float] = (1.78, 1.65)
    stature_sd_m: tuple[float, float] = (0.07, 0.07)
    female_fraction: float = 0.5
    com_fraction: float = 0.55
    com_fraction_sd: float = 0.01
    jump_kind: str = "squat"
    squat_mean_m: float = 0.30
    squat_sd_m: float = 0.06
    cmj_mean_m: float = 0.34
    cmj_sd_m: float = 0.07
    height_min_m: float = 0.10
    height_max_m: float = 0.60


def sample_persons(n: int, *, rng: np.random.Generator, config: PopulationConfig | None = None):
    """Draw ``n`` persons.

    Returns
    -------
    dict of numpy.ndarray
        ``female`` (bool), ``stature_m`` and ``com_height_m`` (standing CoM height above
        the floor), each of shape ``(n,)``.
    """
    cfg = config or PopulationConfig()
    female = rng.random(n) < cfg.female_fraction
    mean = np.where(female, cfg.stature_mean_m[1], cfg.stature_mean_m[0])
    sd = np.where(female, cfg.stature_sd_m[1], cfg.stature_sd_m[0])
    stature = mean + sd * rng.standard_normal(n)
    frac = cfg.com_fraction + cfg.com_fraction_sd * rng.standard_normal(n)
    return {"female": female, "stature_m": stature, "com_height_m": frac * stature}


def sample_jump_heights(
    n: int, *, rng: np.random.Generator, config: PopulationConfig | None = None
) -> np.ndarray:
    """Draw ``n`` jump heights in metres (truncated normal, by rejection)."""
    cfg = config or PopulationConfig()
    if cfg.jump_kind == "squat":
        mu, sd = cfg.squat_mean_m, cfg.squat_sd_m
    elif cfg.jump_kind == "cmj":
        mu, sd = cfg.cmj_mean_m, cfg.cmj_sd_m
    else:
        raise ConfigError(f"jump_kind must be 'squat' or 'cmj', got {cfg.jump_kind!r}")
    out = mu + sd * rng.standard_normal(n)
    bad = (out < cfg.height_min_m) | (out > cfg.height_max_m)
    while np.any(bad):
        out[bad] = mu + sd * rng.standard_normal(int(bad.sum()))
        bad = (out < cfg.height_min_m) | (out > cfg.height_max_m)
    return out
