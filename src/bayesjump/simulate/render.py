"""Render a simulated trial to a phone-like video with known ground truth.

A person-like figure (a flat billboard in the plane of the subject's front) carries a
printed ArUco marker at sacrum height and a real face (scikit-image's astronaut photo) on
its head. It is seen through :mod:`bayesjump.camera` — the same pinhole model, pitch and
all, that the simulator and the Bayesian model use — in front of a textured wall and
floor, with motion blur over the exposure, sensor noise and H.264 compression.

The input is only timestamps, the world centre-of-mass position per frame and a camera,
so any motion (the simulator's trials, or :func:`cmj_motion`) can be rendered.

The scene (backdrop and figure sprite) is drawn once per camera in
:mod:`bayesjump.simulate._scene`; this module moves the figure frame by frame.

Layering: with its scene the one module outside :mod:`bayesjump.track` that imports
OpenCV (to draw); videos are written through :mod:`bayesjump.track.encode`. Imports
numpy, cv2, bayesjump.camera, bayesjump.trajectory, bayesjump.track.encode.
scikit-image is optional: without it a drawn face is used (the face tracker's tests need
the photo).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from bayesjump.camera import CameraSpec
from bayesjump.errors import InputError
from bayesjump.gravity import resolve_gravity
from bayesjump.simulate._scene import COM_FRAC, HIP_FRAC, Scene, paste_face, sprite_corners
from bayesjump.trajectory import Trajectory, write_trajectory

__all__ = [
    "CMJMotion",
    "RenderConfig",
    "RenderResult",
    "cmj_motion",
    "handheld_shake",
    "paste_face",
    "render_motion",
    "render_trial",
    "scene_background",
    "truth_path",
]


# -- a minimal counter-movement-jump motion (for tests and the demo) ----------------------
@dataclass(frozen=True)
class CMJMotion:
    """World centre-of-mass motion of a trial with known jump heights.

    Attributes
    ----------
    t_s
        Frame times (s).
    X_m, Y_m, Z_m
        Lateral position, height above the floor and distance from the camera of the CoM.
    heights_m
        True jump height of each jump: apex minus quiet-standing CoM height.
    apex_t_s
        Time of each apex.
    standing_Y_m
        Quiet-standing CoM height.
    """

    t_s: np.ndarray
    X_m: np.ndarray
    Y_m: np.ndarray
    Z_m: np.ndarray
    heights_m: tuple[float, ...]
    apex_t_s: tuple[float, ...]
    standing_Y_m: float


def cmj_motion(
    heights_m: Sequence[float] = (0.25, 0.32, 0.40),
    *,
    fps: float = 240.0,
    g: float | None = None,
    standing_Y_m: float = 0.96,
    distance_m: float = 2.5,
    lead_s: float = 1.4,
    pause_s: float = 1.4,
    tail_s: float = 0.6,
    depth_m: float = 0.28,
    down_s: float = 0.5,
    land_depth_m: float = 0.15,
    recover_s: float = 0.55,
) -> CMJMotion:
    """Counter-movement jumps of given heights, by the simulator's motion model.

    A thin wrapper on :func:`bayesjump.simulate.motion.layout_jumps` and
    :func:`~bayesjump.simulate.motion.com_motion` with fixed (not random) phase
    durations and depths, and short pauses so that rendered clips stay short: quiet
    standing ``lead_s`` before the first jump, ``pause_s`` between jumps (paper 000's
    1 s quiet window must fit), ``tail_s`` after the last.

    Parameters
    ----------
    heights_m
        True jump heights: apex minus quiet-standing CoM height.
    g
        Gravity of the flight phase; default: the analysis' default site
        (:func:`bayesjump.gravity.resolve_gravity`), so that an analysis with default
        options is unbiased.
    """
    from bayesjump.simulate.motion import MotionConfig, com_motion, layout_jumps

    if g is None:
        g = resolve_gravity(None, None, None)
    heights = np.asarray(tuple(float(h) for h in heights_m), float)
    cfg = MotionConfig(
        quiet_before_s=lead_s,
        pause_s=pause_s,
        quiet_after_s=tail_s,
        depth_m=(depth_m, depth_m),
        down_s=(down_s, down_s),
        land_depth_m=(land_depth_m, land_depth_m),
        recover_s=(recover_s, recover_s),
        return_s=0.0,
    )
    try:
        # degenerate ranges: the generator draws nothing that matters
        events, duration = layout_jumps(heights, g=g, rng=np.random.default_rng(0), config=cfg)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    n = math.floor(duration * fps) + 1
    t_s = np.arange(n) / fps
    Y, _ = com_motion(t_s, events, standing_m=standing_Y_m, g=g)
    apex = events.phases(g)["t_apex"]
    return CMJMotion(
        t_s=t_s,
        X_m=np.zeros(n),
        Y_m=np.asarray(Y, dtype=float),
        Z_m=np.full(n, float(distance_m)),
        heights_m=tuple(float(h) for h in heights),
        apex_t_s=tuple(float(a) for a in np.asarray(apex)),
        standing_Y_m=standing_Y_m,
    )


# -- rendering ----------------------------------------------------------------------------
@dataclass(frozen=True)
class RenderConfig:
    """How the video looks.

    Attributes
    ----------
    marker_side_m
        Side of the printed ArUco marker's black square (on a white card 1.4x as wide).
    dictionary, marker_id
        Which ArUco marker is printed.
    marker_forward_m
        The marker (and the figure's front plane) sits this far in front of the CoM,
        towards the camera.
    stature_m
        Height of the figure when standing.
    exposure_s
        Shutter time; motion during it is blurred.
    noise_sd
        Sensor noise, standard deviation in 8-bit grey levels.
    crf, preset
        H.264 quality (x264 constant rate factor) and speed preset.
    face
        ``"photo"`` (scikit-image astronaut; needs scikit-image), ``"drawn"`` or
        ``"auto"`` (photo when scikit-image is installed).
    supersample
        Supersampling factor of the figure sprite (sub-pixel accurate edges).
    distractor_face
        ``(x_px, y_px, height_px)``: a second copy of the face photo printed on the wall
        (a poster), its face box centred there and this tall, for testing that a face
        tracker does not jump to it; None: no such poster. Needs scikit-image.
    """

    marker_side_m: float = 0.08
    dictionary: str = "DICT_4X4_50"
    marker_id: int = 0
    marker_forward_m: float = 0.10
    stature_m: float = 1.75
    exposure_s: float = 1.0 / 480.0
    noise_sd: float = 2.0
    crf: int = 20
    preset: str = "ultrafast"
    face: str = "auto"
    supersample: int = 4
    distractor_face: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class RenderResult:
    """Paths written and the ground truth.

    Attributes
    ----------
    video
        The MP4.
    truth
        Ground-truth CSV next to it (see :func:`truth_path`).
    truth_trajectory
        True projected marker centre per frame (``x_px, y_px``; ``size_px`` = projected
        marker side) with extra columns ``face_x_px, face_y_px`` (projected face centre),
        ``pelvis_x_px, pelvis_y_px`` (projected midpoint of the figure's hip joints),
        ``X_m, Y_m, Z_m`` (CoM) and the camera in the header.
    heights_m
        True jump heights passed in (or empty).
    """

    video: Path
    truth: Path
    truth_trajectory: Trajectory
    heights_m: tuple[float, ...] = field(default_factory=tuple)


def truth_path(video: str | Path) -> Path:
    """Where the renderer writes a video's ground truth: ``NAME.truth.csv`` next to it."""
    v = Path(video)
    return v.with_name(v.stem + ".truth.csv")


def scene_background(
    camera: CameraSpec, *, rng: np.random.Generator, config: RenderConfig | None = None
) -> np.ndarray:
    """The renderer's backdrop for ``camera`` (BGR): textured wall, tiled floor, posters.

    For drawing other figures over the same scene (``experiments/pose/mocap.py`` draws a
    body posed by motion capture).
    """
    return Scene(camera, config or RenderConfig(), 2.5, rng).background


def _project(camera: CameraSpec, X, Y, Z) -> tuple[np.ndarray, np.ndarray]:
    x, y = camera.project(np.asarray(X, float), np.asarray(Y, float), np.asarray(Z, float))
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def _blur_kernel(dx: float, dy: float) -> np.ndarray | None:
    """Box blur along the image motion (dx, dy) px during the exposure, centred on 0.

    The kernel is the segment from ``-(dx, dy)/2`` to ``+(dx, dy)/2`` splatted
    bilinearly on a grid just big enough (odd sizes, so it stays centred).
    """
    length = math.hypot(dx, dy)
    if length < 0.5:
        return None
    rx, ry = math.ceil(abs(dx) / 2) + 1, math.ceil(abs(dy) / 2) + 1
    k = np.zeros((2 * ry + 1, 2 * rx + 1), np.float32)
    m = max(8, math.ceil(4 * length))
    for s in (np.arange(m) + 0.5) / m - 0.5:
        x, y = rx + s * dx, ry + s * dy
        x0, y0 = math.floor(x), math.floor(y)
        fx, fy = x - x0, y - y0
        k[y0, x0] += (1 - fx) * (1 - fy)
        k[y0, x0 + 1] += fx * (1 - fy)
        k[y0 + 1, x0] += (1 - fx) * fy
        k[y0 + 1, x0 + 1] += fx * fy
    return k / k.sum()


def _figure_box(dst: np.ndarray, w: int, h: int) -> tuple[int, int, int, int] | None:
    """The frame's region ``(x0, y0, x1, y1)`` that the sprite at corners ``dst`` covers
    (8 px of margin for the blur), or None when it lies outside the frame."""
    x0 = max(math.floor(dst[:, 0].min()) - 8, 0)
    y0 = max(math.floor(dst[:, 1].min()) - 8, 0)
    x1 = min(math.ceil(dst[:, 0].max()) + 8, w)
    y1 = min(math.ceil(dst[:, 1].max()) + 8, h)
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def _composite(sprite, background, src, dst, box, kern) -> np.ndarray:
    """The sprite warped from corners ``src`` to ``dst``, blurred by ``kern`` (or not),
    over the background's ``box``: the region's pixels."""
    x0, y0, x1, y1 = box
    Hm = cv2.getPerspectiveTransform(src, (dst - [x0, y0]).astype(np.float32))
    layer = cv2.warpPerspective(
        sprite,
        Hm,
        (x1 - x0, y1 - y0),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=0,
    )
    if kern is not None:
        layer = cv2.filter2D(layer, -1, kern, borderType=cv2.BORDER_CONSTANT)
    # over-compositing of premultiplied colour: out = bg (1 - a) + fg
    inv = cv2.bitwise_not(cv2.extractChannel(layer, 3))
    fg = cv2.cvtColor(layer, cv2.COLOR_BGRA2BGR)  # contiguous: fast path
    roi = background[y0:y1, x0:x1]
    return cv2.add(cv2.multiply(roi, cv2.merge([inv, inv, inv]), scale=1.0 / 255.0), fg)


def handheld_shake(
    t_s: np.ndarray,
    *,
    rng: np.random.Generator,
    sway_px: float = 50.0,
    sway_period_s: float = 2.5,
    tremor_px: float = 1.5,
    tremor_hz: float = 8.0,
) -> np.ndarray:
    """An image-shift path of a handheld phone: a slow vertical sway plus hand tremor.

    Parameters
    ----------
    t_s
        Frame times (s).
    rng
        Random generator (phases of the sway and tremor).
    sway_px
        Peak-to-peak of the slow vertical sway (a sine of period ``sway_period_s``;
        the horizontal sway is a third of it).
    tremor_px, tremor_hz
        Amplitude (standard deviation, each axis) and corner frequency of the tremor:
        white noise through two one-pole low passes at ``tremor_hz``.

    Returns
    -------
    ndarray, shape (frame, 2)
        Shift ``(dx_px, dy_px)`` of the whole picture per frame, zero at the first.
    """
    t = np.asarray(t_s, float) - float(np.asarray(t_s, float)[0])
    ph = rng.uniform(0, 2 * np.pi, 2)
    sway = np.stack(
        [
            sway_px / 6 * np.sin(2 * np.pi * t / (1.7 * sway_period_s) + ph[0]),
            sway_px / 2 * np.sin(2 * np.pi * t / sway_period_s + ph[1]),
        ],
        axis=1,
    )
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    raw = rng.normal(0.0, 1.0, (t.size, 2))
    # two one-pole low passes at tremor_hz (a hand and a phone have inertia: the path
    # is smooth from frame to frame), then scaled to the requested SD
    a = math.exp(-2 * math.pi * tremor_hz * dt)
    trem = np.empty_like(raw)
    acc1 = np.zeros(2)
    acc2 = np.zeros(2)
    for i in range(t.size):
        acc1 = a * acc1 + (1 - a) * raw[i]
        acc2 = a * acc2 + (1 - a) * acc1
        trem[i] = acc2
    sd = trem.std(axis=0)
    trem = tremor_px * trem / np.where(sd > 0, sd, 1.0)
    shift = sway + trem
    return shift - shift[0]


def render_motion(path: str | Path, motion: CMJMotion, **kwargs) -> RenderResult:
    """:func:`render_trial` of a :class:`CMJMotion` (:func:`cmj_motion`): its times and
    CoM positions, and its jump heights recorded in the ground truth; ``kwargs`` go to
    :func:`render_trial` (``rng`` is required there)."""
    kwargs.setdefault("heights_m", motion.heights_m)
    return render_trial(path, motion.t_s, motion.X_m, motion.Y_m, motion.Z_m, **kwargs)


def render_trial(
    path: str | Path,
    t_s: np.ndarray,
    X_m: np.ndarray,
    Y_m: np.ndarray,
    Z_m: np.ndarray,
    *,
    rng: np.random.Generator,
    camera: CameraSpec | None = None,
    config: RenderConfig | None = None,
    heights_m: Sequence[float] = (),
    rotation_deg: int = 0,
    shake_px: np.ndarray | None = None,
    progress: bool = False,
    threaded: bool = True,
) -> RenderResult:
    """Render a trial to an H.264 MP4 and write its ground truth next to it.

    Parameters
    ----------
    path
        Output video (``.mp4``).
    t_s
        Frame timestamps (s), strictly increasing; written as the frames' presentation
        times, so a variable frame rate is rendered as such.
    X_m, Y_m, Z_m
        World CoM position per frame (lateral, height above the floor, distance from the
        camera; :mod:`bayesjump.camera`'s frame).
    rng
        Random generator (background texture, noise).
    camera
        Camera (default: paper 001's phone, 1080 x 1920, 63 deg, 1 m high).
    config
        Look of the video (:class:`RenderConfig`).
    heights_m
        True jump heights to record in the ground truth.
    rotation_deg
        Store the frames rotated by this (90 or 270) with a display-rotation tag, as a
        phone does for portrait video; a reader that honours the tag sees them upright.
    shake_px
        Handheld camera: shift ``(dx_px, dy_px)`` of the whole picture per frame (shape
        ``(frame, 2)``, e.g. :func:`handheld_shake`), applied to the rendered frame
        (edges mirrored). The truth's ``x_px, y_px`` include it (what a tracker sees);
        its columns ``camera_dx_px, camera_dy_px`` hold it.
    progress
        tqdm bar on stderr.
    threaded
        Encode in a background thread while the next frame is drawn.

    Returns
    -------
    RenderResult
        Paths and the ground-truth trajectory (true projected marker centre).

    Notes
    -----
    The figure is a plane at depth :math:`Z - z_f` (``marker_forward_m``) facing the
    camera; the image of its sprite is the exact plane-to-image homography through the
    camera. With radial distortion the sprite is placed by the homography of the
    marker's distorted corners (exact at the marker, approximate elsewhere). The
    marker's true centre is the projection of its centre, which is where the
    diagonals of its projected corners cross.
    """
    from tqdm import tqdm

    from bayesjump.track.encode import VideoWriter

    camera = camera or CameraSpec()
    cfg = config or RenderConfig()
    t = np.asarray(t_s, float)
    X, Y, Z = (np.broadcast_to(np.asarray(a, float), t.shape) for a in (X_m, Y_m, Z_m))
    n = t.size
    if n < 2 or np.any(np.diff(t) <= 0):
        raise InputError("render_trial needs at least two strictly increasing timestamps")
    scene = Scene(camera, cfg, float(np.median(Z)), rng)
    zf = Z - cfg.marker_forward_m
    # projections of everything needed, in one vectorised call each
    mx, my = _project(camera, X, Y, zf)
    half = cfg.marker_side_m / 2
    mc = np.array([[-half, half], [half, half], [half, -half], [-half, -half]])
    cx, cy = _project(camera, X[:, None] + mc[None, :, 0], Y[:, None] + mc[None, :, 1], zf[:, None])
    side = np.mean(np.hypot(np.diff(np.c_[cx, cx[:, :1]]), np.diff(np.c_[cy, cy[:, :1]])), axis=1)
    fx, fy = _project(camera, X, Y + scene.face_v, zf)
    px, py = _project(camera, X, Y + (HIP_FRAC - COM_FRAC) * cfg.stature_m, zf)
    # image motion of the figure during the exposure (for blur)
    vx = np.gradient(mx, t)
    vy = np.gradient(my, t)
    if any(k != 0.0 for k in camera.distortion):
        # Radial distortion bends straight lines, which one homography cannot do: place
        # the sprite by the homography of the *marker's* distorted corners, so that the
        # tracked marker is exact (to the distortion's variation across 8 cm) and the
        # rest of the figure close.
        sx, sy = sprite_corners(scene, cx, cy, cfg.marker_side_m)
    else:
        corners_uv = np.array(
            [
                [scene.u_min, scene.v_max],
                [scene.u_max, scene.v_max],
                [scene.u_max, scene.v_min],
                [scene.u_min, scene.v_min],
            ]
        )
        sx, sy = _project(
            camera,
            X[:, None] + corners_uv[None, :, 0],
            Y[:, None] + corners_uv[None, :, 1],
            zf[:, None],
        )
    src = (
        np.array(
            [[0, 0], [scene.sprite_w, 0], [scene.sprite_w, scene.sprite_h], [0, scene.sprite_h]],
            np.float32,
        )
        - 0.5
    )
    w, h = scene.w, scene.h
    # Sensor noise: fresh noise each frame on the figure's region (what a tracker looks
    # at); the static background carries one fixed noise pattern, as after a phone's
    # temporal denoising (and so the encoder spends its time on the subject).
    margin = 64
    if cfg.noise_sd > 0:
        noise = rng.normal(0.0, cfg.noise_sd, (h + margin, w + margin, 3))
        noise_pos = np.clip(np.rint(noise), 0, 255).astype(np.uint8)
        noise_neg = np.clip(np.rint(-noise), 0, 255).astype(np.uint8)
        background = cv2.subtract(cv2.add(scene.background, noise_pos[:h, :w]), noise_neg[:h, :w])
    else:
        noise_pos = noise_neg = None
        background = scene.background
    shift = None
    if shake_px is not None:
        shift = np.asarray(shake_px, float)
        if shift.shape != (n, 2) or not np.all(np.isfinite(shift)):
            raise InputError(f"shake_px must be finite with shape ({n}, 2), got {shift.shape}")
    rot = int(rotation_deg) % 360
    if rot not in (0, 90, 270):
        raise InputError(f"rotation_deg must be 0, 90 or 270, got {rotation_deg}")
    out_w, out_h = (h, w) if rot in (90, 270) else (w, h)
    video = Path(path)
    with VideoWriter(
        video,
        width_px=out_w,
        height_px=out_h,
        fps=float(1.0 / np.median(np.diff(t))),
        crf=cfg.crf,
        preset=cfg.preset,
        rotation_deg=rot,
        threaded=threaded,
    ) as writer:
        cached: tuple = (None, None)
        for i in tqdm(range(n), desc="render", unit="frame", disable=not progress, leave=False):
            frame = background.copy()
            dst = np.stack([sx[i], sy[i]], axis=1).astype(np.float64) - 0.5
            box = _figure_box(dst, w, h)
            kern = _blur_kernel(vx[i] * cfg.exposure_s, vy[i] * cfg.exposure_s)
            if box is not None:
                key = (dst.tobytes(), kern is None)
                if key != cached[0]:  # quiet standing: the same picture, only the noise differs
                    cached = (key, _composite(scene.sprite, background, src, dst, box, kern))
                roi = cached[1]
                x0, y0, x1, y1 = box
                if noise_pos is not None:
                    ox, oy = rng.integers(0, margin, 2)
                    sl = np.s_[oy : oy + y1 - y0, ox : ox + x1 - x0]
                    roi = cv2.subtract(cv2.add(roi, noise_pos[sl]), noise_neg[sl])
                frame[y0:y1, x0:x1] = roi
            if shift is not None and (shift[i, 0] or shift[i, 1]):
                m = np.float32([[1, 0, shift[i, 0]], [0, 1, shift[i, 1]]])
                frame = cv2.warpAffine(
                    frame, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101
                )
            if rot == 90:  # stored turned clockwise; the tag turns it back
                frame = cv2.rotate(frame, cv2.ROTATE_90_CLOCKWISE)
            elif rot == 270:
                frame = cv2.rotate(frame, cv2.ROTATE_90_COUNTERCLOCKWISE)
            writer.write(frame, float(t[i] - t[0]))
    meta = {
        "source": str(video),
        "kind": "ground truth (rendered)",
        "tracker": "truth",
        "dictionary": cfg.dictionary,
        "marker_id": str(cfg.marker_id),
        "marker_side_m": repr(cfg.marker_side_m),
        "marker_forward_m": repr(cfg.marker_forward_m),
        "true_heights_m": " ".join(f"{h:.6f}" for h in heights_m),
        **camera.to_meta(),
    }
    extra = {
        "face_x_px": fx,
        "face_y_px": fy,
        "pelvis_x_px": px,
        "pelvis_y_px": py,
        "X_m": X,
        "Y_m": Y,
        "Z_m": Z,
    }
    if shift is not None:
        mx, my = mx + shift[:, 0], my + shift[:, 1]
        extra["face_x_px"], extra["face_y_px"] = fx + shift[:, 0], fy + shift[:, 1]
        extra["pelvis_x_px"], extra["pelvis_y_px"] = px + shift[:, 0], py + shift[:, 1]
        extra["camera_dx_px"], extra["camera_dy_px"] = shift[:, 0], shift[:, 1]
    truth = Trajectory(
        t_s=t - t[0],
        x_px=mx,
        y_px=my,
        size_px=side,
        meta=meta,
        extra=extra,
        source=str(truth_path(video)),
    )
    tp = write_trajectory(truth, truth_path(video))
    return RenderResult(video=video, truth=tp, truth_trajectory=truth, heights_m=tuple(heights_m))
