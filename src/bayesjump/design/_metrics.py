"""What a design point measures: agreement with the truth, pooled over replicate studies.

Pure NumPy/SciPy on arrays of errors; the simulation lives in :mod:`._run`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import stats

from bayesjump.agreement import bland_altman, icc_two_methods

__all__ = [
    "METRICS",
    "loa_ci_halfwidth",
    "point_metrics",
    "subjects_needed",
    "variance_decomposition",
]

Z95 = float(stats.norm.ppf(0.975))

#: per-point metric columns (cm unless the name says otherwise)
METRICS = (
    "n_studies",
    "n_jumps",
    "n_measured",
    "bias_cm",
    "bias_ci_low_cm",
    "bias_ci_high_cm",
    "loa_cm",
    "loa_low_cm",
    "loa_high_cm",
    "loa_high_ci_low_cm",
    "loa_high_ci_high_cm",
    "loa_high_q025_cm",
    "loa_high_q975_cm",
    "loa_high_sd_cm",
    "loa_ci_coverage",
    "icc3_1",
    "icc2_1",
    "interval_width_cm",
    "interval_coverage",
    "sd_within_cm",
    "sd_between_cm",
    "error_icc",
)


def _nanmean(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else math.nan


def point_metrics(
    est_m,
    truth_m,
    *,
    study,
    subject,
    lo_m=None,
    hi_m=None,
    n_true: int | None = None,
) -> dict[str, float]:
    """Agreement of one method with the truth at one design point.

    Parameters
    ----------
    est_m, truth_m
        Measured and true heights of every measured jump of every replicate study (m).
    study, subject
        Replicate-study number and subject label per jump.
    lo_m, hi_m
        Ends of each jump's interval (None: the method gives none; NaN columns).
    n_true
        Jumps simulated (measured or not).

    Returns
    -------
    dict
        :data:`METRICS`. ``bias_cm``, ``loa_*`` and ``sd_*``: pooled over all jumps of
        all studies (the design's expected values). ``*_ci_*``: the exact 95 %
        confidence interval (noncentral t, Carkeet 2015) that *one* study of this design
        reports, averaged over the studies; ``loa_high_q025/q975``: where the upper
        limit of one study falls (2.5 and 97.5 % of the studies), ``loa_high_sd_cm``
        its SD over the studies; ``loa_ci_coverage``:
        the fraction of studies whose CI holds the pooled upper limit (below 0.95 when
        the errors cluster within subjects, which that CI ignores). ICCs: mean over the
        studies of ICC(3,1) and ICC(2,1) of measured vs true (Shrout & Fleiss 1979).
        ``error_icc``: between-subject share of the error variance (Bland & Altman
        2007's variance components).
    """
    est = np.asarray(est_m, float)
    tru = np.asarray(truth_m, float)
    study = np.asarray(study)
    subject = np.asarray(subject)
    ok = np.isfinite(est) & np.isfinite(tru)
    out: dict[str, float] = dict.fromkeys(METRICS, math.nan)
    out["n_studies"] = int(np.unique(study).size)
    out["n_jumps"] = int(n_true if n_true is not None else est.size)
    out["n_measured"] = int(ok.sum())
    if ok.sum() < 3:
        return out
    e = 100.0 * (est[ok] - tru[ok])
    bias, sd = float(e.mean()), float(e.std(ddof=1))
    out.update(
        bias_cm=bias,
        loa_cm=Z95 * sd,
        loa_low_cm=bias - Z95 * sd,
        loa_high_cm=bias + Z95 * sd,
    )
    per: dict[str, list] = {
        k: [] for k in ("bias_lo", "bias_hi", "ci_lo", "ci_hi", "hi", "covers", "icc3", "icc2")
    }
    st_ok, a_ok, b_ok = study[ok], est[ok] * 100.0, tru[ok] * 100.0
    for s in np.unique(st_ok):
        m = st_ok == s
        if m.sum() < 3:
            continue
        ba = bland_altman(a_ok[m], b_ok[m])
        per["bias_lo"].append(ba.bias_ci[0])
        per["bias_hi"].append(ba.bias_ci[1])
        per["ci_lo"].append(ba.loa_high_ci[0])
        per["ci_hi"].append(ba.loa_high_ci[1])
        per["hi"].append(ba.loa_high)
        per["covers"].append(ba.loa_high_ci[0] <= out["loa_high_cm"] <= ba.loa_high_ci[1])
        if np.ptp(b_ok[m]) > 0:
            if np.max(np.abs(a_ok[m] - b_ok[m])) < 1e-9:  # exact: no error variance
                per["icc3"].append(1.0)
                per["icc2"].append(1.0)
            else:
                r = icc_two_methods(a_ok[m], b_ok[m])
                per["icc3"].append(r.icc3_1)
                per["icc2"].append(r.icc2_1)
    if per["hi"]:
        out.update(
            bias_ci_low_cm=_nanmean(per["bias_lo"]),
            bias_ci_high_cm=_nanmean(per["bias_hi"]),
            loa_high_ci_low_cm=_nanmean(per["ci_lo"]),
            loa_high_ci_high_cm=_nanmean(per["ci_hi"]),
            loa_high_q025_cm=float(np.quantile(per["hi"], 0.025)),
            loa_high_q975_cm=float(np.quantile(per["hi"], 0.975)),
            loa_high_sd_cm=float(np.std(per["hi"], ddof=1)) if len(per["hi"]) > 1 else math.nan,
            loa_ci_coverage=float(np.mean(per["covers"])),
            icc3_1=_nanmean(per["icc3"]),
            icc2_1=_nanmean(per["icc2"]),
        )
    sw, sb = _variance_components(e, [f"{a}:{b}" for a, b in zip(st_ok, subject[ok], strict=True)])
    out.update(sd_within_cm=sw, sd_between_cm=sb)
    if math.isfinite(sw) and math.isfinite(sb) and sw + sb > 0:
        out["error_icc"] = sb**2 / (sb**2 + sw**2)
    if lo_m is not None and hi_m is not None:
        lo = np.asarray(lo_m, float)[ok]
        hi = np.asarray(hi_m, float)[ok]
        fin = np.isfinite(lo) & np.isfinite(hi)
        if fin.any():
            out["interval_width_cm"] = float(np.mean(100.0 * (hi[fin] - lo[fin])))
            t = tru[ok][fin]
            out["interval_coverage"] = float(np.mean((lo[fin] <= t) & (t <= hi[fin])))
    return out


def _variance_components(e, labels) -> tuple[float, float]:
    """Within- and between-subject SD of the errors (one-way ANOVA, unbalanced)."""
    lab, inv = np.unique(np.asarray(labels), return_inverse=True)
    m, n = lab.size, e.size
    if m < 2 or n - m < 1:
        return math.nan, math.nan
    counts = np.bincount(inv)
    means = np.bincount(inv, weights=e) / counts
    ms_w = float(np.sum((e - means[inv]) ** 2)) / (n - m)
    ms_b = float(np.sum(counts * (means - e.mean()) ** 2)) / (m - 1)
    n0 = (n - np.sum(counts**2) / n) / (m - 1)
    var_b = max((ms_b - ms_w) / n0, 0.0)
    return math.sqrt(ms_w), math.sqrt(var_b)


def loa_ci_halfwidth(sd, rho, n_subjects, n_jumps, *, z: float = Z95, level: float = 0.95):
    """Half-width of the confidence interval of a limit of agreement ``bias + z sd``.

    Parameters
    ----------
    sd
        Total SD of the differences.
    rho
        Share of that variance between subjects (errors cluster within subject).
    n_subjects, n_jumps
        Subjects and jumps per subject.

    Notes
    -----
    Large-sample variance of ``d̄ + z s`` for ``S`` subjects with ``J`` jumps each,
    ``d_ij = b_i + w_ij`` normal, ``ρ = σ_b² / σ²``::

        Var(d̄) = σ² (1 + (J − 1) ρ) / (S J)
        Var(s) = σ² (1 + (J − 1) ρ²) / (2 S J)

    (the second from ``Cov(d_ij², d_ik²) = 2 σ_b⁴``), so the half-width is
    ``q σ sqrt[(1 + (J − 1) ρ) / (S J) + z² (1 + (J − 1) ρ²) / (2 S J)]`` with ``q`` the
    normal quantile of ``level``. With ρ = 0 it is Bland & Altman's (1999)
    ``SE = s sqrt(1/n + z²/2n)``; the exact noncentral-t interval (Carkeet 2015), the
    basis of Lu et al. (2016)'s sample size, agrees with it to a few per cent from
    n = 30 on.

    References
    ----------
    Bland JM, Altman DG (1999). Stat Methods Med Res 8:135-160.
    Lu M-J, Zhong W-H, Liu Y-X, Miao H-Z, Li Y-C, Ji M-H (2016). Sample size for
    assessing agreement between two methods of measurement by Bland-Altman method.
    Int J Biostat 12(2).
    """
    q = float(stats.norm.ppf(0.5 + level / 2))
    S = np.asarray(n_subjects, float)
    J = np.asarray(n_jumps, float)
    a = (1.0 + (J - 1.0) * rho) + z * z * (1.0 + (J - 1.0) * rho * rho) / 2.0
    return q * np.asarray(sd, float) * np.sqrt(a / (S * J))


def subjects_needed(target, sd, rho, n_jumps, *, z: float = Z95, level: float = 0.95) -> int:
    """Fewest subjects with ``n_jumps`` jumps each whose LoA CI half-width <= ``target``.

    The inverse of :func:`loa_ci_halfwidth` (same units for ``target`` and ``sd``);
    at least 2.
    """
    if not (math.isfinite(sd) and math.isfinite(rho)) or target <= 0:
        return -1
    q = float(stats.norm.ppf(0.5 + level / 2))
    J = float(n_jumps)
    a = (1.0 + (J - 1.0) * rho) + z * z * (1.0 + (J - 1.0) * rho * rho) / 2.0
    return max(2, math.ceil(a * (q * sd / target) ** 2 / J - 1e-12))


def variance_decomposition(
    points: Sequence[Mapping[str, object]], factors: Sequence[str], metric: str
) -> dict[str, float]:
    """Main-effect shares of a metric's variance over a full-factorial sweep.

    For each factor: the sum over its levels of ``n_level (mean_level − grand mean)²``
    divided by the total sum of squares; ``interaction`` is what is left. Shares add up
    to 1; with one factor it takes all of it.
    """
    y = np.array([float(p[metric]) for p in points], float)
    keep = np.isfinite(y)
    out: dict[str, float] = {}
    if keep.sum() < 2:
        return {f: math.nan for f in factors} | {"interaction": math.nan}
    y = y[keep]
    pts = [p for p, k in zip(points, keep, strict=True) if k]
    grand = float(y.mean())
    total = float(np.sum((y - grand) ** 2))
    if total == 0:
        return dict.fromkeys(factors, 0.0) | {"interaction": 0.0}
    used = 0.0
    for f in factors:
        levels = [p[f] for p in pts]
        ss = 0.0
        for lv in dict.fromkeys(levels):
            sel = np.array([v == lv for v in levels])
            ss += sel.sum() * (y[sel].mean() - grand) ** 2
        out[f] = float(ss / total)
        used += out[f]
    out["interaction"] = max(0.0, 1.0 - used)
    return out
