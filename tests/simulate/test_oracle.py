"""The fractal noise's exact covariance, and the oracle's studies and jumps."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from bayesjump.simulate.noise import fractal_covariance, fractal_noise
from bayesjump.simulate.oracle import noise_study, oracle_jumps


def test_fractal_covariance_matches_the_simulated_fractal_noise():
    """The exact covariance against the sample covariance of the simulator."""
    fps, n = 240.0, 4000
    t = jax.numpy.broadcast_to(jax.numpy.arange(120) / fps, (n, 120)) + 0.3
    e = np.asarray(fractal_noise(jax.random.key(3), t, 2.0, duration_s=1.0, fps=fps))
    lags = np.array([0, 1, 12, 48, 96])
    got = np.array([np.mean(e[:, 0] * e[:, k]) for k in lags])
    want = fractal_covariance(lags / fps, amplitude_px=2.0, fps=fps)
    # by hand: R(0) = 2 int_0^1 fade(u)^2 du = 2 * 181/462, five octaves up to 120 Hz,
    # var = A^2 / 3 * R(0) * (1 + 1/4 + ... + 1/4^4)
    var = 4.0 / 3.0 * 362.0 / 462.0 * (1 - 0.25**5) / 0.75
    assert want[0] == pytest.approx(var, rel=1e-4)
    se = want[0] * np.sqrt(2.0 / n)  # SE of a product moment of n independent series
    np.testing.assert_allclose(got, want, atol=3 * se)


def test_noise_study_fixes_the_camera_and_the_drifts_it_is_given():
    drifts = [0.1, -0.05, 0.0, 0.2]
    items, truth = noise_study(
        2, 2, noise_px=0.0, size_noise_px=0.0, rng=np.random.default_rng(1), drift_m=drifts
    )
    assert [(s, t) for s, t, _, _ in items] == [("1", "1"), ("2", "1")]
    assert sorted(truth) == [("1", "1", 1), ("1", "1", 2), ("2", "1", 1), ("2", "1", 2)]
    got = [truth[k]["drift_m"] for k in sorted(truth)]
    np.testing.assert_allclose(got, drifts)
    assert all(r["distance_m"] == 2.5 for r in truth.values())


def test_oracle_jumps_carry_the_noise_covariance_and_the_true_scale():
    items, truth = noise_study(1, 2, noise_px=2.0, size_noise_px=0.3, rng=np.random.default_rng(4))
    jumps = oracle_jumps(items, truth, amplitude_px=2.0, fps=240.0)
    assert len(jumps) == 2
    var = 4.0 / 3.0 * 362.0 / 462.0 * (1 - 0.25**5) / 0.75  # as above, A = 2 px
    for j in jumps:
        cov = np.linalg.inv(j["prec"])
        np.testing.assert_allclose(np.diag(cov), var + 1e-6, rtol=1e-3)
        r = truth[("1", "1", 1)]
        assert j["k"] == pytest.approx(r["focal_px"] / 2.5)
        assert j["flight"].any() and (~j["flight"]).any()
