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
