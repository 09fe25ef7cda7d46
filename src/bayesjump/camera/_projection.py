"""Pinhole projection with pitch and Brown–Conrady radial distortion (pure JAX)."""

from __future__ import annotations

import jax.numpy as jnp

import bayesjump._jax  # noqa: F401  (x64 before any array is made)

__all__ = [
    "camera_frame",
    "distort",
    "focal_from_vfov",
    "metres_per_px",
    "project",
    "undistort",
    "unproject",
]


def focal_from_vfov(vfov_deg, image_h_px):
    """Focal length in pixels from the vertical field of view.

    Parameters
    ----------
    vfov_deg
        Full vertical field of view in degrees (paper 001: 63 deg).
    image_h_px
        Image height in pixels (paper 001, portrait: 1920).

    Returns
    -------
    focal_px
        ``(image_h_px / 2) / tan(vfov_deg / 2)``; 1566.58 px for 63 deg and 1920 px.

    Notes
    -----
    .. math:: f = \\frac{h/2}{\\tan(\\mathrm{FOV}_v/2)}
    """
    return (jnp.asarray(image_h_px) / 2.0) / jnp.tan(jnp.deg2rad(jnp.asarray(vfov_deg)) / 2.0)


def camera_frame(X_m, Y_m, Z_m, *, camera_height_m, pitch_deg=0.0):
    """World point to camera coordinates (right, down, forward), in metres.

    World frame: ``X_m`` lateral (to the image's right), ``Y_m`` height above the floor
    (up), ``Z_m`` horizontal distance from the camera along its unpitched optical axis.
    The camera centre is at ``(0, camera_height_m, 0)``. Pitch is a rotation about the
    lateral axis; positive pitch tilts the optical axis up.

    Returns
    -------
    xc, yc, zc
        Right, down and forward (depth) components in the camera frame.

    Notes
    -----
    With :math:`\\alpha` the pitch, the optical axis is
    :math:`\\hat f = (0, \\sin\\alpha, \\cos\\alpha)` and the camera's up vector
    :math:`\\hat u = (0, \\cos\\alpha, -\\sin\\alpha)`; for
    :math:`\\Delta = (X, Y - h, Z)`:

    .. math::
        x_c = X,\\quad y_c = -\\Delta\\cdot\\hat u
        = -(Y-h)\\cos\\alpha + Z\\sin\\alpha,\\quad
        z_c = \\Delta\\cdot\\hat f = (Y-h)\\sin\\alpha + Z\\cos\\alpha .
    """
    a = jnp.deg2rad(jnp.asarray(pitch_deg, dtype=float))
    dy = jnp.asarray(Y_m, dtype=float) - camera_height_m
    Z = jnp.asarray(Z_m, dtype=float)
    xc = jnp.asarray(X_m, dtype=float) + 0.0 * dy
    yc = -dy * jnp.cos(a) + Z * jnp.sin(a)
    zc = dy * jnp.sin(a) + Z * jnp.cos(a)
    return xc, yc, zc


def distort(xn, yn, k1=0.0, k2=0.0, k3=0.0):
    """Brown–Conrady radial distortion of normalised image coordinates.

    ``xn, yn`` are pinhole coordinates divided by the focal length (``x_c / z_c``).
    Positive coefficients push points outward (pincushion), negative inward (barrel).

    Notes
    -----
    .. math::
        r^2 = x_n^2 + y_n^2,\\quad
        (x_d, y_d) = (x_n, y_n)\\,(1 + k_1 r^2 + k_2 r^4 + k_3 r^6)

    This is the direction OpenCV and CameraTransform (``BrownLensDistortion``, used by
    ``Camera.imageFromSpace``) use: the polynomial maps the ideal point to the observed
    one, with the radius normalised by the focal length. With
    :math:`k_1 = k_2 = k_3 = \\pm 0.1` it moves the corner of a 1080 x 1920 image
    (63 deg vertical FOV) by 94.67 px, the 94.7 px of paper 001, Fig. 2.

    References
    ----------
    D. C. Brown, "Decentering distortion of lenses", Photogrammetric Engineering 32 (3),
    444-462, 1966. A. E. Conrady, "Decentred lens-systems", MNRAS 79, 384-390, 1919.
    """
    r2 = xn * xn + yn * yn
    factor = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return xn * factor, yn * factor


def undistort(xd, yd, k1=0.0, k2=0.0, k3=0.0, *, iterations=20):
    """Invert :func:`distort` by fixed-point iteration (jit/grad-able, fixed length).

    Converges for the moderate distortions of phone lenses (``|k| <= 0.1`` over the
    whole 63 deg frame: below 1e-12 in normalised units after 20 iterations).
    """
    xn, yn = xd, yd
    for _ in range(iterations):
        r2 = xn * xn + yn * yn
        factor = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xn, yn = xd / factor, yd / factor
    return xn, yn


def project(
    X_m,
    Y_m,
    Z_m,
    *,
    focal_px,
    image_w_px,
    image_h_px,
    camera_height_m,
    pitch_deg=0.0,
    k1=0.0,
    k2=0.0,
    k3=0.0,
):
    """Project world points to pixel coordinates (column, row; rows grow downward).

    All arguments broadcast against each other, so one call can project a whole
    trajectory, or ``jax.vmap`` can map it over cameras. Pure JAX: jit-, vmap- and
    grad-able.

    Parameters
    ----------
    X_m, Y_m, Z_m
        World point: lateral offset, height above the floor, horizontal distance from
        the camera (see :func:`camera_frame`).
    focal_px
        Focal length in pixels (square pixels), e.g. from :func:`focal_from_vfov`.
    image_w_px, image_h_px
        Image size; the principal point is the image centre
        ``(image_w_px / 2, image_h_px / 2)`` (continuous pixel coordinates, pixel ``i``
        spans ``[i, i + 1)``).
    camera_height_m
        Height of the camera centre above the floor.
    pitch_deg
        Camera pitch; **positive = looking up** (paper 001's convention).
    k1, k2, k3
        Brown–Conrady radial coefficients (paper 001: all equal to delta).

    Returns
    -------
    x_px, y_px
        Column and row. Points behind the camera (``z_c <= 0``) are not masked.

    Notes
    -----
    .. math::
        x_n = x_c / z_c,\\; y_n = y_c / z_c,\\quad
        (x_d, y_d) = \\mathrm{distort}(x_n, y_n),\\quad
        x = c_x + f x_d,\\; y = c_y + f y_d

    References
    ----------
    R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed.,
    ch. 6 (the pinhole camera), 2004.
    """
    xc, yc, zc = camera_frame(X_m, Y_m, Z_m, camera_height_m=camera_height_m, pitch_deg=pitch_deg)
    xd, yd = distort(xc / zc, yc / zc, k1, k2, k3)
    x_px = jnp.asarray(image_w_px) / 2.0 + focal_px * xd
    y_px = jnp.asarray(image_h_px) / 2.0 + focal_px * yd
    return x_px, y_px


def unproject(
    x_px,
    y_px,
    Z_m,
    *,
    focal_px,
    image_w_px,
    image_h_px,
    camera_height_m,
    pitch_deg=0.0,
    k1=0.0,
    k2=0.0,
    k3=0.0,
):
    """World point seen at pixel ``(x_px, y_px)`` that lies at horizontal distance ``Z_m``.

    The inverse of :func:`project` on the plane ``Z = Z_m`` (the subject's plane).

    Returns
    -------
    X_m, Y_m
        Lateral offset and height above the floor.

    Notes
    -----
    The pixel is undistorted to :math:`(x_n, y_n)`; the ray
    :math:`\\vec d = x_n \\hat r - y_n \\hat u + \\hat f` from the camera centre meets the
    plane at :math:`s = Z / d_Z`, so :math:`X = s\\,d_X`, :math:`Y = h + s\\,d_Y`.
    """
    xd = (jnp.asarray(x_px, dtype=float) - jnp.asarray(image_w_px) / 2.0) / focal_px
    yd = (jnp.asarray(y_px, dtype=float) - jnp.asarray(image_h_px) / 2.0) / focal_px
    xn, yn = undistort(xd, yd, k1, k2, k3)
    a = jnp.deg2rad(jnp.asarray(pitch_deg, dtype=float))
    d_x = xn
    d_y = -yn * jnp.cos(a) + jnp.sin(a)
    d_z = yn * jnp.sin(a) + jnp.cos(a)
    s = jnp.asarray(Z_m, dtype=float) / d_z
    return s * d_x, camera_height_m + s * d_y


def metres_per_px(Z_m, *, focal_px):
    """Scale of an upright, undistorted camera at depth ``Z_m``: metres per pixel.

    This is the ``k`` that paper 000's parabola fit estimates (``k = g / 2a``) when its
    preconditions hold; the marker channel gives it too: ``k = side_m / size_px``.

    Notes
    -----
    .. math:: k = Z / f
    """
    return jnp.asarray(Z_m, dtype=float) / focal_px
