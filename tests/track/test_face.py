"""Face tracking on a rendered video (a real photo face) and the DNN-model errors."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.classic import analyze_trajectory
from bayesjump.errors import InputError
from bayesjump.gravity import resolve_gravity
from bayesjump.track import FaceTracker, load_face_detector, track_video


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
