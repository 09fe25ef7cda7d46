"""Paper 000's algorithm end to end on one trajectory."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace

import numpy as np

from bayesjump.classic.config import ClassicConfig
from bayesjump.classic.fit import (
    Parabola,
    fit_parabola,
    flight_time_height_m,
    jump_height_m,
    scale_m_per_px,
)
from bayesjump.classic.recording import check_recording
from bayesjump.classic.segment import (
    amplitude_px,
    crossing_time,
    find_jumps,
    free_fall_indices,
    standing_level,
    still_stretch,
)
from bayesjump.errors import ConfigError, SegmentationError
from bayesjump.trajectory import Trajectory

NAN = math.nan
_EMPTY = np.zeros(0, dtype=int)

#: A measured jump is flagged when fewer than this share of the frames of its standing
#: window, or of its free fall, hold a valid tracked point (docs/decisions.md).
MIN_STANDING_VALID_SHARE = 0.5
MIN_FREEFALL_VALID_SHARE = 0.6


@dataclass(frozen=True, eq=False)
class JumpResult:
    """One detected jump and its classic (least-squares) measurement.

    Heights are in metres, rows in image pixels (growing downward), times in seconds.
    ``flag`` is ``""`` for a good jump, else the reason it could not be measured;
    a flagged jump keeps whatever was found before the failing step.
    ``standing_valid_share`` and ``freefall_valid_share`` are the shares of all frames
    (valid or not) from the first to the last frame of the standing window, and between
    the take-off and landing crossings, that hold a valid tracked point.
    """

    jump: int
    peak_index: int
    t_peak_s: float
    flag: str = ""
    standing_row_px: float = NAN
    apex_row_px: float = NAN
    threshold_row_px: float = NAN
    t_takeoff_s: float = NAN
    t_apex_s: float = NAN
    t_landing_s: float = NAN
    height_m: float = NAN
    k_m_per_px: float = NAN
    rmse_px: float = NAN
    n_points: int = 0
    flight_time_s: float = NAN
    height_flight_time_m: float = NAN
    a_px_per_s2: float = NAN
    b_px_per_s: float = NAN
    c_px: float = NAN
    t_ref_s: float = NAN
    standing_window: str = ""
    standing_window_s: float = NAN
    standing_before_row_px: float = NAN
    standing_after_row_px: float = NAN
    standing_change_m: float = NAN
    standing_valid_share: float = NAN
    freefall_valid_share: float = NAN
    standing_idx: np.ndarray = field(default_factory=lambda: _EMPTY)
    freefall_idx: np.ndarray = field(default_factory=lambda: _EMPTY)

    @property
    def ok(self) -> bool:
        """True when the jump was measured."""
        return self.flag == ""

    @property
    def parabola(self) -> Parabola | None:
        """The fitted parabola, or None when the fit did not happen."""
        if not math.isfinite(self.a_px_per_s2):
            return None
        return Parabola(**{f.name: getattr(self, f.name) for f in fields(Parabola)})

    def row(self) -> dict[str, object]:
        """The jump-table row (no index arrays)."""
        d = asdict(self)
        d.pop("standing_idx")
        d.pop("freefall_idx")
        return d


def analyze_trajectory(
    traj: Trajectory, *, g: float, config: ClassicConfig | None = None
) -> list[JumpResult]:
    """Detect every jump in a trajectory and measure its height (paper 000, V-B to V-F).

    Parameters
    ----------
    traj
        The tracked point (rows grow downward).
    g
        Local gravitational acceleration in m s⁻² (see :mod:`bayesjump.gravity`).
    config
        Thresholds and protocol; by default the standing level of each jump comes from
        the longest still stretch (>= 0.3 s) before or after it
        (:class:`ClassicConfig`); ``ClassicConfig.paper000()`` is the paper's exact
        protocol.

    Returns
    -------
    list of JumpResult
        One per detected jump, in time order. A jump whose measurement failed at some
        step carries the reason in ``flag``; the others are unaffected.

    Raises
    ------
    SegmentationError
        The trajectory is too short or holds no jump at all.

    Notes
    -----
    φ = peak-to-peak of the whole trajectory; jumps are peaks of prominence >= 0.4 φ;
    paper 000's standing row h0 is the median of the first 1 s window before the peak
    whose peak-to-peak is < 0.02 φ (the default protocol: the longest such still
    stretch of >= 0.3 s before the jump, or after it where there is none before or the
    two levels differ by more than ``standing_tol_m``; a peak that only steps down from
    a higher level is dropped, a fall from a box is not a jump); free fall is the
    contiguous run of frames around the apex above h0 + 0.1 φ; a least-squares
    parabola ``y = a τ² + b τ + c`` gives k = g / 2a, the apex row ``c − b²/4a`` and
    H = k (h0 − apex). Flight time T is between the interpolated crossings of the
    free-fall threshold, ``H_ft = g T² / 8``.

    References
    ----------
    P. Webering et al., "Measuring vertical jump height using a smartphone camera with
    simultaneous gravity-based calibration" (paper 000), sections V-B to V-F.
    """
    cfg = config or ClassicConfig()
    if not (math.isfinite(g) and g > 0):
        raise ConfigError(f"g must be positive, got {g!r}")
    if traj.n_valid < 2 * cfg.min_points:
        raise SegmentationError(
            f"{traj.name}: only {traj.n_valid} valid frames; one jump needs at least "
            f"{2 * cfg.min_points} (standing plus free fall)"
        )
    t, y, valid = traj.t_s, traj.y_px, traj.valid
    phi = amplitude_px(y, valid)
    peaks = find_jumps(y, valid, prominence_frac=cfg.prominence_frac)
    if peaks.size == 0:
        raise SegmentationError(
            f"{traj.name}: no jump found (no peak with prominence >= {cfg.prominence_frac:g} of "
            f"the trajectory's {phi:.1f} px range); is this a jump recording, with y_px the "
            "image row?"
        )
    sides = {"auto": ("before", "after"), "before": ("before",), "after": ("after",)}
    wanted = sides.get(cfg.standing, ()) if isinstance(cfg.standing, str) else ()
    windows = []  # per peak: {side: (row, frames) or the reason none was found}
    for j, p in enumerate(peaks):
        stops = {
            "before": int(peaks[j - 1]) if j > 0 else None,
            "after": int(peaks[j + 1]) if j + 1 < peaks.size else None,
        }
        found = {}
        for side in wanted:
            try:
                found[side] = _standing_window(t, y, valid, int(p), stops[side], side, phi, cfg)
            except SegmentationError as exc:
                found[side] = str(exc)
        windows.append(found)
    results = []
    kept = [
        j
        for j, p in enumerate(peaks)
        if not (cfg.standing == "auto" and _is_step_down(y, valid, int(p), j, windows, phi, cfg))
    ]  # a fall from a box (or a step down) is not a jump
    for j in kept:
        p = peaks[j]
        if cfg.standing == "auto" and not any(isinstance(w, tuple) for w in windows[j].values()):
            near = _nearest_window(t, int(p), [windows[i] for i in kept if i != j])
            if near is not None:
                windows[j] = windows[j] | {"neighbour": near}
        r = _measure_jump(
            t, y, valid, int(p), windows[j], number=len(results) + 1, phi=phi, g=g, cfg=cfg
        )
        results.append(_with_valid_shares(r, t, valid))
    if not results:
        raise SegmentationError(
            f"{traj.name}: no jump found (the only peaks step down from a higher level: "
            "a fall from a box is not a jump)"
        )
    # what the video itself cannot vouch for: lost frames, camera motion (issue 23)
    return check_recording(traj, results)


def _share(valid: np.ndarray, first: int, last: int) -> tuple[int, int]:
    """Valid frames and all frames in ``first..last`` (inclusive)."""
    n = last - first + 1
    return (int(np.count_nonzero(valid[first : last + 1])), n) if n > 0 else (0, 0)


def _with_valid_shares(r: JumpResult, t: np.ndarray, valid: np.ndarray) -> JumpResult:
    """Add the valid shares of the standing and free-fall windows; flag a thin jump.

    Gaps are counted as frames of the window, so a jump whose tracked point was lost for
    most of its flight says so instead of resting silently on a handful of frames.
    """
    s_ok = s_n = f_ok = f_n = 0
    if r.standing_idx.size:
        s_ok, s_n = _share(valid, int(r.standing_idx[0]), int(r.standing_idx[-1]))
    if math.isfinite(r.t_takeoff_s) and math.isfinite(r.t_landing_s):
        first = int(np.searchsorted(t, r.t_takeoff_s, side="left"))
        last = int(np.searchsorted(t, r.t_landing_s, side="right")) - 1
        f_ok, f_n = _share(valid, first, last)
    elif r.freefall_idx.size:
        f_ok, f_n = _share(valid, int(r.freefall_idx[0]), int(r.freefall_idx[-1]))
    s_share = s_ok / s_n if s_n else NAN
    f_share = f_ok / f_n if f_n else NAN
    flag = r.flag
    if not flag:
        thin = []
        if s_share < MIN_STANDING_VALID_SHARE:
            thin.append(
                f"{s_ok} of {s_n} frames of the standing window ({s_share:.0%}, needs "
                f"{MIN_STANDING_VALID_SHARE:.0%})"
            )
        if f_share < MIN_FREEFALL_VALID_SHARE:
            thin.append(
                f"{f_ok} of {f_n} frames of the flight ({f_share:.0%}, needs "
                f"{MIN_FREEFALL_VALID_SHARE:.0%})"
            )
        if thin:
            flag = (
                "rests on too few frames: the tracked point was found in only "
                + " and in ".join(thin)
                + "; film in more light, at a higher frame rate, or with an ArUco marker"
            )
    return replace(r, standing_valid_share=s_share, freefall_valid_share=f_share, flag=flag)


def _nearest_window(t, peak, others):
    """The still window of another jump nearest in time to ``peak`` (None: none)."""
    best = None
    for found in others:
        for side, w in found.items():
            if side in ("before", "after") and isinstance(w, tuple):
                d = abs(float(np.median(t[w[1]])) - float(t[peak]))
                if best is None or d < best[0]:
                    best = (d, w)
    return None if best is None else best[1]


def _standing_window(t, y, valid, peak, stop, side, phi, cfg):
    """(standing row, window frames, the window's length in s) on one side: paper 000's
    window or the adaptive one."""
    if cfg.quiet == "fixed":
        h0, w = standing_level(
            t,
            y,
            valid,
            peak,
            phi=phi,
            window_s=cfg.quiet_window_s,
            ptp_frac=cfg.quiet_ptp_frac,
            side=side,
            stop=stop,
        )
        return h0, w, float(t[w[-1]] - t[w[0]])
    w = still_stretch(
        t,
        y,
        valid,
        peak,
        phi=phi,
        min_s=cfg.quiet_min_s,
        ptp_frac=cfg.quiet_ptp_frac,
        side=side,
        stop=stop,
    )
    # A longest still stretch reaches, at both ends, into the slow start of a movement
    # (the end of a landing, the onset of a countermovement) as far as the range limit
    # lets it: its central 70 % is the standing (the median ignores those frames too,
    # but later consumers take the frames: the model's standing data, the noise checks).
    tw = t[w]
    span = float(tw[-1] - tw[0])
    core = w[(tw >= tw[0] + 0.15 * span) & (tw <= tw[-1] - 0.15 * span)]
    w = core if core.size >= 3 else w
    return float(np.median(y[w])), w, span


def _is_step_down(y, valid, peak, j, windows, phi, cfg) -> bool:
    """A peak that stands on a higher level before it and ends on a lower one after.

    Stepping or dropping off a box: the standing level after (the peak's own, else the
    next peak's) lies lower than the level before by more than the free-fall margin
    ``freefall_frac * φ``, and the frames above the lower level's free-fall threshold
    run without a break from the quiet window before (the box) over the peak: the
    subject never touched the lower floor in between. A rebound from the floor (the
    jump of a drop jump) is preceded by its contact, which breaks that run.
    """
    before = windows[j].get("before")
    if not isinstance(before, tuple):
        return False
    after = windows[j].get("after")
    if not isinstance(after, tuple) and j + 1 < len(windows):
        after = windows[j + 1].get("after")
    if not isinstance(after, tuple):
        return False
    margin = cfg.freefall_frac * phi
    if not after[0] - before[0] > margin:
        return False
    run = free_fall_indices(y, valid, peak, threshold_row_px=after[0] - margin)
    return run.size > 0 and run[0] <= before[1][-1]


def _measure_jump(
    t: np.ndarray,
    y: np.ndarray,
    valid: np.ndarray,
    peak: int,
    windows: dict,
    *,
    number: int,
    phi: float,
    g: float,
    cfg: ClassicConfig,
) -> JumpResult:
    base = {"jump": number, "peak_index": peak, "t_peak_s": float(t[peak])}
    if not isinstance(cfg.standing, str):
        return _fit_jump(
            t,
            y,
            valid,
            peak,
            base,
            float(cfg.standing),
            _EMPTY,
            NAN,
            "given",
            phi=phi,
            g=g,
            cfg=cfg,
        )
    ok = {side: w for side, w in windows.items() if isinstance(w, tuple)}
    if "neighbour" in ok:  # no still stretch next to this jump: the nearest jump's level
        return _fit_jump(
            t, y, valid, peak, base, *ok["neighbour"], "neighbour", phi=phi, g=g, cfg=cfg
        )
    rows = {f"standing_{side}_row_px": w[0] for side, w in ok.items()}
    base.update(rows)
    if not ok:
        reasons = "; ".join(str(w) for w in windows.values())
        hint = (
            "; the subject needs to stand still before or after the jump (with strong "
            "tracking noise, a larger --quiet-ptp / quiet_ptp_frac)"
        )
        return JumpResult(**base, flag=reasons + (hint if cfg.quiet == "adaptive" else ""))
    fits = {
        side: _fit_jump(t, y, valid, peak, base, *w, side, phi=phi, g=g, cfg=cfg)
        for side, w in ok.items()
    }
    if len(fits) == 1:
        return next(iter(fits.values()))
    before, after = fits["before"], fits["after"]
    # the levels' difference in metres, through whichever fit gave a scale
    k = before.k_m_per_px if math.isfinite(before.k_m_per_px) else after.k_m_per_px
    change = k * (ok["before"][0] - ok["after"][0]) if math.isfinite(k) else NAN
    if abs(change) > cfg.standing_tol_m or not math.isfinite(before.height_m):
        # the levels disagree: a drop from a box (higher before) or a squat hold (lower
        # before); the subject stands on the landing floor after the jump
        chosen = after
    else:
        chosen = before
    return replace(chosen, standing_change_m=change)


def _fit_jump(
    t: np.ndarray,
    y: np.ndarray,
    valid: np.ndarray,
    peak: int,
    base: dict,
    h0: float,
    quiet: np.ndarray,
    span: float,
    window: str,
    *,
    phi: float,
    g: float,
    cfg: ClassicConfig,
) -> JumpResult:
    """Free fall, parabola and height against the standing row ``h0``."""
    base = base | {"standing_window": window, "standing_window_s": span}
    thr = h0 - cfg.freefall_frac * phi
    base.update(standing_row_px=h0, threshold_row_px=thr, standing_idx=quiet)
    ff = free_fall_indices(y, valid, peak, threshold_row_px=thr)
    if ff.size < cfg.min_points:
        return JumpResult(
            **base,
            freefall_idx=ff,
            n_points=int(ff.size),
            flag=f"only {ff.size} free-fall frames (need {cfg.min_points}); "
            "record at a higher frame rate or check the standing level",
        )
    par = fit_parabola(t[ff], y[ff])
    base.update(freefall_idx=ff, **asdict(par))  # the fit's fields, by the same names
    t_to, t_ld = _crossings(t, y, valid, ff, thr)
    ft = t_ld - t_to
    base.update(
        t_takeoff_s=t_to,
        t_landing_s=t_ld,
        flight_time_s=ft,
        height_flight_time_m=flight_time_height_m(ft, g) if math.isfinite(ft) else NAN,
    )
    if not par.a_px_per_s2 > 0:
        return JumpResult(
            **base, flag="the free-fall frames do not curve like a fall (parabola opens upward)"
        )
    k = scale_m_per_px(par.a_px_per_s2, g)
    apex = par.apex_row_px
    return JumpResult(
        **base,
        apex_row_px=apex,
        t_apex_s=par.t_apex_s,
        k_m_per_px=k,
        height_m=jump_height_m(k, h0, apex),
    )


def _crossings(
    t: np.ndarray, y: np.ndarray, valid: np.ndarray, ff: np.ndarray, thr: float
) -> tuple[float, float]:
    """Interpolated take-off and landing crossings of the threshold row."""
    idx = np.flatnonzero(valid)
    lo = int(np.searchsorted(idx, ff[0]))
    hi = int(np.searchsorted(idx, ff[-1]))
    t_to = t_ld = NAN
    if lo > 0:
        p = idx[lo - 1]
        t_to = crossing_time(t[p], y[p], t[ff[0]], y[ff[0]], thr)
    if hi < idx.size - 1:
        q = idx[hi + 1]
        t_ld = crossing_time(t[ff[-1]], y[ff[-1]], t[q], y[q], thr)
    return float(t_to), float(t_ld)
