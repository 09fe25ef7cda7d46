"""Many one-jump windows on one shared time grid: the input of the batched classic.

Paper 001 draws N persons with one jump each. For speed the whole population shares
one time grid (quiet standing, then the jump starting at ``quiet_before_s``) so that
simulation and reconstruction are single array programs
(:func:`bayesjump.classic.batched.analyze_windows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bayesjump.simulate.motion import JumpEvents, MotionConfig
from bayesjump.simulate.population import (
    PopulationConfig,
    sample_jump_heights,
    sample_persons,
)

__all__ = ["JumpWindows", "jump_windows"]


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
