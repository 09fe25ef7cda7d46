"""Design metrics against hand-worked values and independent simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from bayesjump.design import (
    loa_ci_halfwidth,
    point_metrics,
    subjects_needed,
    variance_decomposition,
)


def test_loa_ci_halfwidth_hand_worked():
    # rho = 0, 100 pairs, sd 1: 1.96 * sqrt(1/100 + 1.96^2 / 200) = 0.33497 (Bland & Altman 1999)
    z = stats.norm.ppf(0.975)
    assert loa_ci_halfwidth(1.0, 0.0, 100, 1) == pytest.approx(
        z * math.sqrt(0.01 + z * z / 200), rel=1e-12
    )
    assert loa_ci_halfwidth(1.0, 0.0, 100, 1) == pytest.approx(0.33497, abs=1e-4)
    # S subjects x J jumps with rho = 0 is the same as S*J independent pairs
    assert loa_ci_halfwidth(2.0, 0.0, 10, 10) == pytest.approx(loa_ci_halfwidth(2.0, 0.0, 100, 1))
    # rho = 1: every jump of a subject has the same error; J jumps count as one
    assert loa_ci_halfwidth(1.0, 1.0, 10, 7) == pytest.approx(loa_ci_halfwidth(1.0, 0.0, 10, 1))


def test_loa_ci_matches_exact_noncentral_t_for_independent_pairs():
    # the exact interval (Carkeet 2015, the basis of Lu et al. 2016) at n = 200
    n, z = 200, stats.norm.ppf(0.975)
    q_lo, q_hi = stats.nct.ppf([0.025, 0.975], n - 1, z * math.sqrt(n))
    exact_half = (q_hi - q_lo) / (2 * math.sqrt(n))
    assert loa_ci_halfwidth(1.0, 0.0, n, 1) == pytest.approx(exact_half, rel=0.03)


def test_loa_ci_clustered_against_monte_carlo():
    # d_ij = b_i + w_ij with rho = 0.5; the spread of bias + 1.96 sd over 4000 studies
    rng = np.random.default_rng(3)
    S, J, rho = 20, 8, 0.5
    b = rng.normal(0, math.sqrt(rho), (4000, S, 1))
    w = rng.normal(0, math.sqrt(1 - rho), (4000, S, J))
    d = (b + w).reshape(4000, -1)
    upper = d.mean(axis=1) + 1.959964 * d.std(axis=1, ddof=1)
    se_formula = loa_ci_halfwidth(1.0, rho, S, J) / 1.959964
    assert np.std(upper) == pytest.approx(se_formula, rel=0.06)
    # ignoring the clustering would understate it by far
    assert loa_ci_halfwidth(1.0, 0.0, S, J) / 1.959964 < 0.75 * np.std(upper)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.9])
@pytest.mark.parametrize("jumps", [1, 5, 11])
def test_subjects_needed_is_the_smallest_that_meets_the_target(rho, jumps):
    target, sd = 0.25, 0.6
    s = subjects_needed(target, sd, rho, jumps)
    assert loa_ci_halfwidth(sd, rho, s, jumps) <= target + 1e-12
    if s > 2:
        assert loa_ci_halfwidth(sd, rho, s - 1, jumps) > target


def test_point_metrics_hand_worked():
    # two studies of 4 jumps; every error is +1 cm except one of -1 cm per study
    truth = np.array([0.30, 0.35, 0.25, 0.40, 0.31, 0.36, 0.26, 0.41])
    err_cm = np.array([1, 1, 1, -1, 1, 1, 1, -1], float)
    est = truth + err_cm / 100
    lo = est - 0.005
    hi = est + 0.005
    study = [0, 0, 0, 0, 1, 1, 1, 1]
    subject = ["a", "a", "b", "b"] * 2
    m = point_metrics(est, truth, study=study, subject=subject, lo_m=lo, hi_m=hi)
    sd = np.std(err_cm, ddof=1)  # sqrt(8 * 0.75 / 7) = 0.9258
    assert m["bias_cm"] == pytest.approx(0.5)
    assert m["loa_cm"] == pytest.approx(1.959964 * sd, rel=1e-6)
    assert m["loa_high_cm"] == pytest.approx(0.5 + 1.959964 * sd, rel=1e-6)
    assert m["n_measured"] == 8 and m["n_studies"] == 2
    # each interval is +-0.5 cm around a value 1 cm off: none covers the truth
    assert m["interval_width_cm"] == pytest.approx(1.0)
    assert m["interval_coverage"] == 0.0
    # per-study bias CI: 0.5 +- t(3) sd / 2 with sd = 1 (errors 1, 1, 1, -1)
    assert m["bias_ci_low_cm"] == pytest.approx(0.5 - stats.t.ppf(0.975, 3) * 1.0 / 2)


def test_point_metrics_without_interval_and_exact_heights():
    truth = np.linspace(0.2, 0.4, 6)
    m = point_metrics(truth, truth, study=[0, 0, 0, 1, 1, 1], subject=[1, 2, 3] * 2)
    assert m["bias_cm"] == 0 and m["loa_cm"] == 0
    assert m["icc3_1"] == 1.0
    assert math.isnan(m["interval_coverage"])


def test_variance_decomposition_additive_two_factor():
    # y = 2 a + b on a 2 x 2 grid: SS_a = 4 * 1^2 = 4, SS_b = 4 * 0.5^2 = 1, total 5
    pts = [{"a": a, "b": b, "y": 2 * a + b} for a in (0, 1) for b in (0, 1)]
    d = variance_decomposition(pts, ["a", "b"], "y")
    assert d["a"] == pytest.approx(0.8)
    assert d["b"] == pytest.approx(0.2)
    assert d["interaction"] == pytest.approx(0.0, abs=1e-12)
