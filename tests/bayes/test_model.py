"""The model's mean function against hand pinhole equations; data layout; init."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import synth

from bayesjump.bayes.data import MAX_STANDING_FRAMES, build_study_data, thin_indices
from bayesjump.bayes.model import BayesModel, focal_prior, noise_coordinates, predict_rows
from bayesjump.bayes.spec import load_model_spec
from bayesjump.classic import ClassicConfig
from bayesjump.errors import FitError


@pytest.mark.parametrize(("pitch", "drift"), [(0.0, 0.0), (4.0, 0.0), (0.0, 0.15), (-3.0, -0.1)])
def test_predicted_rows_equal_hand_pinhole_at_the_truth(pitch, drift):
    rng = np.random.default_rng(2)
    jumps, trials, h = synth.make_study(
        n_subjects=1, n_jumps=2, pitch_deg=pitch, drift_mean_m=drift, noise_px=0.0, rng=rng
    )
    # noise-free rows; the truth of synth: CoM 0.95..1.05 m, camera 1 m, d = 2.5 m
    data = build_study_data(jumps, trials)
    J = data.n_jumps
    # standing rows are exact (no noise): the true standing row is the data's
    r0 = np.array([j.y_stand_px[0] for j in jumps])
    t_apex = np.array([j.extra["t_apex_true_s"] for j in jumps])
    rows, _ = predict_rows(
        data,
        focal=jnp.full(J, synth.F),
        pitch_deg=jnp.full(J, pitch),
        distance_m=jnp.full(J, 2.5),
        standing_row_px=jnp.asarray(r0),
        apex_height_m=jnp.asarray(h),
        apex_time_offset_s=jnp.asarray(t_apex - data.init_t_apex_s),
        drift_m=jnp.full(J, drift),
    )
    err = np.where(data.mask, np.asarray(rows) - data.y_px, 0.0)
    assert np.max(np.abs(err)) < 1e-6


def test_predicted_rows_and_sizes_equal_the_simulator_at_its_truth():
    """The model's camera, flight and drift (predict_rows) against the simulator's own
    (bayesjump.simulate: motion phases, depth profile, camera.project), noise off, at
    1 m with 5 deg pitch and drifts up to ~40 cm, the marker's size channel included.
    A frame-interpolated drift truth (the old ``drift_flight_m``) is off by ~0.5 px here.
    """
    from bayesjump.bayes.study import prepare_study
    from bayesjump.camera import project
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=2,
        n_jumps=4,
        perturbations=Perturbations(noise="none", distance_m=1.0, pitch_deg=5.0),
        spread=Spread(drift_subject_sd_m=0.1, drift_jump_sd_m=0.15),
    )
    sims = simulate_study(cfg, rng=np.random.default_rng([2026, 2, 3]))
    items = [(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims]
    truth = {(str(s.subject), str(s.trial)): s.truth for s in sims}
    # paper 000's fixed 1 s window next to the jump: the adaptive default takes the
    # longest still stretch, which here includes the subject's slow walk back to the
    # take-off spot (rows moving about 1 px), and this test is about the forward model
    data = prepare_study(items, classic_config=ClassicConfig.paper000()).data
    tr = [
        min(truth[(j.subject, j.trial)], key=lambda r, j=j: abs(r["t_apex_s"] - j.t_apex_s))
        for j in data.jumps
    ]
    assert max(abs(r["drift_flight_m"]) for r in tr) > 0.3
    a = lambda k: jnp.array([float(r[k]) for r in tr])  # noqa: E731
    jt = np.asarray(data.jump_trial)
    # the standing frames the data use show the subject at the take-off spot, or where
    # they landed (take-off distance plus the flight's drift) when they follow the landing
    after = np.asarray(data.standing_after)
    _, r_stand = project(
        0.0,
        a("standing_com_m"),
        a("distance_m") + np.where(after, a("drift_flight_m"), 0.0),
        focal_px=a("focal_px"),
        image_w_px=np.asarray(data.image_w_px)[jt],
        image_h_px=np.asarray(data.image_h_px)[jt],
        camera_height_m=a("camera_height_m"),
        pitch_deg=a("pitch_deg"),
    )
    rows, zc = predict_rows(
        data,
        focal=a("focal_px"),
        pitch_deg=a("pitch_deg"),
        distance_m=a("distance_m"),
        standing_row_px=r_stand,
        apex_height_m=a("height_true_m"),
        apex_time_offset_s=a("t_apex_s") - jnp.asarray(data.init_t_apex_s),
        drift_m=a("drift_flight_m"),
        takeoff_offset_m=a("takeoff_offset_m"),
    )
    err = np.where(data.mask, data.y_px - np.asarray(rows), 0.0)
    assert np.max(np.abs(err)) < 1e-8
    size = np.asarray(a("focal_px") * a("marker_side_m"))[:, None] / np.asarray(zc)
    err = np.where(data.size_mask, data.size_px - size, 0.0)
    assert np.max(np.abs(err)) < 1e-8


@pytest.mark.parametrize("h_to", [0.02, 0.29])
def test_drift_runs_over_the_flight_and_at_least_the_free_fall_frames(h_to):
    """Depth in flight, pitch 0 (camera depth = horizontal distance), by hand:
    Z = d + dd (tau / T + 1/2) with T = 2 sqrt(2 (h - h_to) / g) while that flight
    covers the free-fall frames, else T = their span around the apex (the body is in the
    air at least while the rows show free fall)."""
    rng = np.random.default_rng(4)
    jumps, trials, h = synth.make_study(n_subjects=1, n_jumps=1, noise_px=0.0, rng=rng)
    data = build_study_data(jumps, trials)
    fl = np.asarray(data.flight[0]) & np.asarray(data.mask[0])
    t = np.asarray(data.t_rel_s[0])
    g, d, dd = float(data.g[0]), 2.5, 0.1
    h_j = float(h[0])
    _, zc = predict_rows(
        data,
        focal=jnp.full(1, synth.F),
        pitch_deg=jnp.zeros(1),
        distance_m=jnp.full(1, d),
        standing_row_px=jnp.asarray([jumps[0].y_stand_px[0]]),
        apex_height_m=jnp.asarray([h_j]),
        apex_time_offset_s=jnp.zeros(1),
        drift_m=jnp.full(1, dd),
        takeoff_offset_m=jnp.full(1, h_to),
    )
    span_half = np.max(np.abs(t[fl]))
    T_flight = 2.0 * math.sqrt(2.0 * (h_j - h_to) / g)
    T = max(T_flight, 2.0 * span_half)
    assert (T_flight > 2.0 * span_half) == (h_to == 0.02)  # the floor acts in the second case only
    np.testing.assert_allclose(np.asarray(zc[0])[fl], d + dd * (t[fl] / T + 0.5), atol=1e-12)
    z_stand = np.asarray(zc[0])[~np.asarray(data.flight[0]) & np.asarray(data.mask[0])]
    np.testing.assert_allclose(z_stand, d, atol=1e-12)


def _tau_ff_by_frames(data, j: int, ta: float) -> float:
    """Brute force: the longest time from apex time ``ta`` to any free-fall frame of jump j."""
    fl = np.asarray(data.flight[j]) & np.asarray(data.mask[j])
    return float(np.max(np.abs(np.asarray(data.t_rel_s[j])[fl] - ta)))


def test_takeoff_window_penalises_a_fall_shorter_than_the_free_fall_frames():
    """By hand: the free-fall frames reach tau_ff from the apex, so the CoM falls at
    least g tau_ff^2 / 2 from the apex to take-off height; 2 cm short costs
    -(2 / 1)^2 / 2 = -2 (scale 1 cm), 1 cm to spare costs nothing."""
    from bayesjump.bayes.model import takeoff_window_log_density

    rng = np.random.default_rng(4)
    jumps, trials, h = synth.make_study(n_subjects=1, n_jumps=1, noise_px=0.0, rng=rng)
    data = build_study_data(jumps, trials)
    ta = 0.004
    tau_ff = _tau_ff_by_frames(data, 0, ta)
    fall = 0.5 * float(data.g[0]) * tau_ff**2
    h_j = float(h[0])
    lp = lambda h_to: float(  # noqa: E731
        takeoff_window_log_density(data, jnp.array([h_j]), jnp.array([ta]), jnp.array([h_to]))[0]
    )
    assert lp(h_j - fall + 0.02) == pytest.approx(-2.0, rel=1e-9)
    assert lp(h_j - fall - 0.01) == 0.0
    assert lp(0.0) == 0.0  # synth's jumps: take-off from standing covers the frames


def test_free_fall_window_from_its_ends_equals_the_longest_frame_time():
    """The data keep each jump's first and last free-fall time (thinned frames keep both
    ends); from them, the longest time from any apex time to a free-fall frame equals the
    brute-force maximum over the frames, apex inside the window or outside it."""
    from bayesjump.bayes.model import _free_fall_half_window_s

    rng = np.random.default_rng(5)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=3, rng=rng)
    data = build_study_data(jumps, trials, max_flight_frames=20)
    for j, jump in enumerate(jumps):
        t_ff = np.asarray(jump.t_flight_s, float) - jump.t_apex_s
        assert data.flight_first_s[j] == pytest.approx(t_ff[0], abs=1e-12)
        assert data.flight_last_s[j] == pytest.approx(t_ff[-1], abs=1e-12)
    for ta in (-0.5, -0.01, 0.0, 0.03, 0.4):
        ta_j = np.full(data.n_jumps, ta)
        brute = [_tau_ff_by_frames(data, j, ta) for j in range(data.n_jumps)]
        got = np.asarray(_free_fall_half_window_s(data, jnp.asarray(ta_j)))
        np.testing.assert_allclose(got, brute, rtol=0, atol=1e-12)


def test_the_model_charges_each_jump_its_own_take_off_shortfall():
    """The joint density carries the bound per jump, with its trial's take-off offset:
    at offsets of 0.9 and 1.1 m (above every apex) it is the hand-computed sum of
    -((g tau_ff^2 / 2 - (h - h_to)) / 1 cm)^2 / 2 over the jumps, tau_ff from their frames."""
    from numpyro.handlers import seed, substitute, trace

    rng = np.random.default_rng(1)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=2, rng=rng, with_size=True)
    data = build_study_data(jumps, trials)
    m = BayesModel(load_model_spec("hierarchical"))
    init = m.init_values(data)
    h_to_c = np.array([0.9, 1.1])
    init["takeoff_offset_m"] = jnp.asarray(h_to_c)
    tr = trace(substitute(seed(m, 0), data=init)).get_trace(data)
    h = np.asarray(tr["height_m"]["value"])
    ta = np.asarray(tr["apex_time_offset_s"]["value"])
    expect = 0.0
    for j in range(data.n_jumps):
        tau_ff = _tau_ff_by_frames(data, j, ta[j])
        short = 0.5 * float(data.g[data.jump_trial[j]]) * tau_ff**2 - (
            h[j] - h_to_c[data.jump_trial[j]]
        )
        expect += -0.5 * (short / 0.01) ** 2
    assert len(set(np.asarray(data.jump_trial).tolist())) == 2
    got = float(tr["takeoff_window"]["fn"].log_factor)
    assert got == pytest.approx(expect, rel=1e-9)
    assert got < -1e3


def test_the_model_bounds_each_trials_noise_length_by_its_longest_quiet_window():
    """The joint density carries -(log(l / W) / 0.2)^2 / 2 per trial whose smooth-noise
    length l exceeds W, the longest span of its jumps' standing frames (by hand from the
    frames), and nothing for a trial whose length is inside its window."""
    from numpyro.handlers import seed, substitute, trace

    rng = np.random.default_rng(2)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=2, rng=rng, with_size=True)
    data = build_study_data(jumps, trials)
    m = BayesModel(load_model_spec("hierarchical"))
    init = m.init_values(data)
    # at a fixed slope and ratio the length scales with the total smooth SD: trial 0's
    # length x 60 (3 s, beyond its window), trial 1's as it was (0.05 s, inside)
    init["noise_log_sd"] = init["noise_log_sd"] + jnp.array([math.log(60.0), 0.0])
    tr = trace(substitute(seed(m, 0), data=init)).get_trace(data)
    length = np.asarray(tr["noise_length_s"]["value"])
    w = np.zeros(data.n_trials)
    for j, jump in zip(data.jump_trial, data.jumps, strict=True):
        t = np.asarray(jump.t_stand_s)
        w[j] = max(w[j], t.max() - t.min())
    assert length[0] > w[0] and length[1] < w[1]
    expect = -0.5 * (math.log(length[0] / w[0]) / 0.2) ** 2
    got = float(tr["noise_quiet_span"]["fn"].log_factor)
    assert got == pytest.approx(expect, rel=1e-9)
    assert got < -5.0


def test_noise_start_is_the_standing_rms_when_the_flight_fit_is_misfit():
    """Hand-worked: standing rows on a line plus +-0.5 px in the pattern + - - + + - - +
    (orthogonal to a line on 8 even frames), so their RMS about a line is 0.5 px."""
    import dataclasses

    from bayesjump.bayes.data import _noise_start_px

    rng = np.random.default_rng(0)
    (j,), _, _ = synth.make_study(n_subjects=1, n_jumps=1, rng=rng)
    t = np.arange(8) / 240.0
    y = 700.0 + 30.0 * t + 0.5 * np.array([1, -1, -1, 1, 1, -1, -1, 1])
    stand = dict(t_stand_s=t, y_stand_px=y)
    assert _noise_start_px(dataclasses.replace(j, **stand, rmse_px=9.0)) == pytest.approx(0.5)
    assert _noise_start_px(dataclasses.replace(j, **stand, rmse_px=0.3)) == 0.3
    line = dict(t_stand_s=t, y_stand_px=700.0 + 30.0 * t)
    assert _noise_start_px(dataclasses.replace(j, **line, rmse_px=9.0)) == 0.05  # floor
    few = dict(t_stand_s=t[:4], y_stand_px=y[:4])  # too few standing frames: the RMSE
    assert _noise_start_px(dataclasses.replace(j, **few, rmse_px=9.0)) == 9.0


def test_layout_pads_and_masks():
    rng = np.random.default_rng(0)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=2, rng=rng, with_size=True)
    d = build_study_data(jumps, trials, max_standing_frames=10)
    assert d.y_px.shape[0] == 4 and d.y_px.shape[1] % 64 == 0
    assert d.mask.sum(axis=1).tolist() == [
        min(10, len(j.t_stand_s)) + len(j.t_flight_s) for j in jumps
    ]
    # the first flight frame is not AR(1)-linked to the standing phase
    for i in range(4):
        first_flight = np.flatnonzero(d.flight[i])[0]
        assert d.dt_s[i, first_flight] == 1e6 and d.dt_s[i, 0] == 1e6
    assert d.has_size and list(d.jump_trial) == [0, 0, 1, 1]
    assert thin_indices(5, 10).tolist() == [0, 1, 2, 3, 4]
    assert thin_indices(100, 3).tolist() == [0, 50, 99]


def test_no_jumps_is_a_fit_error():
    with pytest.raises(FitError, match="no jump"):
        build_study_data([], [])


@pytest.mark.parametrize("for_sampling", [False, True])
@pytest.mark.parametrize("name", ["webering", "perspective", "hierarchical"])
def test_init_values_are_finite_and_cover_the_sample_sites(name, for_sampling):
    from numpyro.handlers import seed, substitute, trace

    rng = np.random.default_rng(1)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=2, rng=rng, with_size=True)
    data = build_study_data(jumps, trials)
    m = BayesModel(load_model_spec(name), for_sampling=for_sampling)
    init = m.init_values(data)
    # (the noise terms have an improper base density: substitute rather than sample)
    tr = trace(substitute(seed(m, 0), data=init)).get_trace(data)
    sites = {k for k, v in tr.items() if v["type"] == "sample" and not v["is_observed"]}
    assert sites == set(init)
    assert all(bool(jnp.all(jnp.isfinite(v))) for v in init.values())
    assert math.isfinite(float(sum(jnp.sum(v) for v in init.values())))


def test_sampling_coordinates_are_the_same_model():
    """NUTS's drift coordinates vs the MAP's: log densities differ by the Jacobian.

    MAP: drift_j = mu + sd z_j (z standard normal). NUTS: drift_j = d_j r_j with a flat
    base on r and the normal prior of drift_j as a factor, so p(r) = p(drift) d_j and
    p(drift) = p(z) / sd: at the same drifts the NUTS log joint is the MAP one minus
    J log sd plus sum_j log d_j (by hand).
    """
    from numpyro.handlers import substitute, trace
    from numpyro.infer.util import log_density

    rng = np.random.default_rng(3)
    jumps, trials, _ = synth.make_study(n_subjects=2, n_jumps=3, rng=rng, with_size=True)
    data = build_study_data(jumps, trials)
    spec = load_model_spec("hierarchical")
    nc, c = BayesModel(spec), BayesModel(spec, for_sampling=True)
    v = dict(nc.init_values(data))
    v["drift_mean_m"] = jnp.array([0.04, -0.03])
    v["drift_scatter_m"] = jnp.asarray(0.07)
    v["drift_z"] = jnp.asarray(rng.normal(size=data.n_jumps))
    tr = trace(substitute(nc, data=v)).get_trace(data)
    drift = np.asarray(tr["drift_m"]["value"])
    d_j = np.asarray(tr["distance_m"]["value"])
    vc = {k: x for k, x in v.items() if k != "drift_z"} | {"drift_rel": jnp.asarray(drift / d_j)}
    lp_nc, _ = log_density(nc, (data,), {}, v)
    lp_c, tr_c = log_density(c, (data,), {}, vc)
    assert np.allclose(np.asarray(tr_c["drift_m"]["value"]), drift, atol=1e-12)
    want = float(lp_nc) - data.n_jumps * math.log(0.07) + float(np.sum(np.log(d_j)))
    assert float(lp_c) == pytest.approx(want, abs=1e-8)


def _hierarchical_at_start(*, seed, n_subjects, n_jumps):
    """A synthetic study with sizes, the default model and its start values."""
    rng = np.random.default_rng(seed)
    jumps, trials, _ = synth.make_study(
        n_subjects=n_subjects, n_jumps=n_jumps, rng=rng, with_size=True
    )
    data = build_study_data(jumps, trials)
    m = BayesModel(load_model_spec("hierarchical"))
    return rng, jumps, data, m, dict(m.init_values(data))


def _trace_at(model, data, values):
    from numpyro.handlers import substitute, trace

    return trace(substitute(model, data=values)).get_trace(data)


def test_pooled_standing_gives_one_standing_height_per_trial():
    """With the standing scatter ~0, every jump of a trial stands at one CoM height.

    The height relative to the camera follows from a row by inverting the hand pinhole
    of synth (row = cy - f tan(atan(U / Z) - a)): U = Z tan(atan((cy - row) / f) + a).
    Distance scatter moves the jumps' rows, not their height; a scatter s moves the
    height of jump j by s z_j.
    """
    rng, jumps, data, m, v = _hierarchical_at_start(seed=4, n_subjects=2, n_jumps=3)
    assert m.spec.pool_standing
    v["pitch_deg"] = jnp.array([2.0, -1.5])
    v["distance_scatter_rel"] = jnp.asarray(0.05)
    v["distance_z"] = jnp.asarray(rng.normal(size=data.n_jumps))
    v["standing_row_trial_z"] = jnp.array([3.0, -2.0])
    z = rng.normal(size=data.n_jumps)
    v["standing_z"] = jnp.asarray(z)

    def heights(scatter):
        tr = _trace_at(m, data, v | {"standing_scatter_m": jnp.asarray(scatter)})
        r = np.asarray(tr["standing_row_px"]["value"])
        d = np.asarray(tr["distance_m"]["value"])
        f = np.asarray(tr["focal_px"]["value"])[data.jump_trial]
        a = np.radians(np.asarray(tr["pitch_deg"]["value"]))[data.jump_trial]
        return r, d * np.tan(np.arctan((synth.H / 2 - r) / f) + a)

    r, u = heights(1e-12)
    for c in range(data.n_trials):
        sel = data.jump_trial == c
        assert np.ptp(u[sel]) < 1e-9  # one height ...
        assert np.ptp(r[sel]) > 0.05  # ... seen at different distances
    _, u_s = heights(0.004)
    np.testing.assert_allclose(u_s - u, 0.004 * z, atol=1e-9)
    # a trial of a single jump: the scatter term is unidentifiable and left out
    one = build_study_data(jumps[:4], data.trials)  # trial 1: 3 jumps, trial 2: 1
    v1 = {k: (x[:4] if np.shape(x) == (data.n_jumps,) else x) for k, x in v.items()}
    r1 = [
        np.asarray(
            _trace_at(m, one, v1 | {"standing_scatter_m": jnp.asarray(s)})["standing_row_px"][
                "value"
            ]
        )
        for s in (1e-12, 0.004)
    ]
    assert abs(r1[1][3] - r1[0][3]) < 1e-9 and np.all(np.abs(r1[1][:3] - r1[0][:3]) > 1e-6)


def test_shared_marker_is_one_side_for_every_trial():
    rng, jumps, data, m, v = _hierarchical_at_start(seed=6, n_subjects=3, n_jumps=2)
    assert m.spec.pool_marker
    assert "marker_side_z" in v and "log_scale_mean_z" not in v
    v["marker_size_z"] = jnp.asarray(rng.normal(size=data.n_trials))
    v["marker_side_z"] = jnp.asarray(0.7)
    tr = _trace_at(m, data, v)
    side = np.asarray(tr["marker_side_m"]["value"])
    assert side.shape == (3,) and np.ptp(side) == 0.0
    # the sizes pin side x scale: each trial's mean log scale is its mean log standing
    # size (of the kept standing frames) minus the log side, plus 1 % per unit of q
    v0 = v | {"distance_z": jnp.zeros(data.n_jumps)}
    ls = np.asarray(_trace_at(m, data, v0)["log_scale_trial"]["value"])
    want = [
        np.mean(
            np.concatenate(
                [
                    np.log(j.size_stand_px[thin_indices(len(j.t_stand_s), MAX_STANDING_FRAMES)])
                    for j in jumps
                    if j.subject == s
                ]
            )
        )
        for s in ("S1", "S2", "S3")
    ]
    got = np.log(side[0]) + ls - 0.01 * np.asarray(v["marker_size_z"])
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_noise_coordinates_round_trip_through_the_model():
    """``noise_coordinates`` (the start's map) is the inverse of the model's own map from
    the sampler's coordinates back to the noise SD and length."""
    _, _, data, m, init = _hierarchical_at_start(seed=4, n_subjects=2, n_jumps=2)
    sigma, length, ratio = np.array([1.7, 0.4]), np.array([0.08, 0.02]), np.array([0.6, 0.3])
    init.update(noise_coordinates(sigma, length, ratio, octaves=m.spec.octaves))
    init["noise_octave_ratio"] = jnp.asarray(ratio)
    tr = _trace_at(m, data, init)
    np.testing.assert_allclose(tr["noise_px"]["value"], sigma, rtol=1e-12)
    np.testing.assert_allclose(tr["noise_length_s"]["value"], length, rtol=1e-12)


def test_noise_coordinates_are_the_rms_derivative_and_total_sd_of_the_summed_kernel():
    """With octaves the sampler's noise coordinates are log(RMS derivative / sqrt 3) and
    log(total smooth SD); the map to (log sigma, log length, log ratio) has unit
    Jacobian, so the model's prior factors are the priors of sigma and length on the
    log scale (the ratio's is NumPyro's own).

    The derivative's variance is -k''(0) of the summed Matérn-3/2 kernel and the total
    variance k(0); here by the kernel written out by hand (component o: SD sigma r^o,
    length l / 2^o), at the sigma and length the model derives from its coordinates.
    The priors are the lognormal densities written out; the Jacobian by autodiff.
    """
    _, _, data, m, init = _hierarchical_at_start(seed=4, n_subjects=2, n_jumps=2)
    assert m.spec.octaves == 2
    init["noise_log_slope"] = jnp.array([3.0, 2.5])
    init["noise_log_sd"] = jnp.array([-0.4, 0.3])
    init["noise_octave_ratio"] = jnp.array([0.6, 0.3])
    tr = _trace_at(m, data, init)
    sigma = np.asarray(tr["noise_px"]["value"])
    length = np.asarray(tr["noise_length_s"]["value"])
    for c in range(2):
        s, l, r = sigma[c], length[c], float(init["noise_octave_ratio"][c])

        def k(tau, s=s, l=l, r=r):
            out = 0.0
            for o in range(2):
                a = np.sqrt(3.0) * abs(tau) / (l / 2**o)
                out += (s * r**o) ** 2 * (1.0 + a) * np.exp(-a)
            return out

        def d2(h, k=k):  # -k''(0) by central differences; error ~ h (|tau|^3 at 0)
            return -(k(h) - 2.0 * k(0.0) + k(-h)) / h**2

        var_deriv = 2.0 * d2(5e-5) - d2(1e-4)  # Richardson: the O(h) error cancels
        want = np.sqrt(3.0) * np.exp(float(init["noise_log_slope"][c]))
        assert np.sqrt(var_deriv) == pytest.approx(want, rel=1e-4)
        assert np.sqrt(k(0.0)) == pytest.approx(np.exp(float(init["noise_log_sd"][c])), rel=1e-12)

    def lognormal_logpdf(x, mu, sd):
        return -np.log(x * sd * np.sqrt(2 * np.pi)) - 0.5 * ((np.log(x) - mu) / sd) ** 2

    pl, ps = m.spec.prior("noise_length_s"), m.spec.prior("noise_px")
    assert (pl.dist, ps.dist) == ("lognormal", "lognormal")
    want = np.sum(lognormal_logpdf(length, pl.loc, pl.scale) + np.log(length))
    assert float(tr["noise_length_prior"]["fn"].log_prob(0.0)) == pytest.approx(want, rel=1e-12)
    want = np.sum(lognormal_logpdf(sigma, ps.loc, ps.scale) + np.log(sigma))
    assert float(tr["noise_px_prior"]["fn"].log_prob(0.0)) == pytest.approx(want, rel=1e-12)

    def logs(u):  # (slope, log sd, log ratio) of trial 0 -> (log sigma, log length, log ratio)
        v = dict(init)
        v["noise_log_slope"] = v["noise_log_slope"].at[0].set(u[0])
        v["noise_log_sd"] = v["noise_log_sd"].at[0].set(u[1])
        v["noise_octave_ratio"] = v["noise_octave_ratio"].at[0].set(jnp.exp(u[2]))
        t = _trace_at(m, data, v)
        return jnp.stack(
            [jnp.log(t[k]["value"][0]) for k in ("noise_px", "noise_length_s")] + [u[2]]
        )

    u0 = jnp.array([3.0, -0.4, np.log(0.6)])
    assert abs(float(jnp.linalg.det(jax.jacfwd(logs)(u0)))) == pytest.approx(1.0, rel=1e-10)


def test_focal_prior_is_relative_to_the_header_else_the_image_height():
    from types import SimpleNamespace

    # models/hierarchical.toml: focal_rel lognormal(0, 0.03), focal_per_image_h (-0.2, 0.2)
    data = SimpleNamespace(
        focal_px=np.array([1500.0, np.nan]), image_h_px=np.array([1920.0, 1080.0])
    )
    f_ref, loc, sd = focal_prior(load_model_spec("hierarchical"), data)
    np.testing.assert_allclose(f_ref, [1500.0, 1080.0])
    np.testing.assert_allclose(loc, [0.0, -0.2])
    np.testing.assert_allclose(sd, [0.03, 0.2])
