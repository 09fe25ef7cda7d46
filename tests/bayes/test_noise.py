"""The Matérn-3/2 + white noise conditionals against the exact Gaussian process."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from bayesjump.bayes.model import NOISE_NEIGHBOURS, matern32_conditional


def _cov(t, sigma, length, white):
    d = np.abs(t[:, None] - t[None, :])
    a = np.sqrt(3.0) * d / length
    return sigma**2 * (1.0 + a) * np.exp(-a) + white**2 * np.eye(t.size)


def _numpy_conditional(C, i, order):
    """Weights on frames i-1, i-2, ... and SD of frame i given them, by numpy's solver."""
    nb = list(range(i - 1, max(i - order, 0) - 1, -1))
    if not nb:
        return np.zeros(0), np.sqrt(C[i, i])
    A, b = C[np.ix_(nb, nb)], C[nb, i]
    w = np.linalg.solve(A, b)
    return w, np.sqrt(C[i, i] - b @ w)


def _vecchia_logpdf(e, dt, sigma, length, white, order):
    w, sd = matern32_conditional(dt[None], sigma, length, white, order=order)
    w = [np.asarray(x)[0] for x in w]
    sd = np.asarray(sd)[0]
    mu = sum(w[a] * np.r_[np.zeros(a + 1), e[: -(a + 1)]] for a in range(order))
    return float(np.sum(-0.5 * ((e - mu) / sd) ** 2 - np.log(sd) - 0.5 * np.log(2 * np.pi)))


@pytest.mark.parametrize("order", [1, 2, 4])
def test_weights_and_sd_are_the_gaussian_conditional(order):
    # irregular times with a gap: the conditional of frame i given the `order` before it,
    # from the full covariance by numpy's solver
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.002, 0.02, 30))
    t[15:] += 0.1
    C = _cov(t, 1.3, 0.08, 0.2)
    dt = np.r_[1e6, np.diff(t)]
    w, sd = matern32_conditional(dt[None], 1.3, 0.08, 0.2, order=order)
    for i in (0, 1, 3, 16, 29):
        want_w, want_sd = _numpy_conditional(C, i, order)
        nb = want_w
        got_w = np.array([np.asarray(x)[0, i] for x in w])
        np.testing.assert_allclose(got_w[: len(nb)], want_w, atol=1e-10)
        assert np.all(got_w[len(nb) :] == 0.0)
        assert float(np.asarray(sd)[0, i]) == pytest.approx(want_sd, rel=1e-10)


def test_a_break_cuts_the_dependence():
    dt = np.array([1e6, 0.004, 0.004, 1e6, 0.004, 0.004])
    w, sd = matern32_conditional(dt[None], 1.0, 0.1, 0.3, order=3)
    w = np.array([np.asarray(x)[0] for x in w])  # (lag, frame)
    # frame 3 starts a segment: no weight on anything; frame 4 sees only frame 3
    assert np.all(w[:, 3] == 0.0) and np.all(w[1:, 4] == 0.0) and w[0, 4] > 0.5
    assert float(np.asarray(sd)[0, 3]) == pytest.approx(np.sqrt(1.0 + 0.09))


@pytest.mark.parametrize(("sigma", "length", "white"), [(1.0, 0.1, 0.3), (1.0, 0.1, 0.05)])
def test_vecchia_likelihood_is_close_to_the_exact_process(sigma, length, white):
    """120 frames at 240 fps: the default order is within 3 nats of the exact GP.

    (Measured: mean gaps -2.3 and -0.45 nats at 4 neighbours, -17 and -15 at 1.)
    """
    rng = np.random.default_rng(1)
    t = np.arange(120) / 240.0
    C = _cov(t, sigma, length, white)
    dt = np.r_[1e6, np.diff(t)]
    gaps = {o: [] for o in (1, NOISE_NEIGHBOURS)}
    for _ in range(8):
        e = rng.multivariate_normal(np.zeros(t.size), C)
        exact = multivariate_normal(np.zeros(t.size), C).logpdf(e)
        for o in gaps:
            gaps[o].append(_vecchia_logpdf(e, dt, sigma, length, white, o) - exact)
    assert abs(np.mean(gaps[NOISE_NEIGHBOURS])) < 3.0
    assert np.mean(gaps[1]) < np.mean(gaps[NOISE_NEIGHBOURS]) - 3.0  # one neighbour: worse


@pytest.mark.parametrize("octaves", [1, 2])
def test_lag_patterns_give_each_frame_its_gaussian_conditional(octaves):
    # two jumps of two trials, jittered timestamps: the study's lag patterns, looked up
    # per frame, must give the conditional of the frame given the previous frames of
    # its own segment (standing or free fall), from numpy's solver on the covariance
    from bayesjump.bayes.data import JumpInput, TrialInfo, build_study_data
    from bayesjump.bayes.model import matern32_from_lags

    rng = np.random.default_rng(3)
    jumps, trials = [], []
    for k in range(2):
        ts = np.cumsum(rng.uniform(0.004, 0.005, 12))
        tf = ts[-1] + 0.3 + np.cumsum(rng.choice([1 / 240, 2 / 240], 25))
        jumps.append(
            JumpInput(
                subject=f"s{k}",
                trial="t",
                jump=1,
                t_stand_s=ts,
                y_stand_px=np.zeros(12),
                t_flight_s=tf,
                y_flight_px=np.zeros(25),
                t_apex_s=float(tf.mean()),
                standing_row_px=0.0,
                height_m=0.3,
                k_m_per_px=0.001,
            )
        )
        trials.append(
            TrialInfo(subject=f"s{k}", trial="t", g=9.81, image_w_px=1080.0, image_h_px=1920.0)
        )
    data = build_study_data(jumps, trials)
    noise = {0: (1.3, 0.08, 0.2), 1: (0.7, 0.03, 0.05)}  # per trial: sigma, length, white
    pt = data.pattern_trial
    sig, lng, wht = (np.array([noise[c][i] for c in pt]) for i in range(3))
    ratio = np.where(pt == 0, 0.6, 0.4)  # octave o: length / 2^o, SD sigma ratio^o
    w_p, sd_p = matern32_from_lags(data.lag_pattern_s, sig, lng, wht, ratio, octaves=octaves)
    for j, jump in enumerate(jumps):
        c = data.jump_trial[j]
        r = 0.6 if c == 0 else 0.4
        for t, first in ((jump.t_stand_s, 0), (jump.t_flight_s, jump.t_stand_s.size)):
            sigma, length, white = noise[c]
            C = _cov(t, sigma, length, white)
            for o in range(1, octaves):
                C = C + _cov(t, sigma * r**o, length / 2**o, 0.0)
            for i in range(t.size):
                want_w, want_sd = _numpy_conditional(C, i, NOISE_NEIGHBOURS)
                nb = want_w
                p = data.frame_pattern[j, first + i]
                got_w = np.array([np.asarray(x)[p] for x in w_p])
                np.testing.assert_allclose(got_w[: len(nb)], want_w, atol=1e-6)
                assert np.all(np.abs(got_w[len(nb) :]) < 1e-12)
                assert float(np.asarray(sd_p)[p]) == pytest.approx(want_sd, rel=1e-6)
    assert data.lag_pattern_s.shape[0] % 16 == 0


@pytest.mark.parametrize("octaves", [2, 3])
def test_octaves_are_the_conditional_of_the_summed_kernel(octaves):
    # the covariance written out by hand: component o has length 0.12 / 2^o and SD
    # 1.1 * 0.6^o, plus white 0.1; numpy's solver gives the conditional of frame i
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.003, 0.01, 25))
    C = 0.1**2 * np.eye(t.size)
    for o in range(octaves):
        C = C + _cov(t, 1.1 * 0.6**o, 0.12 / 2**o, 0.0)
    dt = np.r_[1e6, np.diff(t)]
    w, sd = matern32_conditional(dt[None], 1.1, 0.12, 0.1, 0.6, order=4, octaves=octaves)
    for i in (0, 2, 10, 24):
        want_w, want_sd = _numpy_conditional(C, i, 4)
        got_w = np.array([np.asarray(x)[0, i] for x in w])
        np.testing.assert_allclose(got_w[: len(want_w)], want_w, atol=1e-9)
        assert float(np.asarray(sd)[0, i]) == pytest.approx(want_sd, rel=1e-9)


def test_one_octave_and_a_zero_ratio_are_the_single_kernel():
    dt = np.r_[1e6, np.full(9, 1 / 240)]
    w1, sd1 = matern32_conditional(dt[None], 1.0, 0.1, 0.3)
    w2, sd2 = matern32_conditional(dt[None], 1.0, 0.1, 0.3, 0.0, octaves=3)
    np.testing.assert_allclose(np.asarray(sd2), np.asarray(sd1), rtol=1e-12)
    for a, b in zip(w1, w2, strict=True):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12, atol=1e-15)


def test_quiet_span_bound_is_flat_within_the_window_and_lognormal_beyond():
    # hand-worked: W = 0.8 s; a length of 0.5 s costs nothing, 1.6 s (twice W) costs
    # (ln 2 / 0.2)^2 / 2 = 6.005, and a trial without a quiet window is not bounded
    from types import SimpleNamespace

    from bayesjump.bayes.model import quiet_span_log_density

    data = SimpleNamespace(trial_quiet_span_s=np.array([0.8, 0.8, 0.0]))
    lp = np.asarray(quiet_span_log_density(data, np.array([0.5, 1.6, 5.0])))
    np.testing.assert_allclose(lp, [0.0, -6.0049, 0.0], atol=1e-3)
