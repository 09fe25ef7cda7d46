"""Tracking artifacts injected into a jump's rows: what the outlier checks must find.

Four kinds, each added to the rows of one flight (take-off to landing): a head nod (a
smooth bump: the head tilts and comes back), a marker slip that stays (a step) or
wobbles (soft tissue under the strap), and a tracker glitch (a few frames displaced).
Used by the injected-artifact study (``experiments/artifacts``) and the real-data
validation (``experiments/realdata``). NumPy only; the draws take an explicit generator.
"""

from __future__ import annotations

import numpy as np

from bayesjump.errors import InputError

__all__ = ["ARTIFACT_KINDS", "inject_artifact"]

ARTIFACT_KINDS = ("head_nod", "slip_step", "slip_sway", "glitch")
"""What :func:`inject_artifact` can add."""


def _smoothstep(x):
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # the logistic, without overflow


def inject_artifact(
    t_s, y_px, kind: str, amp_m: float, flight_s, *, px_per_m: float, rng: np.random.Generator
) -> np.ndarray:
    """The rows ``y_px`` with one artifact added to the flight ``flight_s = (t_takeoff,
    t_landing)``.

    Rows grow downward; an amplitude in metres at the subject becomes
    ``amp_m * px_per_m`` pixels; the sign is random. Where and how wide the artifact
    is, is drawn from ``rng``: a head nod is a Gaussian bump of SD 30-70 ms centred in
    the middle 60 % of the flight, a slip step a 5 ms logistic step there, a slip sway a
    3-6 Hz sine under a half-sine envelope over the flight, a glitch 1-3 consecutive
    frames in the middle 80 %. Returns a new array.
    """
    if kind not in ARTIFACT_KINDS:
        raise InputError(f"artifact kind must be one of {', '.join(ARTIFACT_KINDS)}, not {kind!r}")
    t = np.asarray(t_s, float)
    t0, t1 = flight_s
    T = t1 - t0
    sign = rng.choice([-1.0, 1.0])
    a = sign * amp_m * px_per_m
    y = np.array(y_px, float)
    if kind == "head_nod":
        c = rng.uniform(t0 + 0.2 * T, t1 - 0.2 * T)
        w = rng.uniform(0.03, 0.07)
        y += a * np.exp(-0.5 * ((t - c) / w) ** 2)
    elif kind == "slip_step":
        c = rng.uniform(t0 + 0.2 * T, t1 - 0.2 * T)
        y += a * _smoothstep((t - c) / 0.005)
    elif kind == "slip_sway":
        f = rng.uniform(3.0, 6.0)
        ph = rng.uniform(0, 2 * np.pi)
        win = (t >= t0) & (t <= t1)
        env = np.sin(np.pi * np.clip((t - t0) / T, 0, 1))
        y += np.where(win, a * env * np.sin(2 * np.pi * f * (t - t0) + ph), 0.0)
    else:  # glitch: tracker confusion
        n = int(rng.integers(1, 4))
        i0 = int(np.searchsorted(t, rng.uniform(t0 + 0.1 * T, t1 - 0.1 * T)))
        y[i0 : i0 + n] += a
    return y
