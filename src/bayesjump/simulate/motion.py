"""Vertical CoM motion of a jump trial and the subject's depth drift (pure JAX).

A trial is quiet standing, then jumps separated by pauses. Each jump is five smooth
phases around the standing CoM height ``Y_s`` (times ``t0 < t1 < ... < t5``):

A. countermovement ``[t0, t1]``: down by ``depth_m`` (cubic smoothstep, v = 0 at ends);
B. push-off ``[t1, t2]``: cubic Hermite up to the take-off height
   ``Y_s + takeoff_offset_m``, arriving with the take-off velocity ``v_to``;
C. flight ``[t2, t3]``: ballistic, ``Y = Y_to + v_to τ − g τ² / 2``, apex
   ``Y_s + height_m`` at ``t2 + v_to / g``; landing at the take-off height;
D. landing ``[t3, t4]``: cubic Hermite from ``−v_to`` down to ``Y_s − land_depth_m``;
E. recovery ``[t4, t5]``: back up to ``Y_s`` (smoothstep).

Position and velocity are continuous everywhere (acceleration is not: it jumps to −g at
take-off, as it does in a real jump). Durations of B and D are ``1.5 Δ / v_to`` for a
displacement ``Δ``; that keeps the Hermite cubics monotone and makes the acceleration
at take-off and touch-down continuous from the support side (zero).

**Take-off below the free-fall threshold.** Paper 000 V-D takes as free fall the frames
higher than standing + 0.1 φ (φ = peak-to-peak of the trajectory). With the default
``takeoff_offset_m = 0.02`` m and countermovement depth >= 0.25 m, φ >= 0.35 m, so the
take-off (and touch-down) height lies below the threshold and every frame the classic
algorithm treats as free fall is ballistic: its reconstruction is exact without
perturbations. A larger offset (realistic CoM rise on the toes is ~0.05-0.10 m) puts
push-off frames into the fit; set it in :class:`MotionConfig`.

References
----------
N. P. Linthorne, "Analysis of standing vertical jumps using a force platform",
Am. J. Phys. 69 (11), 1198-1204, 2001 (CMJ phases; CoM descent ~0.3 m; take-off CoM
above standing). Paper 000, section III (≈10 jumps, 2 s pause after each).
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump.errors import ConfigError

__all__ = [
    "DRIFT_PROFILES",
    "JumpEvents",
    "MotionConfig",
    "com_motion",
    "depth_motion",
    "layout_jumps",
]

#: Time profiles of the depth drift Δd; ``"flight"`` is the default.
DRIFT_PROFILES = ("flight", "movement", "none")


@dataclass(frozen=True)
class MotionConfig:
    """Timing and shape of a trial (ranges are uniform draws per jump).

    Attributes
    ----------
    quiet_before_s, pause_s, quiet_after_s
        Quiet standing before the first jump (>= 2 s, paper 000's protocol), between
        jumps (after the subject has stepped back: paper 000 asked for a 2 s pause),
        and after the last jump.
    depth_m
        Countermovement depth of the CoM (0.25-0.35 m; Linthorne 2001).
    down_s
        Duration of the countermovement (0.45-0.60 s).
    takeoff_offset_m
        CoM height at take-off above standing (0.02 m; see the module docstring).
    land_depth_m
        How far the CoM sinks below standing when absorbing the landing (0.12-0.20 m).
    recover_s
        Time to rise back to standing after the landing (0.5-0.7 s).
    return_s
        Time to step back to the start distance after a drifting jump (0.8 s); it
        happens after the recovery, before the pause's quiet standing.
    """

    quiet_before_s: float = 2.0
    pause_s: float = 2.5
    quiet_after_s: float = 2.0
    depth_m: tuple[float, float] = (0.25, 0.35)
    down_s: tuple[float, float] = (0.45, 0.60)
    takeoff_offset_m: float = 0.02
    land_depth_m: tuple[float, float] = (0.12, 0.20)
    recover_s: tuple[float, float] = (0.5, 0.7)
    return_s: float = 0.8


@dataclass(frozen=True)
class JumpEvents:
    """Per-jump motion parameters, arrays of shape ``(..., jump)``.

    ``t0_s`` is the start of the countermovement; the phase boundaries follow from the
    others (see :meth:`phases`).
    """

    t0_s: np.ndarray
    height_m: np.ndarray
    depth_m: np.ndarray
    down_s: np.ndarray
    takeoff_offset_m: np.ndarray
    land_depth_m: np.ndarray
    recover_s: np.ndarray
    return_s: np.ndarray

    def phases(self, g: float) -> dict[str, np.ndarray]:
        """Phase boundary times t0..t5, take-off velocity and apex time (NumPy or JAX)."""
        v_to = (2.0 * g * (self.height_m - self.takeoff_offset_m)) ** 0.5
        t1 = self.t0_s + self.down_s
        t_up = 1.5 * (self.depth_m + self.takeoff_offset_m) / v_to
        t2 = t1 + t_up
        t3 = t2 + 2.0 * v_to / g
        t4 = t3 + 1.5 * (self.takeoff_offset_m + self.land_depth_m) / v_to
        t5 = t4 + self.recover_s
        return {
            "t0": self.t0_s,
            "t1": t1,
            "t2": t2,
            "t3": t3,
            "t4": t4,
            "t5": t5,
            "v_to": v_to,
            "t_apex": t2 + v_to / g,
        }


def layout_jumps(
    heights_m: np.ndarray,
    *,
    g: float,
    rng: np.random.Generator,
    config: MotionConfig | None = None,
    takeoff_offset_m: np.ndarray | None = None,
) -> tuple[JumpEvents, float]:
    """Place one trial's jumps in time.

    ``takeoff_offset_m`` (per jump) replaces the config's one take-off offset (a tracked
    body point's, :mod:`bayesjump.simulate.body`).

    Parameters
    ----------
    heights_m
        Jump heights (apex minus standing CoM) of the trial's jumps, shape ``(jump,)``.

    Returns
    -------
    events, duration_s
        The jumps' motion parameters and the trial's total duration.
    """
    cfg = config or MotionConfig()
    h = np.asarray(heights_m, float)
    n = h.size
    off = np.full(n, cfg.takeoff_offset_m) if takeoff_offset_m is None else takeoff_offset_m
    off = np.broadcast_to(np.asarray(off, float), h.shape)
    if np.any(h <= off):
        raise ConfigError("every jump height must exceed takeoff_offset_m")

    def u(lo_hi):
        return rng.uniform(lo_hi[0], lo_hi[1], n)

    ev = JumpEvents(
        t0_s=np.zeros(n),
        height_m=h,
        depth_m=u(cfg.depth_m),
        down_s=u(cfg.down_s),
        takeoff_offset_m=off.copy(),
        land_depth_m=u(cfg.land_depth_m),
        recover_s=u(cfg.recover_s),
        return_s=np.full(n, cfg.return_s),
    )
    ph = ev.phases(g)
    length = ph["t5"] - ph["t0"] + cfg.return_s
    t0 = np.empty(n)
    t = cfg.quiet_before_s
    for j in range(n):
        t0[j] = t
        t += length[j] + (cfg.pause_s if j < n - 1 else cfg.quiet_after_s)
    return JumpEvents(**{**ev.__dict__, "t0_s": t0}), float(t)


def _smooth(u):
    u = jnp.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


def _hermite(t, ta, tb, p0, p1, v0, v1):
    """Cubic Hermite on [ta, tb] with end positions p and velocities v (per second)."""
    T = tb - ta
    u = jnp.clip((t - ta) / T, 0.0, 1.0)
    u2, u3 = u * u, u * u * u
    p = (
        (2 * u3 - 3 * u2 + 1) * p0
        + (u3 - 2 * u2 + u) * T * v0
        + (-2 * u3 + 3 * u2) * p1
        + (u3 - u2) * T * v1
    )
    dp = (
        (6 * u2 - 6 * u) * p0
        + (3 * u2 - 4 * u + 1) * T * v0
        + (-6 * u2 + 6 * u) * p1
        + (3 * u2 - 2 * u) * T * v1
    ) / T
    return p, dp


def _ev(events: JumpEvents):
    return {k: jnp.asarray(v)[..., :, None] for k, v in events.__dict__.items()}


def com_motion(t_s, events: JumpEvents, *, standing_m, g: float):
    """CoM height and vertical velocity over time.

    Parameters
    ----------
    t_s
        Frame times, shape ``(..., frame)``.
    events
        The trial's jumps (arrays ``(..., jump)``), from :func:`layout_jumps`.
    standing_m
        Standing CoM height, shape ``(...)`` (broadcast).
    g
        Gravitational acceleration (m s⁻²) of the flight phase.

    Returns
    -------
    Y_m, V_m_per_s
        Height above the floor and its time derivative, shape ``(..., frame)``.
    """
    e = _ev(events)
    ph = JumpEvents(**e).phases(g)
    t = jnp.asarray(t_s, dtype=float)[..., None, :]
    zero = jnp.zeros_like(t)
    d, off, dl, v_to = e["depth_m"], e["takeoff_offset_m"], e["land_depth_m"], ph["v_to"]
    sA, dsA = _smooth((t - ph["t0"]) / (ph["t1"] - ph["t0"]))
    pA, vA = -d * sA, -d * dsA / (ph["t1"] - ph["t0"])
    pB, vB = _hermite(t, ph["t1"], ph["t2"], -d, off, zero, v_to)
    tau = t - ph["t2"]
    pC, vC = off + v_to * tau - 0.5 * g * tau * tau, v_to - g * tau
    pD, vD = _hermite(t, ph["t3"], ph["t4"], off, -dl, -v_to, zero)
    sE, dsE = _smooth((t - ph["t4"]) / (ph["t5"] - ph["t4"]))
    pE, vE = -dl + dl * sE, dl * dsE / (ph["t5"] - ph["t4"])
    conds = [
        t < ph["t0"],
        t < ph["t1"],
        t < ph["t2"],
        t < ph["t3"],
        t < ph["t4"],
        t < ph["t5"],
    ]
    p = jnp.select(conds, [zero, pA, pB, pC, pD, pE], zero)
    v = jnp.select(conds, [zero, vA, vB, vC, vD, vE], zero)
    Y = jnp.asarray(standing_m, dtype=float)[..., None] + p.sum(axis=-2)
    return Y, v.sum(axis=-2)


def depth_motion(t_s, events: JumpEvents, *, distance_m, drift_m, g: float, profile="flight"):
    """Horizontal camera distance of the CoM over time, with depth drift Δd per jump.

    Parameters
    ----------
    distance_m
        Distance d at rest, shape ``(...)``.
    drift_m
        Δd of each jump, shape ``(..., jump)``: positive = away from the camera.
    profile
        ``"flight"`` (default, paper 001's case: its simulation had only the flight
        parabola): Z changes linearly during the flight, i.e. a constant horizontal
        velocity Δd / T_flight, as ballistics requires; Z is constant on the ground.
        ``"movement"``: Z changes by Δd smoothly (smoothstep) over the whole movement
        from the start of the countermovement to the end of the recovery, so only part
        of Δd happens in the air. ``"none"``: no drift.
        In both drifting profiles the subject steps back to d (smoothstep, ``return_s``)
        after the recovery, before the pause.

    Returns
    -------
    Z_m
        Shape ``(..., frame)``.
    """
    if profile not in DRIFT_PROFILES:
        raise ConfigError(f"drift profile must be one of {DRIFT_PROFILES}, got {profile!r}")
    t = jnp.asarray(t_s, dtype=float)
    Z0 = jnp.asarray(distance_m, dtype=float)[..., None] + 0.0 * t
    if profile == "none":
        return Z0
    e = _ev(events)
    ph = JumpEvents(**e).phases(g)
    tt = t[..., None, :]
    dd = jnp.asarray(drift_m, dtype=float)[..., :, None]
    if profile == "flight":
        frac = jnp.clip((tt - ph["t2"]) / (ph["t3"] - ph["t2"]), 0.0, 1.0)
    else:
        frac = _smooth((tt - ph["t0"]) / (ph["t5"] - ph["t0"]))[0]
    back = _smooth((tt - ph["t5"]) / e["return_s"])[0]
    return Z0 + (dd * frac * (1.0 - back)).sum(axis=-2)
