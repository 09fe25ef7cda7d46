"""Phone recordings: edit lists (trimmed clips), damaged files, decoder noise, handheld.

Each case is rendered with known truth (heights, camera path), kept small (480 x 854,
60 fps, a phone's common rate) so that the module stays quick.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bayesjump.camera import CameraSpec
from bayesjump.classic import analyze_trajectory
from bayesjump.cli import main
from bayesjump.gravity import resolve_gravity
from bayesjump.jumptable import read_jump_table
from bayesjump.simulate.render import cmj_motion, handheld_shake, render_trial
from bayesjump.track import VideoReader, track_video
from bayesjump.track.camera import stabilise
from bayesjump.track.video import edit_list_trim_s
from bayesjump.trajectory import read_trajectory, write_trajectory

from .conftest import edit_list_copy, packet_bytes

W, H, FPS = 480, 854, 60.0
G = resolve_gravity(None, None, None)
SRC = str(Path(__file__).resolve().parents[2] / "src")


def _render(path: Path, heights, *, shake=None, seed=3):
    camera = CameraSpec.from_vfov(63.0, W, H)
    m = cmj_motion(heights, fps=FPS, lead_s=1.2, pause_s=1.2, tail_s=0.4)
    s = None if shake is None else handheld_shake(m.t_s, rng=np.random.default_rng(shake))
    res = render_trial(
        path,
        m.t_s,
        m.X_m,
        m.Y_m,
        m.Z_m,
        rng=np.random.default_rng(seed),
        camera=camera,
        heights_m=m.heights_m,
        shake_px=s,
    )
    return res, m, s


@pytest.fixture(scope="module")
def two_jumps(tmp_path_factory):
    """Jumps of 25 and 35 cm on a tripod (about 6.5 s, 390 frames)."""
    return _render(tmp_path_factory.mktemp("phone") / "two.mp4", (0.25, 0.35))


@pytest.fixture(scope="module")
def tripod(tmp_path_factory):
    return _render(tmp_path_factory.mktemp("phone") / "tripod.mp4", (0.30,))


@pytest.fixture(scope="module")
def handheld(tmp_path_factory):
    """The same 30 cm jump filmed handheld: 50 px vertical sway plus 1.5 px tremor."""
    return _render(tmp_path_factory.mktemp("phone") / "hand.mp4", (0.30,), shake=7)


# -- edit lists ------------------------------------------------------------------------
def test_edit_list_clip_decodes_the_edit_and_says_so(tripod, tmp_path, capsys):
    res, m, _ = tripod
    trim_s = 0.15  # the phone's editor cut the first 0.15 s (9 frames)
    clip = edit_list_copy(res.video, tmp_path / "trimmed.mp4", trim_s)
    assert edit_list_trim_s(clip) == pytest.approx(trim_s, abs=1e-3)
    assert edit_list_trim_s(res.video) == pytest.approx(0.0, abs=1e-3)  # untrimmed
    with VideoReader(clip) as r:
        frames = list(r)
        announced = r.info.n_frames
        assert r.fault is None and not r.damage
    assert announced == m.t_s.size  # every frame is still in the file
    n_cut = round(trim_s * FPS)
    assert len(frames) == m.t_s.size - n_cut
    # the edit's first frame is shown at 0 s; the rest keep their spacing
    np.testing.assert_allclose([f.t_s for f in frames], m.t_s[n_cut:] - trim_s, atol=1e-5)
    out = tmp_path / "jumps.csv"
    code = main(["analyze", str(clip), "-o", str(out), "--no-progress", "--no-checks"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 0
    assert f"{clip}: {len(frames)} of {announced} announced frames decoded (edit list)" in err
    row = read_jump_table(out)[0]
    note = next(line for line in err if "announced" in line)
    with capsys.disabled():
        print(f"\nedit list: {note}; height {100 * float(row['height_m']):.2f} cm (true 30 cm)")
    assert row["flag"] == ""
    assert abs(float(row["height_m"]) - 0.30) < 0.005


# -- damage in the middle, and a cut file ------------------------------------------------
def _apex_times(m):
    return list(m.apex_t_s)


def test_damaged_frames_in_the_middle_flag_that_jump_only(two_jumps, tmp_path, capsys):
    res, m, _ = two_jumps
    apex2 = _apex_times(m)[1]
    data = bytearray(res.video.read_bytes())
    for pos, size in packet_bytes(res.video, apex2 - 0.05, apex2 + 0.05):
        data[pos : pos + size] = bytes(size)  # zeroed on the card: 7 frames at the apex
    bad = tmp_path / "damaged.mp4"
    bad.write_bytes(bytes(data))
    out, overlay = tmp_path / "jumps.csv", tmp_path / "overlay.mp4"
    argv = ["analyze", str(bad), "-o", str(out), "--overlay", str(overlay), "--no-progress"]
    code = main([*argv, "--no-checks"])
    err = capsys.readouterr().err
    assert code == 0
    assert "damaged frame(s) could not be decoded" in err
    rows = read_jump_table(out)
    assert len(rows) == 2
    assert rows[0]["flag"] == "" and abs(float(rows[0]["height_m"]) - 0.25) < 0.005
    assert "lost to damage" in rows[1]["flag"]
    assert overlay.exists()


def test_cut_file_keeps_the_complete_jumps_and_the_overlay(two_jumps, tmp_path, capsys):
    res, m, _ = two_jumps
    fast = edit_list_copy(res.video, tmp_path / "fast.mp4", 0.0, faststart=True)
    apex2 = _apex_times(m)[1]
    pos, _ = packet_bytes(fast, apex2 - 0.4, apex2)[0]  # cut during the second jump
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(fast.read_bytes()[:pos])
    out, overlay = tmp_path / "jumps.csv", tmp_path / "overlay.mp4"
    code = main(
        [
            "analyze",
            str(cut),
            "-o",
            str(out),
            "--overlay",
            str(overlay),
            "--no-progress",
            "--no-checks",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("bayesjump analyze: error: ")
    assert "decoding stopped at" in err[-1] and "1 jump(s) measured before it are kept" in err[-1]
    rows = read_jump_table(out)
    assert rows[0]["flag"] == "" and abs(float(rows[0]["height_m"]) - 0.25) < 0.005
    assert overlay.exists()
    assert not any("(edit list)" in line for line in err)


# -- decoder noise -------------------------------------------------------------------------
def _stderr_of(*argvs) -> list[tuple[int, list[str]]]:
    """Exit code and the real stderr lines (file descriptor 2) of each CLI call.

    The calls run one after the other in one fresh process (so FFmpeg writes to the
    real stderr, not a capture); a marker line on fd 2 separates them.
    """
    code = (
        "import os, sys\n"
        "from bayesjump.cli import main\n"
        f"for argv in {[list(a) for a in argvs]!r}:\n"
        "    rc = main(argv)\n"
        "    sys.stderr.flush()\n"
        "    os.write(2, f'@@rc {rc}\\n'.encode())\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin"},
        timeout=300,
        check=False,
    )
    out, lines = [], []
    for line in proc.stderr.splitlines():
        if line.startswith("@@rc "):
            out.append((int(line.split()[1]), lines))
            lines = []
        elif line.strip():
            lines.append(line)
    assert len(out) == len(argvs), proc.stderr
    return out


def test_no_ffmpeg_lines_on_stderr(tmp_path):
    from bayesjump.track import VideoWriter

    rng = np.random.default_rng(0)
    full = tmp_path / "full.mp4"
    with VideoWriter(full, width_px=64, height_px=96, fps=30) as wr:
        for i in range(60):
            wr.write(rng.integers(0, 255, (96, 64, 3), np.uint8), i / 30)
    lost = tmp_path / "lost.mp4"
    lost.write_bytes(full.read_bytes()[:-400])  # the index (at the end) is lost
    data = bytearray(full.read_bytes())
    for pos, size in packet_bytes(full, 0.5, 1.0):
        data[pos : pos + size] = bytes(size)  # h264 errors: "Invalid NAL unit size" ...
    damaged = tmp_path / "damaged.mp4"
    damaged.write_bytes(bytes(data))
    (code, err), (code2, err2) = _stderr_of(
        ["track", str(lost), "--no-progress"], ["track", str(damaged), "--no-progress"]
    )
    assert code == 2 and len(err) == 1 and "truncated" in err[0], err
    assert "moov" not in err[0]
    code, err = code2, err2
    assert code == 2 and len(err) == 1 and "marker" in err[0], err
    assert not any("h264" in line or "NAL" in line for line in err)


# -- camera motion ---------------------------------------------------------------------------
def test_camera_path_is_recovered_and_flagged(handheld, tripod, tmp_path, capsys):
    res, _, shake = handheld
    traj = track_video(res.video, progress=False)
    got = np.c_[traj.extra["camera_dx_px"], traj.extra["camera_dy_px"]]
    rms = np.sqrt(np.mean((got - shake) ** 2, axis=0))
    assert np.ptp(shake[:, 1]) > 45  # the path really sways by about 50 px
    assert np.all(rms < 0.5), rms
    raw = analyze_trajectory(traj, g=G)
    assert any("camera moved" in r.flag for r in raw), [r.flag for r in raw]
    steady = stabilise(traj)
    (r,) = analyze_trajectory(steady, g=G)
    with capsys.disabled():  # shown with pytest -s
        print(
            f"\nhandheld: camera path error {rms[0]:.3f} px RMS (dx), {rms[1]:.3f} px (dy); "
            f"without --stabilise: {[f'{100 * j.height_m:.2f} cm ({j.flag})' for j in raw]}; "
            f"with: {100 * r.height_m:.2f} cm for a true 30 cm"
        )
    assert r.flag == "" and abs(r.height_m - 0.30) < 0.005
    assert stabilise(steady) is steady  # twice is once
    # the same from the tracked CSV on the command line
    csv, out = tmp_path / "hand.csv", tmp_path / "jumps.csv"
    write_trajectory(traj, csv)
    assert main(["analyze", str(csv), "--stabilise", "-o", str(out), "--no-checks"]) == 0
    (row,) = read_jump_table(out)
    assert row["flag"] == "" and float(row["height_m"]) == pytest.approx(r.height_m, abs=1e-9)
    capsys.readouterr()
    # a trajectory without camera columns cannot be stabilised: one line, exit 2
    assert main(["analyze", str(tripod[0].truth), "--stabilise"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no camera_dx_px, camera_dy_px columns" in err[0]

    res = tripod[0]
    traj = track_video(res.video, progress=False)
    still = np.max(np.abs(np.c_[traj.extra["camera_dx_px"], traj.extra["camera_dy_px"]]))
    assert still < 0.1
    (r,) = analyze_trajectory(traj, g=G)
    with capsys.disabled():
        print(f"tripod: camera motion at most {still:.4f} px; {100 * r.height_m:.2f} cm {r.flag!r}")
    assert r.flag == "" and abs(r.height_m - 0.30) < 0.005


def test_stabilise_option(handheld, tmp_path, capsys):
    res = handheld[0]
    out, csv = tmp_path / "jumps.csv", tmp_path / "traj.csv"
    argv = ["analyze", str(res.video), "-o", str(out), "--no-progress", "--no-checks"]
    assert main([*argv, "--stabilise", "--save-trajectory", str(csv)]) == 0
    (row,) = read_jump_table(out)
    assert row["flag"] == "" and abs(float(row["height_m"]) - 0.30) < 0.005
    traj = read_trajectory(csv)
    assert traj.meta["stabilised"] == "yes" and "camera_dy_px" in traj.extra
