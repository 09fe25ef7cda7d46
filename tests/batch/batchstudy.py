"""A small study to batch: rendered videos and simulated trajectories with known truth."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bayesjump.camera import CameraSpec
from bayesjump.simulate.render import cmj_motion, render_motion


@dataclass(frozen=True)
class Study:
    folder: Path
    manifest: Path
    truth_m: dict  # (subject, trial) -> [true heights, m]
    videos: tuple  # (subject, trial) of the video rows


def render_video(path: Path, heights_m, *, seed: int) -> list[float]:
    """A rendered ArUco trial: 360 x 640, 120 fps, d = 2.5 m (a few seconds to render)."""
    camera = CameraSpec.from_vfov(63.0, 360, 640)
    motion = cmj_motion(heights_m, fps=120.0, lead_s=1.0, pause_s=1.0, tail_s=0.4)
    render_motion(
        path,
        motion,
        rng=np.random.default_rng(seed),
        camera=camera,
    )
    return list(motion.heights_m)


def read_rows(path: Path) -> list[dict]:
    return list(csv.DictReader(path.read_text().splitlines()))
