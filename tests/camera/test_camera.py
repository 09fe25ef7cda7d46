"""bayesjump.camera against hand-written pinhole equations and CameraTransform 1.2."""

from __future__ import annotations

import math

import cameratransform as ct
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bayesjump.camera import (
    CameraSpec,
    distort,
    focal_from_vfov,
    metres_per_px,
    project,
    undistort,
    unproject,
)
from bayesjump.errors import InputError

W, H = 1080, 1920
F = 960.0 / math.tan(math.radians(31.5))  # 63 deg vertical FOV, worked by hand
CAM = dict(focal_px=F, image_w_px=W, image_h_px=H, camera_height_m=1.0)

RNG = np.random.default_rng(20261213)
PTS = np.column_stack(
    [RNG.uniform(-0.4, 0.4, 50), RNG.uniform(0.6, 1.8, 50), RNG.uniform(1.0, 5.0, 50)]
)


def test_focal_from_vfov_by_hand():
    assert float(focal_from_vfov(63.0, 1920)) == pytest.approx(1566.5776196, abs=1e-6)
    # 90 deg FOV: focal = half the image height.
    assert float(focal_from_vfov(90.0, 1000)) == pytest.approx(500.0, abs=1e-9)


def test_upright_pinhole_by_hand():
    # A point 0.2 m above and 0.1 m right of the camera, 2.5 m away: y = cy - f*0.2/2.5.
    x, y = project(0.1, 1.2, 2.5, **CAM)
    assert float(x) == pytest.approx(540 + F * 0.1 / 2.5, abs=1e-9)
    assert float(y) == pytest.approx(960 - F * 0.2 / 2.5, abs=1e-9)
    # Upright camera: rows are linear in height with slope f / Z (paper 000, Sec. IV).
    Y = np.linspace(0.5, 1.8, 7)
    _, rows = project(0.0, Y, 2.5, **CAM)
    assert np.allclose(np.diff(np.asarray(rows)) / np.diff(Y), -F / 2.5, atol=1e-9)
    assert float(metres_per_px(2.5, focal_px=F)) == pytest.approx(2.5 / F)


def test_pitch_by_hand():
    # Pitch up by a: a point on the camera's horizon appears BELOW the image centre,
    # at row cy + f tan(a).
    a = 10.0
    x, y = project(0.0, 1.0, 3.0, **CAM, pitch_deg=a)
    assert float(y) == pytest.approx(960 + F * math.tan(math.radians(a)), abs=1e-9)
    # A point on the pitched optical axis maps to the principal point.
    x, y = project(0.0, 1.0 + 3.0 * math.tan(math.radians(a)), 3.0, **CAM, pitch_deg=a)
    assert float(x) == pytest.approx(540.0, abs=1e-9)
    assert float(y) == pytest.approx(960.0, abs=1e-9)
    # General point, equations written out: zc = dy sin a + Z cos a, yc = -dy cos a + Z sin a.
    X, Y, Z = 0.3, 1.6, 2.2
    ar = math.radians(-17.0)
    dy = Y - 1.0
    zc = dy * math.sin(ar) + Z * math.cos(ar)
    yc = -dy * math.cos(ar) + Z * math.sin(ar)
    x, y = project(X, Y, Z, **CAM, pitch_deg=-17.0)
    assert float(x) == pytest.approx(540 + F * X / zc, abs=1e-9)
    assert float(y) == pytest.approx(960 + F * yc / zc, abs=1e-9)


def _ct_camera(pitch_deg=0.0, k=0.0):
    # CameraTransform: space z is up, tilt 90 deg = horizontal, heading 0 looks along +y.
    return ct.Camera(
        ct.RectilinearProjection(focallength_px=F, image=(W, H)),
        ct.SpatialOrientation(elevation_m=1.0, tilt_deg=90.0 + pitch_deg, roll_deg=0.0),
        ct.BrownLensDistortion(k, k, k),
    )


@pytest.mark.parametrize(
    ("pitch_deg", "k"),
    [(0.0, 0.0), (12.5, 0.0), (-25.0, 0.0), (7.0, 0.1), (-7.0, -0.1), (30.0, 0.05)],
)
def test_matches_cameratransform(pitch_deg, k):
    cam = _ct_camera(pitch_deg, k)
    ref = cam.imageFromSpace(np.column_stack([PTS[:, 0], PTS[:, 2], PTS[:, 1]]))
    x, y = project(PTS[:, 0], PTS[:, 1], PTS[:, 2], **CAM, pitch_deg=pitch_deg, k1=k, k2=k, k3=k)
    assert np.allclose(np.asarray(x), ref[:, 0], atol=1e-7)
    assert np.allclose(np.asarray(y), ref[:, 1], atol=1e-7)


def test_corner_displacement_paper001():
    # Paper 001, Fig. 2: delta = +-10 % moves the corner of a 1920x1080 image by 94.7 px.
    # Radius normalised by the focal length (OpenCV / CameraTransform convention).
    rc = math.hypot(540.0, 960.0) / F
    for k in (0.1, -0.1):
        xd, yd = distort(540.0 / F, 960.0 / F, k, k, k)
        shift = math.hypot(float(xd) * F - 540.0, float(yd) * F - 960.0)
        hand = math.hypot(540.0, 960.0) * abs(k) * (rc**2 + rc**4 + rc**6)
        assert shift == pytest.approx(hand, rel=1e-12)
        assert shift == pytest.approx(94.7, abs=0.05)
        lens = _ct_camera(0.0, k).lens
        ref = lens.distortedFromImage(np.array([[float(W), float(H)]]))[0]
        assert math.hypot(ref[0] - W, ref[1] - H) == pytest.approx(shift, rel=1e-10)


def test_undistort_inverts_distort():
    xn = jnp.linspace(-0.35, 0.35, 11)
    yn = jnp.linspace(-0.6, 0.6, 11)
    for k in (0.1, -0.1, 0.03):
        xd, yd = distort(xn, yn, k, k, k)
        xu, yu = undistort(xd, yd, k, k, k)
        assert np.allclose(np.asarray(xu), np.asarray(xn), atol=1e-12)
        assert np.allclose(np.asarray(yu), np.asarray(yn), atol=1e-12)


def test_unproject_inverts_project():
    for pitch, k in ((0.0, 0.0), (20.0, 0.08), (-15.0, -0.05)):
        kw = dict(CAM, pitch_deg=pitch, k1=k, k2=k, k3=k)
        x, y = project(PTS[:, 0], PTS[:, 1], PTS[:, 2], **kw)
        X, Y = unproject(x, y, PTS[:, 2], **kw)
        assert np.allclose(np.asarray(X), PTS[:, 0], atol=1e-9)
        assert np.allclose(np.asarray(Y), PTS[:, 1], atol=1e-9)


def test_jit_vmap_grad():
    f = jax.jit(lambda Y, Z, a: project(0.0, Y, Z, **CAM, pitch_deg=a)[1])
    pitches = jnp.array([-10.0, 0.0, 10.0])
    rows = jax.vmap(lambda a: f(1.3, 2.5, a))(pitches)
    expect = [float(project(0.0, 1.3, 2.5, **CAM, pitch_deg=a)[1]) for a in (-10.0, 0.0, 10.0)]
    assert np.allclose(np.asarray(rows), expect, atol=1e-9)
    # d row / d Y = -f / Z for the upright camera.
    assert float(jax.grad(f)(1.3, 2.5, 0.0)) == pytest.approx(-F / 2.5, rel=1e-12)
    # d row / d Z = f (Y - h) / Z^2.
    assert float(jax.grad(f, argnums=1)(1.3, 2.5, 0.0)) == pytest.approx(F * 0.3 / 6.25)


def test_spec_meta_round_trip_and_errors():
    spec = CameraSpec.from_vfov(63.0, camera_height_m=1.1, pitch_deg=-2.5, k1=0.1, k2=0.1, k3=0.1)
    assert spec.focal_px == pytest.approx(F)
    back = CameraSpec.from_meta(spec.to_meta())
    assert back == spec
    assert CameraSpec.from_meta(
        {"image_w_px": "1080", "image_h_px": "1920", "vfov_deg": "63", "distortion": "0.05"}
    ).distortion == (0.05, 0.05, 0.05)
    with pytest.raises(InputError, match="focal_px"):
        CameraSpec.from_meta({"image_w_px": "1080", "image_h_px": "1920"}, source="a.csv")
    with pytest.raises(InputError, match="not a number"):
        CameraSpec.from_meta({"image_w_px": "x", "image_h_px": "1920", "focal_px": "1"})
    x, y = spec.project(0.0, 1.0, 2.0)
    assert np.allclose(spec.unproject(x, y, 2.0), (0.0, 1.0), atol=1e-9)
