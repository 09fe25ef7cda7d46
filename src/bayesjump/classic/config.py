"""Thresholds of paper 000's algorithm, with the paper's values as defaults."""

from __future__ import annotations

from dataclasses import dataclass, fields

from bayesjump.errors import InputError


@dataclass(frozen=True)
class ClassicConfig:
    """Settings of the classic (Webering et al.) jump segmentation and fit.

    Attributes
    ----------
    prominence_frac
        A jump is a peak of topographic prominence >= ``prominence_frac * φ``, where φ is
        the peak-to-peak amplitude of the whole trajectory (paper 000 V-B: 0.4).
    quiet_window_s
        Length of the quiescent window that gives the standing level (V-C: 1 s).
    quiet_ptp_frac
        The window is quiet when its peak-to-peak is below ``quiet_ptp_frac * φ``
        (V-C: 0.02).
    freefall_frac
        Free fall = the contiguous frames around the apex higher than the standing level
        plus ``freefall_frac * φ`` (V-D: 0.1), which leaves out the push-off on the toes.
    standing
        Where the standing level comes from: ``"before"`` (the quiet window left of the
        peak, paper 000), ``"after"`` (the first quiet window right of the peak: drop
        jumps, whose phase before the rebound is the subject on the box), or a number:
        the standing row in pixels, given by the user (e.g. from a static trial).
    min_points
        Fewest free-fall frames a parabola is fitted to; fewer flags the jump.
    """

    prominence_frac: float = 0.4
    quiet_window_s: float = 1.0
    quiet_ptp_frac: float = 0.02
    freefall_frac: float = 0.1
    standing: str | float = "before"
    min_points: int = 5

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "standing":
                if isinstance(v, str):
                    if v not in ("before", "after"):
                        raise InputError(
                            f"standing must be 'before', 'after' or a row in pixels, got {v!r}"
                        )
                elif not isinstance(v, int | float) or v != v:
                    raise InputError(f"standing row must be a finite number, got {v!r}")
                continue
            if f.name == "min_points":
                if int(v) != v or v < 3:
                    raise InputError(f"min_points must be an integer >= 3, got {v!r}")
                continue
            if not (isinstance(v, int | float) and v > 0 and v == v):
                raise InputError(f"{f.name} must be a positive number, got {v!r}")
        if self.prominence_frac > 1 or self.freefall_frac >= 1 or self.quiet_ptp_frac >= 1:
            raise InputError("the threshold fractions of φ must be below 1")
