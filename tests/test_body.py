"""The body term's priors (bayesjump.body, models/body/*.toml, experiments/body/learn.py)."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.body import POINTS, fit_flight, load_body_prior
from bayesjump.errors import InputError

from helpers import window_parabola


@pytest.mark.parametrize("point", POINTS)
def test_every_point_has_a_prior(point):
    p = load_body_prior(point)
    assert p.point == point
    assert p.curvature_sd > 0 and p.wave_rms_m > 0 and p.takeoff_offset_mean_m > 0


def test_unknown_point_names_the_known_ones():
    with pytest.raises(InputError, match="sacrum"):
        load_body_prior("elbow")


def test_face_spread_is_paper000s_ratio_of_the_sacrums():
    # paper 000: face SD 2.85 cm, sacrum marker SD 1.08 cm
    s, f = load_body_prior("sacrum"), load_body_prior("face")
    assert f.curvature_subject_sd / s.curvature_subject_sd == pytest.approx(2.85 / 1.08, rel=2e-3)


def test_fit_flight_reads_the_apparent_g_of_a_parabola():
    # a point falling with 9.5 m/s^2 while g is 9.81: eps = 1 - 9.5/9.81, no wave
    t = np.linspace(0.0, 0.6, 61)
    y = 1.0 + 2.0 * (t - 0.1) - 0.5 * 9.5 * (t - 0.1) ** 2
    ff = fit_flight(t, y, 0.1, 0.5, g=9.81)
    assert ff.g_eff == pytest.approx(9.5, rel=1e-9)
    assert ff.curvature == pytest.approx(1 - 9.5 / 9.81, rel=1e-9)
    assert np.max(np.abs(ff.wave_m)) < 1e-12
    assert ff.s[0] == pytest.approx(0.0) and ff.s[-1] == pytest.approx(1.0)
    # with g known the 0.31 m/s^2 of missing curvature is left over: tau^2 0.155 minus its fit
    tau = t[(t >= 0.1) & (t <= 0.5)] - 0.3
    q = 0.155 * tau**2
    q = q - np.polyval(np.polyfit(tau, q, 1), tau)
    assert ff.rms_known_g_m == pytest.approx(np.sqrt(np.mean(q**2)), rel=1e-9)


def _window(t, y, standing, t_takeoff, t_landing):
    """Paper 000's window by hand: 240 fps (cubic spline), frames around the rebound's
    apex above standing + 0.1 of the range; its parabola's 1 - g_eff / g and the apex
    above the vertex."""
    from scipy.interpolate import CubicSpline

    tt = np.arange(t[0], t[-1], 1 / 240)
    yy = CubicSpline(t, y)(tt)
    thr = standing + 0.1 * (yy.max() - yy.min())
    flight = (tt >= t_takeoff) & (tt <= t_landing)
    i = int(np.flatnonzero(flight)[np.argmax(yy[flight])])
    _, eps, apex = window_parabola(tt, yy, thr, i, g=9.81)
    return eps, apex


def test_sacrum_curvature_recomputed_from_the_real_files(shared_data):
    """The stored deficit is the two subjects' mean of the sacrum's 1 - g_eff / g over
    paper 000's window, and the apex term the mean of the apex above its vertex."""
    from bayesjump.reference import analyze_force, read_force, read_trc

    trials = {
        "Subject4": ["DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3"],
        "OpenCapUnfiltered": ["DJ1", "DJ4", "DJ5"],
    }

    def sacrum(m):
        return 0.5 * (m.marker("L.PSIS")[:, 1] + m.marker("r.PSIS")[:, 1])

    s4 = shared_data / "opencap-dj" / "Subject4"
    standing = float(np.nanmedian(sacrum(read_trc(s4 / "static1.trc"))))
    box = np.mean(
        [np.nanmedian(sacrum(read_trc(s4 / f"{n}.trc"))[:20]) for n in trials["Subject4"]]
    )
    box -= standing  # the box's height for the sacrum; the same box for both people
    means, flight_means, apexes, ss, dof = [], [], [], 0.0, 0
    u = np.linspace(0.0, 1.0, 65)
    for subject, names in trials.items():
        eps, eps_flight, apex, waves = [], [], [], []
        for n in names:
            d = shared_data / "opencap-dj" / subject
            m = read_trc(d / f"{n}.trc")
            fj = analyze_force(read_force(d / f"{n}_grf.mot"), g=9.81)[-1]
            y = sacrum(m)
            st = standing if subject == "Subject4" else float(np.nanmedian(y[:20])) - box
            e, a = _window(m.t_s, y, st, fj.t_takeoff_s, fj.t_landing_s)
            eps.append(e)
            apex.append(a)
            sel = (m.t_s >= fj.t_takeoff_s) & (m.t_s <= fj.t_landing_s)
            coef = np.polyfit(m.t_s[sel], y[sel], 2)
            eps_flight.append(1 + 2 * coef[0] / 9.81)
            s = (m.t_s[sel] - fj.t_takeoff_s) / (fj.t_landing_s - fj.t_takeoff_s)
            waves.append(np.interp(u, s, y[sel] - np.polyval(coef, m.t_s[sel])))
        means.append(np.mean(eps))
        flight_means.append(np.mean(eps_flight))
        apexes.append(np.mean(apex))
        r = np.array(waves) - np.mean(waves, axis=0)
        ss, dof = ss + np.sum(r * r), dof + (len(names) - 1) * u.size
    prior = load_body_prior("sacrum")
    assert prior.curvature_mean == pytest.approx(np.mean(means), abs=1e-4)
    assert prior.apex_mean_m == pytest.approx(np.mean(apexes), abs=2e-4)
    assert prior.apex_subject_sd_m == pytest.approx(np.std(apexes, ddof=1), abs=2e-4)
    # over the flight Subject4's sacrum falls at about 9.4 m/s^2, not 9.81, the other
    # person's at about 9.81; the window (which starts and ends in contact) shows less
    assert flight_means[0] > 0.03 and abs(flight_means[1]) < 0.01
    assert abs(means[0] - means[1]) < 0.5 * abs(flight_means[0] - flight_means[1])
    # one person's apex sits below its window's parabola, the other's above
    assert apexes[0] < -0.004 and apexes[1] > 0.004
    # the wave repeats within a person: about its person's mean it is a quarter of itself
    assert prior.wave_jump_rms_m == pytest.approx(np.sqrt(ss / dof), abs=1e-4)
    assert prior.wave_jump_rms_m < 0.4 * prior.wave_rms_m


def test_spec_body_table_turns_the_term_on_and_the_points_takeoff_is_its_prior():
    """The model's take-off offset (where the rows' free fall may begin) keeps the
    default prior; the point's own take-off height is a lognormal with the learned mean
    and SD (moment-matched by hand)."""
    import math

    from bayesjump.bayes.body import takeoff_log_params
    from bayesjump.bayes.spec import parse_model_spec, with_body
    from bayesjump.errors import ModelSpecError

    spec = parse_model_spec({"name": "t", "body": {"point": "hip_centre"}})
    assert spec.body == "hip_centre"
    default = parse_model_spec({"name": "t"}).prior("takeoff_offset_m")
    assert spec.prior("takeoff_offset_m") == default
    assert with_body(spec, "none").prior("takeoff_offset_m") == default
    b = load_body_prior("hip_centre")
    loc, scale = takeoff_log_params("hip_centre")
    mean = math.exp(loc + scale**2 / 2)
    sd = mean * math.sqrt(math.expm1(scale**2))
    assert mean == pytest.approx(b.takeoff_offset_mean_m) and sd == pytest.approx(
        b.takeoff_offset_sd_m
    )
    with pytest.raises(ModelSpecError, match=r"body\.point"):
        parse_model_spec({"name": "t", "body": {"point": "knee"}})


def test_pose_prior_is_the_hip_centres_plus_the_models_slide():
    # models/body/pose.toml (experiments/pose/mocap.py --write): the hip centre's terms,
    # the pose model's own scatter added in quadrature, never narrower
    h, p = load_body_prior("hip_centre"), load_body_prior("pose")
    assert p.curvature_subject_sd == pytest.approx(h.curvature_subject_sd, abs=1e-4)
    assert p.takeoff_offset_mean_m == pytest.approx(h.takeoff_offset_mean_m, abs=1e-4)
    assert p.curvature_jump_sd >= h.curvature_jump_sd and p.wave_rms_m >= h.wave_rms_m
    assert p.takeoff_offset_sd_m >= h.takeoff_offset_sd_m
    assert "experiments/pose/mocap.py" in p.source


def test_body_term_is_one_check_for_the_simulator_and_the_model(tmp_path):
    """A body term is none, a shipped point or an existing .toml; the simulator's
    perturbations and the model's spec take the same answer from the same check."""
    from bayesjump.bayes.spec import load_model_spec, with_body
    from bayesjump.body import body_term
    from bayesjump.errors import ConfigError, InputError
    from bayesjump.simulate import Perturbations

    prior = tmp_path / "mine.toml"
    prior.write_text("point = 'mine'\n")
    assert [body_term(v) for v in ("none", "sacrum", "pose")] == ["none", "sacrum", "pose"]
    assert body_term(prior) == str(prior)
    want = (
        "body must be none, one of sacrum, hip_centre, face, pose or a body prior file "
        "(.toml), not 'knee'"
    )
    spec = load_model_spec("hierarchical")
    for make in (body_term, lambda v: Perturbations(body=v), lambda v: with_body(spec, v)):
        with pytest.raises(ConfigError) as e:
            make("knee")
        assert str(e.value) == want
        with pytest.raises(InputError) as e:
            make(str(tmp_path / "missing.toml"))
        assert str(e.value) == f"{tmp_path / 'missing.toml'}: no body prior file there"
    assert Perturbations(body="hip_centre").body == "hip_centre"
    assert with_body(spec, "hip_centre").body == "hip_centre"
