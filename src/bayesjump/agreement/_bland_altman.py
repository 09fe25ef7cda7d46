"""Bland–Altman limits of agreement, their confidence intervals, proportional bias."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np
from scipy import stats

from bayesjump.errors import InputError


@dataclass(frozen=True)
class BlandAltman:
    """Bland–Altman summary of the differences ``a - b``.

    All quantities are in the units of the measurements. Interval fields are
    ``(low, high)`` tuples at ``ci_level``.
    """

    n: int
    level: float
    ci_level: float
    ci_method: str
    bias: float
    sd: float
    loa_low: float
    loa_high: float
    bias_ci: tuple[float, float]
    loa_low_ci: tuple[float, float]
    loa_high_ci: tuple[float, float]
    #: proportional bias: least-squares line ``d = intercept + slope * (a + b) / 2``
    prop_intercept: float
    prop_slope: float
    prop_slope_ci: tuple[float, float]
    prop_p: float
    #: with a subject column: number of subjects and the limits of Bland & Altman (2007)
    #: whose SD adds the between-subject variance of the differences (NaN without)
    n_subjects: int = 0
    sd_within: float = float("nan")
    sd_between: float = float("nan")
    sd_total: float = float("nan")
    loa_low_repeated: float = float("nan")
    loa_high_repeated: float = float("nan")

    def to_dict(self) -> dict:
        """Plain JSON-able dict (tuples become lists, NaN becomes None)."""
        out = {}
        for key, value in asdict(self).items():
            if isinstance(value, tuple):
                value = [None if not np.isfinite(v) else float(v) for v in value]
            elif isinstance(value, float) and not np.isfinite(value):
                value = None
            out[key] = value
        return out


def _loa_ci(mean, sd, n, z, alpha, method):
    """Confidence intervals of ``mean - z sd`` and ``mean + z sd``."""
    if method == "exact":
        # sqrt(n) (dbar - theta) / s is noncentral t(n-1, -z sqrt(n)) for theta = mu + z sigma
        nc = z * np.sqrt(n)
        q_lo, q_hi = stats.nct.ppf([alpha / 2, 1 - alpha / 2], n - 1, nc)
        hi_ci = (mean + sd * q_lo / np.sqrt(n), mean + sd * q_hi / np.sqrt(n))
        lo_ci = (mean - sd * q_hi / np.sqrt(n), mean - sd * q_lo / np.sqrt(n))
    else:
        se = sd * np.sqrt(1.0 / n + z**2 / (2.0 * (n - 1)))
        t = stats.t.ppf(1 - alpha / 2, n - 1)
        lo, hi = mean - z * sd, mean + z * sd
        lo_ci, hi_ci = (lo - t * se, lo + t * se), (hi - t * se, hi + t * se)
    return tuple(map(float, lo_ci)), tuple(map(float, hi_ci))


def _repeated_sd(d, subject):
    """Within, between and total SD of the differences (Bland & Altman 2007, §3)."""
    labels, inv = np.unique(subject, return_inverse=True)
    m, n_total = len(labels), len(d)
    counts = np.bincount(inv)
    means = np.bincount(inv, weights=d) / counts
    ss_w = float(np.sum((d - means[inv]) ** 2))
    ss_b = float(np.sum(counts * (means - d.mean()) ** 2))
    if m < 2 or n_total - m < 1:
        return m, float("nan"), float("nan"), float("nan")
    ms_w = ss_w / (n_total - m)
    ms_b = ss_b / (m - 1)
    divisor = (n_total**2 - np.sum(counts**2)) / ((m - 1) * n_total)
    var_b = max((ms_b - ms_w) / divisor, 0.0)
    return m, float(np.sqrt(ms_w)), float(np.sqrt(var_b)), float(np.sqrt(var_b + ms_w))


def bland_altman(
    a,
    b,
    *,
    subject=None,
    level: float = 0.95,
    ci_level: float = 0.95,
    ci_method: Literal["exact", "approximate"] = "exact",
) -> BlandAltman:
    """Bias and limits of agreement of method ``a`` against method ``b``.

    Parameters
    ----------
    a, b
        Paired measurements (same length, finite).
    subject
        Optional subject label per pair. Adds the limits of Bland & Altman (2007) for
        repeated measurements per subject, whose SD includes the between-subject spread.
    level
        Coverage of the limits of agreement (0.95: ``bias +- 1.96 sd``).
    ci_level
        Confidence level of the intervals of bias and limits.
    ci_method
        ``"exact"``: the limits' CIs from the noncentral t distribution (exact under
        normal differences; Carkeet 2015). ``"approximate"``: Bland & Altman (1999)
        ``SE = sd * sqrt(1/n + z^2 / (2 (n - 1)))`` with a t quantile.

    Returns
    -------
    BlandAltman

    Notes
    -----
    With ``d_i = a_i - b_i``, ``bias = mean(d)``, ``sd = std(d, ddof=1)`` and
    ``LoA = bias -+ z sd`` with ``z = Phi^{-1}((1 + level) / 2)``. The bias CI is
    ``bias +- t_{n-1} sd / sqrt(n)``. Proportional bias is the OLS slope of ``d`` on
    ``(a + b) / 2`` with its t-based CI and p-value (Bland & Altman 1999, §3.2).

    References
    ----------
    Bland JM, Altman DG (1999). Measuring agreement in method comparison studies.
    Stat Methods Med Res 8:135-160.
    Bland JM, Altman DG (2007). Agreement between methods of measurement with multiple
    observations per individual. J Biopharm Stat 17:571-582.
    Carkeet A (2015). Exact parametric confidence intervals for Bland-Altman limits of
    agreement. Optom Vis Sci 92:e71-e80.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        msg = f"methods a and b need the same number of values (got {a.shape} and {b.shape})"
        raise InputError(msg)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        msg = "measurements contain NaN or inf; drop incomplete pairs first"
        raise InputError(msg)
    n = a.size
    if n < 3:
        msg = f"Bland-Altman needs at least 3 pairs, got {n}"
        raise InputError(msg)
    if ci_method not in ("exact", "approximate"):
        msg = f"ci_method must be 'exact' or 'approximate', not {ci_method!r}"
        raise InputError(msg)
    d = a - b
    mean_ab = (a + b) / 2
    bias = float(d.mean())
    sd = float(d.std(ddof=1))
    z = float(stats.norm.ppf((1 + level) / 2))
    alpha = 1 - ci_level
    t = float(stats.t.ppf(1 - alpha / 2, n - 1))
    bias_ci = (bias - t * sd / np.sqrt(n), bias + t * sd / np.sqrt(n))
    lo_ci, hi_ci = _loa_ci(bias, sd, n, z, alpha, ci_method)

    if np.ptp(mean_ab) > 0:
        reg = stats.linregress(mean_ab, d)
        t_reg = float(stats.t.ppf(1 - alpha / 2, n - 2))
        slope_ci = (reg.slope - t_reg * reg.stderr, reg.slope + t_reg * reg.stderr)
        prop = (float(reg.intercept), float(reg.slope), tuple(map(float, slope_ci)))
        prop_p = float(reg.pvalue)
    else:
        prop = (bias, float("nan"), (float("nan"), float("nan")))
        prop_p = float("nan")

    extra = {}
    if subject is not None:
        subject = np.asarray(subject)
        if subject.shape != d.shape:
            msg = "subject labels need one value per pair"
            raise InputError(msg)
        m, sw, sb, st = _repeated_sd(d, subject)
        extra = {
            "n_subjects": m,
            "sd_within": sw,
            "sd_between": sb,
            "sd_total": st,
            "loa_low_repeated": bias - z * st,
            "loa_high_repeated": bias + z * st,
        }

    return BlandAltman(
        n=n,
        level=level,
        ci_level=ci_level,
        ci_method=ci_method,
        bias=bias,
        sd=sd,
        loa_low=bias - z * sd,
        loa_high=bias + z * sd,
        bias_ci=tuple(map(float, bias_ci)),
        loa_low_ci=lo_ci,
        loa_high_ci=hi_ci,
        prop_intercept=prop[0],
        prop_slope=prop[1],
        prop_slope_ci=prop[2],
        prop_p=prop_p,
        **extra,
    )
