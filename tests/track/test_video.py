"""Video reading: container timestamps (VFR, B-frames), rotation, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError, TrackingError
from bayesjump.track import VideoReader, VideoWriter, looks_like_video, track_video


def _frames(n, w=64, h=96):
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (h, w, 3), np.uint8)
    out = []
    for i in range(n):
        img = base.copy()
        img[:8] = (0, 0, 255)  # red band at the top: shows which way is up
        img[20:30, (i * 3) % (w - 10) : (i * 3) % (w - 10) + 10] = 255
        out.append(img)
    return out


def _write(path, times, *, rotation_deg=0, bframes=False, images=None):
    images = images or _frames(len(times))
    h, w = images[0].shape[:2]
    with VideoWriter(
        path, width_px=w, height_px=h, fps=240, rotation_deg=rotation_deg, bframes=bframes
    ) as wr:
        for img, t in zip(images, times, strict=True):
            wr.write(img, t)
    return path


@pytest.mark.parametrize("bframes", [False, True])
def test_variable_frame_rate_timestamps_are_the_containers(tmp_path, bframes):
    # a phone-like VFR pattern: 240 fps with every third interval doubled
    dt = np.where(np.arange(59) % 3 == 0, 2 / 240, 1 / 240)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    video = _write(tmp_path / "vfr.mp4", times, bframes=bframes)
    with VideoReader(video) as r:
        got = [(f.index, f.t_s) for f in r]
        assert r.info.codec == "h264"
        assert r.info.n_frames == 60
    assert [i for i, _ in got] == list(range(60))
    # exact to the 1/90000 s time base, not index / average fps
    np.testing.assert_allclose([t for _, t in got], times, atol=1e-5)
    traj = track_video(video, _NullTracker())
    np.testing.assert_allclose(traj.t_s, times, atol=1e-5)


class _NullTracker:
    """Finds a fixed point in every frame (isolates the reading from detection)."""

    name = "null"

    def update(self, image):
        from bayesjump.track import Detection

        return Detection(1.0, 2.0, 3.0)

    def meta(self):
        return {"tracker": "null"}

    def not_found_message(self, n, samples):  # pragma: no cover
        return "never"


@pytest.mark.parametrize("rotation", [90, 270])
def test_portrait_rotation_tag_gives_upright_frames(tmp_path, rotation):
    import cv2

    upright = _frames(5)  # 64 wide, 96 tall, red band on top
    turn = cv2.ROTATE_90_CLOCKWISE if rotation == 90 else cv2.ROTATE_90_COUNTERCLOCKWISE
    stored = [cv2.rotate(img, turn) for img in upright]  # landscape, as a phone stores it
    video = _write(tmp_path / "rot.mp4", np.arange(5) / 30, rotation_deg=rotation, images=stored)
    with VideoReader(video) as r:
        frames = list(r)
        assert r.info.rotation_deg in (90, 270)
        assert (r.info.width_px, r.info.height_px) == (64, 96)
    img = frames[0].image
    assert img.shape == (96, 64, 3)
    assert img[:6, :, 2].mean() > 200 and img[:6, :, 1].mean() < 60  # red band at the top


def test_prefetch_thread_gives_the_same_frames(tmp_path):
    video = _write(tmp_path / "a.mp4", np.arange(20) / 240)
    with VideoReader(video) as r:
        a = [(f.t_s, f.image.sum()) for f in r]
    with VideoReader(video, prefetch=3) as r:
        b = [(f.t_s, f.image.sum()) for f in r]
    assert a == b


def test_progress_bar_on_stderr(tmp_path, capsys):
    video = _write(tmp_path / "p.mp4", np.arange(10) / 240)
    with VideoReader(video, progress=True) as r:
        for _ in r:
            pass
    assert "frame" in capsys.readouterr().err


def test_missing_folder_empty_and_not_a_video(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        VideoReader(tmp_path / "nope.mp4")
    with pytest.raises(InputError, match="folder"):
        VideoReader(tmp_path)
    (tmp_path / "empty.mp4").write_bytes(b"")
    with pytest.raises(InputError, match="empty"):
        VideoReader(tmp_path / "empty.mp4")
    (tmp_path / "text.mp4").write_text("t_s,x_px,y_px\n0,1,2\n")
    with pytest.raises(InputError, match="not a video"):
        VideoReader(tmp_path / "text.mp4")


def test_truncated_file(tmp_path):
    video = _write(tmp_path / "full.mp4", np.arange(40) / 240)
    data = video.read_bytes()
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[: len(data) // 2])  # moov atom (at the end) lost
    with pytest.raises(InputError, match="truncated"):
        track_video(cut, _NullTracker())


def test_absurd_timestamp_keeps_what_came_before(tmp_path):
    times = np.concatenate([np.arange(10) / 240, 3600 + np.arange(5) / 240])  # an hour's gap
    video = _write(tmp_path / "gap.mp4", times)
    with pytest.raises(TrackingError, match="not one recording") as e:
        track_video(video, _NullTracker())
    part = e.value.partial
    assert part is not None and part.n_frames == 10
    np.testing.assert_allclose(part.t_s, times[:10], atol=1e-5)


def test_looks_like_video(tmp_path):
    (tmp_path / "a.csv").write_text("t_s,x_px,y_px\n")
    assert not looks_like_video(tmp_path / "a.csv")
    video = _write(tmp_path / "noext", np.arange(3) / 30)
    assert looks_like_video(video)
    assert looks_like_video(tmp_path / "b.MOV")


def test_file_without_video_frames(tmp_path):
    import av

    path = tmp_path / "voice.mp4"  # an audio-only recording: zero video frames
    with av.open(str(path), "w") as c:
        s = c.add_stream("aac", rate=48000)
        frame = av.AudioFrame.from_ndarray(
            np.zeros((1, 1024), np.float32), format="fltp", layout="mono"
        )
        frame.sample_rate = 48000
        for i in range(5):
            frame.pts = i * 1024
            for p in s.encode(frame):
                c.mux(p)
        for p in s.encode():
            c.mux(p)
    with pytest.raises(InputError, match="no video stream"):
        track_video(path, _NullTracker())


def test_stopping_early_with_a_decode_thread_does_not_hang(tmp_path):
    video = _write(tmp_path / "long.mp4", np.arange(40) / 240)
    with VideoReader(video, prefetch=2) as r:
        for f in r:
            if f.index == 1:
                break  # the decode thread is blocked on a full queue here
    traj = track_video(video, _NullTracker(), prefetch=2, max_frames=3)
    assert traj.n_frames == 3


def test_threaded_writer_same_file_content(tmp_path):
    frames = _frames(12)
    out = []
    for threaded in (False, True):
        p = tmp_path / f"w{threaded}.mp4"
        with VideoWriter(p, width_px=64, height_px=96, threaded=threaded) as wr:
            for i, img in enumerate(frames):
                wr.write(img, i / 240)
        with VideoReader(p) as r:
            out.append([(f.t_s, f.image.tobytes()) for f in r])
    assert out[0] == out[1]
    wr = VideoWriter(tmp_path / "bad.mp4", width_px=64, height_px=96, threaded=True)
    with pytest.raises(ValueError, match="expects 64 x 96"), wr:
        wr.write(np.zeros((10, 10, 3), np.uint8), 0.0)
    assert not (tmp_path / "bad.mp4").exists()


def test_hevc_variable_frame_rate(tmp_path):
    import fractions

    import av

    path = tmp_path / "hevc.mp4"
    times = np.cumsum(np.r_[0.0, [1 / 240, 2 / 240] * 5])
    tb = fractions.Fraction(1, 90000)
    with av.open(str(path), "w") as c:
        s = c.add_stream("libx265", rate=240)
        s.width, s.height, s.pix_fmt = 64, 96, "yuv420p"
        s.time_base = s.codec_context.time_base = tb
        s.options = {"preset": "ultrafast", "x265-params": "log-level=error"}
        for img, t in zip(_frames(times.size), times, strict=True):
            f = av.VideoFrame.from_ndarray(img, format="bgr24")
            f.pts, f.time_base = round(t / tb), tb
            for p in s.encode(f):
                c.mux(p)
        for p in s.encode():
            c.mux(p)
    with VideoReader(path) as r:
        got = [f.t_s for f in r]
        assert r.info.codec == "hevc"
    np.testing.assert_allclose(got, times, atol=1e-5)
