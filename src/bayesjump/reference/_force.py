"""Force-plate vertical force: readers, body weight, flight phases, jump heights."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError, SegmentationError
from bayesjump.reference._tables import (
    EXCEL_SUFFIXES,
    guess_sep,
    is_number,
    open_c3d,
    read_text,
    read_xlsx_rows,
    split_line,
    to_float,
)
from bayesjump.reference._vicon import vicon_blocks

LOADED_N = 100.0
"""A plate reading more than this carries a person; a sustained reading below minus
this is impossible on a plate zeroed empty (it was tared with the subject on it)."""


def _bare(name: str) -> str:
    """A column name without a trailing unit: ``Fz (N)`` -> ``fz``, ``Time [s]`` -> ``time``."""
    return re.sub(r"\s*[\(\[][^\)\]]*[\)\]]\s*$", "", name.lower().strip())


def _is_vertical(name: str) -> bool:
    """OpenSim GRF vertical columns (``ground_force_1_vy``) or ``Fz``-style names
    (``Fz``, ``Fz1``, ``FP1 Fz (N)``, ``fz_left``)."""
    n = _bare(name).replace(" ", "_")
    if "force" in n and re.search(r"(^|_)v?y$", n):
        return True
    return re.fullmatch(r"f_?z\d*|fz_.*|.*_fz", n) is not None


@dataclass(frozen=True)
class ForceRecord:
    """Total vertical ground reaction force of one trial.

    ``fz_n`` sums the plates (``columns`` names what was summed); ``t_s`` starts where
    the file's time column starts (or at 0 when the file has none). ``notes`` says
    what the reader changed (e.g. a negated force).
    """

    t_s: np.ndarray
    fz_n: np.ndarray
    fs_hz: float
    columns: tuple[str, ...] = ()
    source: str | None = None
    notes: tuple[str, ...] = ()


_TIME_NAMES = ("time", "time_s", "t", "t_s", "seconds", "zeit", "temps", "tiempo")
_UNIT_CELLS = ("", "s", "ms", "n", "kn", "m", "cm", "mm", "n.mm", "nmm", "n.m", "nm", "v", "hz")
_EXPORT_BLOCKS = ("devices", "trajectories", "model outputs", "joints", "segments")


def read_force(
    path: str | Path, *, fs_hz: float | None = None, columns: list[str] | None = None
) -> ForceRecord:
    """Read vertical force from a lab export.

    Parameters
    ----------
    path
        Any of: one numeric column (Fz in newtons); several columns with a header line
        (the plates, summed, e.g. ``FP1 FP2``); an OpenSim-style ``.mot`` / CSV (header
        up to ``endheader``) whose vertical columns are found by name
        (``ground_force*_vy``, ``Fz``) and summed; a Vicon Nexus CSV export (the
        ``Devices`` block: every force plate's ``Fz``, summed, at the block's rate); an
        Excel ``.xlsx`` sheet laid out like a CSV; a C3D file (analog channels named
        ``Fz``/``Force.Fz1``, through the optional ezc3d). Text may be comma-, tab-,
        whitespace- or semicolon-separated (the latter with decimal commas).
    fs_hz
        Sampling rate. Needed when the file has no ``time`` column; when it has one, the
        rate is read from it and a different ``fs_hz`` is an error.
    columns
        Force columns to sum, overriding the name search.

    Returns
    -------
    ForceRecord
        Force positive when the plate is loaded: a file whose load reads negative (a
        plate axis pointing down, as in Vicon's Fz) is negated, and ``notes`` says so.

    Raises
    ------
    InputError
        Unreadable or malformed file, with one line that names it.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        t, fz, fs, cols = _read_c3d_force(path, columns)
        rate_from = "file"
    else:
        if suffix in EXCEL_SUFFIXES:
            rows = read_xlsx_rows(path, "force")
            dec = False
        elif suffix == ".xls":
            raise InputError("legacy Excel .xls is not read; save it as .xlsx or CSV", path=path)
        else:
            text = read_text(path, "force")
            lines = text.splitlines()
            first = next((ln for ln in lines if ln.strip()), "")
            if first.strip().strip(",;\t").strip().lower() in _EXPORT_BLOCKS:
                t, fz, fs, cols = _read_vicon_force(path, lines, columns)
                return _finish(path, t, fz, fs, cols, fs_hz, "file")
            sep, dec = guess_sep(lines)
            rows = [split_line(ln, sep) for ln in lines]
        t, fz, fs, cols = _parse_force_rows(path, rows, columns, dec)
        rate_from = "time" if t is not None else None
    return _finish(path, t, fz, fs, cols, fs_hz, rate_from)


def _finish(path, t, fz, fs, cols, fs_hz, rate_from) -> ForceRecord:
    """Common checks: rate, time, finite force, orientation."""
    if fz.size < 10:
        raise InputError(f"{fz.size} samples of force; need at least 10", path=path)
    if t is not None:
        dt = np.diff(t)
        if not np.all(np.isfinite(t)) or not np.all(dt > 0):
            raise InputError("the time column does not increase (or has gaps)", path=path)
        fs_file = 1.0 / float(np.median(dt))
        if fs_hz is not None and abs(fs_hz - fs_file) > 1e-3 * fs_file:
            msg = f"sampling rate {fs_hz:g} Hz given but the time column says {fs_file:.6g} Hz"
            raise InputError(msg, path=path)
        fs = fs_file
    elif fs is not None:
        if fs_hz is not None and abs(fs_hz - fs) > 1e-3 * fs:
            msg = f"sampling rate {fs_hz:g} Hz given but the file says {fs:.6g} Hz"
            raise InputError(msg, path=path)
        t = np.arange(fz.size) / fs
    else:
        if fs_hz is None:
            msg = "the file has no time column; give the sampling rate (fs_hz, e.g. 1000)"
            raise InputError(msg, path=path)
        if not (np.isfinite(fs_hz) and fs_hz > 0):
            raise InputError(f"sampling rate must be a positive number, not {fs_hz!r}")
        fs = float(fs_hz)
        t = np.arange(fz.size) / fs
    if not (np.isfinite(fs) and 0 < fs < 1e7):
        raise InputError(f"implausible sampling rate {fs:.6g} Hz", path=path)
    bad = ~np.isfinite(fz)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        msg = f"{int(bad.sum())} force samples are missing or not finite (first at {t[i]:.6g} s)"
        raise InputError(msg, path=path)
    if np.max(np.abs(fz)) > 1e6:
        raise InputError("force beyond 1 MN: not newtons (check the unit)", path=path)
    notes = []
    hi, lo = float(np.max(fz)), float(np.min(fz))
    if lo < -LOADED_N and hi < LOADED_N:
        fz = -fz
        notes.append("the force reads negative under load (plate axis down): negated")
    return ForceRecord(
        t_s=np.asarray(t, float),
        fz_n=np.asarray(fz, float),
        fs_hz=float(fs),
        columns=tuple(cols),
        source=str(path),
        notes=tuple(notes),
    )


def _parse_force_rows(path, rows, columns, dec):
    """Header (OpenSim ``endheader`` or a line of names) and numeric rows -> force."""
    start = 0
    for i, r in enumerate(rows[:200]):
        if [c for c in r if c] == ["endheader"] or (r and r[0].lower() == "endheader"):
            start = i + 1
            break
    body = [(i, r) for i, r in enumerate(rows[start:], start=start + 1) if any(r)]
    body = [(i, r) for i, r in body if not r[0].startswith("#")]
    # exporters write title / subject / unit lines above the column names: the names
    # are the last non-numeric line before the first all-numeric one
    first_num = next(
        (k for k, (_, r) in enumerate(body[:200]) if all(is_number(c, dec) for c in r if c)),
        None,
    )
    if first_num is None:
        raise InputError("no numeric data rows", path=path)
    header = list(body[first_num - 1][1]) if first_num > 0 else None
    if header and first_num > 1 and all(c.lower() in _UNIT_CELLS for c in header):
        header = list(body[first_num - 2][1])  # a row of units under the names
    body = body[first_num:]
    data = []
    for i, r in body:
        try:
            data.append([to_float(c, dec) for c in r])
        except ValueError:
            bad = next(c for c in r if c and not is_number(c, dec))
            msg = f"non-numeric value {bad[:30]!r}; expected numbers in every column"
            raise InputError(msg, path=path, row=i) from None
    if len(data) < 10:
        raise InputError(f"{len(data)} rows of force; need at least 10", path=path)
    width = max(len(r) for r in data)
    if width == 0:
        raise InputError("no data columns", path=path)
    data = np.array([r + [np.nan] * (width - len(r)) for r in data], float)
    if header is None:
        header = [f"col{i + 1}" for i in range(width)]
    header = [h or f"col{i + 1}" for i, h in enumerate(header[:width])]
    header += [f"col{i + 1}" for i in range(len(header), width)]
    lower = [_bare(h) for h in header]
    t_col = next((lower.index(n) for n in _TIME_NAMES if n in lower), None)
    if columns is not None:
        missing = [c for c in columns if c not in header]
        if missing or not columns:
            msg = f"no column(s) {missing}; the file has {', '.join(header)}"
            raise InputError(msg, path=path)
        use = [header.index(c) for c in columns]
    else:
        use = [i for i, h in enumerate(header) if i != t_col and _is_vertical(h)]
        if not use:
            others = [i for i in range(width) if i != t_col]
            plate = r"(force_?)?(fp|plate)_?\d+"
            plates = all(re.fullmatch(plate, lower[i].replace(" ", "_")) for i in others)
            if t_col is None or len(others) == 1 or plates:
                use = others  # FP1 FP2 (one vertical force per plate), or one column
            else:
                msg = (
                    "cannot tell which columns hold the vertical force; pass columns= "
                    f"(the file has {', '.join(header)[:300]})"
                )
                raise InputError(msg, path=path)
    if not use:
        raise InputError("no force column (only a time column)", path=path)
    sub = data[:, use]
    empty = np.isnan(sub).all(axis=1)
    if empty.any():
        i = int(np.flatnonzero(empty)[0])
        msg = f"{int(empty.sum())} rows have no force value (first: data row {i + 1})"
        raise InputError(msg, path=path)
    fz = np.nansum(sub, axis=1)
    t = data[:, t_col] if t_col is not None else None
    return t, fz, None, [header[i] for i in use]


def _read_vicon_force(path, lines, columns):
    """The Devices block of a Vicon Nexus CSV export: every plate's Fz, summed."""
    blocks = vicon_blocks(path, lines)
    if "devices" not in blocks:
        raise InputError("a Vicon export without a Devices block (no force plates)", path=path)
    b = blocks["devices"]
    if columns is not None:
        use = [k for k, c in enumerate(b.labels) if c in columns]
        if len(use) != len(columns):
            msg = f"no column(s) {columns}; the Devices block has {', '.join(b.labels)[:300]}"
            raise InputError(msg, path=path)
    else:
        use = [
            k
            for k, (grp, name) in enumerate(zip(b.groups, b.names, strict=True))
            if name.lower() == "fz" and "force" in grp.lower() and "moment" not in grp.lower()
        ]
        if not use:
            msg = "the Devices block has no force plate Fz column (expected '... - Force' / Fz)"
            raise InputError(msg, path=path)
    for k in use:
        if b.units[k] and b.units[k].lower() not in ("n", "newton", "newtons"):
            msg = f"force column {b.labels[k]!r} is in {b.units[k]!r}; expected N"
            raise InputError(msg, path=path)
    sub = b.data[:, use]
    if np.isnan(sub).all(axis=1).any():
        raise InputError("rows of the Devices block have no force value", path=path)
    return None, np.nansum(sub, axis=1), b.rate_hz, [b.labels[k] for k in use]


def _read_c3d_force(path, columns):
    """Analog force channels of a C3D file (``Fz``, ``Force.Fz1``, ...), summed."""
    c = open_c3d(path)
    labels = [str(x) for x in c["analog_labels"]]
    units = [str(x) for x in c["analog_units"]]
    an = np.asarray(c["analogs"], float)
    rate = float(c["analog_rate"])
    if an.ndim != 2 or an.shape[0] != len(labels) or an.shape[1] == 0 or not labels:
        raise InputError("the C3D file holds no analog channels", path=path)
    if columns is not None:
        use = [labels.index(cname) for cname in columns if cname in labels]
        if len(use) != len(columns) or not use:
            msg = f"no channel(s) {columns}; the C3D file has {', '.join(labels)[:300]}"
            raise InputError(msg, path=path)
    else:
        use = [k for k, lab in enumerate(labels) if _is_vertical(lab.split(".")[-1])]
        if not use:
            msg = f"no vertical force channel (Fz) among {', '.join(labels)[:300]}; pass columns="
            raise InputError(msg, path=path)
    for k in use:
        u = units[k] if k < len(units) else ""
        if u and u.lower() != "n":
            msg = f"channel {labels[k]!r} is in {u!r}, not N (calibrate it or export forces)"
            raise InputError(msg, path=path)
    return None, an[use].sum(axis=0), rate, [labels[k] for k in use]


QUIET_SD_FRAC = 0.05
"""Quiet standing: a window's force SD below this share of its mean (5 % of body
weight, about 35 N; standing on the real plates here varies by 0.7-7 N)."""

NOISE_K = 5.0
NOISE_FLOOR_N = 20.0
AGREE_M = 0.03
"""Impulse and flight-time heights further apart than this get a flag."""


def body_weight(
    fz_n: np.ndarray,
    fs_hz: float,
    *,
    window_s: float = 0.5,
    start: int = 0,
    stop: int | None = None,
    min_force_n: float = LOADED_N,
    max_sd_frac: float = QUIET_SD_FRAC,
) -> tuple[float, float, int]:
    """Body weight from the quietest on-plate window between ``start`` and ``stop``.

    Parameters
    ----------
    fz_n, fs_hz
        Vertical force (N) and its sampling rate.
    window_s
        Window length.
    start, stop
        Sample range searched.
    min_force_n
        Windows whose every sample exceeds this are on the plate.
    max_sd_frac
        The quietest window must have an SD below ``max_sd_frac`` times its mean;
        otherwise the subject never stood still there and no weight is returned.

    Returns
    -------
    weight_n, sd_n, first_sample
        Mean and SD of the force in the window with the smallest SD, and the window's
        first sample.

    Raises
    ------
    SegmentationError
        No window of standing, or the quietest one is not quiet (the message gives its SD).
    """
    f = np.asarray(fz_n, float)[start:stop]
    w = max(round(window_s * fs_hz), 3)
    if f.size < w:
        raise SegmentationError(f"less than {window_s:g} s of force to find the body weight in")
    c = np.concatenate([[0.0], np.cumsum(f)])
    c2 = np.concatenate([[0.0], np.cumsum(f * f)])
    mean = (c[w:] - c[:-w]) / w
    var = np.maximum((c2[w:] - c2[:-w]) / w - mean**2, 0.0)
    low = np.concatenate([[0], np.cumsum(f <= min_force_n)])
    ok = (low[w:] - low[:-w]) == 0  # on the plate throughout
    if not ok.any():
        msg = f"the subject never stands on the plate for {window_s:g} s here"
        raise SegmentationError(msg)
    var = np.where(ok, var, np.inf)
    i = int(np.argmin(var))
    seg = f[i : i + w]
    weight, sd = float(seg.mean()), float(seg.std(ddof=1))
    if sd > max_sd_frac * weight:
        msg = (
            f"no quiet standing: the quietest {window_s:g} s on the plate (at "
            f"{(start + i) / fs_hz:.2f} s) has a force SD of {sd:.0f} N, above "
            f"{100 * max_sd_frac:g} % of its mean {weight:.0f} N"
        )
        raise SegmentationError(msg)
    return weight, sd, start + i


def flight_threshold(
    fz_n: np.ndarray, fs_hz: float, *, min_flight_s: float = 0.1, k: float = NOISE_K
) -> tuple[float, float, float]:
    """Force threshold of flight from the noise of the unloaded plate.

    The unloaded stretches are the runs of at least ``min_flight_s`` below a fifth of
    the loaded level (the median of the force above ``LOADED_N``), their first and last
    10 % cut off (take-off and landing). Their pooled median ``m`` and robust SD
    ``s = 1.4826 MAD`` (the plain SD where quantised force makes the MAD 0) give the
    threshold ``m + max(k s, 20 N)``: a 5 SD noise peak in flight is not a contact, and
    a clean plate keeps the customary 20 N.

    Returns
    -------
    threshold_n, level_n, sd_n
        The threshold, the flight level ``m`` and the noise SD ``s`` (NaN for both when
        no unloaded stretch exists; the threshold is then 20 N).

    Raises
    ------
    SegmentationError
        The plate is never loaded, or the flight noise is so large that the threshold
        reaches half the unloaded band (take-off and landing cannot be timed).
    """
    f = np.asarray(fz_n, float)
    loaded = f[f > LOADED_N]
    if loaded.size == 0:
        msg = f"the plate never reads more than {LOADED_N:g} N: nobody stands on it"
        raise SegmentationError(msg)
    band = 0.2 * float(np.median(loaded))
    n_min = max(round(min_flight_s * fs_hz), 2)
    runs = [(a, b) for a, b in _runs(f < band) if b - a >= n_min]
    if not runs:
        return 20.0, float("nan"), float("nan")
    cores = []
    for a, b in runs:
        cut = (b - a) // 10
        cores.append(f[a + cut : b - cut])
    # unloaded runs sit at one level; a slow unweighting dip into the band does not
    meds = np.array([np.median(c) for c in cores])
    keep = meds <= meds.min() + 0.25 * band
    s = np.concatenate([c for c, kk in zip(cores, keep, strict=True) if kk])
    level = float(np.median(s))
    sd = 1.4826 * float(np.median(np.abs(s - level)))
    if sd == 0.0:
        sd = float(np.std(s))
    thr = level + max(k * sd, NOISE_FLOOR_N)
    if thr - level > 0.5 * band:
        msg = (
            f"the unloaded plate's noise (SD {sd:.0f} N around {level:.0f} N) is too large "
            f"against the body weight (about {5 * band:.0f} N) to time take-off and landing"
        )
        raise SegmentationError(msg)
    return float(thr), level, sd


def tare_offset(fz_n: np.ndarray, fs_hz: float, *, min_flight_s: float = 0.1):
    """Detect a plate zeroed with the subject standing on it.

    Such a plate reads about minus the body weight in flight. Returns ``None`` for a
    plate zeroed empty, else ``(level_n, t_first_sample, duration_s)`` of the longest
    run of at least ``min_flight_s`` below ``-LOADED_N`` (its median level).
    """
    f = np.asarray(fz_n, float)
    n_min = max(round(min_flight_s * fs_hz), 2)
    runs = [(a, b) for a, b in _runs(f < -LOADED_N) if b - a >= n_min]
    if not runs:
        return None
    a, b = max(runs, key=lambda r: r[1] - r[0])
    return float(np.median(f[a:b])), a, (b - a) / fs_hz


@dataclass(frozen=True)
class ForceJump:
    """One jump seen by the force plate.

    ``height_flight_time_m = g T^2 / 8``. ``height_impulse_m = v^2 / (2 g)`` with ``v``
    the take-off velocity from the impulse-momentum theorem (``impulse_method``:
    ``takeoff`` forward from quiet standing; ``takeoff_from_start`` from the trial's
    first sample; ``from_box`` from quiet standing on a box on the plate, through the
    fall; ``drop_height`` from the box-landing velocity ``-sqrt(2 g h)``;
    ``touchdown_velocity`` from a given velocity at first contact; ``landing``
    the landing velocity integrated backwards from quiet standing after the landing).
    ``com_takeoff_m`` is the centre of mass's rise from standing to take-off (double
    integration; NaN when not computed), so ``com_takeoff_m + height_impulse_m`` is the
    apex above standing, the quantity a sacrum marker's apex-minus-standing
    approximates. ``body_weight_sd_n`` is the force SD in the quiet window the weight
    came from (NaN when the weight was given); ``threshold_n`` the flight threshold.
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
    body_weight_sd_n: float = float("nan")
    threshold_n: float = float("nan")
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


_EDGE_MAX_S = 0.01


def _edge(t, f, i, thr, level, near, *, falling):
    """Take-off (``falling``) or landing time: where the edge reaches the flight level.

    A threshold raised above the noise (50 N for 10 N noise) would open the flight
    early and close it late, by the time the force takes to fall from the threshold to
    zero. The edge's samples between the threshold and four times its height above
    the flight level are fitted by a line and extrapolated to the level, by at most
    ``_EDGE_MAX_S`` and never past the first of two samples in a row inside the flight
    that read ``near`` the level (a force the exporter clipped to zero below 30 N
    stops there).
    """
    t_thr = _crossing(t, f, i, thr)
    if not np.isfinite(level):
        return t_thr
    hi = level + 4.0 * (thr - level)
    step = -1 if falling else 1
    j = i if falling else i + 1  # the edge sample at or above the threshold
    idx = []
    while 0 <= j < f.size and thr <= f[j] <= hi and len(idx) < 50:
        idx.append(j)
        j += step
    if 0 <= j < f.size and len(idx) < 2:
        idx.append(j)  # a steep edge: the sample beyond the band fixes the slope
    if len(idx) < 2:
        return t_thr
    slope, icpt = np.polyfit(t[idx], f[idx], 1)
    if (slope >= 0) if falling else (slope <= 0):
        return t_thr
    t_lvl = (level - icpt) / slope
    at = f <= near
    two = at[:-1] & at[1:]  # two samples in a row: one noise dip is not the level
    if falling:
        k = np.flatnonzero(two[i + 1 :])
        up = t_thr + _EDGE_MAX_S if k.size == 0 else min(t_thr + _EDGE_MAX_S, t[i + 1 + k[0]])
        lo = t_thr
    else:
        k = np.flatnonzero(two[: max(i, 0)])
        lo = t_thr - _EDGE_MAX_S if k.size == 0 else max(t_thr - _EDGE_MAX_S, t[k[-1] + 1])
        up = t_thr
    return float(min(max(t_lvl, lo), up))


def _number(name, x, *, positive=True):
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, not {x!r}") from None
    if not np.isfinite(v) or (positive and v <= 0):
        raise InputError(f"{name} must be a positive number, not {x!r}")
    return v


def analyze_force(
    rec: ForceRecord,
    *,
    g: float = 9.81,
    kind: str = "auto",
    body_weight_n: float | str | None = None,
    mass_kg: float | None = None,
    drop_height_m: float | None = None,
    v_touchdown_m_per_s: float | None = None,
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
        ``"cmj"`` / ``"sj"`` (start standing on the plate), ``"dj"`` (drop jump), or
        ``"auto"``: a trial that starts with force below the threshold is a drop jump
        from a box off the plate; one whose first flight lands more than 10 cm below
        its take-off, from a take-off velocity under 0.5 m/s (by impulse-momentum:
        ``v T - g T^2 / 2 < -0.1 m``; a step off a box standing on the plate) is a drop
        jump whose first flight is the fall.
        With ``"dj"`` and a trial that starts loaded, the first flight is the fall.
    body_weight_n
        Body weight in N, e.g. from a static trial, or ``"trial_mean"``: the mean force
        of the whole trial, which equals the body weight when the subject is at rest at
        both ends (the net impulse is then zero) — the robust choice for subjects who
        never stand still. Default: the quietest ``quiet_s`` window of standing (before
        the first jump for CMJ/SJ, after the last landing for drop jumps), which must
        be quiet (:func:`body_weight`); without one the impulse heights are flagged.
    mass_kg
        The subject's mass. Gives the body weight ``m g``; required for a plate zeroed
        with the subject standing on it (detected: the flight then reads about minus the
        body weight), whose force is corrected to ``measured + m g``.
    drop_height_m
        Drop jumps from a box off the plate: the centre of mass's fall height. The
        touchdown velocity is then ``-sqrt(2 g drop_height_m)`` and the rebound's
        take-off velocity is integrated forward from first contact. The box height is
        only an estimate of it (stepping off lowers the centre of mass by more or
        less); a disagreement with the flight time is flagged.
    v_touchdown_m_per_s
        Drop jumps from a box off the plate: the centre of mass's vertical velocity at
        first contact measured otherwise (e.g. motion capture; negative, downwards),
        instead of ``drop_height_m``.
    threshold_n
        Force below which the plate is unloaded (flight). Default: from the measured
        flight noise, ``median + max(5 robust SD, 20 N)`` of the unloaded stretches
        (:func:`flight_threshold`).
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
        is not a jump). A jump whose impulse height cannot be computed, or disagrees
        with its flight-time height by more than 3 cm, keeps its flight-time height and
        gets a ``flag``; ``meta["notes"]`` lists what was corrected (a tared plate).

    Raises
    ------
    InputError
        A bad argument, or a tared plate without ``mass_kg``.
    SegmentationError
        No flight between two contacts, or flight noise too large to time it.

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
    t, fs = rec.t_s, rec.fs_hz
    f = np.asarray(rec.fz_n, float)
    src = rec.source
    if f.size < 10 or not np.all(np.isfinite(f)) or t.shape != f.shape:
        raise InputError("the force record needs >= 10 finite samples with times", path=src)
    if not (np.isfinite(fs) and fs > 0):
        raise InputError(f"sampling rate must be positive, not {fs!r}", path=src)
    g = _number("g", g)
    dt = 1.0 / fs
    if kind not in ("auto", "cmj", "sj", "dj"):
        raise InputError(f"kind must be auto, cmj, sj or dj, not {kind!r}")
    if integrate_from not in ("quiet", "start"):
        raise InputError(f"integrate_from must be 'quiet' or 'start', not {integrate_from!r}")
    if mass_kg is not None:
        mass_kg = _number("mass_kg", mass_kg)
        if body_weight_n is not None:
            raise InputError("give the body weight or the mass, not both")
    if drop_height_m is not None:
        drop_height_m = _number("drop_height_m", drop_height_m, positive=False)
        if drop_height_m < 0:
            raise InputError(f"drop_height_m must be >= 0, not {drop_height_m!r}")
    if v_touchdown_m_per_s is not None:
        v_touchdown_m_per_s = _number("v_touchdown_m_per_s", v_touchdown_m_per_s, positive=False)
        if drop_height_m is not None:
            raise InputError("give drop_height_m or v_touchdown_m_per_s, not both")
    min_flight_s = _number("min_flight_s", min_flight_s)
    quiet_s = _number("quiet_s", quiet_s)
    notes = list(rec.notes)
    common_flag = ""

    tare = tare_offset(f, fs, min_flight_s=min_flight_s)
    if tare is not None:
        level, at, dur = tare
        implied = -level / g
        if mass_kg is None:
            msg = (
                f"the force reads {level:.0f} N for {dur:.2f} s from {t[at]:.2f} s: the plate "
                "was zeroed with the subject standing on it; give the subject's mass "
                f"(mass_kg / --mass-kg; the force is then measured + m g; the flight level "
                f"says {implied:.1f} kg)"
            )
            raise InputError(msg, path=src)
        f = f + mass_kg * g
        notes.append(
            f"plate zeroed with the subject on it: added m g = {mass_kg * g:.0f} N "
            f"(the flight level says {implied:.1f} kg)"
        )
        if abs(level + mass_kg * g) > max(0.05 * mass_kg * g, 20.0):
            common_flag = (
                f"the given mass {mass_kg:g} kg disagrees with the tare: the flight reads "
                f"{level + mass_kg * g:.0f} N after adding m g ({implied:.1f} kg would zero it)"
            )

    if threshold_n is not None:
        thr = _number("threshold_n", threshold_n, positive=False)
        noise_level = noise_sd = float("nan")
    else:
        thr, noise_level, noise_sd = flight_threshold(f, fs, min_flight_s=min_flight_s)
    starts_off = bool(np.median(f[: max(int(0.05 * fs), 3)]) < thr)
    auto = kind == "auto"
    if auto:
        kind = "dj" if starts_off else "cmj"
    runs = [(a, b) for a, b in _runs(f < thr) if (b - a) * dt >= min_flight_s]
    flights = [(a, b) for a, b in runs if a > 0 and b < f.size]
    if kind == "dj" and not starts_off and flights:
        fall, flights = flights[0], flights[1:]  # the box stands on the plate
    else:
        fall = runs[0] if kind == "dj" and runs and runs[0][0] == 0 else None
    if not flights:
        msg = (
            f"no flight phase (force below {thr:.0f} N for {min_flight_s:g} s between two "
            "contacts) found"
        )
        raise SegmentationError(msg)

    bw_sd, bw_at, bw_reason = float("nan"), -1, ""
    if isinstance(body_weight_n, str):
        if body_weight_n != "trial_mean":
            msg = f"body_weight_n must be a number or 'trial_mean', not {body_weight_n!r}"
            raise InputError(msg)
        bw = float(np.mean(f))
    elif body_weight_n is not None:
        bw = _number("body_weight_n", body_weight_n)
    elif mass_kg is not None:
        bw = mass_kg * g
    else:
        if kind == "dj" and fall is not None and fall[0] > 0:
            span, where = {"stop": fall[0]}, "on the box"
        elif kind == "dj":
            span, where = {"start": flights[-1][1]}, "after the last landing"
        else:
            span, where = {"stop": flights[0][0]}, "before the first jump"
        try:
            bw, bw_sd, bw_at = body_weight(f, fs, window_s=quiet_s, **span)
        except SegmentationError as exc:
            # flight times need no body weight; impulse heights do (flagged below)
            bw, bw_reason = float("nan"), f"{exc} ({where})"
    mass = bw / g
    w = max(round(quiet_s * fs), 3)
    # a threshold the noise raised above the floor times the edges late: they are then
    # extrapolated to the flight level (a clean plate keeps the threshold crossing)
    raised = np.isfinite(noise_level) and thr - noise_level > NOISE_FLOOR_N + 1e-9
    level0 = noise_level if raised else float("nan")
    near = level0 + max(2.0 * noise_sd, 0.25 * (thr - level0)) if raised else float("nan")
    net = (f - bw) / mass  # acceleration of the centre of mass
    if auto and kind == "cmj" and np.isfinite(bw) and len(flights) >= 2 and bw_at >= 0:
        # a step off a box on the plate: the "flight" lands far below its take-off
        a, b = flights[0]
        v1 = float(np.sum(net[bw_at:a]) * dt)
        T1 = (b - a) * dt
        if v1 < 0.5 and v1 * T1 - g * T1**2 / 2 < -0.1:
            kind, fall, flights = "dj", flights[0], flights[1:]
            notes.append(
                f"the first flight ({t[a]:.2f}-{t[b]:.2f} s) lands "
                f"{g * T1**2 / 2 - v1 * T1:.2f} m below its take-off: a fall from a box, "
                "not a jump"
            )

    out = []
    prev_end = 0
    for j, (a, b) in enumerate(flights, start=1):
        t_to = _edge(t, f, a - 1, thr, level0, near, falling=True)
        t_ld = _edge(t, f, b - 1, thr, level0, near, falling=False)
        T = t_ld - t_to
        h_ft = g * T**2 / 8
        flag, method = "", ""
        v_to = h_imp = z_to = float("nan")
        if not np.isfinite(bw):
            flag = f"impulse height not computed ({bw_reason}); give body_weight_n or mass_kg"
        elif kind in ("cmj", "sj") and integrate_from == "start":
            method = "takeoff_from_start"
            v = np.concatenate([[0.0], np.cumsum(net[:a]) * dt])
            v_to = float(v[-1])
        elif kind in ("cmj", "sj") or (kind == "dj" and j == 1 and fall and fall[0] > 0):
            method = "from_box" if kind == "dj" else "takeoff"
            stop = fall[0] if method == "from_box" else a
            try:
                _, _, q0 = body_weight(f, fs, window_s=quiet_s, start=prev_end, stop=stop)
                # integrate from the quiet window's start: the subject is at rest there
                v = np.concatenate([[0.0], np.cumsum(net[q0:a]) * dt])
                z = np.concatenate([[0.0], np.cumsum(v[:-1]) * dt])
                v_to, z_to = float(v[-1]), float(z[-1])
                if method == "takeoff" and a - q0 < w + int(0.2 * fs):
                    flag = "little quiet standing before the jump: impulse height uncertain"
            except SegmentationError as exc:
                where = "on the box" if method == "from_box" else "before the jump"
                flag = f"impulse height not computed: {exc} ({where})"
        else:
            prev = [r for r in runs if r[1] <= a]
            contact_start = prev[-1][1] if prev else None
            given = drop_height_m is not None or v_touchdown_m_per_s is not None
            if given and j == 1 and contact_start is not None:
                if drop_height_m is not None:
                    method, v0 = "drop_height", -np.sqrt(2 * g * drop_height_m)
                else:
                    method, v0 = "touchdown_velocity", v_touchdown_m_per_s
                v_to = float(v0 + np.sum(net[contact_start:a]) * dt)
            else:
                method = "landing"
                # backward from rest after the landing: v(t_land) = -int_{land}^{rest} a dt
                nxt = flights[j][0] if j < len(flights) else f.size
                try:
                    _, _, q0 = body_weight(f, fs, window_s=quiet_s, start=b, stop=nxt)
                    v_ld = -float(np.sum(net[b:q0]) * dt)
                    v_to = -v_ld  # reported with the sign of a take-off
                except SegmentationError as exc:
                    flag = (
                        f"impulse height not computed: {exc} (after the landing); for a "
                        "drop jump give drop_height_m (the centre of mass's fall height) "
                        "or v_touchdown_m_per_s"
                    )
        if np.isfinite(v_to):
            h_imp = v_to**2 / (2 * g)
            v_ft = g * T / 2
            if v_to <= 0:
                flag = flag or (
                    f"the impulse gives a downward take-off velocity ({v_to:.2f} m/s): "
                    "check the body weight, the threshold and the drop height"
                )
            elif abs(h_imp - h_ft) > AGREE_M and not flag:
                flag = (
                    f"impulse height {h_imp:.3f} m and flight-time height {h_ft:.3f} m "
                    f"differ by {100 * abs(h_imp - h_ft):.0f} cm"
                )
                if method == "drop_height":
                    h_fall = (v_ft - (v_to + np.sqrt(2 * g * drop_height_m))) ** 2 / (2 * g)
                    flag += (
                        f": the flight time implies a fall of {h_fall:.2f} m, "
                        f"not {drop_height_m:g} m"
                    )
                else:
                    flag += ": check the body weight and the threshold"
        if common_flag:
            flag = f"{common_flag}; {flag}" if flag else common_flag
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
                body_weight_sd_n=bw_sd,
                threshold_n=float(thr),
                meta={
                    "threshold_n": float(thr),
                    "flight_noise_level_n": noise_level,
                    "flight_noise_sd_n": noise_sd,
                    "body_weight_sd_n": bw_sd,
                    "body_weight_at": bw_at,
                    "notes": tuple(notes),
                },
            )
        )
        prev_end = b
    return out
