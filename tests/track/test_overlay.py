"""The overlay's text: a long flag is wrapped to the frame, not cut off at its edge."""

from __future__ import annotations

import itertools

import cv2
import numpy as np

from bayesjump.track.overlay import OverlayJump, _draw, wrap_text
from bayesjump.trajectory import Trajectory

FLAG = (
    "jump 1: flagged (rests on too few frames: the tracked point was found in only 5 of "
    "13 frames of the flight (38%, needs 60%); film in more light, at a higher frame rate, "
    "or with an ArUco marker)"
)


def _width(text: str, scale: float, thickness: int) -> int:
    return cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)[0][0]


def test_wrap_keeps_every_word_and_each_line_fits():
    lines = wrap_text(FLAG, 220, scale=0.6, thickness=2)
    assert len(lines) >= 4
    assert " ".join(lines) == " ".join(FLAG.split())
    assert all(_width(line, 0.6, 2) <= 220 for line in lines)
    # greedy: the next line's first word would not have fitted on the line before
    for a, b in itertools.pairwise(lines):
        assert _width(f"{a} {b.split()[0]}", 0.6, 2) > 220
    assert wrap_text("short", 220, scale=0.6, thickness=2) == ["short"]


def test_a_word_longer_than_the_line_is_split():
    word = "x" * 60
    lines = wrap_text(word, 50, scale=0.6, thickness=1)
    assert "".join(lines) == word and len(lines) > 1
    assert all(_width(line, 0.6, 1) <= 50 for line in lines)


def test_flag_drawn_inside_a_narrow_frame():
    h, w = 320, 240
    img = np.zeros((h, w, 3), np.uint8)
    t = np.arange(10) / 30
    traj = Trajectory(t_s=t, x_px=np.full(10, 120.0), y_px=np.full(10, 200.0))
    jump = OverlayJump(label=FLAG, t_start_s=0.0, t_end_s=1.0, standing_row_px=np.nan, flagged=True)
    _draw(img, traj, 0, 0.0, [jump], 1.0)
    red = (img[..., 2] > 150) & (img[..., 0] < 120) & (img[..., 1] < 120)
    rows = np.flatnonzero(red.any(axis=1))
    assert rows.size and rows.max() - rows.min() > 3 * 24  # several lines of text
    assert not red[:, w - 8 :].any()  # nothing reaches the right edge


def _pose_traj(n=10):
    t = np.arange(n) / 30
    full = lambda v: np.full(n, float(v))  # noqa: E731
    return Trajectory(
        t_s=t,
        x_px=full(120),
        y_px=full(200),
        extra={
            "hip_left_x_px": full(150),
            "hip_left_y_px": full(200),
            "hip_right_x_px": full(90),
            "hip_right_y_px": full(200),
            "shoulder_x_px": full(120),
            "shoulder_y_px": full(100),
        },
    )


def test_pose_hips_and_trunk_drawn():
    img = np.zeros((320, 240, 3), np.uint8)
    _draw(img, _pose_traj(), 0, 0.0, [], 1.0)
    magenta = (img[..., 0] > 150) & (img[..., 2] > 150) & (img[..., 1] < 100)
    # both hips (discs at x 90 and 150, row 200) and the trunk line up to row 100
    for x, y in ((150, 200), (90, 200), (120, 130)):
        assert magenta[y - 3 : y + 3, x - 3 : x + 3].any(), (x, y)
    assert not magenta[:90, :].any()  # nothing above the shoulders


def test_frames_the_fit_used_are_filled():
    def centre_green(t):
        img = np.zeros((320, 240, 3), np.uint8)
        jump = OverlayJump(
            label="jump 1",
            t_start_s=0.0,
            t_end_s=1.0,
            standing_row_px=np.nan,
            t_fit0_s=0.1,
            t_fit1_s=0.2,
        )
        _draw(img, _pose_traj(), round(t * 30), t, [jump], 1.0)
        return img[199:201, 119:121, 1].min()  # the point's centre: inside the circle

    assert centre_green(0.0) < 100  # before the flight: a ring, its centre empty
    assert centre_green(0.133) > 200  # a frame the fit used: filled
