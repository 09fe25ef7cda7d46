"""Batched (JAX) classic algorithm against the lead's NumPy version and exact truth."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.classic import ClassicConfig, analyze_trajectory
from bayesjump.classic.batched import STATUS, analyze_windows
from bayesjump.simulate.batch import jump_windows
from bayesjump.simulate.trial import render_pixels
from bayesjump.trajectory import Trajectory

G = 9.81
CAM = CameraSpec()


def _windows(n, seed, **perturb):
    w = jump_windows(n, rng=np.random.default_rng(seed), g=G)
    out = render_pixels(
        jax.random.key(seed),
        w.t_s,
        w.events,
        standing_m=w.standing_m,
        g=G,
        focal_px=CAM.focal_px,
        image_w_px=CAM.image_w_px,
        image_h_px=CAM.image_h_px,
        camera_height_m=CAM.camera_height_m,
        distance_m=perturb.pop("distance_m", 2.5),
        duration_s=w.t_s[-1] + 1 / 240,
        **perturb,
    )
    return w, np.asarray(out["y_px"])


def test_exact_without_perturbation():
    w, y = _windows(300, 1)
    r = analyze_windows(w.t_s, y, g=G, max_freefall_frames=200)
    assert np.all(np.asarray(r.status) == 0)
    assert np.max(np.abs(np.asarray(r.height_m) - w.height_m)) < 1e-9
    assert np.max(np.abs(np.asarray(r.t_apex_s) - w.t_apex_s)) < 1e-9
    # k = Z / f exactly when the camera is upright and undistorted.
    assert np.allclose(np.asarray(r.k_m_per_px), 2.5 / CAM.focal_px, rtol=1e-12)


@pytest.mark.parametrize(
    "perturb",
    [
        dict(noise="fractal", noise_px=2.0),
        dict(noise="gaussian", noise_px=3.0, rounding=True, pitch_deg=10.0),
        dict(noise="uniform", noise_px=1.0, drift_m=0.2, distortion=0.1, distance_m=1.0),
        dict(noise="fractal", noise_px=10.0),
    ],
)
def test_matches_numpy_version(perturb):
    w, y = _windows(40, 2, **perturb)
    r = analyze_windows(w.t_s, y, g=G)
    status = np.asarray(r.status)
    for i in range(y.shape[0]):
        traj = Trajectory(w.t_s, np.zeros_like(y[i]), y[i])
        res = analyze_trajectory(traj, g=G, config=ClassicConfig.paper000())
        # Rounded rows can tie at the apex; the first tied peak is the measured one.
        ref = res[0]
        assert (ref.flag == "") == (status[i] == 0), (i, ref.flag, STATUS[int(status[i])])
        if ref.flag == "":
            assert abs(ref.height_m - float(r.height_m[i])) < 1e-6
            assert abs(ref.k_m_per_px - float(r.k_m_per_px[i])) < 1e-12
            assert ref.n_points == int(r.n_points[i])
            assert abs(ref.standing_row_px - float(r.standing_row_px[i])) < 1e-9


def test_status_codes():
    t = np.arange(600) / 240.0
    # Never quiet: a steady ramp with a dip; no 1 s window has a small peak-to-peak.
    y = 1000.0 - 200.0 * t + 300.0 * np.exp(-((t - 1.2) ** 2) / 0.01)
    y = 2000.0 - 0.5 * y
    r = analyze_windows(t, np.stack([y, np.full(600, np.nan)]), g=G)
    assert list(np.asarray(r.status)) == [1, 4]
    assert np.all(np.isnan(np.asarray(r.height_m)))


@pytest.mark.parametrize("movement", [0.0, 1.0])
def test_window_renderer_matches_render_pixels(movement):
    # The sweep renderer precomputes the motion; it must equal the reference renderer.
    from bayesjump.simulate.batch import window_renderer

    w = jump_windows(30, rng=np.random.default_rng(4), g=G)
    n = 30
    kw = dict(distance_m=1.5, pitch_deg=-12.0, drift_m=0.15, distortion=0.07)
    fast = window_renderer(w, g=G, camera=CAM)(
        jax.random.key(0),
        standing_m=w.standing_m,
        rounding=np.zeros(n),
        movement_drift=np.full(n, movement),
        **{k: np.full(n, v) for k, v in kw.items()},
    )
    ref = render_pixels(
        jax.random.key(0),
        w.t_s,
        w.events,
        standing_m=w.standing_m,
        g=G,
        focal_px=CAM.focal_px,
        image_w_px=CAM.image_w_px,
        image_h_px=CAM.image_h_px,
        camera_height_m=CAM.camera_height_m,
        drift_profile="movement" if movement else "flight",
        **kw,
    )
    assert np.allclose(np.asarray(fast), np.asarray(ref["y_px"]), rtol=0, atol=1e-9)
