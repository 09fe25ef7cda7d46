"""Paper 000's algorithm on hand-built trajectories with known truth."""

import math

import numpy as np
import pytest

from bayesjump.classic import ClassicConfig, analyze_trajectory
from bayesjump.errors import SegmentationError
from bayesjump.trajectory import Trajectory

from helpers import G, as_trajectory, hand_trial


@pytest.fixture(scope="module")
def trial():
    return hand_trial((0.30, 0.25, 0.35, 0.20))


def test_exact_parabolas_recover_heights(trial):
    res = analyze_trajectory(as_trajectory(trial), g=G)
    assert [r.flag for r in res] == [""] * 4
    for r, h, ta in zip(res, trial.heights_m, trial.apex_t_s, strict=True):
        assert abs(r.height_m - h) < 1e-5  # 0.01 mm
        assert r.t_apex_s == pytest.approx(ta, abs=1e-9)
        # k is the true metres per pixel at the subject's plane: d / f.
        assert r.k_m_per_px == pytest.approx(trial.distance_m / trial.focal_px, rel=1e-9)
        assert r.rmse_px < 1e-8


def test_gaps_inside_free_fall(trial):
    valid = np.ones(trial.t_s.size, bool)
    for ta in trial.apex_t_s:
        i = int(np.searchsorted(trial.t_s, ta))
        valid[i - 20 : i - 16] = False  # a 4-frame gap on the way up
        valid[i - 1 : i + 2] = False  # 3 frames at the apex itself
        valid[i + 30 : i + 35] = False  # 5 frames on the way down
    res = analyze_trajectory(as_trajectory(trial, valid), g=G)
    for r, h in zip(res, trial.heights_m, strict=True):
        assert r.flag == ""
        assert abs(r.height_m - h) < 1e-4  # 0.1 mm


def test_variable_frame_rate():
    tr = hand_trial((0.3, 0.28), jitter_s=0.0015, rng=np.random.default_rng(3))
    res = analyze_trajectory(as_trajectory(tr), g=G)
    for r, h in zip(res, tr.heights_m, strict=True):
        assert abs(r.height_m - h) < 1e-5


def test_flight_time_from_threshold_crossings(trial):
    res = analyze_trajectory(as_trajectory(trial), g=G)
    phi_m = np.ptp(trial.Y_m)
    for r, h in zip(res, trial.heights_m, strict=True):
        # Time the exact parabola spends above standing + 0.1 phi (in metres).
        above = trial.standing_Y_m + h - (trial.standing_Y_m + 0.1 * phi_m)
        t_above = 2 * math.sqrt(2 * above / G)
        assert r.flight_time_s == pytest.approx(t_above, abs=2e-5)
        assert r.height_flight_time_m == pytest.approx(G * t_above**2 / 8, abs=1e-4)
        # Flight-time height is biased low (threshold above take-off): what apps miss.
        assert r.height_flight_time_m < h


def test_standing_after_for_drop_jumps(trial):
    res = analyze_trajectory(as_trajectory(trial), g=G, config=ClassicConfig(standing="after"))
    for r, h in zip(res, trial.heights_m, strict=True):
        assert abs(r.height_m - h) < 1e-5


def test_standing_given_row(trial):
    # Standing row written out from the camera: cy - f (Y0 - Hc) / d with Y0 = Hc = 1 m.
    res = analyze_trajectory(as_trajectory(trial), g=G, config=ClassicConfig(standing=960.0))
    for r, h in zip(res, trial.heights_m, strict=True):
        assert abs(r.height_m - h) < 1e-5


def test_no_quiet_window_flags_only_that_jump():
    tr = hand_trial((0.3, 0.3, 0.3))
    y = tr.y_px.copy()
    # Make the standing phase before jump 2 restless: a 4 Hz sway of +-4.5 px
    # (peak-to-peak 9 px, above the quiet limit 0.02 phi = 7.3 px).
    t2 = tr.apex_t_s[1]
    m = (tr.t_s > t2 - 3.3) & (tr.t_s < t2 - 0.7)
    y[m] += 4.5 * np.sin(2 * np.pi * 4 * tr.t_s[m])
    traj = Trajectory(tr.t_s, np.zeros_like(y), y)
    res = analyze_trajectory(traj, g=G, config=ClassicConfig.paper000())
    assert [bool(r.flag) for r in res] == [False, True, False]
    assert "quiet" in res[1].flag
    assert math.isnan(res[1].height_m)
    assert abs(res[0].height_m - 0.3) < 1e-5 and abs(res[2].height_m - 0.3) < 1e-5
    # the default protocol measures jump 2 from the quiet phase after its landing
    res = analyze_trajectory(traj, g=G)
    assert [r.flag for r in res] == ["", "", ""]
    assert [r.standing_window for r in res] == ["before", "after", "before"]
    assert all(abs(r.height_m - 0.3) < 1e-5 for r in res)


def test_too_few_free_fall_points_flagged():
    tr = hand_trial((0.3,), fps=240)
    keep = np.ones(tr.t_s.size, bool)
    i = int(np.searchsorted(tr.t_s, tr.apex_t_s[0]))
    # Leave only 3 flight frames by blanking the rest of the flight.
    fl = np.flatnonzero(tr.y_px < 960.0 - 0.05 * np.ptp(tr.y_px))  # all of the flight
    keep[fl] = False
    keep[[i - 1, i, i + 1]] = True
    res = analyze_trajectory(as_trajectory(tr, keep), g=G)
    assert len(res) == 1 and "free-fall frames" in res[0].flag


def test_no_jump_is_an_error():
    t = np.arange(1000) / 240
    traj = Trajectory(t, np.zeros_like(t), 900 + 0.1 * np.sin(t), source="still.csv")
    with pytest.raises(SegmentationError, match=r"still\.csv: no jump found"):
        analyze_trajectory(traj, g=G)


def test_too_short_is_an_error():
    t = np.arange(4) / 240
    with pytest.raises(SegmentationError, match="valid frames"):
        analyze_trajectory(Trajectory(t, t, t), g=G)


def test_indices_point_at_the_frames(trial):
    traj = as_trajectory(trial)
    (r, *_) = analyze_trajectory(traj, g=G)
    # Most quiet frames are at standing height (a few catch the countermovement's
    # onset); free-fall frames are all above take-off.
    at_rest = np.isclose(trial.Y_m[r.standing_idx], trial.standing_Y_m, atol=1e-9)
    assert at_rest.mean() > 0.8
    assert r.standing_idx.size >= 239
    assert np.all(trial.Y_m[r.freefall_idx] > trial.standing_Y_m + 0.03)
    assert np.all(np.diff(r.freefall_idx) == 1)


def test_tied_apex_rows_are_one_jump():
    # Whole-pixel rows plus tracker noise put several equal minima of y at each apex;
    # scipy gives each tie full prominence, which once split one jump into several.
    # (Before the fix these seeds gave 4 to 7 "jumps" each.)
    tr = hand_trial((0.3, 0.25, 0.35))
    for seed in range(5):
        rng = np.random.default_rng(seed)
        y = np.round(tr.y_px + rng.normal(0, 2.0 / 1.96, tr.y_px.size))  # A = 2 px
        res = analyze_trajectory(Trajectory(tr.t_s, np.zeros_like(y), y), g=G)
        assert len(res) == 3
        for r, h in zip(res, tr.heights_m, strict=True):
            assert r.flag == ""
            assert abs(r.height_m - h) < 0.01  # 1 px of noise at 1.5 mm/px


def test_two_exactly_equal_peaks_in_one_flight():
    # A flat-topped bump with a one-row dip: one jump, not two.
    t = np.arange(2400) / 240
    y = np.full(t.size, 900.0)
    m = (t > 4) & (t < 4.5)
    y[m] = 900 - 300 * np.sin(np.pi * (t[m] - 4) / 0.5)
    top = np.flatnonzero(m)[np.argsort(y[m])[:6]]
    y[top] = y[m].min()
    y[top[2]] += 1.0  # a one-row dip between equal rows
    res = analyze_trajectory(Trajectory(t, np.zeros_like(t), y), g=G)
    assert len(res) == 1


def test_valid_shares_of_standing_and_flight_and_the_thin_jump_flag(trial):
    n = trial.t_s.size
    t = trial.t_s
    p000 = ClassicConfig.paper000()  # the 1 s window before each jump, as counted below
    clean = analyze_trajectory(as_trajectory(trial), g=G, config=p000)
    assert all(r.standing_valid_share == 1.0 and r.freefall_valid_share == 1.0 for r in clean)
    valid = np.ones(n, bool)
    # Jump 1: every other frame within 0.1 s of the apex lost (the flight's ends kept,
    # so the threshold crossings are those of the clean trial).
    a1 = trial.apex_t_s[0]
    inner = np.flatnonzero(np.abs(t - a1) <= 0.1)
    lost1 = inner[::2]
    valid[lost1] = False
    # Jump 2: two of every three frames of the flight's middle lost.
    a2, f2 = trial.apex_t_s[1], trial.flight_s[1]
    mid2 = np.flatnonzero(np.abs(t - a2) <= 0.4 * f2)
    valid[mid2] = np.arange(mid2.size) % 3 == 0
    # Jump 3: three of every four frames of the pause and the countermovement lost.
    a3, f3 = trial.apex_t_s[2], trial.flight_s[2]
    onset3 = a3 - f3 / 2 - 0.65
    pause = np.flatnonzero((t > onset3 - 2.4) & (t < onset3 + 0.2))
    valid[pause] = np.arange(pause.size) % 4 == 0
    res = analyze_trajectory(as_trajectory(trial, valid), g=G, config=p000)
    # jump 1: the flight's frames are those between the clean crossings (hand count)
    r1, c1 = res[0], clean[0]
    in_flight = np.count_nonzero((t >= c1.t_takeoff_s) & (t <= c1.t_landing_s))
    assert r1.freefall_valid_share == pytest.approx((in_flight - lost1.size) / in_flight)
    assert r1.freefall_valid_share > 0.6 and r1.flag == ""
    r2 = res[1]
    assert r2.freefall_valid_share < 0.6
    assert "rests on too few frames" in r2.flag and "of the flight" in r2.flag
    assert abs(r2.height_m - trial.heights_m[1]) < 1e-4  # the height is kept, flagged
    r3 = res[2]
    assert r3.standing_valid_share == pytest.approx(0.25, abs=0.01)
    assert "of the standing window" in r3.flag and "of the flight" not in r3.flag
    assert res[3].flag == ""
    assert not r3.ok and math.isfinite(r3.height_m)
