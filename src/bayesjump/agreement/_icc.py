"""Intraclass correlations of Shrout & Fleiss (1979) from the two-way ANOVA."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from bayesjump.errors import InputError


@dataclass(frozen=True)
class ICCResult:
    """Single-measure ICCs with their confidence intervals and the ANOVA mean squares.

    ``bms`` between targets, ``wms`` within targets, ``jms`` between judges (methods),
    ``ems`` residual; ``n`` targets, ``k`` judges.
    """

    n: int
    k: int
    bms: float
    wms: float
    jms: float
    ems: float
    icc1_1: float
    icc2_1: float
    icc3_1: float
    icc1_1_ci: tuple[float, float]
    icc2_1_ci: tuple[float, float]
    icc3_1_ci: tuple[float, float]
    ci_level: float


def _ratio_ci(f0, df1, df2, k, alpha):
    fl = f0 / stats.f.ppf(1 - alpha / 2, df1, df2)
    fu = f0 * stats.f.ppf(1 - alpha / 2, df2, df1)
    return float((fl - 1) / (fl + k - 1)), float((fu - 1) / (fu + k - 1))


def icc(ratings, *, ci_level: float = 0.95) -> ICCResult:
    """ICC(1,1), ICC(2,1) and ICC(3,1) of an ``n targets x k judges`` matrix.

    Parameters
    ----------
    ratings
        Complete 2-D array, one row per target (jump), one column per judge (method).
    ci_level
        Level of the F-based confidence intervals.

    Notes
    -----
    With the two-way ANOVA mean squares BMS (targets), JMS (judges), EMS (residual)
    and WMS (within targets, pooling JMS and EMS)::

        ICC(1,1) = (BMS - WMS) / (BMS + (k - 1) WMS)
        ICC(2,1) = (BMS - EMS) / (BMS + (k - 1) EMS + k (JMS - EMS) / n)
        ICC(3,1) = (BMS - EMS) / (BMS + (k - 1) EMS)

    ICC(3,1) is "consistency" (two-way mixed, fixed judges), ICC(2,1) "absolute
    agreement" (two-way random). The ICC(1,1) and ICC(3,1) intervals use the exact F
    ratios; ICC(2,1) uses Satterthwaite's approximate degrees of freedom (McGraw &
    Wong 1996, Table 7), as R's ``psych::ICC`` does.

    References
    ----------
    Shrout PE, Fleiss JL (1979). Intraclass correlations: uses in assessing rater
    reliability. Psychol Bull 86:420-428.
    McGraw KO, Wong SP (1996). Forming inferences about some intraclass correlation
    coefficients. Psychol Methods 1:30-46.
    """
    x = np.asarray(ratings, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 2:
        msg = f"ICC needs a targets x judges matrix with at least 2 of each, got shape {x.shape}"
        raise InputError(msg)
    if not np.all(np.isfinite(x)):
        msg = "ICC needs complete ratings; drop targets with missing values first"
        raise InputError(msg)
    n, k = x.shape
    grand = x.mean()
    ss_total = float(np.sum((x - grand) ** 2))
    ss_b = float(k * np.sum((x.mean(axis=1) - grand) ** 2))
    ss_j = float(n * np.sum((x.mean(axis=0) - grand) ** 2))
    ss_e = ss_total - ss_b - ss_j
    bms = ss_b / (n - 1)
    jms = ss_j / (k - 1)
    ems = ss_e / ((n - 1) * (k - 1))
    wms = (ss_j + ss_e) / (n * (k - 1))
    alpha = 1 - ci_level

    icc1 = (bms - wms) / (bms + (k - 1) * wms)
    icc2 = (bms - ems) / (bms + (k - 1) * ems + k * (jms - ems) / n)
    icc3 = (bms - ems) / (bms + (k - 1) * ems)

    with np.errstate(divide="ignore", invalid="ignore"):
        ci1 = _ratio_ci(bms / wms, n - 1, n * (k - 1), k, alpha)
        ci3 = _ratio_ci(bms / ems, n - 1, (n - 1) * (k - 1), k, alpha)
        fj = jms / ems
        num = (k - 1) * (n - 1) * (k * icc2 * fj + n * (1 + (k - 1) * icc2) - k * icc2) ** 2
        den = (n - 1) * k**2 * icc2**2 * fj**2 + (n * (1 + (k - 1) * icc2) - k * icc2) ** 2
        v = num / den
        f_star = stats.f.ppf(1 - alpha / 2, n - 1, v)
        f_2star = stats.f.ppf(1 - alpha / 2, v, n - 1)
        lo = n * (bms - f_star * ems) / (f_star * (k * jms + (k * n - k - n) * ems) + n * bms)
        hi = n * (f_2star * bms - ems) / (k * jms + (k * n - k - n) * ems + n * f_2star * bms)
    return ICCResult(
        n=n,
        k=k,
        bms=bms,
        wms=wms,
        jms=jms,
        ems=ems,
        icc1_1=float(icc1),
        icc2_1=float(icc2),
        icc3_1=float(icc3),
        icc1_1_ci=ci1,
        icc2_1_ci=(float(lo), float(hi)),
        icc3_1_ci=ci3,
        ci_level=ci_level,
    )


def icc_two_methods(a, b, *, ci_level: float = 0.95) -> ICCResult:
    """ICCs of two methods measuring the same targets (each jump is one target)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        msg = f"methods a and b need the same number of values (got {a.shape} and {b.shape})"
        raise InputError(msg)
    return icc(np.column_stack([a, b]), ci_level=ci_level)
