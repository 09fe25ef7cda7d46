"""ICC against the Shrout & Fleiss (1979) worked example."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from bayesjump.agreement import icc, icc_two_methods
from bayesjump.errors import InputError

# Shrout & Fleiss (1979), Psychol Bull 86:420, Table 1: 6 targets (rows) x 4 judges.
# Matrix as in R's psych package test (tests/testthat/test_ICC.R,
# https://rdrr.io/cran/psych/src/tests/testthat/test_ICC.R), which checks ICC(1,1)=.17,
# ICC(2,1)=.29, ICC(3,1)=.71 against the paper's Table 2.
SF = np.array(
    [
        [9, 2, 5, 8],
        [6, 1, 3, 2],
        [8, 4, 6, 8],
        [7, 1, 2, 6],
        [10, 5, 6, 9],
        [6, 2, 4, 7],
    ],
    dtype=float,
)


def test_shrout_fleiss_published_values():
    """Paper, Table 2: BMS 11.24, WMS 6.26, JMS 32.49, EMS 1.02; ICCs .17 / .29 / .71."""
    r = icc(SF)
    assert (r.n, r.k) == (6, 4)
    assert round(r.bms, 2) == 11.24
    assert round(r.wms, 2) == 6.26
    assert round(r.jms, 2) == 32.49
    assert round(r.ems, 2) == 1.02
    assert round(r.icc1_1, 2) == 0.17
    assert round(r.icc2_1, 2) == 0.29
    assert round(r.icc3_1, 2) == 0.71


def test_shrout_fleiss_three_decimals_by_hand():
    """Exact ANOVA by hand (fractions) on the same matrix.

    Grand mean 127/24; SS_targets = 1349/24, SS_judges = 2339/24, SS_residual = 367/24,
    so BMS = 1349/120, JMS = 2339/72, EMS = 367/360, WMS = 451/72 and
    ICC(1,1) = 448/2703 = 0.166, ICC(2,1) = 184/635 = 0.290, ICC(3,1) = 920/1287 = 0.715.
    """
    r = icc(SF)
    assert r.bms == pytest.approx(1349 / 120, rel=1e-12)
    assert r.ems == pytest.approx(367 / 360, rel=1e-12)
    assert round(r.icc1_1, 3) == 0.166
    assert round(r.icc2_1, 3) == 0.290
    assert round(r.icc3_1, 3) == 0.715
    assert r.icc1_1 == pytest.approx(448 / 2703, abs=1e-12)
    assert r.icc2_1 == pytest.approx(184 / 635, abs=1e-12)
    assert r.icc3_1 == pytest.approx(920 / 1287, abs=1e-12)


def test_icc3_interval_from_f_ratio():
    """Shrout & Fleiss, ICC(3,1) interval: F0 = BMS/EMS, FL = F0 / F_.975(5, 15),
    FU = F0 F_.975(15, 5)."""
    f0 = (1349 / 120) / (367 / 360)
    fl = f0 / stats.f.ppf(0.975, 5, 15)
    fu = f0 * stats.f.ppf(0.975, 15, 5)
    lo, hi = (fl - 1) / (fl + 3), (fu - 1) / (fu + 3)
    r = icc(SF)
    assert r.icc3_1_ci == pytest.approx((lo, hi), abs=1e-12)
    assert r.icc3_1_ci[0] < r.icc3_1 < r.icc3_1_ci[1]
    assert r.icc2_1_ci[0] < r.icc2_1 < r.icc2_1_ci[1]


def test_two_methods_recover_simulated_icc():
    """Truth: var(target)=4, var(error of each method)=1 -> ICC(3,1) = 0.8; a constant offset 0.5
    lowers absolute agreement ICC(2,1) to 4 / (4 + 1 + 0.5**2 / 2) = 0.7619."""
    rng = np.random.default_rng(3)
    true = rng.normal(0, 2, 4000)
    a = true + rng.normal(0, 1.0, true.size) + 0.5
    b = true + rng.normal(0, 1.0, true.size)
    r = icc_two_methods(a, b)
    assert r.icc3_1 == pytest.approx(0.8, abs=0.02)
    assert r.icc2_1 == pytest.approx(4 / (4 + 1 + 0.125), abs=0.02)


def test_icc_rejects_bad_input():
    with pytest.raises(InputError):
        icc(np.ones(5))
    with pytest.raises(InputError):
        icc(np.array([[1.0, np.nan], [2.0, 3.0], [1.0, 1.0]]))
