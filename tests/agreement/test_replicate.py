"""The replicate model recovers known agreement parameters from simulated data."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.bayes.replicate import fit_replicate
from bayesjump.errors import InputError


def _simulate(rng, n_subjects, bias, tau, sig_a, sig_b, omega=0.03, sd_subj=0.06):
    counts = rng.integers(3, 14, n_subjects)  # unbalanced: 3..13 jumps per subject
    subj = np.repeat(np.arange(n_subjects), counts)
    mu = rng.normal(0.35, sd_subj, n_subjects)
    a_int = rng.normal(0, tau, (n_subjects, 2))
    jump = mu[subj] + rng.normal(0, omega, subj.size)
    a = bias + jump + a_int[subj, 0] + rng.normal(0, sig_a, subj.size)
    b = jump + a_int[subj, 1] + rng.normal(0, sig_b, subj.size)
    return a, b, subj


def test_recovers_simulated_bias_and_limits():
    """Truth in metres: bias 0.0085, tau 0.006, sigma 0.008 / 0.003;
    sd_diff = sqrt(2*0.006^2 + 0.008^2 + 0.003^2) = 0.01192, LoA 0.0085 -+ 0.02336."""
    rng = np.random.default_rng(4)
    a, b, subj = _simulate(rng, 30, 0.0085, 0.006, 0.008, 0.003)
    r = fit_replicate(a, b, subj, seed=1, num_warmup=250, num_samples=250, num_chains=2)
    true_sd = np.sqrt(2 * 0.006**2 + 0.008**2 + 0.003**2)
    assert r.n_subjects == 30 and r.n_obs == 2 * a.size
    assert r.bias_ci[0] < 0.0085 < r.bias_ci[1]
    assert r.sd_diff_ci[0] < true_sd < r.sd_diff_ci[1]
    assert r.loa_high_ci[0] < 0.0085 + 1.96 * true_sd < r.loa_high_ci[1]
    assert r.loa_low_ci[0] < 0.0085 - 1.96 * true_sd < r.loa_low_ci[1]
    assert r.sd_diff == pytest.approx(true_sd, rel=0.2)
    # single-measurement correlation: shared = .06^2 + .03^2 = .0045
    shared = 0.06**2 + 0.03**2
    true_icc = shared / np.sqrt((shared + 0.006**2 + 0.008**2) * (shared + 0.006**2 + 0.003**2))
    assert r.icc_ci[0] < true_icc < r.icc_ci[1]
    assert r.max_rhat < 1.05
    assert r.to_dict()["bias"] == r.bias


def test_missing_reference_values_are_allowed():
    rng = np.random.default_rng(9)
    a, b, subj = _simulate(rng, 6, 0.01, 0.004, 0.006, 0.003)
    b[[0, 5, 9]] = np.nan  # the reference missed three jumps
    r = fit_replicate(a, b, subj, seed=0, num_warmup=150, num_samples=150, num_chains=1)
    assert r.n_obs == 2 * a.size - 3
    assert np.isfinite(r.bias) and r.bias_ci[0] < r.bias < r.bias_ci[1]


def test_rejects_too_little_data():
    with pytest.raises(InputError):
        fit_replicate([1.0, 2.0], [1.0, 2.0], ["a", "b"])


def test_degenerate_design_is_reported():
    """A reference that repeats one value per subject (no within-subject spread)
    leaves omega and sigma_b at zero: the run must say it is unreliable."""
    rng = np.random.default_rng(2)
    subj = np.repeat(np.arange(6), 6)
    ref = rng.normal(0.3, 0.02, 6)[subj]
    new = ref + 0.01 + rng.normal(0, 0.003, subj.size)
    r = fit_replicate(
        new, ref, subj, seed=0, num_warmup=100, num_samples=100, num_chains=2, max_tree_depth=5
    )
    assert r.warnings and r.to_dict()["status"] == "warning"
