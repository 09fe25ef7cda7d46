"""Simulator: motion physics, noise definitions, exact reconstruction, files."""

from __future__ import annotations

import csv
import dataclasses
import math

import jax
import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.classic import analyze_trajectory
from bayesjump.errors import InputError
from bayesjump.simulate import (
    MotionConfig,
    Perturbations,
    Spread,
    StudyConfig,
    com_motion,
    depth_motion,
    fractal_noise,
    fractal_noise_grid,
    layout_jumps,
    load_config,
    pixel_noise,
    sample_jump_heights,
    sample_persons,
    simulate_study,
    simulate_trial,
    write_study,
)
from bayesjump.simulate.study import G_SITE
from bayesjump.trajectory import read_trajectory

G = 9.81
FPS = 240.0


def _trial(heights=(0.3, 0.18, 0.42), seed=0, **motion):
    ev, dur = layout_jumps(
        np.asarray(heights), g=G, rng=np.random.default_rng(seed), config=MotionConfig(**motion)
    )
    t = np.arange(int(dur * 2000)) / 2000.0
    Y, V = com_motion(t, ev, standing_m=0.95, g=G)
    return ev, t, np.asarray(Y), np.asarray(V)


def test_motion_is_continuous_and_ballistic():
    ev, t, Y, V = _trial()
    ph = ev.phases(G)
    dt = t[1] - t[0]
    # Continuous position and velocity: no step bigger than the largest speed/accel allow.
    assert np.max(np.abs(np.diff(Y))) < 3.0 * dt
    assert np.max(np.abs(np.diff(V))) < 60.0 * dt
    # Velocity is the derivative of position (central differences, O(dt^2) + accel jumps).
    assert np.max(np.abs(np.gradient(Y, t)[1:-1] - V[1:-1])) < 0.05
    for j, h in enumerate((0.3, 0.18, 0.42)):
        m = (t > ph["t2"][j]) & (t < ph["t3"][j])
        tau = t[m] - ph["t2"][j]
        # Free fall: Y = Y_to + v_to tau - g tau^2 / 2, so d2Y/dt2 = -g exactly.
        expect = 0.95 + 0.02 + ph["v_to"][j] * tau - 0.5 * G * tau**2
        assert np.allclose(Y[m], expect, atol=1e-12)
        assert np.max(Y[m]) == pytest.approx(0.95 + h, abs=1e-6)
        # Quiet standing before each jump lasts >= 2 s.
        before = ph["t0"][j] - (ph["t5"][j - 1] + 0.8 if j else 0.0)
        assert before >= 2.0 - 1e-9
    assert ph["t0"][0] == pytest.approx(2.0)
    assert np.all(Y[t < ph["t0"][0]] == 0.95)


def test_takeoff_below_freefall_threshold_by_default():
    ev, t, Y, _ = _trial()
    ph = ev.phases(G)
    phi = Y.max() - Y.min()
    free = 0.95 + 0.1 * phi < Y
    for j in range(3):
        m = (t > ph["t0"][j]) & (t < ph["t5"][j])
        inside = (t >= ph["t2"][j]) & (t <= ph["t3"][j])
        assert not np.any(free & m & ~inside)


def test_drift_profiles():
    ev, dur = layout_jumps(np.array([0.3]), g=G, rng=np.random.default_rng(1))
    ph = ev.phases(G)
    t = np.linspace(0, dur, 20001)
    Zf = np.asarray(depth_motion(t, ev, distance_m=2.5, drift_m=np.array([0.1]), g=G))

    def at(profile, tq):
        z = depth_motion(
            np.array([tq]), ev, distance_m=2.5, drift_m=np.array([0.1]), g=G, profile=profile
        )
        return float(np.asarray(z)[0])

    assert at("flight", ph["t3"][0]) - at("flight", ph["t2"][0]) == pytest.approx(0.1, abs=1e-12)
    assert at("flight", ph["t2"][0]) == pytest.approx(2.5, abs=1e-12)
    # Constant horizontal velocity in flight.
    m = (t > ph["t2"][0]) & (t < ph["t3"][0])
    assert np.allclose(np.diff(Zf[m]), np.diff(Zf[m])[0], atol=1e-12)
    Zm = np.asarray(
        depth_motion(t, ev, distance_m=2.5, drift_m=np.array([0.1]), g=G, profile="movement")
    )
    assert at("movement", ph["t5"][0]) == pytest.approx(2.6, abs=1e-9)
    in_flight = at("movement", ph["t3"][0]) - at("movement", ph["t2"][0])
    assert 0.0 < in_flight < 0.1
    assert Zf[-1] == pytest.approx(2.5) and Zm[-1] == pytest.approx(2.5)


def test_noise_definitions():
    key = jax.random.key(3)
    t = np.arange(200000) / FPS
    kw = dict(duration_s=t[-1] + 1.0 / FPS, fps=FPS)
    u = np.asarray(pixel_noise(key, t, "uniform", 2.0, **kw))
    assert np.max(np.abs(u)) <= 2.0 and np.std(u) == pytest.approx(2.0 / np.sqrt(3), rel=0.01)
    gsn = np.asarray(pixel_noise(key, t, "gaussian", 2.0, **kw))
    assert np.mean(np.abs(gsn) < 2.0) == pytest.approx(0.95, abs=0.003)
    lowest = np.asarray(fractal_noise(key, t, 2.0, n_octaves=1, **kw))
    assert np.max(np.abs(lowest)) <= 2.0 and np.max(np.abs(lowest)) > 1.95
    full = np.asarray(fractal_noise(key, t, 2.0, **kw))
    assert np.max(np.abs(full)) <= 4.0
    # 5 Hz base at 240 fps: octaves 5, 10, 20, 40, 80 Hz (the next, 160 Hz, > Nyquist).
    assert np.corrcoef(full[:-1], full[1:])[0, 1] > 0.9  # correlated, unlike white noise
    again = np.asarray(fractal_noise(jax.random.key(3), t, 2.0, **kw))
    assert np.array_equal(full, again)
    # The shared-grid variant: same amplitude law, independent rows.
    grid = np.asarray(fractal_noise_grid(key, t[:5000], np.array([2.0, 2.0, 0.5]), **kw))
    assert grid.shape == (3, 5000) and np.max(np.abs(grid[:2])) <= 4.0
    assert np.max(np.abs(grid[2])) <= 1.0 and abs(np.corrcoef(grid[0], grid[1])[0, 1]) < 0.2
    low = np.asarray(fractal_noise_grid(key, t, np.array([2.0]), n_octaves=1, **kw))
    assert np.max(np.abs(low)) <= 2.0 and np.max(np.abs(low)) > 1.95


def test_population():
    rng = np.random.default_rng(5)
    p = sample_persons(20000, rng=rng)
    assert np.mean(p["stature_m"]) == pytest.approx((1.78 + 1.65) / 2, abs=0.005)
    assert np.mean(p["com_height_m"] / p["stature_m"]) == pytest.approx(0.55, abs=0.001)
    h = sample_jump_heights(20000, rng=rng)
    assert h.min() >= 0.10 and h.max() <= 0.60
    assert np.mean(h) == pytest.approx(0.30, abs=0.003)


def test_unperturbed_reconstruction_is_exact():
    trials = simulate_study(StudyConfig(n_subjects=4, n_jumps=3), rng=np.random.default_rng(7))
    # paper 000 site, analyze default: IGF 1980 at 52° N minus 55 m of free air
    assert pytest.approx(9.812476 - 55 * 3.086e-6, abs=1e-6) == G_SITE
    n = 0
    for st in trials:
        res = analyze_trajectory(st.trajectory, g=G_SITE)
        assert len(res) == 3
        for r, tr in zip(res, st.truth, strict=True):
            assert r.flag == ""
            assert abs(r.height_m - tr["height_true_m"]) < 1e-6
            assert abs(r.t_apex_s - tr["t_apex_s"]) < 1e-6
            n += 1
    assert n == 12


def test_marker_size_channel_and_camera_meta():
    p = Perturbations(drift_m=0.2, size_noise_px=0.0)
    traj, truth = simulate_trial(
        [0.3], standing_m=0.95, rng=np.random.default_rng(2), perturbations=p
    )
    cam = CameraSpec.from_meta(traj.meta)
    assert cam == CameraSpec()
    assert np.allclose(traj.size_px, cam.focal_px * 0.08 / traj.extra["Z_m"], rtol=1e-12)
    # the "flight" profile: all of the drift happens between take-off and landing
    assert truth[0]["drift_flight_m"] == pytest.approx(0.2, rel=1e-12)
    _, y = cam.project(traj.extra["X_m"], traj.extra["Y_m"], traj.extra["Z_m"])
    assert np.allclose(np.asarray(y), traj.y_px, atol=1e-9)


def test_drift_over_the_flight_of_the_movement_profile_is_the_smoothstep_written_out():
    # "movement": Z moves by the drift along u^2 (3 - 2u), u = (t - t0) / (t5 - t0), so the
    # flight (t2..t3) gets drift x (s(u3) - s(u2)); the frames' grid must not enter.
    # Fixed phase durations, so t0 and t5 follow from the take-off and landing times.
    drift, h, depth, down, land, rec, h_to = 0.3, 0.35, 0.3, 0.5, 0.15, 0.6, 0.02
    motion = MotionConfig(
        depth_m=(depth, depth),
        down_s=(down, down),
        land_depth_m=(land, land),
        recover_s=(rec, rec),
        takeoff_offset_m=h_to,
    )
    p = Perturbations(drift_m=drift, drift_profile="movement")
    _, truth = simulate_trial(
        [h], standing_m=0.95, rng=np.random.default_rng(4), perturbations=p, motion=motion
    )
    tr = truth[0]
    g = tr["g"]
    v_to = math.sqrt(2 * g * (h - h_to))
    t2, t3 = tr["t_takeoff_s"], tr["t_landing_s"]
    assert t3 - t2 == pytest.approx(2 * v_to / g, rel=1e-12)
    t0 = t2 - 1.5 * (depth + h_to) / v_to - down  # countermovement + push-off
    t5 = t3 + 1.5 * (h_to + land) / v_to + rec  # landing + recovery
    s = lambda t: ((t - t0) / (t5 - t0)) ** 2 * (3 - 2 * (t - t0) / (t5 - t0))  # noqa: E731
    assert tr["drift_flight_m"] == pytest.approx(drift * (s(t3) - s(t2)), rel=1e-9)
    assert 0.05 < tr["drift_flight_m"] < 0.25  # only part of the drift is in the air


def test_perturbations_change_pixels_not_truth():
    rng = lambda: np.random.default_rng(11)  # noqa: E731
    base, t0 = simulate_trial([0.3], standing_m=0.95, rng=rng())
    tilt, t1 = simulate_trial(
        [0.3],
        standing_m=0.95,
        rng=rng(),
        perturbations=Perturbations(pitch_deg=10.0, distortion=0.1),
    )
    assert t0[0]["height_true_m"] == t1[0]["height_true_m"]
    assert np.array_equal(base.extra["Y_m"], tilt.extra["Y_m"])
    assert not np.allclose(base.y_px, tilt.y_px)
    assert float(tilt.meta["pitch_deg"]) == 10.0
    rnd, _ = simulate_trial(
        [0.3], standing_m=0.95, rng=rng(), perturbations=Perturbations(rounding=True)
    )
    assert np.array_equal(rnd.y_px, np.round(rnd.y_px))
    assert np.max(np.abs(rnd.y_px - base.y_px)) <= 0.5


def test_header_focal_error_is_lognormal_and_leaves_the_pixels_alone():
    """The header states focal x exp(sd z), z ~ N(0, 1) per trial; pixels and truth
    keep the true focal length, and the rest of the study is the same draw."""
    sd = 0.03
    cfg = StudyConfig(n_subjects=60, perturbations=Perturbations(noise="gaussian", noise_px=1.0))
    exact = simulate_study(cfg, rng=np.random.default_rng(5))
    off_cfg = dataclasses.replace(
        cfg, perturbations=dataclasses.replace(cfg.perturbations, focal_header_sd_rel=sd)
    )
    off = simulate_study(off_cfg, rng=np.random.default_rng(5))
    f_true = CameraSpec().focal_px
    log_err = []
    for a, b in zip(exact, off, strict=True):
        assert np.array_equal(a.trajectory.y_px, b.trajectory.y_px)
        assert np.array_equal(a.trajectory.size_px, b.trajectory.size_px)
        assert float(a.trajectory.meta["focal_px"]) == f_true
        assert a.truth[0]["focal_header_px"] == f_true
        assert b.truth[0]["focal_px"] == f_true
        header = float(b.trajectory.meta["focal_px"])
        assert b.truth[0]["focal_header_px"] == header
        log_err.append(np.log(header / f_true))
    log_err = np.asarray(log_err)
    # 60 draws of N(0, sd^2): the sample SD within +-30 % (about 3.3 of its SEs), the
    # mean within 4 of its SEs, and one value per trial
    assert 0.7 * sd < log_err.std(ddof=1) < 1.3 * sd
    assert abs(log_err.mean()) < 4 * sd / np.sqrt(log_err.size)
    assert np.unique(log_err).size == log_err.size
    again = simulate_study(off_cfg, rng=np.random.default_rng(5))
    assert [t.trajectory.meta["focal_px"] for t in again] == [
        t.trajectory.meta["focal_px"] for t in off
    ]
    with pytest.raises(ValueError, match="focal_header_sd_rel"):
        Perturbations(focal_header_sd_rel=-0.01)


def test_study_files_round_trip(tmp_path):
    cfg = StudyConfig(
        n_subjects=2,
        n_trials=2,
        n_jumps=2,
        perturbations=Perturbations(noise="fractal", noise_px=1.0),
        spread=Spread(drift_subject_sd_m=0.05),
        subjects=({"distance_m": 2.0},),
    )
    trials = simulate_study(cfg, rng=np.random.default_rng(3))
    man = write_study(trials, tmp_path / "sim")
    rows = list(csv.DictReader(man.read_text().splitlines()))
    assert [(r["subject"], r["trial"]) for r in rows] == [
        ("1", "1"),
        ("1", "2"),
        ("2", "1"),
        ("2", "2"),
    ]
    truth = list(csv.DictReader((tmp_path / "sim" / "truth.csv").read_text().splitlines()))
    assert len(truth) == 8
    assert {float(r["distance_m"]) for r in truth if r["subject"] == "1"} == {2.0}
    tr = read_trajectory(tmp_path / "sim" / rows[0]["path"])
    assert {"X_m", "Y_m", "Z_m"} <= set(tr.extra)
    assert tr.size_px is not None
    assert CameraSpec.from_meta(tr.meta).focal_px == pytest.approx(CameraSpec().focal_px)
    assert np.array_equal(tr.y_px, trials[0].trajectory.y_px)
    # Same seed, same study.
    again = simulate_study(cfg, rng=np.random.default_rng(3))
    assert np.array_equal(again[3].trajectory.y_px, trials[3].trajectory.y_px)


def test_load_config(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        "[study]\nn_subjects = 6\nn_jumps = 11\nseed = 4\n[camera]\nvfov_deg = 63\n"
        '[perturbations]\nnoise = "fractal"\nnoise_px = 2\n[spread]\ndrift_jump_sd_m = 0.02\n'
        "[motion]\ndepth_m = [0.3, 0.4]\n[[subjects]]\npitch_deg = 3.0\n"
    )
    cfg, seed = load_config(f)
    assert seed == 4 and cfg.n_subjects == 6 and cfg.n_jumps == 11
    assert cfg.perturbations.noise_px == 2.0 and cfg.motion.depth_m == (0.3, 0.4)
    assert cfg.subjects[0]["pitch_deg"] == 3.0
    f.write_text("[perturbations]\nnoize = 1\n")
    with pytest.raises(InputError, match="noize"):
        load_config(f)
    f.write_text('[perturbations]\nnoise = "pink"\n')
    with pytest.raises(InputError, match="noise"):
        load_config(f)
    with pytest.raises(InputError, match="no such"):
        load_config(tmp_path / "missing.toml")


def test_example_config_loads():
    from pathlib import Path

    cfg, _ = load_config(Path(__file__).parents[2] / "experiments/paper001/example_study.toml")
    assert dataclasses.is_dataclass(cfg)
