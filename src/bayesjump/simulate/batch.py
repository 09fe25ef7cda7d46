"""Many one-jump windows on one shared time grid: the input of the batched classic.

Paper 001 draws N persons with one jump each. For speed the whole population shares
one time grid (quiet standing, then the jump starting at ``quiet_before_s``) so that
simulation and reconstruction are single array programs
(:func:`bayesjump.classic.batched.analyze_windows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump.camera import CameraSpec, project
from bayesjump.simulate.motion import JumpEvents, MotionConfig, com_motion, depth_motion
from bayesjump.simulate.noise import fractal_noise_grid, pixel_noise
from bayesjump.simulate.population import (
    PopulationConfig,
    sample_jump_heights,
    sample_persons,
)

__all__ = ["JumpWindows", "jump_windows", "window_renderer"]


@dataclass(frozen=True, eq=False)
class JumpWindows:
    """N persons, one jump each, on a shared grid.

    Attributes
    ----------
    t_s
        Shared frame times, ``(frame,)``.
    events
        Jump parameters, arrays ``(person, 1)``.
    standing_m, height_m, stature_m
        Standing CoM height, true jump height, stature, ``(person,)``.
    t_apex_s
        True apex times, ``(person,)``.
    """

    t_s: np.ndarray
    events: JumpEvents
    standing_m: np.ndarray
    height_m: np.ndarray
    stature_m: np.ndarray
    t_apex_s: np.ndarray


def jump_windows(
    n: int,
    *,
    rng: np.random.Generator,
    g: float,
    fps: float = 240.0,
    population: PopulationConfig | None = None,
    motion: MotionConfig | None = None,
    quiet_before_s: float = 1.5,
    quiet_after_s: float = 0.3,
    standing_m: float | None = None,
) -> JumpWindows:
    """Draw ``n`` persons and lay out one jump each on a common time grid.

    Parameters
    ----------
    quiet_before_s
        Quiet standing before the countermovement. 1.5 s leaves the 1 s standing
        window of paper 000 V-C room; use >= 2 s for protocol-like trials.
    quiet_after_s
        Standing after the recovery of the longest jump.
    standing_m
        Fix every person's standing CoM height (e.g. to the camera height, to study
        that convention); default: drawn from the population (0.55 x stature).
    """
    cfg = motion or MotionConfig()
    persons = sample_persons(n, rng=rng, config=population)
    h = sample_jump_heights(n, rng=rng, config=population)

    def u(lo_hi):
        return rng.uniform(lo_hi[0], lo_hi[1], (n, 1))

    ev = JumpEvents(
        t0_s=np.full((n, 1), quiet_before_s),
        height_m=h[:, None],
        depth_m=u(cfg.depth_m),
        down_s=u(cfg.down_s),
        takeoff_offset_m=np.full((n, 1), cfg.takeoff_offset_m),
        land_depth_m=u(cfg.land_depth_m),
        recover_s=u(cfg.recover_s),
        return_s=np.full((n, 1), cfg.return_s),
    )
    ph = ev.phases(g)
    duration = float(np.max(ph["t5"])) + quiet_after_s
    t = np.arange(math.floor(duration * fps) + 1) / fps
    standing = persons["com_height_m"] if standing_m is None else np.full(n, float(standing_m))
    return JumpWindows(
        t_s=t,
        events=ev,
        standing_m=standing,
        height_m=h,
        stature_m=persons["stature_m"],
        t_apex_s=ph["t_apex"][:, 0],
    )


def window_renderer(
    windows: JumpWindows,
    *,
    g: float,
    camera: CameraSpec | None = None,
    fps: float = 240.0,
    fractal_base_hz: float = 5.0,
):
    """A jitted ``f(key, **settings) -> y_px`` for sweeping perturbations over windows.

    Every perturbation is a traced argument (no recompilation between sweep points):
    ``distance_m, pitch_deg, drift_m, distortion`` (scalars or ``(person,)``),
    ``uniform_px, gaussian_px, fractal_px`` (noise amplitudes A of each kind; all
    three are drawn and scaled, so a zero switches a kind off), ``rounding`` and
    ``movement_drift`` (0/1 flags: round to whole pixels; Δd over the whole movement
    instead of over the flight) and ``standing_m`` (``(person,)``). The noise of each
    kind is the same definition as :mod:`bayesjump.simulate.noise` (fractal: the
    shared-grid variant :func:`~bayesjump.simulate.noise.fractal_noise_grid`, whose knot
    phase is common to the batch of one call); the rows returned
    are the image rows ``y_px`` of the CoM, shape ``(person, frame)``.
    """
    cam = camera or CameraSpec()
    t = jnp.asarray(windows.t_s)
    duration = float(windows.t_s[-1]) + 1.0 / fps
    ev = JumpEvents(**{k: jnp.asarray(v) for k, v in windows.events.__dict__.items()})
    n = windows.height_m.shape[0]
    tt = jnp.broadcast_to(t, (n, t.shape[0]))
    dev, _ = com_motion(tt, ev, standing_m=jnp.zeros(n), g=g)
    ones = jnp.ones((n, 1))
    frac_f = depth_motion(tt, ev, distance_m=jnp.zeros(n), drift_m=ones, g=g)
    frac_m = depth_motion(tt, ev, distance_m=jnp.zeros(n), drift_m=ones, g=g, profile="movement")

    def f(
        key,
        *,
        standing_m,
        distance_m,
        pitch_deg=0.0,
        drift_m=0.0,
        distortion=0.0,
        uniform_px=0.0,
        gaussian_px=0.0,
        fractal_px=0.0,
        rounding=0.0,
        movement_drift=0.0,
    ):
        bc = lambda v: jnp.broadcast_to(jnp.asarray(v, dtype=float), (n,))  # noqa: E731
        # Motion is linear in the perturbations: Y = standing + dev(t) and
        # Z = d + Δd · frac(t), with dev and frac fixed per person (precomputed).
        Y = bc(standing_m)[:, None] + dev
        mv = bc(movement_drift)[:, None]
        Z = bc(distance_m)[:, None] + bc(drift_m)[:, None] * (frac_f + mv * (frac_m - frac_f))
        k = bc(distortion)[:, None]
        _, y = project(
            0.0,
            Y,
            Z,
            focal_px=cam.focal_px,
            image_w_px=cam.image_w_px,
            image_h_px=cam.image_h_px,
            camera_height_m=cam.camera_height_m,
            pitch_deg=bc(pitch_deg)[:, None],
            k1=k,
            k2=k,
            k3=k,
        )
        ku, kg, kf = jax.random.split(key, 3)
        kw = dict(duration_s=duration, fps=fps, base_hz=fractal_base_hz)
        for kk, kind, amp in (
            (ku, "uniform", uniform_px),
            (kg, "gaussian", gaussian_px),
            (kf, "fractal", fractal_px),
        ):
            amp = bc(amp)
            # Skip a kind switched off everywhere: a sweep point pays only for its noise.
            y = y + jax.lax.cond(
                jnp.any(amp != 0.0),
                lambda k=kk, kind=kind, amp=amp: (
                    fractal_noise_grid(k, t, amp, **kw)
                    if kind == "fractal"
                    else pixel_noise(k, tt, kind, amp, **kw)
                ),
                lambda: jnp.zeros_like(tt),
            )
        r = bc(rounding)[:, None]
        return y + r * (jnp.round(y) - y)

    return jax.jit(f)
