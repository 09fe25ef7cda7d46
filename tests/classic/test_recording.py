"""Per-jump checks of the recording: camera motion and lost video frames flag a jump."""

from __future__ import annotations

import re

import numpy as np
import pytest

from bayesjump.classic import analyze_trajectory
from bayesjump.classic.recording import CAMERA_MOTION_SHARE
from bayesjump.gravity import resolve_gravity
from bayesjump.simulate.render import cmj_motion
from bayesjump.trajectory import Trajectory

G = resolve_gravity(None, None, None)
PX_PER_M = 500.0  # a camera whose rows are Y scaled: the jump's rise is 0.3 m = 150 px


def _trial(camera_px: float, *, meta=None):
    """A 30 cm jump; the camera moves by ``camera_px`` rows, smoothly, during the flight."""
    m = cmj_motion((0.30,), fps=120.0)
    t = m.t_s
    t_apex = m.apex_t_s[0]
    ramp = np.clip((t - (t_apex - 0.2)) / 0.4, 0.0, 1.0)  # 0 before the flight, 1 after
    dy = camera_px * (3 * ramp**2 - 2 * ramp**3)
    y = 1000.0 - PX_PER_M * m.Y_m + dy  # the tracked point moves with the picture
    traj = Trajectory(
        t_s=t,
        x_px=np.full(t.size, 300.0),
        y_px=y,
        meta=meta or {},
        extra={"camera_dx_px": np.zeros(t.size), "camera_dy_px": dy},
    )
    return traj


def test_camera_motion_below_the_share_is_not_flagged():
    rise = 0.30 * PX_PER_M
    (r,) = analyze_trajectory(_trial(0.5 * CAMERA_MOTION_SHARE * rise), g=G)
    assert r.flag == ""
    (r,) = analyze_trajectory(_trial(0.0), g=G)
    assert r.flag == "" and r.height_m == pytest.approx(0.30, abs=1e-3)


def test_camera_motion_above_the_share_is_flagged_with_its_size():
    rise = 0.30 * PX_PER_M
    (r,) = analyze_trajectory(_trial(2 * CAMERA_MOTION_SHARE * rise), g=G)  # 9 px
    assert "the camera moved 9 px vertically during this jump" in r.flag
    # the rise is measured on the moving picture: 146 px, not 150
    assert re.search(r"\(6 % of its 14\d px rise, more than 3 %\)", r.flag), r.flag
    assert np.isfinite(r.height_m)  # the number is kept; the flag says why not to trust it
    # once the motion is subtracted (header stabilised: yes) the flag is not raised
    traj = _trial(2 * CAMERA_MOTION_SHARE * rise, meta={"stabilised": "yes"})
    traj = traj.replace(y_px=traj.y_px - traj.extra["camera_dy_px"])
    (r,) = analyze_trajectory(traj, g=G)
    assert r.flag == "" and r.height_m == pytest.approx(0.30, abs=1e-3)


def test_lost_frames_flag_only_the_jump_they_touch():
    m = cmj_motion((0.30,), fps=120.0)
    t_apex = m.apex_t_s[0]
    inside = {"damaged_s": f"{t_apex - 0.05:.6f}-{t_apex + 0.05:.6f}"}
    (r,) = analyze_trajectory(_trial(0.0, meta=inside), g=G)
    assert "video frames were lost to damage between" in r.flag
    after = {"damaged_s": f"{m.t_s[-1] - 0.05:.6f}-inf"}  # damage in the last 0.05 s
    (r,) = analyze_trajectory(_trial(0.0, meta=after), g=G)
    assert r.flag == ""
