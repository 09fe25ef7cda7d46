"""Jump segmentation of paper 000 (sections V-B to V-D), NumPy/SciPy only.

All functions take the full frame arrays (gaps included) and a boolean ``valid`` mask,
and return indices into those arrays, so later layers can take the same frames.
Image rows grow downward: a jump's apex is a *minimum* of ``y_px``.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

from bayesjump.errors import ConfigError, SegmentationError


def amplitude_px(y_px: np.ndarray, valid: np.ndarray) -> float:
    """φ: peak-to-peak amplitude of the whole trajectory over its valid frames."""
    yv = np.asarray(y_px, float)[np.asarray(valid, bool)]
    if yv.size == 0:
        return 0.0
    return float(np.max(yv) - np.min(yv))


def find_jumps(y_px: np.ndarray, valid: np.ndarray, *, prominence_frac: float = 0.4) -> np.ndarray:
    """Frames of the jumps' highest points (paper 000 V-B).

    A jump is a local maximum of height (minimum of ``y_px``) whose topographic
    prominence is at least ``prominence_frac * φ``; small peaks (the bounce after a
    landing) are left out.

    Returns
    -------
    numpy.ndarray
        Sorted frame indices (into the full arrays) of the detected apexes; may be empty.
    """
    valid = np.asarray(valid, bool)
    idx = np.flatnonzero(valid)
    if idx.size < 3:
        return np.zeros(0, dtype=int)
    yv = np.asarray(y_px, float)[idx]
    phi = float(np.max(yv) - np.min(yv))
    if not phi > 0:
        return np.zeros(0, dtype=int)
    limit = prominence_frac * phi
    peaks, _ = find_peaks(-yv, prominence=limit)
    return idx[_merge_tied(yv, peaks, limit)].astype(int)


def _merge_tied(yv: np.ndarray, peaks: np.ndarray, limit: float) -> np.ndarray:
    """Merge peaks that no dip of at least ``limit`` separates.

    ``scipy.signal.find_peaks`` gives *each* of two equally high maxima full prominence
    (neither is strictly higher than the other), so whole-pixel rows or tracker noise at
    an apex can split one jump into several. Two neighbouring peaks are one jump when the
    deepest point between them is less than ``limit`` below the lower of the two; the
    higher one is kept (the first of exact ties).
    """
    kept: list[int] = []
    for q in peaks:
        if kept:
            p = kept[-1]
            valley = float(np.max(yv[p : q + 1]))  # lowest point = largest row
            if valley - max(yv[p], yv[q]) < limit:
                if yv[q] < yv[p]:
                    kept[-1] = int(q)
                continue
        kept.append(int(q))
    return np.asarray(kept, dtype=int)


def quiet_window(
    t_s: np.ndarray,
    y_px: np.ndarray,
    valid: np.ndarray,
    peak: int,
    *,
    phi: float,
    window_s: float = 1.0,
    ptp_frac: float = 0.02,
    side: str = "before",
    stop: int | None = None,
) -> np.ndarray:
    """Frames of the first quiet window next to a peak (paper 000 V-C).

    Searching from the peak outwards (leftwards for ``side="before"``, rightwards for
    ``"after"``), the first window of length ``window_s`` whose peak-to-peak height is
    below ``ptp_frac * φ``. The window must lie wholly inside the recording and hold at
    least three valid frames, and it may not reach past frame ``stop`` (the
    neighbouring jump's apex), so a restless pause is never measured against the quiet
    phase of another jump.

    Raises
    ------
    SegmentationError
        No such window exists on that side.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    idx = np.flatnonzero(np.asarray(valid, bool))
    tv, yv = t[idx], y[idx]
    limit = ptp_frac * phi
    p = int(np.searchsorted(idx, peak))
    if side == "before":
        first = 0 if stop is None else int(np.searchsorted(idx, stop, side="right"))
        for e in range(p, first - 1, -1):
            t0 = tv[e] - window_s
            if t0 < tv[first]:
                break
            s = int(np.searchsorted(tv, t0, side="left"))
            if e - s + 1 >= 3 and np.ptp(yv[s : e + 1]) < limit:
                return idx[s : e + 1].copy()
    elif side == "after":
        last = tv.size - 1 if stop is None else int(np.searchsorted(idx, stop, side="left")) - 1
        for s in range(p, last + 1):
            t1 = tv[s] + window_s
            if t1 > tv[last]:
                break
            e = int(np.searchsorted(tv, t1, side="right")) - 1
            if e - s + 1 >= 3 and np.ptp(yv[s : e + 1]) < limit:
                return idx[s : e + 1].copy()
    else:
        raise ConfigError(f"side must be 'before' or 'after', got {side!r}")
    where = "" if stop is None else " (searched up to the neighbouring jump)"
    raise SegmentationError(
        f"no quiet {window_s:g} s window {side} the jump{where} (peak-to-peak below "
        f"{limit:.2f} px); the protocol needs the subject to stand still (with strong "
        "tracking noise, a larger --quiet-ptp / quiet_ptp_frac)"
    )


def _range_tables(y: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Sparse tables: ``mx[k][i] = max(y[i : i + 2**k])`` (and ``mn`` for the minimum)."""
    mx, mn = [y], [y]
    k = 1
    while 2**k <= y.size:
        h = 2 ** (k - 1)
        mx.append(np.maximum(mx[-1][:-h], mx[-1][h:]))
        mn.append(np.minimum(mn[-1][:-h], mn[-1][h:]))
        k += 1
    return mx, mn


def _range_ptp(mx, mn, s: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Peak-to-peak of ``y[s..e]`` (inclusive) for arrays of bounds, from the tables."""
    n = e - s + 1
    k = np.floor(np.log2(n)).astype(int)
    out = np.empty(s.shape)
    for lv in np.unique(k):
        m = k == lv
        a, b = s[m], e[m] - 2**lv + 1
        out[m] = np.maximum(mx[lv][a], mx[lv][b]) - np.minimum(mn[lv][a], mn[lv][b])
    return out


def still_stretch(
    t_s: np.ndarray,
    y_px: np.ndarray,
    valid: np.ndarray,
    peak: int,
    *,
    phi: float,
    min_s: float = 0.3,
    ptp_frac: float = 0.02,
    side: str = "before",
    stop: int | None = None,
) -> np.ndarray:
    """Frames of the longest still stretch on one side of a peak (adaptive V-C).

    Among the valid frames between the peak and ``stop`` (the neighbouring jump's
    apex; the recording's edge when None), the longest run of consecutive valid frames
    whose peak-to-peak height is below ``ptp_frac * φ``; it must last at least
    ``min_s`` (first to last frame) and hold at least three frames. Of equally long
    runs, the one nearest the peak.

    Notes
    -----
    For every end frame e the earliest start s(e) with a quiet range is found by a
    vectorised bisection on range maxima and minima (sparse tables): the range only
    grows as the start moves back, so s(e) is well defined. O(n log n) time and
    memory in the length of the searched stretch, not of the recording.

    Raises
    ------
    SegmentationError
        No such stretch exists on that side.
    """
    t = np.asarray(t_s, float)
    y = np.asarray(y_px, float)
    idx = np.flatnonzero(np.asarray(valid, bool))
    limit = ptp_frac * phi
    p = int(np.searchsorted(idx, peak))
    if side == "before":
        a = 0 if stop is None else int(np.searchsorted(idx, stop, side="right"))
        b = min(p, idx.size - 1)
    elif side == "after":
        a = p
        b = idx.size - 1 if stop is None else int(np.searchsorted(idx, stop, side="left")) - 1
    else:
        raise ConfigError(f"side must be 'before' or 'after', got {side!r}")
    found = None
    if b - a + 1 >= 3:
        ys, ts = y[idx[a : b + 1]], t[idx[a : b + 1]]
        mx, mn = _range_tables(ys)
        e = np.arange(ys.size)
        lo, hi = np.zeros_like(e), e.copy()
        while np.any(lo < hi):
            mid = (lo + hi) // 2
            quiet = _range_ptp(mx, mn, mid, e) < limit
            hi = np.where(quiet, mid, hi)
            lo = np.where(quiet, lo, mid + 1)
        span = ts - ts[lo]
        ok = (span >= min_s * (1 - 1e-9)) & (e - lo + 1 >= 3)
        if ok.any():
            best = np.max(span[ok])
            cand = np.flatnonzero(ok & (span >= best * (1 - 1e-12)))
            k = int(cand[-1] if side == "before" else cand[0])
            found = idx[a + lo[k] : a + k + 1]
    if found is not None:
        return found
    where = "" if stop is None else " (searched up to the neighbouring jump)"
    raise SegmentationError(
        f"no still stretch of {min_s:g} s or more {side} the jump{where} (peak-to-peak "
        f"below {limit:.2f} px)"
    )


def standing_level(
    t_s: np.ndarray,
    y_px: np.ndarray,
    valid: np.ndarray,
    peak: int,
    *,
    phi: float,
    window_s: float = 1.0,
    ptp_frac: float = 0.02,
    side: str = "before",
    stop: int | None = None,
) -> tuple[float, np.ndarray]:
    """Standing row h0 and the quiet window's frames.

    h0 is the *median* row of the window: the first quiet window next to a jump usually
    catches the slow onset of the countermovement (or the end of the landing recovery)
    at one edge, which would pull a mean off the standing level; the median ignores
    those few frames.
    """
    w = quiet_window(
        t_s,
        y_px,
        valid,
        peak,
        phi=phi,
        window_s=window_s,
        ptp_frac=ptp_frac,
        side=side,
        stop=stop,
    )
    return float(np.median(np.asarray(y_px, float)[w])), w


def free_fall_indices(
    y_px: np.ndarray, valid: np.ndarray, peak: int, *, threshold_row_px: float
) -> np.ndarray:
    """The contiguous valid frames around the apex that are higher than a row (V-D).

    "Higher" means ``y_px < threshold_row_px`` (rows grow downward). Invalid frames
    (tracking gaps) inside the flight are skipped, not treated as landing.
    """
    y = np.asarray(y_px, float)
    idx = np.flatnonzero(np.asarray(valid, bool))
    p = int(np.searchsorted(idx, peak))
    if p >= idx.size or idx[p] != peak or not y[peak] < threshold_row_px:
        return np.zeros(0, dtype=int)
    above = y[idx] < threshold_row_px
    lo = p
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = p
    while hi < idx.size - 1 and above[hi + 1]:
        hi += 1
    return idx[lo : hi + 1].copy()  # not a view: it would keep the whole index alive


def crossing_time(t0: float, y0: float, t1: float, y1: float, level: float) -> float:
    """Time at which the straight line through (t0, y0), (t1, y1) crosses ``level``."""
    if y1 == y0:
        return 0.5 * (t0 + t1)
    return t0 + (level - y0) * (t1 - t0) / (y1 - y0)
