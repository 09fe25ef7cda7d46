"""Real jump protocols (issue 23 item 5): short quiet phases, standing only after the
landing, drop jumps; paper 000's exact protocol kept as ``ClassicConfig.paper000()``.

The hand-built trajectories are piecewise: still phases, smooth (Hermite) moves, and
exact ballistic flights, mapped to rows by a known linear scale, so the true height
is written down from the pieces.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bayesjump.classic import ClassicConfig, analyze_trajectory, still_stretch
from bayesjump.errors import InputError, SegmentationError
from bayesjump.trajectory import Trajectory

G = 9.81
FPS = 240.0
K = 0.0016  # metres per pixel at the subject's plane
STAND = 1.0  # the standing height of the tracked point


class Path:
    """Y(t) built piece by piece at 240 fps; ``y_px`` maps it to rows."""

    def __init__(self, y0: float):
        self.y = [y0]
        self.v = 0.0

    def _n(self, dur):
        return max(round(dur * FPS), 1)

    def still(self, dur):
        self.y += [self.y[-1]] * self._n(dur)
        self.v = 0.0
        return self

    def move(self, to, dur, v_end=0.0):
        """Cubic Hermite from the current state to (to, v_end)."""
        n = self._n(dur)
        u = np.arange(1, n + 1) / n
        p0, v0 = self.y[-1], self.v
        h = (2 * u**3 - 3 * u**2 + 1) * p0 + (u**3 - 2 * u**2 + u) * dur * v0
        h += (-2 * u**3 + 3 * u**2) * to + (u**3 - u**2) * dur * v_end
        self.y += list(h)
        self.v = v_end
        return self

    def fly(self, down_to=None):
        """Ballistic from the current state until back at its level (or ``down_to``)."""
        y0, v0 = self.y[-1], self.v
        end = y0 if down_to is None else down_to
        t_end = (v0 + math.sqrt(v0**2 + 2 * G * (y0 - end))) / G
        tau = np.arange(1, math.floor(t_end * FPS) + 1) / FPS
        self.y += list(y0 + v0 * tau - 0.5 * G * tau**2)
        self.y.append(end)  # the contact frame: exactly at the level (a kink there)
        self.v = v0 - G * t_end
        return self

    def traj(self):
        y = np.asarray(self.y)
        t = np.arange(y.size) / FPS
        rows = 960.0 - (y - STAND) / K
        return Trajectory(t, np.zeros_like(rows), rows)


def _jump(p: Path, height_m: float, takeoff_m: float = STAND + 0.03):
    """Countermovement, push-off, flight of ``height_m`` above standing, landing.

    Take-off 3 cm above standing: below the free-fall threshold (0.1 φ, 6 cm here), so
    only ballistic frames are fitted.
    """
    v = math.sqrt(2 * G * (STAND + height_m - takeoff_m))
    return p.move(STAND - 0.3, 0.5).move(takeoff_m, 0.3, v_end=v).fly().move(STAND - 0.25, 0.25)


def test_countermovement_with_a_short_quiet_phase_and_no_stand_after():
    p = Path(STAND).still(0.35)
    _jump(p, 0.30)
    p.move(STAND - 0.1, 0.3, v_end=0.3)  # the clip ends while the subject gets up
    traj = p.traj()
    with_paper = analyze_trajectory(traj, g=G, config=ClassicConfig.paper000())
    assert "no quiet 1 s window before" in with_paper[0].flag
    (r,) = analyze_trajectory(traj, g=G)
    assert r.flag == "" and r.standing_window == "before"
    assert r.height_m == pytest.approx(0.30, abs=1e-5)
    # the still phase, plus the slow start of the countermovement within the limit
    assert 0.35 <= r.standing_window_s < 0.45
    assert math.isnan(r.standing_after_row_px) and math.isnan(r.standing_change_m)


def test_squat_jump_still_only_in_the_squat_before_and_standing_after():
    p = Path(STAND - 0.3).still(1.2)  # the squat hold is still, but not standing
    p.move(STAND + 0.03, 0.3, v_end=math.sqrt(2 * G * 0.27)).fly().move(STAND - 0.2, 0.25)
    p.move(STAND, 0.5).still(0.5)
    (r,) = analyze_trajectory(p.traj(), g=G)
    assert r.flag == "" and r.standing_window == "after"
    assert r.height_m == pytest.approx(0.30, abs=1e-5)
    assert r.standing_change_m == pytest.approx(0.30, abs=1e-4)  # after is 30 cm higher


def _drop_from_box(p: Path, box_m: float, hop_v: float = 0.0):
    """Off the box (an optional little hop), fall to contact, rebound of 0.32 m, land."""
    if hop_v:
        p.v = hop_v
    p.fly(down_to=STAND + 0.05).move(STAND - 0.3, 0.2)
    v = math.sqrt(2 * G * (0.32 - 0.03))
    p.move(STAND + 0.03, 0.25, v_end=v).fly().move(STAND - 0.2, 0.25).move(STAND, 0.5)
    return p.still(0.45)


def test_drop_jump_the_rebound_is_the_jump_measured_from_after():
    p = _drop_from_box(Path(STAND + 0.3).still(0.6), 0.3)
    traj = p.traj()
    (r,) = analyze_trajectory(traj, g=G)
    assert r.flag == "" and r.standing_window == "after"
    assert r.height_m == pytest.approx(0.32, abs=1e-5)
    assert r.standing_change_m == pytest.approx(-0.30, abs=1e-4)  # the box, 30 cm higher
    # paper 000 (with a window short enough for the box) measures against the box: the
    # rebound rises only 2 cm above it, too little to count as a flight
    (q,) = analyze_trajectory(traj, g=G, config=ClassicConfig.paper000(quiet_window_s=0.5))
    assert "free-fall frames" in q.flag


def test_drop_jump_climbing_onto_the_box_the_hop_off_is_not_a_jump():
    """Stepping up onto the box makes the hop off it a prominent peak: it starts high
    and ends low, so it is dropped; the rebound is the only jump."""
    p = Path(STAND).still(0.5).move(STAND + 0.3, 0.8).still(1.0)
    _drop_from_box(p, 0.3, hop_v=1.0)
    traj = p.traj()
    paper = analyze_trajectory(traj, g=G, config=ClassicConfig.paper000())
    assert len(paper) == 2  # paper 000 sees the hop off the box as a jump
    (r,) = analyze_trajectory(traj, g=G)
    assert r.flag == "" and r.standing_window == "after"
    assert r.height_m == pytest.approx(0.32, abs=1e-5)


def test_both_quiet_phases_reported_with_their_difference():
    p = Path(STAND).still(0.6)
    _jump(p, 0.25)
    p.move(STAND + 0.01, 0.5).still(0.6)  # stands 1 cm higher after (within tolerance)
    (r,) = analyze_trajectory(p.traj(), g=G)
    assert r.standing_window == "before"
    assert r.height_m == pytest.approx(0.25, abs=1e-5)
    assert r.standing_change_m == pytest.approx(0.01, abs=1e-4)
    assert r.standing_before_row_px == pytest.approx(960.0)
    assert r.standing_after_row_px == pytest.approx(960.0 - 0.01 / K)
    row = r.row()
    for col in ("standing_window", "standing_window_s", "standing_change_m"):
        assert col in row


def test_no_still_phase_anywhere_is_flagged_with_both_reasons():
    p = Path(STAND).move(STAND + 0.005, 0.1)
    _jump(p, 0.3)
    p.move(STAND - 0.05, 0.2, v_end=0.2)
    (r,) = analyze_trajectory(p.traj(), g=G)
    assert "before the jump" in r.flag and "after the jump" in r.flag
    assert math.isnan(r.height_m)


def test_a_jump_with_no_still_phase_of_its_own_takes_the_nearest_jumps():
    """Three jumps; the subject sways between them (never still for 0.3 s), stands still
    only before the first and after the last: the middle one uses the nearest level."""
    p = Path(STAND).still(0.5)
    for h in (0.30, 0.28, 0.33):
        v = math.sqrt(2 * G * (h - 0.03))
        p.move(STAND - 0.3, 0.5).move(STAND + 0.03, 0.3, v_end=v).fly().move(STAND - 0.1, 0.25)
        p.move(STAND + 0.02, 0.3).move(STAND - 0.02, 0.3).move(STAND + 0.02, 0.3)
        p.move(STAND, 0.3)
    p.still(0.5)
    res = analyze_trajectory(p.traj(), g=G)
    assert [r.standing_window for r in res] == ["before", "neighbour", "after"]
    for r, h in zip(res, (0.30, 0.28, 0.33), strict=True):
        assert r.flag == "" and r.height_m == pytest.approx(h, abs=1e-5)


def test_still_stretch_is_the_longest_and_nearest_of_ties():
    t = np.arange(0, 6, 0.01)
    y = np.where(t < 1.0, 0.0, 5.0)  # still 0-1 s at 0
    y = np.where((t >= 1.5) & (t < 3.5), 10.0, y)  # still 1.5-3.5 s at 10: the longest
    y = np.where(t >= 3.5, 20.0 + 3 * np.sin(40 * t), y)  # restless before the peak
    y[-1] = -100.0  # the "peak"
    valid = np.ones(t.size, bool)
    w = still_stretch(t, y, valid, t.size - 1, phi=100.0, min_s=0.3, ptp_frac=0.02)
    assert t[w[0]] == pytest.approx(1.5) and t[w[-1]] == pytest.approx(3.49)
    # from a stop at 2 s: the rest of that phase; none lasts 2.5 s
    w = still_stretch(t, y, valid, t.size - 1, phi=100.0, min_s=0.3, stop=200)
    assert t[w[0]] == pytest.approx(2.01) and t[w[-1]] == pytest.approx(3.49)
    with pytest.raises(SegmentationError, match=r"still stretch of 2\.5 s"):
        still_stretch(t, y, valid, t.size - 1, phi=100.0, min_s=2.5)
    # after the first frame: the first phase (1 s) is the longest there up to 1.2 s
    w = still_stretch(t, y, valid, 0, phi=100.0, side="after", stop=120)
    assert t[w[0]] == pytest.approx(0.0) and t[w[-1]] == pytest.approx(0.99)


def test_protocol_names():
    assert ClassicConfig.protocol("paper000") == ClassicConfig.paper000()
    assert ClassicConfig.protocol("default") == ClassicConfig()
    assert ClassicConfig.paper000().standing == "before"
    with pytest.raises(InputError, match="unknown protocol"):
        ClassicConfig.protocol("webering")


# Paper 000's protocol on simulated paper-000 trials (1 s quiet before every jump):
# heights, standing rows and free-fall frame counts of the classic code before the
# adaptive protocol existed (commit 98b20bb, ``analyze_trajectory(traj, g=truth g)``),
# each within 0.5 cm of the simulator's true height (checked below too). The simulator's
# default g was then 52° N computed at 0 m; it is given explicitly here.
G_PINNED = 9.812476135693144
PAPER000_CASES = [
    (1, (0.30, 0.25, 0.35), dict(noise="fractal", noise_px=1.0)),
    (2, (0.20, 0.40), dict(noise="fractal", noise_px=2.0, distance_m=1.5, pitch_deg=3.0)),
    (3, (0.32, 0.28, 0.30), dict(noise="gaussian", noise_px=1.0, drift_m=0.05, distance_m=3.5)),
    (4, (0.15,), dict(noise="uniform", noise_px=0.5, rounding=True)),
]
PAPER000_BEFORE = {
    1: [
        (0.30145374550420945, 959.4228100760565, 104),
        (0.2513229920794208, 960.3773643215866, 93),
        (0.3491130338716387, 959.889678636867, 114),
    ],
    2: [(0.1991368874037147, 1041.956284184158, 79), (0.4042435731144918, 1041.4345142349835, 125)],
    3: [
        (0.3193690620682287, 960.0201640282919, 110),
        (0.28032754205524035, 960.1146248405976, 101),
        (0.29992673456536256, 960.0554243681358, 105),
    ],
    4: [(0.1502840956738948, 960.0, 68)],
}


@pytest.mark.parametrize("case", PAPER000_CASES, ids=lambda c: f"seed{c[0]}")
def test_paper000_protocol_unchanged_on_simulated_trials(case):
    from bayesjump.simulate import Perturbations, simulate_trial

    seed, heights, pert = case
    traj, truth = simulate_trial(
        heights,
        standing_m=1.0,
        rng=np.random.default_rng(seed),
        perturbations=Perturbations(**pert),
        g=G_PINNED,
    )
    res = analyze_trajectory(traj, g=truth[0]["g"], config=ClassicConfig.paper000())
    assert len(res) == len(PAPER000_BEFORE[seed])
    for r, (h, row, n), tr in zip(res, PAPER000_BEFORE[seed], truth, strict=True):
        assert r.flag == ""
        assert abs(h - tr["height_true_m"]) < 5e-3  # the pinned value is right
        assert r.height_m == pytest.approx(h, abs=1e-9)
        assert r.standing_row_px == pytest.approx(row, abs=1e-6)
        assert r.n_points == n
    # the default protocol on the same trials: the same jumps, near the truth (its
    # standing window differs: 0.5 mm more error at most here, 1.5 m and 2 px noise)
    for r, tr in zip(analyze_trajectory(traj, g=truth[0]["g"]), truth, strict=True):
        assert r.flag == "" and abs(r.height_m - tr["height_true_m"]) < 6e-3
