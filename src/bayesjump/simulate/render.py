"""Render a simulated trial to a phone-like video with known ground truth.

A person-like figure (a flat billboard in the plane of the subject's front) carries a
printed ArUco marker at sacrum height and a real face (scikit-image's astronaut photo) on
its head. It is seen through :mod:`bayesjump.camera` — the same pinhole model, pitch and
all, that the simulator and the Bayesian model use — in front of a textured wall and
floor, with motion blur over the exposure, sensor noise and H.264 compression.

The input is only timestamps, the world centre-of-mass position per frame and a camera,
so any motion (the simulator's trials, or :func:`cmj_motion`) can be rendered.

Layering: the one module outside :mod:`bayesjump.track` that imports OpenCV (to draw);
videos are written through :mod:`bayesjump.track.encode`. Imports numpy, cv2,
bayesjump.camera, bayesjump.trajectory, bayesjump.track.encode. scikit-image is optional:
without it a drawn face is used (the face tracker's tests need the photo).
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


# Figure layout in body coordinates (metres): u to the image's right, v up, origin at the
# CoM, for a 1.75 m figure; scaled to the configured stature.
_REF_STATURE = 1.75
_COM_FRAC = 0.55  # CoM at 55 % of stature (as the simulator assumes)
# The figure's hip joints (where its thighs meet the trunk), at 53 % of stature: the
# greater trochanter's height in Winter's anthropometric table (Biomechanics and Motor
# Control of Human Movement, 4th ed., fig. 4.1). A pose model's hips are judged on it.
_HIP_FRAC = 0.530


def _face_patch(kind: str) -> tuple[np.ndarray, float] | None:
    """A BGR head photo and the fraction of its height the face box spans."""
    if kind == "drawn":
        return None
    try:
        from skimage import data  # optional dependency
    except ImportError:
        if kind == "photo":
            raise InputError(
                "the photo face needs scikit-image (pip install scikit-image); "
                "or render with face='drawn'"
            ) from None
        return None
    img = data.astronaut()[:, :, ::-1]
    # Head of the astronaut: Haar's face box is (177, 66, 95, 95) in the 512 x 512 photo.
    head = np.ascontiguousarray(img[16:206, 152:297])
    return head, 95.0 / 190.0


def paste_face(img: np.ndarray, x_px: float, y_px: float, height_px: float) -> None:
    """Blend the face photo into ``img``, its face box centred at (x, y), ``height_px`` tall.

    Needs scikit-image (the astronaut photo). Raises InputError when the photo would not
    lie wholly inside the image.
    """
    patch = _face_patch("photo")
    assert patch is not None
    head, box_frac = patch
    hh = height_px / box_frac  # the head photo is taller than its face box
    hw = hh * head.shape[1] / head.shape[0]
    head = cv2.resize(head, (max(round(hw), 2), max(round(hh), 2)), interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[0 : head.shape[0], 0 : head.shape[1]].astype(np.float32)
    ry, rx = head.shape[0] / 2, head.shape[1] / 2
    rr = ((xx + 0.5 - rx) / (0.95 * rx)) ** 2 + ((yy + 0.5 - ry) / ry) ** 2
    alpha = np.clip((1.0 - rr) / 0.15, 0.0, 1.0)[..., None]
    x0, y0 = round(x_px - rx), round(y_px - ry)
    if x0 < 0 or y0 < 0 or x0 + head.shape[1] > img.shape[1] or y0 + head.shape[0] > img.shape[0]:
        raise InputError("the face photo must lie wholly inside the image")
    region = img[y0 : y0 + head.shape[0], x0 : x0 + head.shape[1]]
    region[:] = (alpha * head + (1 - alpha) * region).astype(np.uint8)


def scene_background(
    camera: CameraSpec, *, rng: np.random.Generator, config: RenderConfig | None = None
) -> np.ndarray:
    """The renderer's backdrop for ``camera`` (BGR): textured wall, tiled floor, posters.

    For drawing other figures over the same scene (``experiments/pose/mocap.py`` draws a
    body posed by motion capture).
    """
    return _Scene(camera, config or RenderConfig(), 2.5, rng).background


class _Scene:
    """Pre-rendered background and figure sprite for one camera."""

    def __init__(self, camera: CameraSpec, config: RenderConfig, Z_ref_m: float, rng):
        self.camera = camera
        self.cfg = config
        self.w, self.h = int(camera.image_w_px), int(camera.image_h_px)
        self.background = self._background(rng)
        self._sprite(Z_ref_m)

    # background: a wall 1.8 m behind the subject, a tiled floor, posters, fine texture
    def _background(self, rng) -> np.ndarray:
        w, h, cam = self.w, self.h, self.camera
        f = cam.focal_px
        img = np.empty((h, w, 3), np.float32)
        rows = np.arange(h, dtype=np.float32)[:, None]
        img[:] = (np.array([178, 186, 192], np.float32) - 0.02 * rows[..., None]).astype(np.float32)
        texture = rng.normal(0.0, 1.0, (h // 4, w // 4)).astype(np.float32)
        texture = cv2.GaussianBlur(texture, (0, 0), 1.5)
        texture = cv2.resize(texture, (w, h), interpolation=cv2.INTER_CUBIC)
        img += 14.0 * texture[..., None]
        wall_z = 4.3
        floor_row = h / 2 + f * cam.camera_height_m / wall_z
        fr = int(min(max(floor_row, 0), h))
        img[fr:] = np.array([92, 110, 128], np.float32) + 10.0 * texture[fr:, :, None]
        bg = np.clip(img, 0, 255).astype(np.uint8)
        # floor tiles: lines at 0.5 m spacing, in perspective
        for zx in np.arange(-3.0, 3.01, 0.5):
            pts = [(zx, 2.0), (zx, wall_z)]
            p = [(w / 2 + f * x / z, h / 2 + f * cam.camera_height_m / z) for x, z in pts]
            cv2.line(bg, _pt(p[0]), _pt(p[1]), (70, 84, 100), 2, cv2.LINE_AA)
        for z in np.arange(2.0, wall_z, 0.5):
            r = h / 2 + f * cam.camera_height_m / z
            cv2.line(bg, _pt((0, r)), _pt((w, r)), (70, 84, 100), 2, cv2.LINE_AA)
        # posters on the wall (give the face detector something to reject)
        for _ in range(5):
            x0 = int(rng.uniform(0, w - 200))
            y0 = int(rng.uniform(0, max(floor_row - 400, 1)))
            colour = tuple(int(c) for c in rng.uniform(40, 230, 3))
            cv2.rectangle(bg, (x0, y0), (x0 + int(rng.uniform(80, 240)), y0 + 300), colour, -1)
        if self.cfg.distractor_face is not None:
            paste_face(bg, *self.cfg.distractor_face)
        return bg

    def _sprite(self, Z_ref_m: float) -> None:
        cfg = self.cfg
        S = int(cfg.supersample)
        scale = cfg.stature_m / _REF_STATURE
        f = self.camera.focal_px
        ppm = f / (Z_ref_m - cfg.marker_forward_m)  # sprite pixels per metre (about 1:1)
        com = _COM_FRAC * cfg.stature_m
        self.u_min, self.u_max = -0.36 * scale, 0.36 * scale
        self.v_min, self.v_max = -com - 0.01, cfg.stature_m - com + 0.03
        W = math.ceil((self.u_max - self.u_min) * ppm)
        H = math.ceil((self.v_max - self.v_min) * ppm)
        # exact metre extent of the sprite so that pixel (i, j) spans [j, j + 1) exactly
        self.u_max = self.u_min + W / ppm
        self.v_min = self.v_max - H / ppm
        self.ppm = ppm
        big = np.zeros((H * S, W * S, 4), np.uint8)

        def P(u, v):  # body metres -> supersampled OpenCV coordinates, fixed point
            x = ((u - self.u_min) * ppm) * S - 0.5
            y = ((self.v_max - v) * ppm) * S - 0.5
            return [round(x * 256), round(y * 256)]

        def poly(points, colour):
            pts = np.array([P(u, v) for u, v in points], np.int32)
            cv2.fillPoly(big, [pts], (*colour, 255), cv2.LINE_AA, 8)

        def ellipse(cu, cv, ru, rv, colour):
            c = P(cu, cv)
            axes = (round(ru * ppm * S * 256), round(rv * ppm * S * 256))
            cv2.ellipse(big, c, axes, 0, 0, 360, (*colour, 255), -1, cv2.LINE_AA, 8)

        k = scale
        skin, shirt, trousers, shoe = (120, 150, 200), (150, 80, 40), (50, 45, 40), (30, 30, 30)
        floor_v = -com
        # legs, torso, arms akimbo, neck, head
        poly(
            [
                (-0.16 * k, -0.06 * k),
                (-0.03 * k, -0.06 * k),
                (-0.04 * k, floor_v + 0.05),
                (-0.13 * k, floor_v + 0.05),
            ],
            trousers,
        )
        poly(
            [
                (0.03 * k, -0.06 * k),
                (0.16 * k, -0.06 * k),
                (0.13 * k, floor_v + 0.05),
                (0.04 * k, floor_v + 0.05),
            ],
            trousers,
        )
        poly(
            [
                (-0.16 * k, floor_v + 0.06),
                (-0.02 * k, floor_v + 0.06),
                (-0.02 * k, floor_v),
                (-0.17 * k, floor_v),
            ],
            shoe,
        )
        poly(
            [
                (0.02 * k, floor_v + 0.06),
                (0.16 * k, floor_v + 0.06),
                (0.17 * k, floor_v),
                (0.02 * k, floor_v),
            ],
            shoe,
        )
        poly(
            [
                (-0.19 * k, 0.50 * k),
                (0.19 * k, 0.50 * k),
                (0.17 * k, -0.08 * k),
                (-0.17 * k, -0.08 * k),
            ],
            shirt,
        )
        for sgn in (-1, 1):
            poly(
                [
                    (sgn * 0.18 * k, 0.48 * k),
                    (sgn * 0.26 * k, 0.44 * k),
                    (sgn * 0.33 * k, 0.20 * k),
                    (sgn * 0.26 * k, 0.16 * k),
                ],
                shirt,
            )
            poly(
                [
                    (sgn * 0.33 * k, 0.21 * k),
                    (sgn * 0.25 * k, 0.16 * k),
                    (sgn * 0.15 * k, 0.02 * k),
                    (sgn * 0.18 * k, 0.08 * k),
                ],
                skin,
            )
        poly(
            [
                (-0.05 * k, 0.56 * k),
                (0.05 * k, 0.56 * k),
                (0.05 * k, 0.48 * k),
                (-0.05 * k, 0.48 * k),
            ],
            skin,
        )
        # belt (elastic strap) with the white card and the marker, centred on the CoM
        poly(
            [(-0.175 * k, 0.035), (0.175 * k, 0.035), (0.175 * k, -0.035), (-0.175 * k, -0.035)],
            (35, 35, 35),
        )
        s = cfg.marker_side_m
        card = 0.7 * s
        poly([(-card, card), (card, card), (card, -card), (-card, -card)], (235, 235, 235))
        self._draw_marker(big, P, s)
        # head: an ellipse of skin with the face photo blended in
        head_cv = 0.665 * k
        self.face_v = head_cv
        ellipse(0.0, head_cv, 0.085 * k, 0.115 * k, skin)
        small = cv2.resize(big, (W, H), interpolation=cv2.INTER_AREA)
        patch = _face_patch(cfg.face)
        if patch is not None:
            head, _ = patch
            hh = 0.23 * k * ppm
            hw = hh * head.shape[1] / head.shape[0]
            head = cv2.resize(
                head, (max(round(hw), 2), max(round(hh), 2)), interpolation=cv2.INTER_AREA
            )
            yy, xx = np.mgrid[0 : head.shape[0], 0 : head.shape[1]].astype(np.float32)
            ry, rx = head.shape[0] / 2, head.shape[1] / 2
            rr = ((xx + 0.5 - rx) / (0.95 * rx)) ** 2 + ((yy + 0.5 - ry) / ry) ** 2
            alpha = np.clip((1.0 - rr) / 0.15, 0.0, 1.0)[..., None]
            cx = (0.0 - self.u_min) * ppm
            cy = (self.v_max - head_cv) * ppm
            x0, y0 = round(cx - rx), round(cy - ry)
            region = small[y0 : y0 + head.shape[0], x0 : x0 + head.shape[1]]
            a = alpha[: region.shape[0], : region.shape[1]]
            hd = head[: region.shape[0], : region.shape[1]].astype(np.float32)
            region[..., :3] = (a * hd + (1 - a) * region[..., :3]).astype(np.uint8)
            region[..., 3] = np.maximum(region[..., 3], (a[..., 0] * 255).astype(np.uint8))
        else:  # a drawn face: eyes, nose, mouth
            c = ((0.0 - self.u_min) * ppm, (self.v_max - head_cv) * ppm)
            for dx in (-0.035, 0.035):
                cv2.circle(
                    small,
                    _pt((c[0] + dx * k * ppm, c[1] - 0.02 * k * ppm)),
                    max(2, round(0.012 * ppm)),
                    (40, 40, 40, 255),
                    -1,
                    cv2.LINE_AA,
                )
            cv2.ellipse(
                small,
                _pt((c[0], c[1] + 0.055 * k * ppm)),
                (round(0.03 * k * ppm), round(0.01 * k * ppm)),
                0,
                0,
                360,
                (60, 60, 150, 255),
                -1,
                cv2.LINE_AA,
            )
        # premultiplied colour for compositing
        # premultiplied 8-bit BGRA: warping and blurring it treats colour and coverage alike
        alpha = small[..., 3:4].astype(np.float32) / 255.0
        rgb = np.clip(small[..., :3].astype(np.float32) * alpha + 0.5, 0, 255)
        self.sprite = np.dstack([rgb.astype(np.uint8), small[..., 3:4]])
        self.sprite_w, self.sprite_h = W, H

    def _draw_marker(self, big, P, side_m: float) -> None:
        cfg = self.cfg
        from bayesjump.track.aruco import DICTIONARIES, dictionary_name

        d = cv2.aruco.getPredefinedDictionary(DICTIONARIES[dictionary_name(cfg.dictionary)])
        n = d.markerSize + 2
        bits = cv2.aruco.generateImageMarker(d, int(cfg.marker_id), n, borderBits=1)
        cell = side_m / n
        for i in range(n):
            for j in range(n):
                colour = (20, 20, 20) if bits[i, j] < 128 else (235, 235, 235)
                u0 = -side_m / 2 + j * cell
                v0 = side_m / 2 - i * cell
                pts = np.array(
                    [P(u0, v0), P(u0 + cell, v0), P(u0 + cell, v0 - cell), P(u0, v0 - cell)],
                    np.int32,
                )
                cv2.fillPoly(big, [pts], (*colour, 255), cv2.LINE_8, 8)


def _pt(p) -> tuple[int, int]:
    return (round(p[0]), round(p[1]))


def _project(camera: CameraSpec, X, Y, Z) -> tuple[np.ndarray, np.ndarray]:
    x, y = camera.project(np.asarray(X, float), np.asarray(Y, float), np.asarray(Z, float))
    return np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def _sprite_from_marker(scene, cx, cy, side_m: float):
    """Sprite corners (continuous image coordinates) from the marker corners' homography."""
    half = side_m / 2
    mu = np.array([-half, half, half, -half])
    mv = np.array([half, half, -half, -half])
    m_src = np.stack([(mu - scene.u_min) * scene.ppm, (scene.v_max - mv) * scene.ppm], 1)
    corners = np.array(
        [[0, 0], [scene.sprite_w, 0], [scene.sprite_w, scene.sprite_h], [0, scene.sprite_h]],
        np.float64,
    )
    sx = np.empty((cx.shape[0], 4))
    sy = np.empty((cx.shape[0], 4))
    for i in range(cx.shape[0]):
        dst = np.stack([cx[i], cy[i]], 1)
        H, _ = cv2.findHomography(m_src, dst)  # float64, exact for four points
        p = cv2.perspectiveTransform(corners[None], H)[0]
        sx[i], sy[i] = p[:, 0], p[:, 1]
    return sx, sy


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
    scene = _Scene(camera, cfg, float(np.median(Z)), rng)
    zf = Z - cfg.marker_forward_m
    # projections of everything needed, in one vectorised call each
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
    mx, my = _project(camera, X, Y, zf)
    half = cfg.marker_side_m / 2
    mc = np.array([[-half, half], [half, half], [half, -half], [-half, -half]])
    cx, cy = _project(camera, X[:, None] + mc[None, :, 0], Y[:, None] + mc[None, :, 1], zf[:, None])
    side = np.mean(np.hypot(np.diff(np.c_[cx, cx[:, :1]]), np.diff(np.c_[cy, cy[:, :1]])), axis=1)
    fx, fy = _project(camera, X, Y + scene.face_v, zf)
    px, py = _project(camera, X, Y + (_HIP_FRAC - _COM_FRAC) * cfg.stature_m, zf)
    # image motion of the figure during the exposure (for blur)
    vx = np.gradient(mx, t)
    vy = np.gradient(my, t)
    if any(k != 0.0 for k in camera.distortion):
        # Radial distortion bends straight lines, which one homography cannot do: place
        # the sprite by the homography of the *marker's* distorted corners, so that the
        # tracked marker is exact (to the distortion's variation across 8 cm) and the
        # rest of the figure close.
        sx, sy = _sprite_from_marker(scene, cx, cy, cfg.marker_side_m)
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
            x0 = max(math.floor(dst[:, 0].min()) - 8, 0)
            y0 = max(math.floor(dst[:, 1].min()) - 8, 0)
            x1 = min(math.ceil(dst[:, 0].max()) + 8, w)
            y1 = min(math.ceil(dst[:, 1].max()) + 8, h)
            kern = _blur_kernel(vx[i] * cfg.exposure_s, vy[i] * cfg.exposure_s)
            key = (dst.tobytes(), kern is None)
            if x1 > x0 and y1 > y0 and key == cached[0]:
                roi = cached[1]  # quiet standing: the same picture, only the noise differs
            elif x1 > x0 and y1 > y0:
                Hm = cv2.getPerspectiveTransform(src, (dst - [x0, y0]).astype(np.float32))
                layer = cv2.warpPerspective(
                    scene.sprite,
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
                roi = cv2.add(cv2.multiply(roi, cv2.merge([inv, inv, inv]), scale=1.0 / 255.0), fg)
                cached = (key, roi)
            if x1 > x0 and y1 > y0:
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
