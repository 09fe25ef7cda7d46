"""Force-plate vertical force: readers, body weight, flight phases, jump heights."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError, SegmentationError


def _is_vertical(name: str) -> bool:
    """OpenSim GRF vertical columns (``ground_force_1_vy``) or ``Fz``-style names."""
    n = name.lower().strip()
    if "force" in n and re.search(r"(^|_)v?y$", n):
        return True
    return re.fullmatch(r"f_?z\d*|fz_.*|.*_fz", n) is not None


@dataclass(frozen=True)
class ForceRecord:
    """Total vertical ground reaction force of one trial.

    ``fz_n`` sums the plates (``columns`` names what was summed); ``t_s`` starts where
    the file's time column starts (or at 0 when the file has none).
    """

    t_s: np.ndarray
    fz_n: np.ndarray
    fs_hz: float
    columns: tuple[str, ...] = ()
    source: str | None = None


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def read_force(
    path: str | Path, *, fs_hz: float | None = None, columns: list[str] | None = None
) -> ForceRecord:
    """Read vertical force from plain text, CSV or an OpenSim ``.mot`` / GRF file.

    Parameters
    ----------
    path
        One numeric column (Fz in newtons); several columns with a header line (the
        plates, summed, e.g. ``FP1 FP2``); or an OpenSim-style file (header up to
        ``endheader``, then named columns, tab- or comma-separated) whose vertical
        columns are found by name (``ground_force*_vy``, ``Fz``) and summed.
    fs_hz
        Sampling rate. Needed when the file has no ``time`` column; when it has one, the
        rate is read from it and a different ``fs_hz`` is an error.
    columns
        Force columns to sum, overriding the name search.

    Returns
    -------
    ForceRecord
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        msg = f"cannot read the force file ({exc.strerror}); check the path"
        raise InputError(msg, path=path) from exc
    lines = text.splitlines()
    start = 0
    for i, line in enumerate(lines[:200]):
        if line.strip().strip(",").lower() == "endheader":
            start = i + 1
            break
    body = [ln for ln in lines[start:] if ln.strip() and not ln.lstrip().startswith("#")]
    if not body:
        raise InputError("no data rows", path=path)
    sep = "," if "," in body[0] else None

    def split(line):
        return [t.strip() for t in (line.split(sep) if sep else line.split())]

    first = split(body[0])
    header = None if all(_is_number(t) for t in first if t) else first
    rows = body[1:] if header else body
    try:
        data = np.array([[float(t) if t else np.nan for t in split(r)] for r in rows], float)
    except ValueError as exc:
        msg = f"non-numeric value in the data ({exc}); expected numbers in every column"
        raise InputError(msg, path=path) from None
    if data.ndim != 2 or data.shape[0] < 10:
        raise InputError("fewer than 10 samples of force", path=path)
    if header is None:
        header = [f"col{i + 1}" for i in range(data.shape[1])]
    if len(header) != data.shape[1]:
        header = header[: data.shape[1]] + [
            f"col{i + 1}" for i in range(len(header), data.shape[1])
        ]
    lower = [h.lower() for h in header]
    t_col = lower.index("time") if "time" in lower else None
    if columns is not None:
        missing = [c for c in columns if c not in header]
        if missing:
            msg = f"no column(s) {missing}; the file has {', '.join(header)}"
            raise InputError(msg, path=path)
        use = [header.index(c) for c in columns]
    else:
        use = [i for i, h in enumerate(header) if i != t_col and _is_vertical(h)]
        if not use:
            if t_col is None:
                use = list(range(data.shape[1]))  # FP1 FP2 or one plain column
            else:
                others = [h for i, h in enumerate(header) if i != t_col]
                if len(others) == 1:
                    use = [header.index(others[0])]
                else:
                    msg = (
                        "cannot tell which columns hold the vertical force; pass "
                        f"columns= (the file has {', '.join(header)})"
                    )
                    raise InputError(msg, path=path)
    fz = np.nansum(data[:, use], axis=1)
    if t_col is not None:
        t = data[:, t_col]
        dt = np.diff(t)
        if not np.all(dt > 0):
            raise InputError("the time column does not increase", path=path)
        fs_file = 1.0 / float(np.median(dt))
        if fs_hz is not None and abs(fs_hz - fs_file) > 1e-3 * fs_file:
            msg = f"sampling rate {fs_hz:g} Hz given but the time column says {fs_file:.6g} Hz"
            raise InputError(msg, path=path)
        fs = fs_file
    else:
        if fs_hz is None:
            msg = "the file has no time column; give the sampling rate (fs_hz, e.g. 1000)"
            raise InputError(msg, path=path)
        fs = float(fs_hz)
        t = np.arange(fz.size) / fs
    return ForceRecord(
        t_s=t, fz_n=fz, fs_hz=fs, columns=tuple(header[i] for i in use), source=str(path)
    )


def body_weight(
    fz_n: np.ndarray,
    fs_hz: float,
    *,
    window_s: float = 0.5,
    start: int = 0,
    stop: int | None = None,
    min_force_n: float = 100.0,
) -> tuple[float, float, int]:
    """Body weight from the quietest on-plate window between ``start`` and ``stop``.

    Returns
    -------
    weight_n, sd_n, first_sample
        Mean and SD of the force in the window with the smallest SD (among windows
        whose mean exceeds ``min_force_n``: the subject stands on the plate), and the
        window's first sample.
    """
    f = np.asarray(fz_n, float)[start:stop]
    w = max(round(window_s * fs_hz), 3)
    if f.size < w:
        raise SegmentationError(f"less than {window_s:g} s of force to find the body weight in")
    c = np.concatenate([[0.0], np.cumsum(f)])
    c2 = np.concatenate([[0.0], np.cumsum(f * f)])
    mean = (c[w:] - c[:-w]) / w
    var = np.maximum((c2[w:] - c2[:-w]) / w - mean**2, 0.0)
    ok = mean > min_force_n
    if not ok.any():
        msg = f"the subject never stands on the plate for {window_s:g} s here; give body_weight_n"
        raise SegmentationError(msg)
    var = np.where(ok, var, np.inf)
    i = int(np.argmin(var))
    seg = f[i : i + w]
    return float(seg.mean()), float(seg.std(ddof=1)), start + i


@dataclass(frozen=True)
class ForceJump:
    """One jump seen by the force plate.

    ``height_flight_time_m = g T^2 / 8``. ``height_impulse_m = v^2 / (2 g)`` with ``v``
    the take-off velocity from the impulse-momentum theorem (forward from quiet
    standing, or from the box-landing velocity of a drop jump with a given drop
    height) or, with ``impulse_method == "landing"``, the landing velocity integrated
    backwards from the quiet standing after the landing. ``com_takeoff_m`` is the
    centre of mass's rise from standing to take-off (double integration; NaN when not
    computed), so ``com_takeoff_m + height_impulse_m`` is the apex above standing, the
    quantity a sacrum marker's apex-minus-standing approximates.
    """

    jump: int
    kind: str
    t_takeoff_s: float
    t_landing_s: float
    flight_time_s: float
    height_flight_time_m: float
    height_impulse_m: float
    v_takeoff_m_per_s: float
    com_takeoff_m: float
    body_weight_n: float
    mass_kg: float
    impulse_method: str
    flag: str = ""
    meta: dict = field(default_factory=dict, compare=False)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of the runs of True."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def _crossing(t, f, i, thr):
    """Time between samples i and i+1 at which the force crosses ``thr``."""
    f0, f1 = f[i], f[i + 1]
    if f1 == f0:
        return 0.5 * (t[i] + t[i + 1])
    return float(t[i] + (thr - f0) * (t[i + 1] - t[i]) / (f1 - f0))


def analyze_force(
    rec: ForceRecord,
    *,
    g: float = 9.81,
    kind: str = "auto",
    body_weight_n: float | str | None = None,
    drop_height_m: float | None = None,
    threshold_n: float | None = None,
    min_flight_s: float = 0.1,
    quiet_s: float = 0.5,
    integrate_from: str = "quiet",
) -> list[ForceJump]:
    """Jumps of a force-plate trial: take-off, landing, heights by flight time and impulse.

    Parameters
    ----------
    rec
        The trial (:func:`read_force`).
    g
        Gravitational acceleration in m/s^2 (:func:`bayesjump.gravity.gravity`).
    kind
        ``"cmj"`` / ``"sj"`` (start standing on the plate), ``"dj"`` (drop jump: the
        trial starts off the plate, on a box), or ``"auto"`` (a trial that starts with
        force below the threshold is a drop jump).
    body_weight_n
        Body weight in N, e.g. from a static trial, or ``"trial_mean"``: the mean force
        of the whole trial, which equals the body weight when the subject is at rest at
        both ends (the net impulse is then zero) — the robust choice for subjects who
        never stand still. Default: the quietest ``quiet_s`` window of standing (before
        the first jump for CMJ/SJ, after the last landing for drop jumps).
    drop_height_m
        Drop jumps only: the box height; the box-landing velocity is then
        ``-sqrt(2 g drop_height_m)`` and the rebound's take-off velocity is integrated
        forward through the contact. Without it the rebound's height by impulse comes
        from the landing velocity, integrated backward from quiet standing after it.
    threshold_n
        Force below which the plate is unloaded (flight); default 5 % of body weight,
        at least 20 N (the plates here read up to 15 N in flight).
    min_flight_s
        Shorter unloaded runs are noise, not flights.
    quiet_s
        Length of the quiet-standing window for body weight and the start of integration.
    integrate_from
        CMJ/SJ: ``"quiet"`` integrates each jump from the start of the quietest window
        before it (at rest there); ``"start"`` integrates the whole trial from its first
        sample (the subject must be at rest then), carrying the velocity through
        earlier jumps.

    Returns
    -------
    list of ForceJump
        One per flight bounded by contact on both sides (a drop jump's fall from the box
        is not a jump). A jump whose impulse height cannot be computed keeps its
        flight-time height and gets a ``flag``.

    Notes
    -----
    Each sample stands for the interval ``[t_i, t_i + 1/fs)`` (left Riemann sums), so
    a force that steps to zero at take-off is integrated without a half-sample loss.
    Impulse-momentum: ``v(t) = v(t0) + (1/m) \\int_{t0}^{t} (F - W) dt`` with
    ``m = W / g``; the take-off velocity gives ``h = v^2 / (2 g)``, the rise of the centre
    of mass after take-off. Integrating again from rest gives the centre of mass's
    height at take-off relative to standing. Flight time: ``h = g T^2 / 8``.

    References
    ----------
    Linthorne NP (2001). Analysis of standing vertical jumps using a force platform.
    Am J Phys 69:1198-1204.
    """
    t, f, fs = rec.t_s, rec.fz_n, rec.fs_hz
    dt = 1.0 / fs
    if kind not in ("auto", "cmj", "sj", "dj"):
        raise InputError(f"kind must be auto, cmj, sj or dj, not {kind!r}")
    thr0 = 20.0 if threshold_n is None else threshold_n
    starts_off = bool(np.median(f[: max(int(0.05 * fs), 3)]) < thr0)
    if kind == "auto":
        kind = "dj" if starts_off else "cmj"
    unloaded = f < thr0
    runs = [(a, b) for a, b in _runs(unloaded) if (b - a) * dt >= min_flight_s]
    flights = [(a, b) for a, b in runs if a > 0 and b < f.size]
    if not flights:
        msg = "no flight phase (force below the threshold between two contacts) found"
        raise SegmentationError(msg)

    if integrate_from not in ("quiet", "start"):
        raise InputError(f"integrate_from must be 'quiet' or 'start', not {integrate_from!r}")
    if isinstance(body_weight_n, str):
        if body_weight_n != "trial_mean":
            msg = f"body_weight_n must be a number or 'trial_mean', not {body_weight_n!r}"
            raise InputError(msg)
        bw, bw_sd, bw_at = float(np.mean(f)), float("nan"), -1
    elif body_weight_n is not None:
        bw, bw_sd, bw_at = float(body_weight_n), float("nan"), -1
    else:
        try:
            if kind == "dj":
                bw, bw_sd, bw_at = body_weight(f, fs, window_s=quiet_s, start=flights[-1][1])
            else:
                bw, bw_sd, bw_at = body_weight(f, fs, window_s=quiet_s, stop=flights[0][0])
        except SegmentationError:
            # flight times need no body weight; impulse heights do (flagged below)
            bw, bw_sd, bw_at = float("nan"), float("nan"), -1
    if threshold_n is not None:
        thr = threshold_n
    else:
        thr = max(20.0, 0.05 * bw) if np.isfinite(bw) else 20.0
    if thr != thr0:
        unloaded = f < thr
        runs = [(a, b) for a, b in _runs(unloaded) if (b - a) * dt >= min_flight_s]
        flights = [(a, b) for a, b in runs if a > 0 and b < f.size]
    mass = bw / g
    w = max(round(quiet_s * fs), 3)

    out = []
    prev_end = 0
    for j, (a, b) in enumerate(flights, start=1):
        t_to = _crossing(t, f, a - 1, thr)
        t_ld = _crossing(t, f, b - 1, thr)
        T = t_ld - t_to
        h_ft = g * T**2 / 8
        flag, method = "", ""
        v_to = h_imp = z_to = float("nan")
        net = (f - bw) / mass  # acceleration of the centre of mass
        if not np.isfinite(bw):
            flag = "no quiet standing to take the body weight from: give body_weight_n"
        elif kind in ("cmj", "sj") and integrate_from == "start":
            method = "takeoff_from_start"
            acc = net[:a]
            v = np.concatenate([[0.0], np.cumsum(acc) * dt])
            v_to = float(v[-1])
        elif kind in ("cmj", "sj"):
            method = "takeoff"
            try:
                _, _, q0 = body_weight(f, fs, window_s=quiet_s, start=prev_end, stop=a)
                # integrate from the quiet window's start: the subject is at rest there
                acc = net[q0:a]
                v = np.concatenate([[0.0], np.cumsum(acc) * dt])
                z = np.concatenate([[0.0], np.cumsum(v[:-1]) * dt])
                v_to, z_to = float(v[-1]), float(z[-1])
                if a - q0 < w + int(0.2 * fs):
                    flag = "little quiet standing before the jump: impulse height uncertain"
            except SegmentationError:
                flag = "no quiet standing before the jump: impulse height not computed"
        else:
            contact_start = runs[runs.index((a, b)) - 1][1] if runs.index((a, b)) > 0 else None
            if drop_height_m is not None and contact_start is not None:
                method = "drop_height"
                v0 = -np.sqrt(2 * g * drop_height_m)
                acc = net[contact_start:a]
                v = v0 + np.concatenate([[0.0], np.cumsum(acc) * dt])
                v_to = float(v[-1])
            else:
                method = "landing"
                # backward from rest after the landing: v(t_land) = -int_{land}^{rest} a dt
                nxt = flights[j][0] if j < len(flights) else f.size
                try:
                    _, _, q0 = body_weight(f, fs, window_s=quiet_s, start=b, stop=nxt)
                    acc = net[b:q0]
                    v_ld = -float(np.sum(acc) * dt)
                    v_to = -v_ld  # reported with the sign of a take-off
                except SegmentationError:
                    flag = "no quiet standing after the landing: impulse height not computed"
        if np.isfinite(v_to):
            if v_to <= 0:
                flag = flag or "take-off velocity not upward: check body weight and threshold"
            h_imp = v_to**2 / (2 * g)
        out.append(
            ForceJump(
                jump=j,
                kind=kind,
                t_takeoff_s=float(t_to),
                t_landing_s=float(t_ld),
                flight_time_s=float(T),
                height_flight_time_m=float(h_ft),
                height_impulse_m=float(h_imp),
                v_takeoff_m_per_s=float(v_to),
                com_takeoff_m=float(z_to),
                body_weight_n=bw,
                mass_kg=mass,
                impulse_method=method,
                flag=flag,
                meta={"threshold_n": thr, "body_weight_sd_n": bw_sd, "body_weight_at": bw_at},
            )
        )
        prev_end = b
    return out
