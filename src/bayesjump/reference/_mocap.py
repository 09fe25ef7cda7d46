"""Marker motion capture: OpenSim .trc (and C3D via ezc3d), apex-minus-standing heights."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError, SegmentationError

_TO_M = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}


@dataclass(frozen=True)
class MarkerData:
    """Marker trajectories in metres: ``markers[name]`` is an ``(n_frames, 3)`` array
    (X, Y, Z in the file's lab frame; NaN where the marker was not seen)."""

    t_s: np.ndarray
    markers: dict[str, np.ndarray]
    rate_hz: float
    source: str | None = None
    meta: dict = field(default_factory=dict)

    def marker(self, name: str) -> np.ndarray:
        """One marker's ``(n, 3)`` array; the error lists the names there are."""
        if name not in self.markers:
            known = ", ".join(sorted(self.markers))
            raise InputError(f"no marker {name!r}; the file has {known}", path=self.source)
        return self.markers[name]


def read_trc(path: str | Path) -> MarkerData:
    """Read an OpenSim ``.trc`` marker file (tab-separated, units from its header).

    Raises
    ------
    InputError
        Not a TRC file, or a malformed one.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except OSError as exc:
        msg = f"cannot read the marker file ({exc.strerror}); check the path"
        raise InputError(msg, path=path) from exc
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise InputError("not an OpenSim .trc file (first line is not PathFileType)", path=path)
    keys = lines[1].split("\t")
    vals = lines[2].split("\t")
    meta = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=False)}
    units = meta.get("Units", "m").lower()
    if units not in _TO_M:
        raise InputError(f"unknown marker units {units!r} (expected m, cm or mm)", path=path)
    names_row = lines[3].split("\t")
    names = [n.strip() for n in names_row[2::3]]
    names = [n for n in names if n]
    rows = []
    for i, ln in enumerate(lines[5:], start=6):
        if not ln.strip():
            continue
        toks = ln.split("\t")
        try:
            vals_f = [float(x) if x.strip() else np.nan for x in toks[: 2 + 3 * len(names)]]
        except ValueError:
            raise InputError("non-numeric marker value", path=path, row=i) from None
        vals_f += [np.nan] * (2 + 3 * len(names) - len(vals_f))
        rows.append(vals_f)
    if not rows:
        raise InputError("no marker frames", path=path)
    data = np.asarray(rows)
    t = data[:, 1]
    scale = _TO_M[units]
    markers = {n: data[:, 2 + 3 * k : 5 + 3 * k] * scale for k, n in enumerate(names)}
    rate = float(meta.get("DataRate", 0) or 0) or 1.0 / float(np.median(np.diff(t)))
    return MarkerData(t_s=t, markers=markers, rate_hz=rate, source=str(path), meta=meta)


def read_c3d(path: str | Path) -> MarkerData:
    """Read marker points of a C3D file through ezc3d (``pip install ezc3d``).

    Raises
    ------
    InputError
        ezc3d is not installed (it is an optional dependency) or the file is unreadable.
    """
    try:
        import ezc3d
    except ImportError:
        msg = "reading C3D needs the optional package ezc3d (pip install ezc3d)"
        raise InputError(msg, path=path) from None
    try:
        c = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError/IOError
        raise InputError(f"cannot read the C3D file ({exc})", path=path) from exc
    pts = np.asarray(c["data"]["points"])[:3]  # (3, n_markers, n_frames)
    labels = list(c["parameters"]["POINT"]["LABELS"]["value"])
    unit_val = list(c["parameters"]["POINT"].get("UNITS", {}).get("value", []))
    units = str(unit_val[0]).strip().lower() if unit_val else "mm"  # C3D's default
    rate = float(c["header"]["points"]["frame_rate"])
    scale = _TO_M.get(units, 1e-3)
    n = pts.shape[2]
    markers = {lab: pts[:, k, :].T * scale for k, lab in enumerate(labels)}
    return MarkerData(t_s=np.arange(n) / rate, markers=markers, rate_hz=rate, source=str(path))


@dataclass(frozen=True)
class MarkerJump:
    """A jump of a marker: apex (interpolated) minus the standing height, in metres."""

    jump: int
    t_apex_s: float
    apex_m: float
    standing_m: float
    height_m: float
    standing_source: str
    flag: str = ""
    standing_idx: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)


def _apex(t, y, i):
    """Vertex of the parabola through the three samples around a maximum."""
    if 0 < i < y.size - 1 and np.all(np.isfinite(y[i - 1 : i + 2])):
        c = np.polyfit(t[i - 1 : i + 2] - t[i], y[i - 1 : i + 2], 2)
        if c[0] < 0:
            tv = -c[1] / (2 * c[0])
            if abs(tv) <= t[i + 1] - t[i]:
                return float(t[i] + tv), float(np.polyval(c, tv))
    return float(t[i]), float(y[i])


def marker_jump_heights(
    t_s,
    height_m,
    *,
    standing: str | float = "before",
    prominence_frac: float = 0.4,
    quiet_window_s: float = 1.0,
    quiet_ptp_frac: float = 0.02,
) -> list[MarkerJump]:
    """Apex-minus-standing heights of a marker's vertical trajectory (paper 000 VI).

    Paper 000 obtained its motion-capture reference by running its own segmentation
    (sections V-B and V-C) on the sacrum marker's height: jumps are peaks of
    prominence >= ``prominence_frac * φ``; the standing height is the median of the
    first quiet window (``quiet_window_s`` long, peak-to-peak < ``quiet_ptp_frac * φ``)
    next to the peak. The same is done here, with the classic module's functions.

    Parameters
    ----------
    t_s, height_m
        Times and the marker's height (world Y, up), NaN where it was not seen.
    standing
        ``"before"`` (paper 000), ``"after"`` (drop jumps: quiet standing after the
        landing) or a number: the standing height in metres (e.g. the marker's median
        height in a static trial).

    Returns
    -------
    list of MarkerJump
        A jump without a quiet window is returned with NaN height and a flag.
    """
    from bayesjump.classic import amplitude_px, find_jumps, standing_level

    t = np.asarray(t_s, float)
    y = np.asarray(height_m, float)
    if t.shape != y.shape or t.ndim != 1:
        raise InputError("t_s and height_m need the same 1-D shape")
    valid = np.isfinite(y)
    rows = -np.where(valid, y, 0.0)  # the classic functions work in rows (down)
    phi = amplitude_px(rows, valid)
    peaks = find_jumps(rows, valid, prominence_frac=prominence_frac)
    out = []
    for j, p in enumerate(peaks, start=1):
        t_ap, apex = _apex(t, y, int(p))
        idx = np.zeros(0, int)
        flag = ""
        if isinstance(standing, str):
            if standing not in ("before", "after"):
                raise InputError(
                    f"standing must be 'before', 'after' or a height, not {standing!r}"
                )
            stop = None
            if standing == "before" and j > 1:
                stop = int(peaks[j - 2])
            if standing == "after" and j < len(peaks):
                stop = int(peaks[j])
            try:
                row0, idx = standing_level(
                    t,
                    rows,
                    valid,
                    int(p),
                    phi=phi,
                    window_s=quiet_window_s,
                    ptp_frac=quiet_ptp_frac,
                    side=standing,
                    stop=stop,
                )
                h0 = -row0
            except SegmentationError as exc:
                h0, flag = float("nan"), str(exc)
            src = standing
        else:
            h0, src = float(standing), "given"
        out.append(
            MarkerJump(
                jump=j,
                t_apex_s=t_ap,
                apex_m=apex,
                standing_m=float(h0),
                height_m=float(apex - h0),
                standing_source=src,
                flag=flag,
                standing_idx=np.asarray(idx, int),
            )
        )
    return out
