"""The tracked trajectory: data type and its CSV form (NumPy only).

CSV format (DESIGN.md §4)::

    # source: clip.mp4
    # fps: 240
    # tracker: aruco
    t_s,x_px,y_px,size_px,valid
    0.000000,540.12,1210.55,84.2,1
    0.004167,,,,0

Required columns ``t_s, x_px, y_px``; optional ``size_px`` (marker side or face-box
height, pixels) and ``valid`` (1/0). Any further numeric columns (the simulator's
``X_m, Y_m, Z_m`` ground truth, say) are kept in :attr:`Trajectory.extra`. ``y_px`` is the
image row and grows *downward*. Timestamps must increase strictly but need not be
uniform. A frame with no detection is a gap: ``valid = 0`` or an empty/NaN coordinate;
it is never an error.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump._io import atomic_write
from bayesjump.errors import InputError

REQUIRED_COLUMNS = ("t_s", "x_px", "y_px")
OPTIONAL_COLUMNS = ("size_px", "valid")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A tracked point over time.

    Attributes
    ----------
    t_s
        Frame timestamps in seconds, strictly increasing, shape (frame,).
    x_px, y_px
        Image column and row of the tracked point (row grows downward); NaN in gaps.
    size_px
        Apparent size of the tracked object (marker side, face-box height) or None.
    valid
        Boolean mask: True where the frame has a usable detection. Always False where
        ``x_px`` or ``y_px`` is NaN.
    meta
        ``# key: value`` header metadata (source, fps, tracker, camera parameters...).
    extra
        Additional numeric columns by name (e.g. simulator ground truth ``Y_m``).
    source
        Where the trajectory came from (a path), for error messages.
    """

    t_s: np.ndarray
    x_px: np.ndarray
    y_px: np.ndarray
    size_px: np.ndarray | None = None
    valid: np.ndarray | None = None
    meta: Mapping[str, str] = field(default_factory=dict)
    extra: Mapping[str, np.ndarray] = field(default_factory=dict)
    source: str | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        x = np.asarray(self.x_px, dtype=float)
        y = np.asarray(self.y_px, dtype=float)
        n = t.shape[0] if t.ndim == 1 else -1
        where = self.source or "trajectory"
        if t.ndim != 1 or x.shape != (n,) or y.shape != (n,):
            raise InputError(
                f"t_s, x_px and y_px must be 1-D arrays of one length, got shapes "
                f"{t.shape}, {x.shape}, {y.shape}",
                path=where,
            )
        size = None if self.size_px is None else np.asarray(self.size_px, dtype=float)
        if size is not None and size.shape != (n,):
            raise InputError(f"size_px has shape {size.shape}, expected ({n},)", path=where)
        valid = np.ones(n, bool) if self.valid is None else np.asarray(self.valid, dtype=bool)
        if valid.shape != (n,):
            raise InputError(f"valid has shape {valid.shape}, expected ({n},)", path=where)
        if not np.all(np.isfinite(t)):
            bad = int(np.flatnonzero(~np.isfinite(t))[0])
            raise InputError(f"timestamp of frame {bad} is not a finite number", path=where)
        if n > 1:
            dt = np.diff(t)
            if np.any(dt <= 0):
                i = int(np.flatnonzero(dt <= 0)[0]) + 1
                kind = "repeats" if dt[i - 1] == 0 else "goes backwards"
                raise InputError(
                    f"timestamp of frame {i} ({t[i]:.6f} s) {kind} after {t[i - 1]:.6f} s; "
                    "timestamps must increase strictly (re-export the trajectory, or drop the "
                    "duplicated frames)",
                    path=where,
                )
        valid = valid & np.isfinite(x) & np.isfinite(y)
        extra = {k: np.asarray(v, dtype=float) for k, v in dict(self.extra).items()}
        for k, v in extra.items():
            if v.shape != (n,):
                raise InputError(f"column {k!r} has shape {v.shape}, expected ({n},)", path=where)
        for name, arr in (("t_s", t), ("x_px", x), ("y_px", y)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        valid.setflags(write=False)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "size_px", size)
        object.__setattr__(self, "meta", {str(k): str(v) for k, v in dict(self.meta).items()})
        object.__setattr__(self, "extra", extra)

    # -- convenience -------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        """Number of frames, gaps included."""
        return int(self.t_s.shape[0])

    @property
    def n_valid(self) -> int:
        """Number of frames with a usable detection."""
        return int(np.count_nonzero(self.valid))

    @property
    def fps(self) -> float:
        """Median frame rate from the timestamps (frames per second)."""
        if self.n_frames < 2:
            return float("nan")
        return float(1.0 / np.median(np.diff(self.t_s)))

    @property
    def name(self) -> str:
        """A short label for messages."""
        return self.source or "trajectory"

    def replace(self, **changes) -> Trajectory:
        """A copy with some fields replaced."""
        fields = {
            "t_s": self.t_s,
            "x_px": self.x_px,
            "y_px": self.y_px,
            "size_px": self.size_px,
            "valid": self.valid,
            "meta": self.meta,
            "extra": self.extra,
            "source": self.source,
        }
        fields.update(changes)
        return Trajectory(**fields)


# -- CSV -------------------------------------------------------------------------------
def _parse_float(text: str, *, path: str, row: int, column: str, allow_empty: bool) -> float:
    s = text.strip()
    if s == "" or s.lower() in {"nan", "na"}:
        if allow_empty:
            return math.nan
        raise InputError(
            f"column {column!r} is empty; every frame needs a value", path=path, row=row
        )
    try:
        return float(s)
    except ValueError:
        raise InputError(
            f"column {column!r} holds {s[:40]!r}, which is not a number", path=path, row=row
        ) from None


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory CSV (format in the module docstring).

    Raises
    ------
    InputError
        Missing file, missing column, non-numeric value, non-increasing timestamps:
        the message names the file and line.
    """
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise InputError("no such file; check the path", path=name)
    if p.is_dir():
        raise InputError("is a folder, not a trajectory CSV", path=name)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(
            "is not a text file; expected a trajectory CSV (for a video use "
            "`bayesjump track` or `bayesjump analyze VIDEO`)",
            path=name,
        ) from None
    return parse_trajectory(text, source=name)


def parse_trajectory(text: str, *, source: str = "trajectory") -> Trajectory:
    """Parse the CSV text of a trajectory (see :func:`read_trajectory`)."""
    meta: dict[str, str] = {}
    lines = text.splitlines()
    first = 0
    while first < len(lines) and (lines[first].startswith("#") or not lines[first].strip()):
        line = lines[first][1:].strip() if lines[first].startswith("#") else ""
        if ":" in line:
            key, _, value = line.partition(":")
            if key.strip():
                meta[key.strip()] = value.strip()
        first += 1
    if first >= len(lines):
        raise InputError(
            "is empty: expected a header line 't_s,x_px,y_px' followed by one row per frame",
            path=source,
        )
    try:
        reader = csv.reader(io.StringIO("\n".join(lines[first:])))
        header = [h.strip() for h in next(reader)]
        rows = list(reader)
    except csv.Error as exc:
        raise InputError(f"is not valid CSV ({exc})", path=source) from None
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"missing column(s) {', '.join(missing)} (found: {', '.join(header) or 'none'}); "
            "a trajectory CSV needs t_s, x_px, y_px",
            path=source,
            row=first + 1,
        )
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise InputError(f"duplicate column(s) {', '.join(dup)}", path=source, row=first + 1)
    idx = {h: i for i, h in enumerate(header)}
    cols: dict[str, list[float]] = {h: [] for h in header if h}
    for j, row in enumerate(rows):
        lineno = first + 2 + j
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise InputError(
                f"has {len(row)} fields, the header has {len(header)}", path=source, row=lineno
            )
        for h in cols:
            cell = row[idx[h]]
            if h == "valid":
                s = cell.strip()
                if s not in {"0", "1", "0.0", "1.0", ""}:
                    raise InputError(
                        f"column 'valid' must be 1 or 0, got {s[:40]!r}", path=source, row=lineno
                    )
                cols[h].append(0.0 if s in {"0", "0.0"} else 1.0)
            else:
                cols[h].append(
                    _parse_float(cell, path=source, row=lineno, column=h, allow_empty=h != "t_s")
                )
    t = np.asarray(cols["t_s"], dtype=float)
    if t.size == 0:
        raise InputError("has a header but no frames", path=source)
    # Report timestamp problems with their line number before the generic check.
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise InputError("t_s is not a finite number", path=source, row=_line(rows, first, bad[0]))
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        kind = "repeats the previous one" if dt[i - 1] == 0 else "goes backwards"
        raise InputError(
            f"timestamp {t[i]:.6f} s {kind} ({t[i - 1]:.6f} s); timestamps must increase "
            "strictly (drop duplicated frames or re-export the trajectory)",
            path=source,
            row=_line(rows, first, i),
        )
    extra = {
        h: np.asarray(v) for h, v in cols.items() if h not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS
    }
    return Trajectory(
        t_s=t,
        x_px=np.asarray(cols["x_px"]),
        y_px=np.asarray(cols["y_px"]),
        size_px=np.asarray(cols["size_px"]) if "size_px" in cols else None,
        valid=np.asarray(cols["valid"]) > 0.5 if "valid" in cols else None,
        meta=meta,
        extra=extra,
        source=source,
    )


def _line(rows: list[list[str]], first: int, k: int) -> int:
    """File line number of the k-th non-blank data row."""
    seen = -1
    for j, row in enumerate(rows):
        if row and any(c.strip() for c in row):
            seen += 1
            if seen == k:
                return first + 2 + j
    return first + 2 + len(rows)


def _fmt(v: float) -> str:
    return "" if not math.isfinite(v) else repr(float(v))


def format_trajectory(traj: Trajectory) -> str:
    """The CSV text of a trajectory (inverse of :func:`parse_trajectory`)."""
    out = io.StringIO()
    for k, v in traj.meta.items():
        out.write(f"# {k}: {v}\n")
    header = list(REQUIRED_COLUMNS)
    columns = [traj.t_s, traj.x_px, traj.y_px]
    if traj.size_px is not None:
        header.append("size_px")
        columns.append(traj.size_px)
    header.append("valid")
    columns.append(traj.valid.astype(float))
    for k, v in traj.extra.items():
        header.append(k)
        columns.append(v)
    out.write(",".join(header) + "\n")
    for i in range(traj.n_frames):
        cells = []
        for name, col in zip(header, columns, strict=True):
            v = col[i]
            if name == "valid":
                cells.append("1" if v else "0")
            elif name in ("x_px", "y_px", "size_px") and not traj.valid[i]:
                cells.append(_fmt(v) if math.isfinite(v) else "")
            else:
                cells.append(_fmt(v))
        out.write(",".join(cells) + "\n")
    return out.getvalue()


def write_trajectory(traj: Trajectory, path: str | Path) -> Path:
    """Write a trajectory CSV atomically; returns the path."""
    p = Path(path)
    with atomic_write(p, "w", encoding="utf-8", newline="") as fh:
        fh.write(format_trajectory(traj))
    return p
