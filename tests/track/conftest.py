"""Rendered test videos with known truth (shared by the tracking tests)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.simulate.render import CMJMotion, RenderResult, cmj_motion, render_trial


@dataclass
class Clip:
    video: Path
    render: RenderResult
    motion: CMJMotion
    camera: CameraSpec


def render_clip(tmp: Path, *, heights=(0.30,), w=720, h=1280, seed=3, **kw) -> Clip:
    """A rendered trial at d = 2.5 m, 240 fps, phone-like 63 deg vertical FOV."""
    camera = CameraSpec.from_vfov(63.0, w, h)
    motion = cmj_motion(heights, lead_s=1.2, pause_s=1.2, tail_s=0.4)
    video = tmp / f"clip_{w}x{h}.mp4"
    res = render_trial(
        video,
        motion.t_s,
        motion.X_m,
        motion.Y_m,
        motion.Z_m,
        rng=np.random.default_rng(seed),
        camera=camera,
        heights_m=motion.heights_m,
        **kw,
    )
    return Clip(video, res, motion, camera)


@pytest.fixture(scope="session")
def clip(tmp_path_factory) -> Clip:
    """One 30 cm jump, 720 x 1280, 240 fps, ~3.5 s (about 10 s to render)."""
    return render_clip(tmp_path_factory.mktemp("render"))
