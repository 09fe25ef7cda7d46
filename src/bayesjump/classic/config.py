"""Thresholds of paper 000's algorithm and the protocols built from them."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from bayesjump.errors import InputError

STANDING_CHOICES = ("auto", "before", "after")
QUIET_CHOICES = ("adaptive", "fixed")


@dataclass(frozen=True)
class ClassicConfig:
    """Settings of the classic (Webering et al.) jump segmentation and fit.

    The defaults measure real protocols (short or missing quiet phases before the jump,
    drop and squat jumps still only after landing); :meth:`paper000` gives the paper's
    exact thresholds (``--protocol paper000``).

    Attributes
    ----------
    prominence_frac
        A jump is a peak of topographic prominence >= ``prominence_frac * φ``, where φ is
        the peak-to-peak amplitude of the whole trajectory (paper 000 V-B: 0.4).
    quiet
        ``"adaptive"`` (default): the standing level is the median of the longest still
        stretch (peak-to-peak below ``quiet_ptp_frac * φ``) of at least ``quiet_min_s``
        between the jump and its neighbour. ``"fixed"`` (paper 000 V-C): the first
        window of exactly ``quiet_window_s`` next to the peak.
    quiet_window_s
        Length of the fixed quiescent window (V-C: 1 s).
    quiet_min_s
        Shortest still stretch the adaptive window accepts (0.3 s: countermovement
        protocols often hold still for 0.3-0.5 s).
    quiet_ptp_frac
        The window is quiet when its peak-to-peak is below ``quiet_ptp_frac * φ``
        (V-C: 0.02).
    freefall_frac
        Free fall = the contiguous frames around the apex higher than the standing level
        plus ``freefall_frac * φ`` (V-D: 0.1), which leaves out the push-off on the toes.
    standing
        Where the standing level comes from: ``"auto"`` (default: the quiet phase
        before the jump or after it, whichever exists; where both exist and agree
        within ``standing_tol_m``, before, as paper 000; where they differ by more, the
        level after the landing: a drop from a box or a squat hold before a squat
        jump is not standing), ``"before"`` (paper 000), ``"after"`` (drop jumps), or a
        number: the standing row in pixels, given by the user (e.g. from a static
        trial).
    standing_tol_m
        ``"auto"``: the standing levels before and after a jump agree when they differ
        by at most this (metres, through the jump's own scale k).
    min_points
        Fewest free-fall frames a parabola is fitted to; fewer flags the jump.
    """

    prominence_frac: float = 0.4
    quiet: str = "adaptive"
    quiet_window_s: float = 1.0
    quiet_min_s: float = 0.3
    quiet_ptp_frac: float = 0.02
    freefall_frac: float = 0.1
    standing: str | float = "auto"
    standing_tol_m: float = 0.03
    min_points: int = 5

    @classmethod
    def paper000(cls, **overrides) -> ClassicConfig:
        """Paper 000's exact protocol: standing from the first 1 s quiet window before
        each jump (V-C), nothing adaptive."""
        return replace(cls(standing="before", quiet="fixed"), **overrides)

    @classmethod
    def protocol(cls, name: str, **overrides) -> ClassicConfig:
        """A named protocol (:data:`PROTOCOLS`) with optional field overrides."""
        if name not in PROTOCOLS:
            raise InputError(f"unknown protocol {name!r}; choose one of {', '.join(PROTOCOLS)}")
        return replace(PROTOCOLS[name], **overrides)

    @property
    def window_label_s(self) -> float:
        """The quiet window's length setting of this protocol (fixed or minimum)."""
        return self.quiet_window_s if self.quiet == "fixed" else self.quiet_min_s

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "standing":
                if isinstance(v, str):
                    if v not in STANDING_CHOICES:
                        raise InputError(
                            f"standing must be 'auto', 'before', 'after' or a row in pixels, "
                            f"got {v!r}"
                        )
                elif not isinstance(v, int | float) or v != v:
                    raise InputError(f"standing row must be a finite number, got {v!r}")
                continue
            if f.name == "quiet":
                if v not in QUIET_CHOICES:
                    raise InputError(f"quiet must be 'adaptive' or 'fixed', got {v!r}")
                continue
            if f.name == "min_points":
                if int(v) != v or v < 3:
                    raise InputError(f"min_points must be an integer >= 3, got {v!r}")
                continue
            if not (isinstance(v, int | float) and v > 0 and v == v):
                raise InputError(f"{f.name} must be a positive number, got {v!r}")
        if self.prominence_frac > 1 or self.freefall_frac >= 1 or self.quiet_ptp_frac >= 1:
            raise InputError("the threshold fractions of φ must be below 1")


#: Named protocols: ``default`` (real protocols, adaptive) and ``paper000`` (exact).
PROTOCOLS: dict[str, ClassicConfig] = {
    "default": ClassicConfig(),
    "paper000": ClassicConfig.paper000(),
}
