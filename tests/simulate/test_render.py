"""The video renderer: ground truth by hand-written pinhole equations, files, timing."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.simulate.render import RenderConfig, cmj_motion, render_trial, truth_path
from bayesjump.track import VideoReader, track_video
from bayesjump.trajectory import read_trajectory

W, H = 540, 960
FOCAL = (H / 2) / math.tan(math.radians(63.0) / 2)  # 63 deg vertical FOV, by hand


def _camera():
    return CameraSpec(focal_px=FOCAL, image_w_px=W, image_h_px=H, camera_height_m=1.0)


def _render(tmp_path, t, X, Y, Z, *, name="r.mp4", seed=0, **kw):
    return render_trial(
        tmp_path / name, t, X, Y, Z, rng=np.random.default_rng(seed), camera=_camera(), **kw
    )


def test_truth_is_the_pinhole_projection_of_the_marker(tmp_path):
    n = 12
    t = np.arange(n) / 240
    X = np.linspace(-0.05, 0.05, n)
    Y = np.linspace(0.9, 1.1, n)
    Z = np.linspace(2.2, 2.8, n)
    res = _render(tmp_path, t, X, Y, Z)
    tr = res.truth_trajectory
    zf = Z - RenderConfig().marker_forward_m  # marker plane in front of the CoM
    # upright pinhole, pixel i spans [i, i+1): x = w/2 + f X/Z, y = h/2 - f (Y - h_cam)/Z
    np.testing.assert_allclose(tr.x_px, W / 2 + FOCAL * X / zf, atol=1e-9)
    np.testing.assert_allclose(tr.y_px, H / 2 - FOCAL * (Y - 1.0) / zf, atol=1e-9)
    np.testing.assert_allclose(tr.size_px, FOCAL * 0.08 / zf, rtol=1e-9)
    back = read_trajectory(truth_path(res.video))
    np.testing.assert_allclose(back.y_px, tr.y_px)
    assert back.meta["marker_side_m"] == "0.08"
    np.testing.assert_allclose(back.extra["Z_m"], Z)


def test_video_file_h264_timestamps_and_size(tmp_path):
    # variable frame rate: 240 fps with some doubled intervals
    dt = np.where(np.arange(29) % 4 == 0, 2 / 240, 1 / 240)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    res = _render(tmp_path, t, 0.0, 0.96, 2.5)
    with VideoReader(res.video) as r:
        frames = list(r)
        assert r.info.codec == "h264"
        assert (r.info.width_px, r.info.height_px) == (W, H)
    np.testing.assert_allclose([f.t_s for f in frames], t, atol=1e-5)


def test_marker_is_found_where_the_truth_says_and_shrinks_with_distance(tmp_path):
    n = 48
    t = np.arange(n) / 240
    Z = np.linspace(2.0, 3.2, n)  # walking away: the marker must get smaller
    res = _render(tmp_path, t, 0.0, 1.0, Z, config=RenderConfig(noise_sd=1.0))
    traj = track_video(res.video, "aruco")
    tr = res.truth_trajectory
    assert traj.n_valid == n
    assert np.sqrt(np.mean((traj.y_px - tr.y_px) ** 2 + (traj.x_px - tr.x_px) ** 2)) < 0.5
    np.testing.assert_allclose(traj.size_px, FOCAL * 0.08 / (Z - 0.10), atol=0.5)
    assert traj.size_px[0] > 1.4 * traj.size_px[-1]


def test_rotation_tag_portrait_stored_landscape(tmp_path):
    t = np.arange(6) / 240
    res = _render(tmp_path, t, 0.0, 0.96, 2.5, rotation_deg=90)
    cap = cv2.VideoCapture(str(res.video))
    cap.set(cv2.CAP_PROP_ORIENTATION_AUTO, 0)  # look at the stored frames
    ok, stored = cap.read()
    cap.release()
    assert ok and stored.shape[:2] == (W, H)  # landscape in the file
    traj = track_video(res.video, "aruco")  # ... upright for the tracker
    assert traj.meta["rotation_deg"] in ("90", "270")
    np.testing.assert_allclose(traj.y_px, res.truth_trajectory.y_px, atol=0.5)


def test_same_seed_same_video(tmp_path):
    t = np.arange(5) / 240
    a = _render(tmp_path, t, 0.0, 0.96, 2.5, name="a.mp4", seed=4)
    b = _render(tmp_path, t, 0.0, 0.96, 2.5, name="b.mp4", seed=4)
    c = _render(tmp_path, t, 0.0, 0.96, 2.5, name="c.mp4", seed=5)
    with VideoReader(a.video) as ra, VideoReader(b.video) as rb, VideoReader(c.video) as rc:
        fa, fb, fc = (next(iter(r)).image for r in (ra, rb, rc))
    assert np.array_equal(fa, fb)
    assert not np.array_equal(fa, fc)


def test_drawn_face_without_photo(tmp_path):
    res = _render(tmp_path, np.arange(3) / 240, 0.0, 0.96, 2.5, config=RenderConfig(face="drawn"))
    assert res.video.stat().st_size > 0


def test_cmj_motion_heights_and_continuity():
    g = 9.81
    m = cmj_motion((0.25, 0.40), g=g, fps=1000.0)
    standing = m.standing_Y_m
    assert m.Y_m[0] == pytest.approx(standing)
    for apex_t, h in zip(m.apex_t_s, m.heights_m, strict=True):
        near = np.abs(m.t_s - apex_t) < 0.2
        # sampled apex is at most g/2 (0.5 ms)^2 below the true one
        assert m.Y_m[near].max() - standing == pytest.approx(h, abs=1e-5)
    # continuous position (no jumps between frames larger than 2.6 m/s * 1 ms)
    assert np.max(np.abs(np.diff(m.Y_m))) < 0.004
    # ballistic near the apex: second difference is -g dt^2
    i = int(np.argmin(np.abs(m.t_s - m.apex_t_s[0])))
    acc = (m.Y_m[i + 1] - 2 * m.Y_m[i] + m.Y_m[i - 1]) * 1000.0**2
    assert acc == pytest.approx(-g, rel=1e-6)


@pytest.mark.parametrize(
    ("pitch_deg", "k"),
    [(6.0, 0.0), (0.0, 0.1)],
    ids=["pitch 6 deg", "distortion 10 %"],
)
def test_pitch_and_distortion_follow_the_camera_model(tmp_path, pitch_deg, k):
    # marker well off-centre (0.5 m right, 0.6 m below the camera) where pitch and
    # distortion move it by pixels
    camera = CameraSpec(
        focal_px=FOCAL,
        image_w_px=W,
        image_h_px=H,
        camera_height_m=1.0,
        pitch_deg=pitch_deg,
        k1=k,
        k2=k,
        k3=k,
    )
    t = np.arange(10) / 240
    res = render_trial(
        tmp_path / "c.mp4", t, 0.5, 0.4, 2.5, rng=np.random.default_rng(0), camera=camera
    )
    truth = res.truth_trajectory
    plain = (W / 2 + FOCAL * 0.5 / 2.4, H / 2 + FOCAL * 0.6 / 2.4)  # upright, undistorted
    assert math.hypot(truth.x_px[0] - plain[0], truth.y_px[0] - plain[1]) > 3.0
    traj = track_video(res.video, "aruco")
    err = np.hypot(traj.x_px - truth.x_px, traj.y_px - truth.y_px)
    assert np.sqrt(np.mean(err**2)) < 0.5
