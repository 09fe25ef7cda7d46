"""The frame size that `track` writes is the one the model fits with (issue: 720 x 1280).

A 720 x 1280 clip is tracked (a stand-in tracker reports a known countermovement jump, so
only the reading and writing of the header is under test), written, read back and
prepared for the fit; the model must receive the frame size of the video, which puts the
principal point at row 640, not the 960 of a 1080 x 1920 default.
"""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.bayes.study import prepare_study
from bayesjump.trajectory import (
    META_IMAGE_H,
    META_IMAGE_W,
    image_size_px,
    parse_trajectory,
    read_trajectory,
    write_trajectory,
)

from helpers import G, hand_trial

W_PX, H_PX = 720, 1280  # the phone clip's frame size, written into the video below


class _ScriptedTracker:
    """Reports the rows of a known trajectory, one per decoded frame."""

    name = "scripted"

    def __init__(self, y_px):
        self._y = iter(y_px)

    def update(self, image):
        from bayesjump.track import Detection

        return Detection(360.0, float(next(self._y)), 40.0)

    def meta(self):
        return {"tracker": self.name}


def test_tracked_720x1280_clip_is_fitted_with_its_own_frame_size(tmp_path):
    from bayesjump.track import VideoWriter, track_video

    trial = hand_trial((0.30,), fps=60.0, lead_s=1.5, pause_s=1.5, cy_px=H_PX / 2)
    video = tmp_path / "clip.mp4"
    grey = np.full((H_PX, W_PX, 3), 128, np.uint8)
    with VideoWriter(video, width_px=W_PX, height_px=H_PX, fps=60) as wr:
        for t in trial.t_s:
            wr.write(grey, float(t))
    traj = track_video(video, _ScriptedTracker(trial.y_px))
    csv = write_trajectory(traj, tmp_path / "clip.csv")
    back = read_trajectory(csv)
    assert image_size_px(back.meta) == (W_PX, H_PX)
    prep = prepare_study([("s1", "1", back, G)])
    np.testing.assert_array_equal(prep.data.image_w_px, [W_PX])
    np.testing.assert_array_equal(prep.data.image_h_px, [H_PX])
    # the principal point the model uses is the frame's centre row
    assert prep.data.image_h_px[0] / 2 == 640.0
    assert not any("no image size" in w for w in prep.warnings)


@pytest.mark.parametrize(
    ("header", "expected"),
    [
        ("# frame_w_px: 720\n# frame_h_px: 1280\n", (720.0, 1280.0)),  # what track wrote
        ("# image_w_px: 720\n# image_h_px: 1280\n", (720.0, 1280.0)),
        # both spellings: the current name wins
        ("# frame_w_px: 1\n# frame_h_px: 2\n# image_w_px: 720\n# image_h_px: 1280\n", (720, 1280)),
        ("", None),
    ],
)
def test_old_and_new_header_names(header, expected):
    traj = parse_trajectory(header + "t_s,x_px,y_px\n0,1,2\n0.1,1,2\n", source="x.csv")
    assert image_size_px(traj.meta) == expected
    if expected is not None:  # written back under the current names only
        assert {META_IMAGE_W, META_IMAGE_H} <= set(traj.meta)
        assert "frame_w_px" not in traj.meta


def test_old_header_reaches_the_model():
    trial = hand_trial((0.30,), fps=120.0, lead_s=1.5, pause_s=1.5, cy_px=640.0)
    rows = "\n".join(
        f"{float(t)!r},360,{float(y)!r}" for t, y in zip(trial.t_s, trial.y_px, strict=True)
    )
    traj = parse_trajectory(
        "# frame_w_px: 720\n# frame_h_px: 1280\nt_s,x_px,y_px\n" + rows + "\n", source="old.csv"
    )
    prep = prepare_study([("s1", "1", traj, G)])
    assert (prep.data.image_w_px[0], prep.data.image_h_px[0]) == (720.0, 1280.0)
