"""From motion to pixels: world CoM -> camera -> noise -> rounding (pure JAX)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump.body import body_term
from bayesjump.camera import camera_frame, project
from bayesjump.errors import ConfigError
from bayesjump.simulate.motion import DRIFT_PROFILES, JumpEvents, com_motion, depth_motion
from bayesjump.simulate.noise import NOISE_KINDS, pixel_noise

__all__ = ["Perturbations", "render_pixels"]


@dataclass(frozen=True)
class Perturbations:
    """What breaks paper 000's preconditions; defaults are paper 001's clean case.

    Every perturbation is off by default and switches on independently.

    Attributes
    ----------
    distance_m
        Distance d from the camera to the subject at rest (2.5 m).
    pitch_deg
        Camera pitch α, positive = looking up (paper 001's convention).
    drift_m
        Depth drift Δd of every jump, positive = away from the camera.
    drift_profile
        ``"flight"`` (default), ``"movement"`` or ``"none"``; see
        :func:`bayesjump.simulate.motion.depth_motion`.
    distortion
        δ: Brown–Conrady K1 = K2 = K3 = δ (0.1 = paper 001's 10 %).
    noise, noise_px
        Noise kind (``"none"``, ``"uniform"``, ``"gaussian"``, ``"fractal"``; see
        :mod:`bayesjump.simulate.noise`) and its amplitude A, on both pixel coordinates.
    fractal_base_hz
        f0 of the fractal noise's lowest octave.
    rounding
        Round both coordinates to whole pixels after the noise.
    marker_side_m
        Side of the ArUco marker whose apparent size goes into ``size_px``.
    size_noise_px
        SD of white Gaussian noise on ``size_px`` (0: exact).
    body
        The tracked point's body term (:mod:`bayesjump.simulate.body`): ``"none"``
        (the point is the centre of mass, paper 001's case) or a point with a learned
        prior in ``models/body`` (``"sacrum"``, ``"hip_centre"``, ``"face"``,
        ``"pose"``), or the path of a body prior file of that form (``*.toml``).
    body_person_z
        The person's standard-normal curvature offset (drawn per subject by
        :func:`bayesjump.simulate.iter_study` when ``body`` is on).
    body_person_seed
        Seed of the person's own wave (drawn per subject with ``body_person_z``): each
        jump's wave is that wave plus its own part of the prior's ``wave_jump_rms_m``,
        as real waves repeat within a person. None: every jump's wave independent.
    focal_header_sd_rel
        SD of the log error of the focal length written into the trajectory's header
        (0: the true one). A phone's nominal field of view is off by a few per cent
        (stabilisation and slow-motion crops change it); the shipped models' prior
        ``focal_rel`` expects 3 %. The pixels use the true focal length either way.
    """

    distance_m: float = 2.5
    pitch_deg: float = 0.0
    drift_m: float = 0.0
    drift_profile: str = "flight"
    distortion: float = 0.0
    noise: str = "none"
    noise_px: float = 0.0
    fractal_base_hz: float = 5.0
    rounding: bool = False
    marker_side_m: float = 0.08
    size_noise_px: float = 0.0
    focal_header_sd_rel: float = 0.0
    body: str = "none"
    body_person_z: float = 0.0
    body_person_seed: int | None = None

    def __post_init__(self) -> None:
        body_term(self.body)
        if not (math.isfinite(self.focal_header_sd_rel) and self.focal_header_sd_rel >= 0):
            raise ConfigError(
                "focal_header_sd_rel must be a finite number >= 0, "
                f"got {self.focal_header_sd_rel!r}"
            )
        if self.noise not in NOISE_KINDS:
            raise ConfigError(f"noise must be one of {NOISE_KINDS}, got {self.noise!r}")
        # Amplitudes and sizes: a negative one is a typo, not a perturbation.
        for name in ("noise_px", "size_noise_px"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{name} is a noise level and must be >= 0, got {v!r}")
        for name in ("marker_side_m", "fractal_base_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} must be a positive number, got {v!r}")
        if self.drift_profile not in DRIFT_PROFILES:
            raise ConfigError(
                f"drift_profile must be one of {DRIFT_PROFILES}, got {self.drift_profile!r}"
            )


def render_pixels(
    key,
    t_s,
    events: JumpEvents,
    *,
    standing_m,
    g: float,
    focal_px,
    image_w_px,
    image_h_px,
    camera_height_m,
    distance_m,
    pitch_deg=0.0,
    drift_m=0.0,
    distortion=0.0,
    noise_px=0.0,
    size_noise_px=0.0,
    marker_side_m=0.08,
    lateral_m=0.0,
    body_m=0.0,
    noise: str = "none",
    drift_profile: str = "flight",
    rounding: bool = False,
    fractal_base_hz: float = 5.0,
    duration_s: float | None = None,
    fps: float = 240.0,
):
    """Pixel trajectory (and its world truth) of trials, batched over leading axes.

    Array arguments broadcast over the batch shape ``(...)`` of ``t_s`` (``(..., frame)``)
    and ``events`` (``(..., jump)``); ``drift_m`` is per jump, shape ``(..., jump)`` or
    scalar. ``body_m`` (``(..., frame)`` or scalar) is added to the CoM height: the
    tracked point's departure (:mod:`bayesjump.simulate.body`); ``Y_m`` is the point's.
    The string/bool arguments and sizes are static (they change the program).

    Returns
    -------
    dict
        ``x_px, y_px, size_px`` (observed, perturbed) and ``X_m, Y_m, Z_m, V_m_per_s``
        (world truth), each ``(..., frame)``.

    Notes
    -----
    Order: CoM motion (:func:`com_motion`) and depth (:func:`depth_motion`) in the
    world, pinhole projection with pitch and distortion (:func:`bayesjump.camera.project`),
    then noise, then rounding. ``size_px = focal · marker_side / z_c`` with ``z_c`` the
    depth along the (pitched) optical axis: a fronto-parallel marker at the CoM.
    """
    t = jnp.asarray(t_s, dtype=float)
    if duration_s is None:
        duration_s = float(jnp.max(t)) + 1.0 / fps
    Y, V = com_motion(t, events, standing_m=standing_m, g=g)
    Y = Y + jnp.asarray(body_m, dtype=float)  # the tracked point: CoM + body departure
    t = jnp.broadcast_to(t, Y.shape)  # a shared time grid serves the whole batch
    drift = jnp.broadcast_to(jnp.asarray(drift_m, dtype=float), jnp.shape(events.height_m))
    Z = depth_motion(t, events, distance_m=distance_m, drift_m=drift, g=g, profile=drift_profile)
    X = jnp.asarray(lateral_m, dtype=float)[..., None] + 0.0 * t
    bc = lambda v: jnp.asarray(v, dtype=float)[..., None]  # noqa: E731  (batch -> frames)
    k = bc(distortion)
    cam = dict(
        focal_px=bc(focal_px),
        image_w_px=bc(image_w_px),
        image_h_px=bc(image_h_px),
        camera_height_m=bc(camera_height_m),
    )
    x_px, y_px = project(X, Y, Z, **cam, pitch_deg=bc(pitch_deg), k1=k, k2=k, k3=k)
    kx, ky, ks = jax.random.split(key, 3)
    if noise != "none":
        kw = dict(duration_s=duration_s, fps=fps, base_hz=fractal_base_hz)
        x_px = x_px + pixel_noise(kx, t, noise, noise_px, **kw)
        y_px = y_px + pixel_noise(ky, t, noise, noise_px, **kw)
    if rounding:
        x_px, y_px = jnp.round(x_px), jnp.round(y_px)
    _, _, zc = camera_frame(
        X, Y, Z, camera_height_m=cam["camera_height_m"], pitch_deg=bc(pitch_deg)
    )
    size = cam["focal_px"] * bc(marker_side_m) / zc
    size = size + bc(size_noise_px) * jax.random.normal(ks, size.shape)
    return {
        "x_px": x_px,
        "y_px": y_px,
        "size_px": size,
        "X_m": X,
        "Y_m": Y,
        "Z_m": Z,
        "V_m_per_s": V,
    }
