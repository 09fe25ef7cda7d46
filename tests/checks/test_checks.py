"""Outlier checks: hand-worked discrepancies, calibration on clean data, detection."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.checks import (
    check_jump,
    discrepancies,
    fit_parabola_ar1,
    pareto_k,
    standing_noise,
)
from bayesjump.checks.parabola import standing_residuals

FPS = 240.0


def test_discrepancies_by_hand():
    """r = [1, -1, 2, -2] at t = 0..3, apex at 1.5: RMSE sqrt(10/4); max 2;
    lag-1 (1*-1 + -1*2 + 2*-2) / 10 = -0.7; |mean(1,-1) - mean(2,-2)| = 0."""
    d = discrepancies(np.array([[1.0, -1, 2, -2]]), np.arange(4.0), np.array([1.5]))
    assert d[0] == pytest.approx([np.sqrt(2.5), 2.0, -0.7, 0.0])
    d2 = discrepancies(np.array([[1.0, 1, -1, -1]]), np.arange(4.0), np.array([1.5]))
    assert d2[0, 3] == pytest.approx(2.0)  # rise +1, fall -1


def _flight(rng, n=110, sigma=1.0, rho=0.0):
    t = np.arange(n) / FPS
    t = t - t.mean()
    truth = 150.0 * t**2 - 3.0 * t + 600.0  # a = g / (2 k), rows down
    e = np.empty(n)
    e[0] = rng.normal(0, sigma)
    for i in range(1, n):
        e[i] = rho * e[i - 1] + np.sqrt(1 - rho**2) * rng.normal(0, sigma)
    return t, truth, truth + e


def test_parabola_posterior_covers_truth():
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(100):
        t, _, y = _flight(rng, sigma=1.0, rho=0.5)
        post = fit_parabola_ar1(t, y, sigma_px=1.0, rho=0.5, dt_s=1 / FPS, n_draws=400, rng=rng)
        lo, hi = np.percentile(post.coef[:, 0], [5, 95])
        hits += lo < 150.0 < hi
    assert hits / 100 == pytest.approx(0.90, abs=0.08)


def test_clean_jumps_are_rarely_flagged_and_p_uniform():
    """White noise, correctly known: p-values of the residual checks are uniform,
    so the fraction below 0.05 is about 5 %."""
    rng = np.random.default_rng(2)
    ps, flagged = [], 0
    for _ in range(150):
        t, _, y = _flight(rng)
        post = fit_parabola_ar1(t, y, sigma_px=1.0, rho=0.0, dt_s=1 / FPS, n_draws=400, rng=rng)
        c = check_jump(
            t, y, t_apex_s=post.t_apex_ls_s, resid_obs=post.resid_obs, resid_rep=post.resid_rep
        )
        ps.append(c.p["rmse"])
        flagged += bool(c.flag)
    assert np.mean(np.asarray(ps) < 0.05) == pytest.approx(0.05, abs=0.04)
    assert flagged / 150 <= 0.05


@pytest.mark.parametrize(
    ("kind", "word"),
    [("bump", "waves"), ("step", "marker slip"), ("glitch", "far off")],
)
def test_artifacts_are_flagged_with_a_reason(kind, word):
    rng = np.random.default_rng(3)
    t, _, y = _flight(rng)
    if kind == "bump":  # head nod: 8 px smooth bump after the apex
        y = y - 8.0 * np.exp(-0.5 * ((t - 0.06) / 0.03) ** 2)
    elif kind == "step":  # marker slip: 5 px step after the apex
        y = y + 5.0 * (t > 0.02)
    else:  # one frame 12 px off
        y[30] += 12.0
    post = fit_parabola_ar1(t, y, sigma_px=1.0, rho=0.0, dt_s=1 / FPS, n_draws=1000, rng=rng)
    c = check_jump(
        t, y, t_apex_s=post.t_apex_ls_s, resid_obs=post.resid_obs, resid_rep=post.resid_rep
    )
    assert c.flag and word in c.flag
    assert c.score > 4


def test_model_based_ppc_path():
    """Generic inputs from any model: mu and y_rep draws."""
    rng = np.random.default_rng(4)
    t, truth, y = _flight(rng)
    mu = truth[None, :] + rng.normal(0, 0.05, (500, 1))
    y_rep = mu + rng.normal(0, 1.0, mu.shape)
    c = check_jump(t, y, mu, y_rep, np.zeros(500))
    assert not c.flag
    y2 = y.copy()
    y2[10] += 15
    c2 = check_jump(t, y2, mu, y_rep, np.zeros(500))
    assert "far off" in c2.flag


def test_pareto_k_finds_the_influential_observation():
    """Normal mean model, 20 points, one at 10 sd: the posterior draws of the mean
    come from the full-data posterior; leaving the outlier out shifts the mean a lot,
    so its k is large; the others stay below 0.5."""
    rng = np.random.default_rng(5)
    x = rng.normal(0, 1, 20)
    x[7] = 10.0
    mu = rng.normal(x.mean(), 1 / np.sqrt(20), (2, 500))
    ll = -0.5 * (x[None, None, :] - mu[..., None]) ** 2 - 0.5 * np.log(2 * np.pi)
    k, elpd = pareto_k(ll)
    assert k[7] > 0.7 and np.max(np.delete(k, 7)) < 0.5
    assert elpd[7] < np.min(np.delete(elpd, 7))
    kg, _ = pareto_k(ll, groups=np.repeat([1, 2], 10))
    assert kg[0] > 0.7 and kg[1] < 0.5


def test_standing_noise_estimates():
    rng = np.random.default_rng(6)
    n = 4000
    e = np.empty(n)
    e[0] = 0
    for i in range(1, n):
        e[i] = 0.8 * e[i - 1] + np.sqrt(1 - 0.64) * rng.normal(0, 1.5)
    t = np.arange(n) / FPS
    sigma, rho, dt = standing_noise(t, 500 + 3.0 * t + e)  # slow sway removed
    assert sigma == pytest.approx(1.5, rel=0.08)
    assert rho == pytest.approx(0.8, abs=0.03)
    assert dt == pytest.approx(1 / FPS)
    assert standing_residuals(t, 500 + e).std() == pytest.approx(e.std(), rel=0.01)


def test_check_figure(tmp_path):
    from bayesjump.plots.agreement import save_figure
    from bayesjump.plots.checks import jump_check_figure

    rng = np.random.default_rng(7)
    t, _, y = _flight(rng)
    post = fit_parabola_ar1(t, y, sigma_px=1.0, rho=0.0, dt_s=1 / FPS, n_draws=200, rng=rng)
    c = check_jump(
        t, y, t_apex_s=post.t_apex_ls_s, resid_obs=post.resid_obs, resid_rep=post.resid_rep
    )
    fig = jump_check_figure(t, y, post.mu, post.y_rep, check=c, title="jump 1")
    out = save_figure(fig, tmp_path / "c.png")
    assert out.stat().st_size > 10_000


def test_check_rows_on_a_simulated_trial():
    """Classic results of a simulated clean trial plus one 2 cm glitch: the jump table
    rows gain the check columns, the glitched jump alone is flagged."""
    import dataclasses

    from bayesjump.checks import CHECK_COLUMNS, check_rows
    from bayesjump.classic import analyze_trajectory
    from bayesjump.simulate import Perturbations, simulate_trial

    rng = np.random.default_rng(8)
    traj, truth = simulate_trial(
        [0.3, 0.32, 0.28],
        standing_m=1.0,
        rng=rng,
        perturbations=Perturbations(noise="fractal", noise_px=1.0),
    )
    g = float(traj.meta["g"])
    y = np.asarray(traj.y_px, float).copy()
    i = int(np.searchsorted(traj.t_s, truth[1]["t_apex_s"] + 0.1))
    y[i] += 0.02 * float(traj.meta["focal_px"]) / 2.5  # 2 cm at 2.5 m
    traj = dataclasses.replace(traj, y_px=y)
    rows = check_rows(traj, analyze_trajectory(traj, g=g), n_draws=300)
    assert len(rows) == 3 and all(set(CHECK_COLUMNS) <= set(r) for r in rows)
    assert [bool(r["outlier_flag"]) for r in rows] == [False, True, False]
    assert "far off" in rows[1]["outlier_flag"]


def test_pareto_k_from_a_datatree_per_jump():
    """The hierarchical fit's form: a DataTree whose log_likelihood holds one summed
    value per jump; a jump whose rows are far off gets the large k."""
    import arviz as az

    rng = np.random.default_rng(9)
    x = rng.normal(0, 1, 12)
    x[3] = 9.0
    mu = rng.normal(x.mean(), 1 / np.sqrt(12), (2, 400))
    ll = -0.5 * (x[None, None, :] - mu[..., None]) ** 2
    tree = az.from_dict(
        {"posterior": {"mu": mu}, "log_likelihood": {"rows": ll}}, dims={"rows": ["jump"]}
    )
    k, _ = pareto_k(tree)
    assert k.shape == (12,) and int(np.argmax(k)) == 3 and k[3] > 0.7


def _wavy_session(rng, n_jumps=5, wave_px=5.0):
    """Jumps whose marker is not ballistic: parabola + a shared ~4.5 Hz wave (the shape
    the real opencap-dj sacrum shows, experiments/realdata) of jump-to-jump varying
    amplitude, plus white tracking noise of SD 0.7 px."""
    flights = []
    for _ in range(n_jumps):
        n = int(rng.integers(100, 112))
        t = np.arange(n) / FPS
        u = 2 * t / t[-1] - 1
        wave = wave_px * rng.uniform(0.8, 1.2) * np.cos(2 * np.pi * 1.1 * (u + 1))
        y = 150.0 * (t - t.mean()) ** 2 + 600.0 + wave + rng.normal(0, 0.7, n)
        flights.append((t, y))
    ts = np.arange(480) / FPS
    return flights, [(ts, 500.0 + rng.normal(0, 0.7, ts.size))]


def test_shared_shape_by_hand():
    from bayesjump.checks._score import _shared_shape

    u = np.linspace(-1, 1, 80)
    c = np.sin(3 * u)
    assert _shared_shape([(u, c), (u, 2 * c), (u, 0.5 * c)]) == pytest.approx(1.0)
    # three alike and one unrelated: the median correlation with the median curve stays high
    assert _shared_shape([(u, c), (u, 1.2 * c), (u, 0.9 * c), (u, np.cos(7 * u))]) > 0.9
    assert _shared_shape([(u, np.sin(3 * u)), (u, np.cos(5 * u))]) < 0.7


def test_session_stage_tolerates_shared_non_ballistic_motion():
    """Against tracking noise alone every wavy jump is flagged; compared with the
    session (template + reference level) only the jump with a 12 px glitch is, and its
    reason says it is unlike the others."""
    from bayesjump.checks import check_flights

    rng = np.random.default_rng(10)
    flights, noise = _wavy_session(rng)
    t, y = flights[2]
    y = y.copy()
    y[40:42] += 12.0  # 2 frames 12 px off (a 2 cm glitch at ~2.6 m)
    flights[2] = (t, y)
    alone = check_flights(flights, noise, rng=rng, n_draws=300, session=False)
    assert all(c.flag for c in alone)
    both = check_flights(flights, noise, rng=rng, n_draws=300)
    assert [bool(c.flag) for c in both] == [False, False, True, False, False]
    assert "far off" in both[2].flag and "unlike the other 4 jumps" in both[2].flag
    assert all(c.basis.startswith("4 other jumps") for c in both)
    assert all(c.score_abs >= c.score for c in both)


def test_session_template_absorbs_the_shared_shape_only():
    """With the template, the shared wave leaves residuals at the noise level (RMSE
    z within 2 of white noise's); a 2 cm marker slip (12 px step) in one jump is not
    absorbed."""
    from bayesjump.checks import check_flights

    rng = np.random.default_rng(11)
    flights, noise = _wavy_session(rng)
    t, y = flights[0]
    flights[0] = (t, y + 12.0 * (t > 0.6 * t[-1]))
    out = check_flights(flights, noise, rng=rng, n_draws=300, session="template")
    assert all(abs(c.z["rmse"]) < 2 for c in out[1:])
    assert out[0].z["rmse"] > 10 and out[0].score > 3 * max(c.score for c in out[1:])
    assert "marker slip" in out[0].flag or "waves" in out[0].flag


def test_session_scale_is_unbiased_and_predictive_for_normal_references():
    """Against n normal references, (new - median) / session_scale has SD 1 (+-5 %).

    Independent truth by simulation: 200 000 sessions of n = 3..8 standard normal jumps
    plus one new jump from the same distribution.
    """
    from bayesjump.checks._score import session_scale

    rng = np.random.default_rng(11)
    for n in range(3, 9):
        ref = rng.standard_normal((n, 200_000))
        new = rng.standard_normal(200_000)
        med = np.median(ref, axis=0)
        s = session_scale(ref, med)
        # the scale is unbiased for the predictive SD sqrt(1 + var(median)): the ratio
        # of the mean scale to the new value's SD about the median is 1
        assert abs(np.mean(s) / np.std(new - med) - 1.0) < 0.05, n
        # the plain MAD of 5 others was low by 18 %: too many clean jumps flagged
    ref = rng.standard_normal((5, 200_000))
    plain = 1.4826 * np.median(np.abs(ref - np.median(ref, axis=0)), axis=0)
    assert np.mean(plain) < 0.85
