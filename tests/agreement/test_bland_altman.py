"""Bland–Altman: hand-worked numbers, interval coverage, proportional bias."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from bayesjump.agreement import bland_altman, read_paired_table, summarize
from bayesjump.errors import InputError


def test_hand_worked_example():
    """d = [1, 2, 3, 4, 5]: mean 3, sd sqrt(2.5); LoA 3 -+ 1.959964 * 1.581139."""
    a = np.array([11.0, 12, 13, 14, 15])
    b = np.array([10.0, 10, 10, 10, 10])
    r = bland_altman(a, b, ci_method="approximate")
    sd = np.sqrt(2.5)
    assert r.bias == pytest.approx(3.0)
    assert r.sd == pytest.approx(sd)
    assert r.loa_low == pytest.approx(3 - 1.959964 * sd, abs=1e-6)
    assert r.loa_high == pytest.approx(3 + 1.959964 * sd, abs=1e-6)
    t4 = 2.776445  # t_{0.975, 4}
    assert r.bias_ci == pytest.approx((3 - t4 * sd / np.sqrt(5), 3 + t4 * sd / np.sqrt(5)), 1e-6)
    # Bland & Altman 1999: SE(LoA) = sd sqrt(1/n + z^2 / (2 (n - 1)))
    se = sd * np.sqrt(1 / 5 + 1.959964**2 / 8)
    assert r.loa_high_ci == pytest.approx((r.loa_high - t4 * se, r.loa_high + t4 * se), 1e-6)
    # d rises exactly 1 per unit of mean((a+b)/2) rising 0.5: slope 2
    assert r.prop_slope == pytest.approx(2.0)


@pytest.mark.parametrize("method", ["exact", "approximate"])
def test_loa_interval_coverage(method):
    """Simulated truth: d ~ N(0.85, 1.08), n = 20; the 95 % CI of the upper LoA
    (true value 0.85 + 1.96 * 1.08) must cover it about 95 % of the time."""
    rng = np.random.default_rng(11)
    mu, sigma, n = 0.85, 1.08, 20
    z = stats.norm.ppf(0.975)
    true_hi, true_lo = mu + z * sigma, mu - z * sigma
    hits_hi = hits_lo = 0
    reps = 2000
    for _ in range(reps):
        d = rng.normal(mu, sigma, n)
        r = bland_altman(d, np.zeros(n), ci_method=method)
        hits_hi += r.loa_high_ci[0] <= true_hi <= r.loa_high_ci[1]
        hits_lo += r.loa_low_ci[0] <= true_lo <= r.loa_low_ci[1]
    tol = 0.015 if method == "exact" else 0.03  # the approximation is a bit liberal
    assert hits_hi / reps == pytest.approx(0.95, abs=tol)
    assert hits_lo / reps == pytest.approx(0.95, abs=tol)


def test_proportional_bias_detected_and_absent():
    rng = np.random.default_rng(5)
    truth = rng.uniform(0.2, 0.5, 200)
    b = truth + rng.normal(0, 0.005, 200)
    a_prop = 1.1 * truth + rng.normal(0, 0.005, 200)  # 10 % too high
    r = bland_altman(a_prop, b)
    assert r.prop_slope_ci[0] < 0.1 / 1.05 + 0.02 and r.prop_slope_ci[1] > 0.1 / 1.05 - 0.02
    assert r.prop_p < 1e-6
    r0 = bland_altman(truth + 0.01 + rng.normal(0, 0.005, 200), b)
    assert r0.prop_slope_ci[0] < 0 < r0.prop_slope_ci[1] or r0.prop_p > 0.001


def test_repeated_measures_sd_includes_between_subject_spread():
    """Truth: subject effect on d with SD 1, within-subject SD 0.5, unbalanced counts;
    total SD of d is sqrt(1.25) = 1.118 (Bland & Altman 2007)."""
    rng = np.random.default_rng(8)
    counts = rng.integers(2, 12, 400)
    subj = np.repeat(np.arange(400), counts)
    d = rng.normal(0, 1, 400)[subj] + rng.normal(0, 0.5, subj.size)
    r = bland_altman(d, np.zeros_like(d), subject=subj)
    assert r.n_subjects == 400
    assert r.sd_within == pytest.approx(0.5, rel=0.05)
    assert r.sd_between == pytest.approx(1.0, rel=0.1)
    assert r.sd_total == pytest.approx(np.sqrt(1.25), rel=0.06)


def test_bad_input():
    with pytest.raises(InputError):
        bland_altman([1, 2], [1, 2])
    with pytest.raises(InputError):
        bland_altman([1, 2, 3], [1, 2])
    with pytest.raises(InputError):
        bland_altman([1, 2, np.nan], [1, 2, 3])


def test_table_and_summary(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text(
        "# comment\nsubject,video,mocap\ns1,0.31,0.30\ns1,0.33,\n"
        "s2,0.25,0.24\ns2,0.27,0.27\ns3,0.40,0.38\n"
    )
    a, b, s, dropped = read_paired_table(p, "video", "mocap", "subject")
    assert dropped == 1 and list(s) == ["s1", "s2", "s2", "s3"]
    out = summarize(a, b, subject=s)
    assert out["bias"] == pytest.approx(np.mean([0.01, 0.01, 0.0, 0.02]))
    for key in ("loa_low", "loa_high", "icc3_1", "icc2_1", "bias_ci"):
        assert key in out
    with pytest.raises(InputError, match="no column 'x'"):
        read_paired_table(p, "x", "mocap")
