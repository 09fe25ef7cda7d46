"""Full-size check of the issue's targets (slow: renders 1080 x 1920 at 240 fps).

    .venv/bin/python -m pytest tests/track/test_fullres.py -m slow -s

Three jumps (25, 32, 40 cm) at d = 2.5 m: ArUco centre within 0.5 px RMS of the true
projected marker centre and heights within 0.5 cm; the face found in >= 95 % of frames
and its heights within 2 cm. Prints the measured numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.classic import analyze_trajectory
from bayesjump.gravity import resolve_gravity
from bayesjump.track import track_video

from .conftest import render_clip

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def full_clip(tmp_path_factory):
    return render_clip(
        tmp_path_factory.mktemp("full"), heights=(0.25, 0.32, 0.40), w=1080, h=1920, seed=11
    )


def test_aruco_full_resolution(full_clip):
    traj = track_video(full_clip.video, "aruco")
    truth = full_clip.render.truth_trajectory
    err = np.hypot(traj.x_px - truth.x_px, traj.y_px - truth.y_px)
    rms = float(np.sqrt(np.nanmean(err**2)))
    res = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
    dh = [r.height_m - h for r, h in zip(res, full_clip.motion.heights_m, strict=True)]
    print(
        f"\nArUco 1080x1920: found {traj.n_valid}/{traj.n_frames}, centre RMS {rms:.3f} px, "
        f"max {np.nanmax(err):.3f} px, height errors [mm] {[round(1000 * d, 2) for d in dh]}"
    )
    assert rms < 0.5
    assert len(res) == 3 and all(abs(d) < 0.005 for d in dh)


def test_face_full_resolution(full_clip):
    traj = track_video(full_clip.video, "face")
    res = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
    dh = [r.height_m - h for r, h in zip(res, full_clip.motion.heights_m, strict=True)]
    frac = traj.n_valid / traj.n_frames
    print(
        f"\nface 1080x1920: found in {100 * frac:.1f} % of frames, "
        f"height errors [mm] {[round(1000 * d, 2) for d in dh]}"
    )
    assert frac >= 0.95
    assert len(res) == 3 and all(abs(d) < 0.02 for d in dh)
