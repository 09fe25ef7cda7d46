"""`bayesjump track` and `bayesjump analyze VIDEO` from the command line."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.cli import main
from bayesjump.jumptable import read_jump_table
from bayesjump.trajectory import read_trajectory


def _one_error_line(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def test_track_writes_trajectory_and_overlay(clip, tmp_path, capsys):
    out = tmp_path / "trial.csv"
    overlay = tmp_path / "annotated.mp4"
    code = main(
        ["track", str(clip.video), "-o", str(out), "--overlay", str(overlay), "--no-progress"]
    )
    assert code == 0
    traj = read_trajectory(out)
    truth = clip.render.truth_trajectory
    assert traj.n_frames == truth.n_frames
    assert np.sqrt(np.mean((traj.y_px - truth.y_px) ** 2)) < 0.5
    assert traj.meta["tracker"] == "aruco" and traj.meta["dictionary"] == "DICT_4X4_50"
    assert "corner0_x_px" in traj.extra
    import cv2

    cap = cv2.VideoCapture(str(overlay))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == truth.n_frames
    cap.release()


def test_analyze_video_in_one_go(clip, tmp_path, capsys):
    out = tmp_path / "jumps.csv"
    assert main(["analyze", str(clip.video), "-o", str(out), "--no-progress"]) == 0
    rows = read_jump_table(out)
    assert len(rows) == len(clip.motion.heights_m)
    for row, h in zip(rows, clip.motion.heights_m, strict=True):
        assert abs(float(row["height_m"]) - h) < 0.005


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda p: p / "missing.mp4", "no such file"),
        (lambda p: (p / "notes.mp4").write_text("hello") and p / "notes.mp4", "not a video"),
    ],
)
def test_bad_video_exit_2_one_line(tmp_path, capsys, make, pattern):
    path = make(tmp_path)
    code, err = _one_error_line(capsys, ["track", str(path), "--no-progress"])
    assert code == 2
    assert len(err) == 1 and pattern in err[0] and err[0].startswith("bayesjump track: error:")


def test_marker_never_seen_exit_2_names_dictionary(tmp_path, capsys):
    from bayesjump.track import VideoWriter

    with VideoWriter(tmp_path / "blank.mp4", width_px=160, height_px=240) as wr:
        for i in range(5):
            wr.write(np.full((240, 160, 3), 200, np.uint8), i / 30)
    code, err = _one_error_line(
        capsys, ["track", str(tmp_path / "blank.mp4"), "--marker-id", "4", "--no-progress"]
    )
    assert code == 2 and len(err) == 1
    assert "DICT_4X4_50" in err[0] and "id 4" in err[0] and "--tracker face" in err[0]


def test_unknown_dictionary_exit_2(clip, capsys):
    code, err = _one_error_line(capsys, ["track", str(clip.video), "--dictionary", "9x9_1"])
    assert code == 2 and len(err) == 1 and "DICT_4X4_50" in err[0]


def test_partial_trajectory_kept_on_fault(tmp_path, capsys):
    import cv2

    from bayesjump.track import VideoWriter

    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    img = np.full((240, 320, 3), 230, np.uint8)
    img[80:160, 120:200] = cv2.aruco.generateImageMarker(d, 0, 80, borderBits=1)[..., None]
    times = [0.0, 0.1, 0.2, 50.0]  # a 50 s hole between frames: not one recording
    with VideoWriter(tmp_path / "hole.mp4", width_px=320, height_px=240) as wr:
        for t in times:
            wr.write(img, t)
    out = tmp_path / "hole.csv"
    code = main(["track", str(tmp_path / "hole.mp4"), "-o", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "not one recording" in err
    kept = read_trajectory(out)
    assert kept.n_frames == 3 and kept.n_valid == 3


def test_marker_lost_for_part_of_the_video_reports_gaps(tmp_path, capsys):
    import cv2

    from bayesjump.track import VideoWriter

    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    seen = np.full((240, 320, 3), 230, np.uint8)
    seen[80:160, 120:200] = cv2.aruco.generateImageMarker(d, 0, 80, borderBits=1)[..., None]
    hidden = np.full_like(seen, 230)
    frames = [seen, hidden, hidden, seen, seen, hidden, seen]
    with VideoWriter(tmp_path / "lost.mp4", width_px=320, height_px=240) as wr:
        for i, img in enumerate(frames):
            wr.write(img, i / 30)
    out = tmp_path / "lost.csv"
    assert main(["track", str(tmp_path / "lost.mp4"), "-o", str(out), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "found in 4 of 7 frames" in err and "3 frames missing in 2 gap(s)" in err
    assert read_trajectory(out).valid.tolist() == [bool(f is seen) for f in frames]


def test_truncated_video_exit_2_one_line(tmp_path, capsys):
    from bayesjump.track import VideoWriter

    full = tmp_path / "full.mp4"
    with VideoWriter(full, width_px=160, height_px=240) as wr:
        for i in range(20):
            wr.write(np.full((240, 160, 3), 10 * i, np.uint8), i / 240)
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(full.read_bytes()[:-400])  # the index at the end is lost
    code, err = _one_error_line(capsys, ["analyze", str(cut), "--no-progress"])
    assert code == 2 and len(err) == 1 and "truncated" in err[0]


def test_missing_frames_at_the_ends_are_not_gaps():
    from bayesjump.cli.track import missing_message
    from bayesjump.trajectory import Trajectory

    # a 30 fps clip of 54 frames: the face in 21 of them, 12 lost before, 19 after and
    # two single frames lost in the middle
    valid = np.array([False] * 12 + [True] * 8 + [False] + [True] * 6 + [False] + [True] * 7)
    valid = np.r_[valid, [False] * 19]
    assert valid.size == 54 and valid.sum() == 21
    t = np.arange(54) / 30
    y = np.where(valid, 500.0, np.nan)
    traj = Trajectory(t_s=t, x_px=y, y_px=y, valid=valid, meta={"face_rejected": "4"})
    msg = missing_message(traj)
    assert msg.startswith(
        "found in 21 of 54 frames; 33 frames missing: 12 before the first detection, "
        "19 after the last, 2 in 2 gap(s) in between (kept as valid = 0)"
    ), msg
    assert "; 4 face detection(s) rejected" in msg
    middle = valid[12:35]  # 23 frames from the first to the last detection
    tr = Trajectory(t_s=t[:23], x_px=y[12:35], y_px=y[12:35], valid=middle)
    assert missing_message(tr) == (
        "found in 21 of 23 frames; 2 frames missing in 2 gap(s) (kept as valid = 0)"
    )
