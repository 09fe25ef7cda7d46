"""Rendered test videos with known truth (shared by the tracking tests)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.simulate.render import CMJMotion, RenderResult, cmj_motion, render_motion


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
    res = render_motion(
        video,
        motion,
        rng=np.random.default_rng(seed),
        camera=camera,
        **kw,
    )
    return Clip(video, res, motion, camera)


@pytest.fixture(scope="session")
def clip(tmp_path_factory) -> Clip:
    """One 30 cm jump, 720 x 1280, 240 fps, ~3.5 s (about 10 s to render)."""
    return render_clip(tmp_path_factory.mktemp("render"))


def edit_list_copy(src: Path, dst: Path, trim_s: float, *, faststart: bool = False) -> Path:
    """Copy an MP4 without re-encoding, trimmed as a phone's editor trims: with an edit list.

    Every packet is kept; timestamps move ``trim_s`` earlier, so the first frames have
    negative presentation times and FFmpeg's MP4 muxer writes an edit list (``elst``)
    that starts the presentation at the old ``trim_s``. Players (and FFmpeg's demuxer)
    decode those frames as references and show only the rest. ``faststart`` puts the
    index (``moov``) before the media, as many phones do.
    """
    import av

    opts = {"movflags": "faststart"} if faststart else {}
    with av.open(str(src)) as inp, av.open(str(dst), "w", format="mp4", options=opts) as out:
        ins = inp.streams.video[0]
        outs = out.add_stream_from_template(ins)
        off = round(trim_s / ins.time_base)
        for packet in inp.demux(ins):
            if packet.dts is None:
                continue  # the demuxer's final flush packet
            packet.pts -= off
            packet.dts -= off
            packet.stream = outs
            out.mux(packet)
    return dst


def packet_bytes(video: Path, t0_s: float, t1_s: float) -> list[tuple[int, int]]:
    """(file offset, size) of the video packets shown between ``t0_s`` and ``t1_s``."""
    import av

    with av.open(str(video)) as c:
        s = c.streams.video[0]
        return [
            (p.pos, p.size)
            for p in c.demux(s)
            if p.pts is not None and t0_s <= float(p.pts * s.time_base) <= t1_s
        ]
