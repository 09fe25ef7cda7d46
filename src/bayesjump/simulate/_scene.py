"""The rendered scene: the backdrop and the figure, drawn once per camera.

:class:`Scene` holds the pre-rendered background (a textured wall 1.8 m behind the
subject, a tiled floor in perspective, posters) and the figure's sprite: a flat
billboard person in body coordinates (metres; u to the image's right, v up, origin at
the CoM) with a printed ArUco marker card at sacrum height and a face on its head.
:func:`sprite_corners` places the sprite in a frame from the marker's projected
corners. The frame loop that composites the sprite over the background, with motion
blur and sensor noise, is :func:`bayesjump.simulate.render.render_trial`.

Layering: with :mod:`bayesjump.simulate.render` the only modules outside
:mod:`bayesjump.track` that import OpenCV (to draw).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from bayesjump.camera import CameraSpec
from bayesjump.errors import InputError

if TYPE_CHECKING:
    from bayesjump.simulate.render import RenderConfig

# Figure layout in body coordinates (metres): u to the image's right, v up, origin at the
# CoM, for a 1.75 m figure; scaled to the configured stature.
REF_STATURE_M = 1.75
COM_FRAC = 0.55  # CoM at 55 % of stature (as the simulator assumes)
# The figure's hip joints (where its thighs meet the trunk), at 53 % of stature: the
# greater trochanter's height in Winter's anthropometric table (Biomechanics and Motor
# Control of Human Movement, 4th ed., fig. 4.1). A pose model's hips are judged on it.
HIP_FRAC = 0.530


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


class Scene:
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
        scale = cfg.stature_m / REF_STATURE_M
        f = self.camera.focal_px
        ppm = f / (Z_ref_m - cfg.marker_forward_m)  # sprite pixels per metre (about 1:1)
        com = COM_FRAC * cfg.stature_m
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


def sprite_corners(scene: Scene, cx, cy, side_m: float):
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
