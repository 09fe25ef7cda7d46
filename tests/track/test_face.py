"""Face tracking on a rendered video (a real photo face) and the DNN-model errors."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.classic import analyze_trajectory
from bayesjump.errors import InputError
from bayesjump.gravity import resolve_gravity
from bayesjump.track import FaceTracker, load_face_detector, track_video
from bayesjump.track.face import gate_reason, max_step_px


def test_face_tracked_in_95_percent_of_frames_and_heights_within_2_cm(clip):
    traj = track_video(clip.video, "face")
    assert traj.n_valid >= 0.95 * traj.n_frames, (traj.n_valid, traj.n_frames)
    truth = clip.render.truth_trajectory
    # the tracked point moves with the true face point: a fixed offset, sub-pixel jitter
    d = (traj.y_px - truth.extra["face_y_px"])[traj.valid]
    assert np.std(d) < 0.5, np.std(d)
    assert abs(np.median(d)) < 0.25 * np.median(traj.size_px[traj.valid])
    results = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
    assert [r.flag for r in results] == [""]
    for r, h in zip(results, clip.motion.heights_m, strict=True):
        assert abs(r.height_m - h) < 0.02, (r.height_m, h)
    assert traj.meta["tracker"] == "face" and traj.meta["face_detector"] == "haar"
    # the motion and size gate never fires on a clean clip's true face
    assert traj.meta["face_rejected"] == "0"


def test_missing_face_model_file(tmp_path):
    with pytest.raises(InputError, match="no such face model"):
        FaceTracker(model=tmp_path / "yunet.onnx")


def test_invalid_onnx_face_model(tmp_path):
    bad = tmp_path / "face_detection_yunet.onnx"
    bad.write_bytes(b"this is not an ONNX protobuf")
    with pytest.raises(InputError, match="not a YuNet ONNX face model"):
        load_face_detector(bad)


def test_caffe_model_without_prototxt_and_unknown_kind(tmp_path):
    caffe = tmp_path / "res10_300x300_ssd_iter_140000.caffemodel"
    caffe.write_bytes(b"\x00" * 16)
    with pytest.raises(InputError, match=r"deploy\.prototxt"):
        load_face_detector(caffe)
    (tmp_path / "deploy.prototxt").write_text("name: 'x'\n")
    # OpenCV 5 dropped the Caffe importer: the message must say what to use instead
    import cv2

    if not hasattr(cv2.dnn, "readNetFromCaffe"):
        with pytest.raises(InputError, match="YuNet"):
            load_face_detector(caffe)
    other = tmp_path / "model.pt"
    other.write_bytes(b"x")
    with pytest.raises(InputError, match="unsupported face model"):
        load_face_detector(other)


def test_no_face_in_video_is_a_clear_error(tmp_path):
    from bayesjump.errors import TrackingError
    from bayesjump.track import VideoWriter

    with VideoWriter(tmp_path / "wall.mp4", width_px=160, height_px=240) as wr:
        for i in range(8):
            wr.write(np.full((240, 160, 3), 128, np.uint8), i / 30)
    with pytest.raises(TrackingError, match="no face found"):
        track_video(tmp_path / "wall.mp4", "face")


def test_max_step_is_the_speed_of_a_jump_at_the_face_scale():
    # 4 m/s x 1.25 over 1/30 s is 0.1667 m; a 100 px box spans >= 0.12 m, so <= 833 px/m:
    # 138.9 px, plus half a box of slack
    assert max_step_px(100.0, 1 / 30) == pytest.approx(0.1667 * 100 / 0.12 + 50, rel=1e-3)
    assert max_step_px(100.0, 0.0) == pytest.approx(50.0)
    last = (0.0, 300.0, 200.0, 100.0)  # t, x, y, size of the last accepted frame
    one_frame = 1 / 30
    assert gate_reason(None, 0.0, (0, 0, 10, 10)) == ""
    assert gate_reason(last, one_frame, (250, 150 + 180, 100, 100)) == ""  # 180 px: allowed
    assert "450 px from the face" in gate_reason(last, one_frame, (250, 150 + 450, 100, 100))
    assert "x the face's size" in gate_reason(last, one_frame, (250, 150, 140, 140))
    assert gate_reason(last, one_frame, (250, 150, 130, 130)) == ""  # 1.3x: allowed
    assert "x the face's size" in gate_reason(last, one_frame, (250, 150, 70, 70))


def _face_frames(tmp_path, centres, *, fps=240.0, box_px=100.0):
    """A video of the face photo, its face box centred at ``centres[i]`` (None: absent)."""
    from bayesjump.simulate.render import paste_face
    from bayesjump.track import VideoWriter

    path = tmp_path / "faces.mp4"
    rng = np.random.default_rng(0)
    wall = np.clip(150 + rng.normal(0, 4, (640, 480, 3)), 0, 255).astype(np.uint8)
    with VideoWriter(path, width_px=480, height_px=640, fps=fps) as wr:
        for i, c in enumerate(centres):
            img = wall.copy()
            if c is not None:
                paste_face(img, c[0], c[1], box_px)
            wr.write(img, i / fps)
    return path


def test_gate_rejects_a_face_that_teleports_and_keeps_the_face_that_returns(tmp_path):
    # The face stands at A, is replaced for 5 frames by a face 300 px lower (at 240 fps
    # a face of 100 px moves at most 17 px a frame, plus 50 px slack), then returns.
    a, b = (240.0, 170.0), (240.0, 470.0)
    centres = [a] * 10 + [b] * 5 + [a] * 10
    trk = FaceTracker()
    traj = track_video(_face_frames(tmp_path, centres), trk)
    assert traj.valid.tolist() == [c == a for c in centres]
    assert np.all(np.abs(traj.y_px[traj.valid] - a[1]) < 5)
    assert traj.meta["face_rejected"] == "1" and traj.meta["face_candidates"] == "2"
    (frame, _, y, _, why), *_ = trk.rejected
    assert frame == 10 and abs(y - b[1]) < 10 and "px from the face" in why


def test_face_with_a_distractor_on_the_wall(tmp_path):
    """A second copy of the face on the wall, as big as the subject's, at 30 fps."""
    from bayesjump.camera import CameraSpec
    from bayesjump.simulate.render import RenderConfig, cmj_motion, render_motion

    camera = CameraSpec.from_vfov(63.0, 720, 1280)
    motion = cmj_motion((0.30,), fps=30.0, lead_s=1.2, pause_s=1.2, tail_s=0.6)
    # the standing face's box: centre (360, 368), 54 px tall (rendered and measured)
    distractor = (610.0, 368.0, 54.0)
    res = render_motion(
        tmp_path / "distractor.mp4",
        motion,
        rng=np.random.default_rng(3),
        camera=camera,
        config=RenderConfig(exposure_s=1 / 120, distractor_face=distractor),
    )
    trk = FaceTracker()
    traj = track_video(res.video, trk)
    truth = res.truth_trajectory
    fx, fy = truth.extra["face_x_px"], truth.extra["face_y_px"]
    size = np.median(traj.size_px[traj.valid])
    on_face = traj.valid & (np.hypot(traj.x_px - fx, traj.y_px - fy) < 0.5 * size)
    on_distractor = traj.valid & (
        np.hypot(traj.x_px - distractor[0], traj.y_px - distractor[1]) < 0.5 * size
    )
    assert on_face.sum() >= 0.95 * traj.n_frames, (on_face.sum(), traj.n_frames)
    assert on_distractor.sum() == 0
    assert traj.n_valid == on_face.sum()
    # nothing the gate rejected was the true face
    for frame, x, y, _, _ in trk.rejected:
        assert np.hypot(x - fx[frame], y - fy[frame]) > size
    results = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
    assert [r.flag for r in results] == [""]
    assert abs(results[0].height_m - 0.30) < 0.02, results[0].height_m
