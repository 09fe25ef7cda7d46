"""Paper 000's reconstruction, jitted and vmapped over thousands of one-jump windows.

The NumPy version (:func:`bayesjump.classic.analyze_trajectory`) finds jumps by
prominence in a long trajectory and loops over them. In a simulation every jump is
known, so here each row of ``y_px`` is one *window* holding exactly one jump (quiet
standing before it, the jump, the landing), all on one shared time grid, and every step
runs on the whole batch at once:

1. φ = peak-to-peak of the window; the apex frame p = the highest point (min row).
2. Standing row h0 (V-C): the first window of ``quiet_window_s`` left of p whose
   peak-to-peak is below ``quiet_ptp_frac · φ``, searched from p leftwards with the same
   frame arithmetic as :func:`bayesjump.classic.quiet_window`; h0 = its median row.
   Range maxima come from a sparse table (O(frames · log window) per jump).
3. Free fall (V-D): the contiguous frames around p with row < h0 − ``freefall_frac`` · φ.
4. Least squares parabola in centred time (V-E), k = g / 2a, apex = c − b² / 4a,
   H = k (h0 − apex) (V-F).

For a window holding one jump the result equals the NumPy version's to rounding
(tests/classic/test_batched.py checks 1e-6 m on noisy, pitched, drifting jumps).
Failures are carried as a status code, never raised inside the jitted code.

May import: numpy, jax, bayesjump._jax, bayesjump.classic.config.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump.classic.config import ClassicConfig
from bayesjump.errors import ConfigError

__all__ = ["STATUS", "BatchResult", "analyze_windows"]

#: Status codes of :class:`BatchResult` and their meaning.
STATUS = {
    0: "",
    1: "no quiet window before the jump",
    2: "too few free-fall frames",
    3: "the free-fall frames do not curve like a fall (parabola opens upward)",
    4: "apex on the window's edge or non-finite rows",
    5: "free fall longer than max_freefall_frames",
}


class BatchResult(NamedTuple):
    """Per-window results (arrays of shape ``(window,)``); NaN where not measured."""

    height_m: jax.Array
    k_m_per_px: jax.Array
    standing_row_px: jax.Array
    apex_row_px: jax.Array
    t_apex_s: jax.Array
    a_px_per_s2: jax.Array
    b_px_per_s: jax.Array
    c_px: jax.Array
    t_ref_s: jax.Array
    rmse_px: jax.Array
    n_points: jax.Array
    peak_index: jax.Array
    status: jax.Array


def _range_table(y, level: int, op):
    """``M[..., i] = op(y[..., i : i + 2**level])`` for ``i <= frames - 2**level``.

    Sparse-table doubling: ``level`` fused elementwise passes over shrinking slices
    (cheaper on XLA's CPU backend than cumulative scans).
    """
    m = y
    for j in range(level):
        step = 2**j
        m = op(m[..., :-step], m[..., step:])
    return m


def _middle_pair(win, n_e, kth: tuple[int, ...]):
    """Rows' two middle order statistics (NumPy partition via a host callback).

    ``win`` holds each window padded with +inf; ``n_e`` its true length. XLA's CPU
    sort is several times slower than ``numpy.partition`` for this.
    """

    def host(w, n):
        w = np.asarray(w)
        n = np.asarray(n)
        part = np.partition(w, kth, axis=-1)
        rows = np.arange(w.shape[0])
        return np.stack([part[rows, (n - 1) // 2], part[rows, n // 2]], axis=-1)

    out = jax.ShapeDtypeStruct((win.shape[0], 2), win.dtype)
    return jax.pure_callback(host, out, win, n_e)


def _plan(t: np.ndarray, window_s: float):
    """Window start per end frame, and which ends are allowed (NumPy, static)."""
    s = np.searchsorted(t, t - window_s, side="left")
    length = np.arange(t.size) - s + 1
    ok = (t - window_s >= t[0]) & (length >= 3)
    levels = np.zeros(t.size, dtype=int)
    levels[ok] = np.floor(np.log2(length[ok])).astype(int)
    return s, length, ok, levels


def _quiet_search(y, phi, p, idx, *, s, length, ok, levels, level_set, max_len, kth, cfg):
    """Standing row h0 of the first quiet window left of the apex, and whether found."""
    T = y.shape[-1]
    # Sliding peak-to-peak of [s_e, e] via sparse tables of the needed levels.
    ptp = jnp.full(y.shape, jnp.inf)
    for lv in level_set:
        mx = _range_table(y, lv, jnp.maximum)
        mn = _range_table(y, lv, jnp.minimum)
        last = T - 2**lv
        a = jnp.asarray(np.clip(s, 0, last))
        b = jnp.asarray(np.clip(np.arange(T) - 2**lv + 1, 0, last))
        rng = jnp.maximum(mx[..., a], mx[..., b]) - jnp.minimum(mn[..., a], mn[..., b])
        ptp = jnp.where(jnp.asarray(levels == lv), rng, ptp)
    limit = cfg.quiet_ptp_frac * phi
    quiet = jnp.asarray(ok) & (ptp < limit[:, None]) & (idx[None, :] <= p[:, None])
    has_quiet = jnp.any(quiet, axis=-1)
    e = jnp.max(jnp.where(quiet, idx[None, :], -1), axis=-1)
    e = jnp.maximum(e, 0)
    s_arr, len_arr = jnp.asarray(s), jnp.asarray(length)
    s_e, n_e = s_arr[e], len_arr[e]
    k = jnp.arange(max_len)
    gather = jnp.clip(s_e[:, None] + k[None, :], 0, T - 1)
    win = jnp.take_along_axis(y, gather, axis=-1)
    win = jnp.where(k[None, :] < n_e[:, None], win, jnp.inf)
    mid = _middle_pair(win, n_e, kth)
    h0 = 0.5 * (mid[:, 0] + mid[:, 1])
    return h0, has_quiet


def _core(t, y, h0_given, *, g, s, length, ok, levels, level_set, max_len, max_ff, kth, cfg):
    T = y.shape[-1]
    idx = jnp.arange(T)
    lowest = jnp.min(y, axis=-1)
    phi = jnp.max(y, axis=-1) - lowest
    finite = jnp.isfinite(phi)  # max/min propagate NaN and inf: such rows get status 4
    # First frame of the highest point (= jnp.argmin, whose variadic reduction is
    # several times slower on XLA's CPU backend).
    p = jnp.min(jnp.where(y == lowest[:, None], idx[None, :], T - 1), axis=-1)
    if h0_given is not None:  # the standing row is known: no search (ClassicConfig float)
        h0 = h0_given
        has_quiet = jnp.isfinite(h0_given)
    else:
        h0, has_quiet = _quiet_search(
            y,
            phi,
            p,
            idx,
            s=s,
            length=length,
            ok=ok,
            levels=levels,
            level_set=level_set,
            max_len=max_len,
            kth=kth,
            cfg=cfg,
        )
    # Free fall: the contiguous run around the apex above the threshold row, searched in
    # a slab of 2F + 1 frames centred on the apex (F = max_ff, static), so everything
    # after the apex search works on the slab, not on the whole window.
    thr = h0 - cfg.freefall_frac * phi
    F = max_ff
    W = 2 * F + 1
    j = jnp.arange(W)
    pos = p[:, None] + (j - F)[None, :]
    inside = (pos >= 0) & (pos < T)
    cols = jnp.clip(pos, 0, T - 1)
    ys = jnp.take_along_axis(y, cols, axis=-1)
    ts = t[cols]
    # Frames outside the window end the run, as the window's edge does in NumPy.
    above = inside & (ys < thr[:, None])
    left = jnp.max(jnp.where((j[None, :] < F) & ~above, j[None, :], -1), axis=-1)
    right = jnp.min(jnp.where((j[None, :] > F) & ~above, j[None, :], W), axis=-1)
    m = (j[None, :] > left[:, None]) & (j[None, :] < right[:, None]) & above[:, F : F + 1]
    fits = (left >= 0) & (right < W)  # else the run may go on beyond the slab
    mf = m.astype(float)
    n = jnp.sum(mf, axis=-1)
    nn = jnp.maximum(n, 1.0)
    t_ref = jnp.sum(mf * ts, axis=-1) / nn
    tau = ts - t_ref[:, None]
    tau2 = tau * tau
    powers = jnp.stack([mf, mf * tau, mf * tau2, mf * tau2 * tau, mf * tau2 * tau2], axis=-1)
    S = jnp.sum(powers, axis=-2)
    Sy = jnp.einsum("wfq,wf->wq", powers[..., :3], ys)
    S = [S[:, q] for q in range(5)]
    Sy = [Sy[:, q] for q in range(3)]
    enough = n >= max(cfg.min_points, 3)
    # Normal equations [[S4 S3 S2] [S3 S2 S1] [S2 S1 S0]] (a b c) = (Sy2 Sy1 Sy0),
    # solved by Cramer's rule: elementwise, far cheaper than a batched LAPACK solve,
    # and accurate in float64 because the time is centred (cond ~ 1e4).
    S0, S1, S2, S3, S4 = S
    Y0, Y1, Y2 = Sy
    m11 = S2 * S0 - S1 * S1
    m12 = S3 * S0 - S1 * S2
    m13 = S3 * S1 - S2 * S2
    det = S4 * m11 - S3 * m12 + S2 * m13
    det = jnp.where(enough & (det != 0), det, 1.0)
    a = (Y2 * m11 - S3 * (Y1 * S0 - S1 * Y0) + S2 * (Y1 * S1 - S2 * Y0)) / det
    b = (S4 * (Y1 * S0 - S1 * Y0) - Y2 * m12 + S2 * (S3 * Y0 - Y1 * S2)) / det
    c = (S4 * (S2 * Y0 - Y1 * S1) - S3 * (S3 * Y0 - Y1 * S2) + Y2 * m13) / det
    resid = (a[:, None] * tau2 + b[:, None] * tau + c[:, None]) - ys
    rmse = jnp.sqrt(jnp.sum(mf * resid * resid, axis=-1) / nn)
    kk = g / (2.0 * a)
    apex = c - b * b / (4.0 * a)
    height = kk * (h0 - apex)
    edge = (p == 0) | (p == T - 1) | ~finite
    status = jnp.select(
        [edge, ~has_quiet, ~enough, ~fits, ~(a > 0)],
        [4, 1, 2, 5, 3],
        0,
    )
    good = status == 0
    nan = jnp.nan
    fitted = good | (status == 3)
    return BatchResult(
        height_m=jnp.where(good, height, nan),
        k_m_per_px=jnp.where(good, kk, nan),
        standing_row_px=jnp.where(has_quiet & ~edge, h0, nan),
        apex_row_px=jnp.where(good, apex, nan),
        t_apex_s=jnp.where(good, t_ref - b / (2.0 * a), nan),
        a_px_per_s2=jnp.where(fitted, a, nan),
        b_px_per_s=jnp.where(fitted, b, nan),
        c_px=jnp.where(fitted, c, nan),
        t_ref_s=jnp.where(fitted, t_ref, nan),
        rmse_px=jnp.where(fitted, rmse, nan),
        n_points=jnp.where(has_quiet & ~edge, n, 0).astype(int),
        peak_index=p,
        status=status,
    )


_CACHE: dict = {}


def analyze_windows(
    t_s,
    y_px,
    *,
    g: float,
    config: ClassicConfig | None = None,
    max_freefall_frames: int | None = None,
    standing_row_px=None,
) -> BatchResult:
    """Measure one jump per window, for a whole batch at once (jitted).

    Parameters
    ----------
    t_s
        Shared frame times, shape ``(frame,)``, strictly increasing (NumPy array: the
        window arithmetic is planned on the host).
    y_px
        Rows, shape ``(window, frame)``; every frame valid (no gaps), one jump each.
    g
        Gravitational acceleration in m s⁻².
    config
        Thresholds of paper 000's protocol (``ClassicConfig.paper000(...)``: standing
        before, fixed quiet window); the paper's by default.
    max_freefall_frames
        Upper bound on each half of the free-fall run (apex to take-off, apex to
        landing), in frames; the run search and the fit then work on ``2 F + 1``
        frames around the apex instead of the whole window (faster). A run reaching
        beyond gets status 5.
        Default: the window length (always safe).
    standing_row_px
        Optional standing row per window, shape ``(window,)``: skips the quiet-window
        search (like ``ClassicConfig(standing=row)`` in the NumPy version), e.g. when
        the quiet phase is known, as in a simulation.

    Returns
    -------
    BatchResult
        ``status`` 0 = measured; see :data:`STATUS`.

    Notes
    -----
    Paper 000, V-B to V-F; see the module docstring. The compiled program is cached per
    (time grid, thresholds, batch shape).
    """
    cfg = config or ClassicConfig.paper000()
    if cfg.standing != "before" or cfg.quiet != "fixed":
        raise ConfigError(
            "analyze_windows is paper 000's protocol (standing before, fixed quiet window): "
            "pass ClassicConfig.paper000(...)"
        )
    t = np.asarray(t_s, dtype=float)
    y = jnp.asarray(y_px, dtype=float)
    if y.ndim == 1:
        y = y[None, :]
    if t.ndim != 1 or y.shape[-1] != t.size:
        raise ConfigError(
            f"t_s must be (frame,) and y_px (window, frame); got {t.shape}, {y.shape}"
        )
    max_ff = t.size if max_freefall_frames is None else min(int(max_freefall_frames), t.size)
    max_ff = max(max_ff, 3)
    given = standing_row_px is not None
    key = (t.tobytes(), cfg, float(g), max_ff, given)
    fn = _CACHE.get(key)
    if fn is None:
        s, length, ok, levels = _plan(t, cfg.quiet_window_s)
        level_set = tuple(sorted(set(levels[ok].tolist())))
        max_len = int(length[ok].max()) if ok.any() else 3
        lens = np.unique(length[ok]) if ok.any() else np.array([3])
        kth = tuple(sorted({int(v) for n_ in lens for v in ((n_ - 1) // 2, n_ // 2)}))
        tj = jnp.asarray(t)
        fn = jax.jit(
            lambda yy, h0: _core(
                tj,
                yy,
                h0 if given else None,
                g=float(g),
                s=s,
                length=length,
                ok=ok,
                levels=levels,
                level_set=level_set,
                max_len=max_len,
                max_ff=max_ff,
                kth=kth,
                cfg=cfg,
            )
        )
        if len(_CACHE) > 32:
            _CACHE.clear()
        _CACHE[key] = fn
    h0 = jnp.zeros(y.shape[0]) if not given else jnp.asarray(standing_row_px, dtype=float)
    return fn(y, h0)
