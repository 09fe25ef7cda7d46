"""Marker motion capture: OpenSim .trc, Vicon Nexus CSV, C3D (ezc3d); apex-minus-standing."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError, SegmentationError
from bayesjump.reference._tables import is_number, open_c3d, read_text, to_float
from bayesjump.reference._vicon import vicon_blocks

_TO_M = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}


@dataclass(frozen=True)
class MarkerData:
    """Marker trajectories in metres: ``markers[name]`` is an ``(n_frames, 3)`` array
    (X, Y, Z in the file's lab frame; NaN where the marker was not seen). OpenSim
    ``.trc`` files are Y-up; Vicon exports and most C3D files are Z-up
    (``meta["up_axis"]`` says which the format implies)."""

    t_s: np.ndarray
    markers: dict[str, np.ndarray]
    rate_hz: float
    source: str | None = None
    meta: dict = field(default_factory=dict)

    def marker(self, name: str) -> np.ndarray:
        """One marker's ``(n, 3)`` array (``LASI`` also finds Vicon's ``Subject:LASI``);
        the error lists the names there are."""
        if name in self.markers:
            return self.markers[name]
        hits = [k for k in self.markers if k.split(":")[-1] == name]
        if len(hits) == 1:
            return self.markers[hits[0]]
        known = ", ".join(sorted(self.markers))
        raise InputError(f"no marker {name!r}; the file has {known[:400]}", path=self.source)


def _scale(units: str, path) -> float:
    u = units.strip().lower()
    if u not in _TO_M:
        raise InputError(f"unknown marker units {units[:20]!r} (expected m, cm or mm)", path=path)
    return _TO_M[u]


def _check_times(t, path):
    if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise InputError("the marker times do not increase (or fewer than 2 frames)", path=path)


def read_markers(path: str | Path) -> MarkerData:
    """Read a marker file by its suffix: ``.trc`` (OpenSim), ``.c3d`` (through ezc3d),
    ``.csv`` / ``.txt`` (a Vicon Nexus export's ``Trajectories`` block).

    Raises
    ------
    InputError
        Unknown suffix, or the reader's own errors.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".trc":
        return read_trc(path)
    if suffix == ".c3d":
        return read_c3d(path)
    if suffix in (".csv", ".txt"):
        return read_vicon_trajectories(path)
    msg = f"unknown marker file type {suffix or '(none)'!r}; expected .trc, .c3d or a Vicon .csv"
    raise InputError(msg, path=path)


def read_trc(path: str | Path) -> MarkerData:
    """Read an OpenSim ``.trc`` marker file (tab-separated, units from its header).

    Raises
    ------
    InputError
        Not a TRC file, or a malformed one.
    """
    path = Path(path)
    lines = read_text(path, "marker").splitlines()
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise InputError("not an OpenSim .trc file (first line is not PathFileType)", path=path)
    keys = lines[1].split("\t")
    vals = lines[2].split("\t")
    meta = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=False)}
    scale = _scale(meta.get("Units", "m"), path)
    names_row = lines[3].split("\t")
    names = [n.strip() for n in names_row[2::3]]
    names = [n for n in names if n]
    if not names:
        raise InputError("no marker names on line 4", path=path, row=4)
    if len(set(names)) != len(names):
        raise InputError("a marker name appears twice on line 4", path=path, row=4)
    width = 2 + 3 * len(names)
    rows = []
    for i, ln in enumerate(lines[5:], start=6):
        if not ln.strip():
            continue
        toks = ln.split("\t")
        try:
            vals_f = [to_float(x.strip()) for x in toks[:width]]
        except ValueError:
            raise InputError("non-numeric marker value", path=path, row=i) from None
        vals_f += [np.nan] * (width - len(vals_f))
        rows.append(vals_f)
    if not rows:
        raise InputError("no marker frames", path=path)
    data = np.asarray(rows, float)
    t = data[:, 1]
    _check_times(t, path)
    markers = {n: data[:, 2 + 3 * k : 5 + 3 * k] * scale for k, n in enumerate(names)}
    rate = 1.0 / float(np.median(np.diff(t)))
    rate_txt = meta.get("DataRate", "")
    if is_number(rate_txt) and 0 < float(rate_txt) < 1e6:
        rate = float(rate_txt)
    meta["up_axis"] = "Y"
    return MarkerData(t_s=t, markers=markers, rate_hz=rate, source=str(path), meta=meta)


def read_vicon_trajectories(path: str | Path) -> MarkerData:
    """Markers of a Vicon Nexus CSV export (its ``Trajectories`` block; Z up).

    Raises
    ------
    InputError
        Not a Nexus export, no Trajectories block, or a malformed one.
    """
    path = Path(path)
    lines = read_text(path, "marker").splitlines()
    blocks = vicon_blocks(path, lines)
    if "trajectories" not in blocks:
        raise InputError("the Vicon export has no Trajectories block (no markers)", path=path)
    b = blocks["trajectories"]
    markers = {}
    k = 0
    while k < len(b.names):
        axes = [n.upper() for n in b.names[k : k + 3]]
        name = b.groups[k]
        if axes != ["X", "Y", "Z"] or not name:
            msg = f"the Trajectories block's columns {k + 3}-{k + 5} are not one marker's X, Y, Z"
            raise InputError(msg, path=path)
        if name in markers:
            raise InputError(f"marker {name!r} appears twice", path=path)
        markers[name] = b.data[:, k : k + 3] * _scale(b.units[k] or "mm", path)
        k += 3
    if not markers:
        raise InputError("the Trajectories block has no markers", path=path)
    n = b.data.shape[0]
    return MarkerData(
        t_s=np.arange(n) / b.rate_hz,
        markers=markers,
        rate_hz=b.rate_hz,
        source=str(path),
        meta={"up_axis": "Z", "format": "vicon"},
    )


def read_c3d(path: str | Path) -> MarkerData:
    """Read marker points of a C3D file through ezc3d (``pip install ezc3d``).

    Raises
    ------
    InputError
        ezc3d is not installed (it is an optional dependency) or the file is unreadable.
    """
    path = Path(path)
    c = open_c3d(path)
    pts = np.asarray(c["points"], float)[:3]  # (3, n_markers, n_frames)
    labels = [str(x) for x in c["point_labels"]]
    unit_val = [str(x) for x in c["point_units"]]
    rate = float(c["point_rate"])
    units = unit_val[0].strip().lower() if unit_val else "mm"  # C3D's default
    if pts.ndim != 3 or pts.shape[1] != len(labels) or pts.shape[2] == 0 or not labels:
        raise InputError("the C3D file holds no marker frames", path=path)
    if not (np.isfinite(rate) and 0 < rate < 1e6):
        raise InputError(f"implausible C3D point rate {rate!r}", path=path)
    if len(set(labels)) != len(labels):
        raise InputError("a marker label appears twice in the C3D file", path=path)
    scale = _TO_M.get(units, 1e-3)
    n = pts.shape[2]
    markers = {lab: pts[:, k, :].T * scale for k, lab in enumerate(labels)}
    return MarkerData(
        t_s=np.arange(n) / rate,
        markers=markers,
        rate_hz=rate,
        source=str(path),
        meta={"up_axis": "Z", "units": units},
    )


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

    prominence_frac, quiet_window_s, quiet_ptp_frac
        Paper 000's segmentation settings (shares of φ, the marker's full range in
        metres, and seconds); messages give the resulting limits in metres.

    Returns
    -------
    list of MarkerJump
        A jump without a quiet window is returned with NaN height and a flag.

    Raises
    ------
    InputError
        Arrays of different shapes, times that do not increase, bad settings.
    """
    from bayesjump.classic import amplitude_px, find_jumps, standing_level

    t = np.asarray(t_s, float)
    y = np.asarray(height_m, float)
    if t.shape != y.shape or t.ndim != 1:
        raise InputError("t_s and height_m need the same 1-D shape")
    if t.size < 3 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
        raise InputError("t_s must be at least 3 finite, increasing times")
    for name, v in (("prominence_frac", prominence_frac), ("quiet_ptp_frac", quiet_ptp_frac)):
        if not (isinstance(v, int | float) and 0 < v < 1):
            raise InputError(f"{name} must be a fraction in (0, 1), not {v!r}")
    if not (isinstance(quiet_window_s, int | float) and quiet_window_s > 0):
        raise InputError(f"quiet_window_s must be a positive number, not {quiet_window_s!r}")
    if isinstance(standing, str):
        if standing not in ("before", "after"):
            raise InputError(f"standing must be 'before', 'after' or a height, not {standing!r}")
    elif not (isinstance(standing, int | float) and np.isfinite(standing)):
        raise InputError(f"standing must be 'before', 'after' or a height, not {standing!r}")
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
            except SegmentationError:
                # the classic module words this for image rows; these are metres
                where = "" if stop is None else " (searched up to the neighbouring jump)"
                flag = (
                    f"no quiet {quiet_window_s:g} s window {standing} the jump{where}: none "
                    f"ranges less than {quiet_ptp_frac * phi:.3f} m (quiet_ptp_frac "
                    f"{quiet_ptp_frac:g} of the marker's {phi:.3f} m range); give a larger "
                    "quiet_ptp_frac, a shorter quiet_window_s or the standing height"
                )
                h0 = float("nan")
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
