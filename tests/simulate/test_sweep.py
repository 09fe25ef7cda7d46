"""Paper 001's sweep points from a sweep configuration, counted and spot-checked by hand."""

from __future__ import annotations

from bayesjump.simulate.sweep import SWEEP_SETTINGS, sweep_points

CFG = {
    "default_distance_m": 2.5,
    "close_distance_m": 1.0,
    "noise_kinds": ["gaussian", "fractal"],
    "noise_px": [0, 2],
    "distances_m": [1.0, 2.5],
    "distance_noise_px": 2.0,
    "pitch_deg": [-10, 10],
    "drift_cm": [30],
    "distortion_pct": [10],
    "combined": [3],
    "com_conventions": {"low": -0.2},
    "combined_conventions": [["neg", -1, 0.0]],
}


def test_sweep_points_by_hand():
    pts = sweep_points(CFG)
    # noise 2 kinds x 2 + window 2 + distance 2 x 2; per distance (2): pitch 2, drift 1,
    # drift-with-movement 1, distortion 1, and the "low" convention's 2 + 1 + 1;
    # combined 1 and its "neg" convention 1
    assert len(pts) == 4 + 2 + 4 + 2 * (2 + 1 + 1 + 1 + 4) + 1 + 1
    assert dict(sweep="pitch_d1", x=10, distance_m=1.0, pitch_deg=10) in pts
    assert dict(sweep="drift_d2.5", x=30, distance_m=2.5, drift_m=0.3) in pts
    assert {"sweep": "noise_gaussian", "x": 2, "distance_m": 2.5, "gaussian_px": 2} in pts
    neg = next(p for p in pts if p["sweep"] == "combinedneg")
    assert neg["pitch_deg"] == -3 and neg["fractal_px"] == 3 and neg["distortion"] == 0.03
    extra = {"sweep", "x", "standing", "com_shift_m"}
    assert all(set(p) <= set(SWEEP_SETTINGS) | extra for p in pts)
