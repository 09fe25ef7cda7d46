"""ArUco tracking against rendered ground truth and hand-made geometry."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from bayesjump.classic import analyze_trajectory
from bayesjump.errors import InputError, TrackingError
from bayesjump.gravity import resolve_gravity
from bayesjump.track import ArucoTracker, VideoWriter, marker_centre, track_video
from bayesjump.track.aruco import dictionary_name


def test_marker_centre_square_and_perspective_quad():
    # square: centre is the mean of the corners
    sq = np.array([[10.0, 20.0], [30.0, 20.0], [30.0, 40.0], [10.0, 40.0]])
    assert marker_centre(sq) == pytest.approx((20.0, 30.0))
    # trapezoid: diagonals (0,0)-(3,2) and (4,0)-(1,2) cross at x = 2, y = 4/3
    # (worked by hand: p0 + s (3, 2) = (4, 0) + u (-3, 2) -> s = u = 2/3), not the mean (2, 1)
    quad = np.array([[0.0, 0.0], [4.0, 0.0], [3.0, 2.0], [1.0, 2.0]])
    assert marker_centre(quad) == pytest.approx((2.0, 4.0 / 3.0))


def test_dictionary_names():
    assert dictionary_name("4x4_50") == "DICT_4X4_50"
    assert dictionary_name("dict_5x5_100") == "DICT_5X5_100"
    with pytest.raises(InputError, match="DICT_6X6_250"):
        dictionary_name("7x3_12")


def test_tracks_rendered_marker_within_half_pixel_and_heights(clip):
    trk = ArucoTracker()
    traj = track_video(clip.video, trk)
    truth = clip.render.truth_trajectory
    assert traj.n_frames == truth.n_frames
    np.testing.assert_allclose(traj.t_s, truth.t_s, atol=1e-6)
    assert traj.n_valid == traj.n_frames
    err = np.hypot(traj.x_px - truth.x_px, traj.y_px - truth.y_px)
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms < 0.5, rms
    # size_px: the projected side of the 8 cm marker (about 25 px here)
    assert np.median(traj.size_px) == pytest.approx(np.median(truth.size_px), abs=0.5)
    assert traj.meta["dictionary"] == "DICT_4X4_50" and traj.meta["marker_id"] == "0"
    # the search window's tuned detector (one threshold window, perimeter limits) keeps
    # the marker: the full frame is searched for the first frame and hardly ever again
    assert trk.n_full_searches <= 1 + 0.01 * traj.n_frames, trk.n_full_searches
    assert trk.n_roi_hits + trk.n_full_searches == traj.n_frames
    results = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
    assert [r.flag for r in results] == [""]
    for r, h in zip(results, clip.motion.heights_m, strict=True):
        assert abs(r.height_m - h) < 0.005, (r.height_m, h)


def _still_video(path, images, fps=30.0):
    h, w = images[0].shape[:2]
    with VideoWriter(path, width_px=w, height_px=h, fps=fps, crf=12) as wr:
        for i, img in enumerate(images):
            wr.write(img, i / fps)
    return path


def _marker_frame(
    dictionary: int, marker_id: int, *, w=320, h=240, x0=120, y0=80, side=80
) -> np.ndarray:
    d = cv2.aruco.getPredefinedDictionary(dictionary)
    m = cv2.aruco.generateImageMarker(d, marker_id, side, borderBits=1)
    img = np.full((h, w, 3), 230, np.uint8)
    img[y0 : y0 + side, x0 : x0 + side] = m[..., None]
    return img


def test_marker_outside_the_search_window_is_found_in_the_full_frame():
    # the marker jumps further than the search window reaches (+-2 sizes around the
    # predicted centre), then grows 1.5x, beyond the window's perimeter limits; each
    # frame's true centre is the middle of the pasted square (continuous coordinates)
    places = [(40, 40, 60), (40, 40, 60), (500, 380, 60), (500, 380, 60), (480, 360, 90)]
    trk = ArucoTracker()
    for x0, y0, side in places:
        img = _marker_frame(cv2.aruco.DICT_4X4_50, 0, w=640, h=480, x0=x0, y0=y0, side=side)
        det = trk.update(img)
        assert det is not None
        assert det.x_px == pytest.approx(x0 + side / 2, abs=0.2)
        assert det.y_px == pytest.approx(y0 + side / 2, abs=0.2)
        assert det.size_px == pytest.approx(side, abs=0.5)
    # frames 0 (nothing to predict from) and 2 (the jump) need the full frame; frame 4's
    # bigger marker is refound in the window by the retry with OpenCV's defaults
    assert trk.n_full_searches == 2 and trk.n_roi_hits == 3 and trk.n_roi_retries == 1


def test_marker_of_other_dictionary_is_named(tmp_path):
    frames = [_marker_frame(cv2.aruco.DICT_5X5_100, 7)] * 5
    video = _still_video(tmp_path / "five.mp4", frames)
    with pytest.raises(TrackingError) as e:
        track_video(video, "aruco")
    msg = str(e.value)
    assert "DICT_4X4_50" in msg and "DICT_5X5_50" in msg and "7" in msg
    assert e.value.partial is not None and e.value.partial.n_valid == 0


def test_wrong_marker_id_suggests_the_visible_one(tmp_path):
    frames = [_marker_frame(cv2.aruco.DICT_4X4_50, 3)] * 4
    video = _still_video(tmp_path / "three.mp4", frames)
    with pytest.raises(TrackingError, match="--marker-id 3"):
        track_video(video, "aruco", marker_id=9)
    traj = track_video(video, "aruco")  # first seen
    assert traj.meta["marker_id"] == "3" and traj.n_valid == 4
    # the marker square spans columns 120..200, rows 80..160 (continuous coordinates)
    assert traj.x_px[0] == pytest.approx(160.0, abs=0.3)
    assert traj.y_px[0] == pytest.approx(120.0, abs=0.3)
    assert traj.size_px[0] == pytest.approx(80.0, abs=0.5)


def test_gaps_are_nan_and_counted(tmp_path):
    seen = _marker_frame(cv2.aruco.DICT_4X4_50, 0)
    hidden = np.full_like(seen, 230)
    frames = [seen, seen, hidden, hidden, seen, hidden, seen]
    traj = track_video(_still_video(tmp_path / "gaps.mp4", frames), "aruco")
    assert traj.valid.tolist() == [True, True, False, False, True, False, True]
    assert np.isnan(traj.x_px[2]) and np.isnan(traj.size_px[3])
    assert traj.meta["n_missing"] == "3" and traj.meta["n_gaps"] == "2"
