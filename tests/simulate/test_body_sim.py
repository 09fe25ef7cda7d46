"""The simulator's body term (bayesjump.simulate.body): drawn from the learned prior."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bayesjump.body import fit_flight, load_body_prior
from bayesjump.simulate import Perturbations, simulate_trial
from bayesjump.simulate.body import draw_body

from helpers import window_parabola

G = 9.81


def _one_jump(t2=1.0, T=0.4):
    ph = {"t2": np.array([t2]), "t3": np.array([t2 + T]), "t_apex": np.array([t2 + T / 2])}
    return ph, np.arange(0.0, 2.0, 1 / 1000)


def test_curvature_alone_gives_the_apparent_g_and_lowers_the_apex():
    # no spread and no wave: the point is a parabola with g (1 - mean), and its rise from
    # take-off to apex is the CoM's g T^2 / 8 times (1 - mean)
    p = dataclasses.replace(
        load_body_prior("sacrum"), curvature_subject_sd=0.0, curvature_jump_sd=0.0, wave_rms_m=0.0
    )
    ph, t = _one_jump()
    d = draw_body(np.random.default_rng(1), t, ph, np.array([0.3]), g=G, prior=p, person_z=0.0)
    tau = t - 1.2
    com = 0.3 - 0.5 * G * tau**2
    ff = fit_flight(t, com + d.delta_m, 1.0, 1.4, g=G)
    assert ff.g_eff == pytest.approx(G * (1 - p.curvature_mean), rel=1e-9)
    h_air = G * 0.4**2 / 8
    assert d.point_height_m[0] == pytest.approx(0.3 - p.curvature_mean * h_air, abs=1e-7)
    assert np.all(d.delta_m[(t < 1.0) | (t > 1.4)] == 0.0)


def test_wave_has_the_learned_rms_and_leaves_the_curvature_alone():
    p = dataclasses.replace(
        load_body_prior("sacrum"), curvature_subject_sd=0.0, curvature_jump_sd=0.0
    )
    ph, t = _one_jump()
    rng = np.random.default_rng(3)
    rms, geff = [], []
    for _ in range(200):
        d = draw_body(rng, t, ph, np.array([0.3]), g=G, prior=p, person_z=0.0)
        ff = fit_flight(t, 0.3 - 0.5 * G * (t - 1.2) ** 2 + d.delta_m, 1.0, 1.4, g=G)
        rms.append(np.sqrt(np.mean(ff.wave_m**2)))
        geff.append(ff.g_eff)
    assert np.sqrt(np.mean(np.square(rms))) == pytest.approx(p.wave_rms_m, rel=0.1)
    assert np.mean(geff) == pytest.approx(G * (1 - p.curvature_mean), rel=2e-3)


def test_a_persons_waves_repeat_and_another_persons_do_not():
    # with a person seed each jump's wave is sqrt(1 - q) of the person's plus sqrt(q) of
    # its own, q = (jump RMS / RMS)^2: two jumps of one person correlate by about 1 - q
    p = dataclasses.replace(
        load_body_prior("sacrum"), curvature_subject_sd=0.0, curvature_jump_sd=0.0
    )
    q = (p.wave_jump_rms_m / p.wave_rms_m) ** 2
    ph, t = _one_jump()
    sel = (t >= 1.0) & (t <= 1.4)

    def wave(rng, seed):
        d = draw_body(rng, t, ph, np.array([0.3]), g=G, prior=p, person_z=0.0, person_seed=seed)
        return d.delta_m[sel] - np.polyval(np.polyfit(t[sel], d.delta_m[sel], 2), t[sel])

    rng = np.random.default_rng(7)
    same = [np.corrcoef(wave(rng, s), wave(rng, s))[0, 1] for s in range(40)]
    other = [np.corrcoef(wave(rng, s), wave(rng, s + 100))[0, 1] for s in range(40)]
    assert np.median(same) == pytest.approx(1 - q, abs=0.08)
    assert abs(np.median(other)) < 0.3


def test_simulate_trial_switches_the_body_on_and_is_seeded():
    kw = dict(standing_m=1.0, fps=120.0)
    off = Perturbations()
    on = dataclasses.replace(off, body="sacrum", body_person_z=1.0)
    _, t_off = simulate_trial([0.3], rng=np.random.default_rng(5), perturbations=off, **kw)
    tr1, t_on = simulate_trial([0.3], rng=np.random.default_rng(5), perturbations=on, **kw)
    tr2, _ = simulate_trial([0.3], rng=np.random.default_rng(5), perturbations=on, **kw)
    assert t_off[0]["body"] == "none" and t_off[0]["height_true_m"] == pytest.approx(0.3)
    assert t_on[0]["height_com_m"] == pytest.approx(0.3)
    s = load_body_prior("sacrum")
    assert t_on[0]["body_curvature"] == pytest.approx(
        s.curvature_mean + s.curvature_subject_sd, abs=4 * s.curvature_jump_sd
    )
    # the point's rise is the CoM's less eps times the rise after take-off (+- the wave)
    h_air = 0.3 - t_on[0]["takeoff_offset_m"]
    assert t_on[0]["height_true_m"] == pytest.approx(
        0.3 - t_on[0]["body_curvature"] * h_air, abs=3 * s.wave_rms_m
    )
    np.testing.assert_array_equal(tr1.y_px, tr2.y_px)


def test_unknown_body_point_is_refused():
    with pytest.raises(ValueError, match="body"):
        Perturbations(body="knee")


def test_a_body_point_seen_through_paper000s_window_has_the_drawn_deficit_and_apex():
    """The prior was learned over paper 000's window (which starts and ends in contact:
    the sacrum leaves the ground 12-17 cm up). The simulated point, through the same
    window by hand (frames around the apex above standing + 0.1 of the trial's range; a
    parabola), falls with g (1 - drawn eps) and its top sits the drawn apex term above
    the parabola's vertex; it leaves the ground at the learned height."""
    from bayesjump.simulate import simulate_study
    from bayesjump.simulate.study import Spread, StudyConfig

    cfg = StudyConfig(
        n_subjects=4,
        n_jumps=3,
        perturbations=Perturbations(noise="none", noise_px=0.0, body="sacrum"),
        spread=Spread(drift_subject_sd_m=0.0, drift_jump_sd_m=0.0),
    )
    prior = load_body_prior("sacrum")
    n, offsets = 0, []
    for sim in simulate_study(cfg, rng=np.random.default_rng(3)):
        t, y = sim.trajectory.t_s, sim.trajectory.extra["Y_m"]
        st = sim.truth[0]["standing_com_m"]
        thr = st + 0.1 * (y.max() - y.min())
        for tr in sim.truth:
            i = int(np.argmin(np.abs(t - tr["t_apex_s"])))
            (lo, _), eps, apex = window_parabola(t, y, thr, i, g=cfg.g)
            assert eps == pytest.approx(tr["body_curvature"], abs=3e-3)
            assert apex == pytest.approx(tr["body_apex_m"], abs=1e-3)
            assert t[lo] < tr["t_takeoff_s"]  # the window starts in contact
            offsets.append(tr["takeoff_offset_m"])
            n += 1
    assert n == 12
    assert np.mean(offsets) == pytest.approx(prior.takeoff_offset_mean_m, abs=0.03)
