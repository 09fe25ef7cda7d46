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

import io
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump._io import atomic_write, parse_commented_csv, read_text_file
from bayesjump.errors import InputError

__all__ = [
    "META_ALIASES",
    "META_FOCAL",
    "META_FPS",
    "META_G",
    "META_IMAGE_H",
    "META_IMAGE_W",
    "META_SOURCE",
    "META_SUBJECT",
    "META_TRACKER",
    "META_TRIAL",
    "META_VFOV",
    "OPTIONAL_COLUMNS",
    "REQUIRED_COLUMNS",
    "Trajectory",
    "canonical_meta",
    "check_timestamps",
    "format_trajectory",
    "image_size_px",
    "meta_float",
    "parse_trajectory",
    "read_trajectory",
    "write_trajectory",
]

REQUIRED_COLUMNS = ("t_s", "x_px", "y_px")
OPTIONAL_COLUMNS = ("size_px", "valid")

# -- header keys ---------------------------------------------------------------------------
# Every module that reads or writes one of these ``# key: value`` lines uses the name
# from here, so a writer and a reader cannot drift apart.
META_SOURCE = "source"
"""Where the trajectory came from (the video's path)."""
META_FPS = "fps"
"""Median frame rate (frames per second), informative."""
META_TRACKER = "tracker"
"""What produced the rows: ``aruco``, ``face``, ``truth`` (the simulator)."""
META_IMAGE_W = "image_w_px"
"""Width of the video frame in pixels (upright, after the rotation tag)."""
META_IMAGE_H = "image_h_px"
"""Height of the video frame in pixels; the model puts the principal point at its centre."""
META_FOCAL = "focal_px"
"""Focal length in pixels, if known."""
META_VFOV = "vfov_deg"
"""Vertical field of view in degrees (an alternative to ``focal_px``)."""
META_G = "g"
"""Gravity the recording was made (or simulated) with, in m/s²."""
META_SUBJECT = "subject"
META_TRIAL = "trial"

META_ALIASES = {"frame_w_px": META_IMAGE_W, "frame_h_px": META_IMAGE_H}
"""Older names still read: ``bayesjump track`` once wrote the frame size under these."""


def canonical_meta(meta: Mapping[str, object]) -> dict[str, str]:
    """Header metadata as text with old key names renamed (a current name wins)."""
    out = {str(k): str(v) for k, v in dict(meta).items()}
    for old, new in META_ALIASES.items():
        if old in out:
            value = out.pop(old)
            out.setdefault(new, value)
    return out


def meta_float(meta: Mapping[str, str], key: str) -> float | None:
    """A header entry as a finite float, or None when absent or not a finite number."""
    if key not in meta:
        return None
    try:
        v = float(str(meta[key]).strip())
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def image_size_px(meta: Mapping[str, str]) -> tuple[float, float] | None:
    """``(width, height)`` of the frame from the header (old names too), or None."""
    m = canonical_meta(meta)
    w, h = meta_float(m, META_IMAGE_W), meta_float(m, META_IMAGE_H)
    if w is None or h is None or w <= 0 or h <= 0:
        return None
    return w, h


def check_timestamps(
    t_s: np.ndarray, *, source: str = "trajectory", lines: Sequence[int] | None = None
) -> None:
    """Raise InputError unless the timestamps are finite and strictly increasing.

    ``lines`` gives each frame's line in the file, for the message; without it the
    frame index is named.
    """
    t = np.asarray(t_s, dtype=float)

    def where(i: int) -> dict:
        return {"path": source, "row": None if lines is None else int(lines[i])}

    def frame(i: int) -> str:
        return "" if lines is not None else f" of frame {i}"

    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"timestamp{frame(i)} is not a finite number", **where(i))
    if t.size > 1:
        dt = np.diff(t)
        back = np.flatnonzero(dt <= 0)
        if back.size:
            i = int(back[0]) + 1
            kind = "repeats the previous one" if dt[i - 1] == 0 else "goes backwards"
            more = f" ({back.size} such frames)" if back.size > 1 else ""
            raise InputError(
                f"timestamp{frame(i)} {t[i]:.6f} s {kind} ({t[i - 1]:.6f} s){more}; timestamps "
                "must increase strictly (drop duplicated frames or re-export the trajectory)",
                **where(i),
            )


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
        check_timestamps(t, source=where)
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
        object.__setattr__(self, "meta", canonical_meta(self.meta))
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
def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory CSV (format in the module docstring).

    Comma-separated with decimal points, or semicolon-separated with decimal commas
    (European spreadsheet exports); the header line tells which.

    Raises
    ------
    InputError
        Missing file, missing column, non-numeric value, non-increasing timestamps:
        the message names the file and line.
    """
    text = read_text_file(
        path,
        what="a trajectory CSV (for a video use `bayesjump track` or `bayesjump analyze VIDEO`)",
    )
    return parse_trajectory(text, source=str(path))


#: Files at least this long try the plain numeric reader first (numpy's C parser): the
#: per-cell path holds every cell as a Python string, 0.55 GB for an hour at 240 fps.
FAST_PARSE_MIN_CHARS = 1_000_000


def parse_trajectory(text: str, *, source: str = "trajectory") -> Trajectory:
    """Parse the CSV text of a trajectory (see :func:`read_trajectory`)."""
    if len(text) >= FAST_PARSE_MIN_CHARS:
        fast = _parse_plain_numeric(text, source)
        if fast is not None:
            return fast
    try:
        table = parse_commented_csv(text, source=source)
    except InputError as exc:
        if "is empty" in exc.reason:
            raise InputError(
                "is empty: expected a header line 't_s,x_px,y_px' followed by one row per frame",
                path=source,
            ) from None
        raise
    header = table.header
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        sep = (
            " (semicolon-separated files need a header like t_s;x_px;y_px)"
            if (table.delimiter == ";")
            else ""
        )
        raise InputError(
            f"missing column(s) {', '.join(missing)} (found: {', '.join(header) or 'none'}); "
            f"a trajectory CSV needs t_s, x_px, y_px{sep}",
            path=source,
            row=table.header_line,
        )
    idx = {h: i for i, h in enumerate(header) if h}
    cols: dict[str, list[float]] = {h: [] for h in idx}
    lines: list[int] = []
    for lineno, row in table.rows:
        lines.append(lineno)
        for h, i in idx.items():
            cell = row[i]
            if h == "valid":
                v = cell.strip()
                if v not in {"0", "1", "0.0", "1.0", "0,0", "1,0", ""}:
                    raise InputError(
                        f"column 'valid' must be 1 or 0, got {v[:40]!r}", path=source, row=lineno
                    )
                cols[h].append(0.0 if v in {"0", "0.0", "0,0"} else 1.0)
                continue
            x = table.number(cell, row=lineno, column=h)
            if h == "t_s" and math.isnan(x):
                raise InputError(
                    "column 't_s' is empty; every frame needs a value", path=source, row=lineno
                )
            cols[h].append(x)
    t = np.asarray(cols["t_s"], dtype=float)
    if t.size == 0:
        raise InputError("has a header but no frames", path=source)
    check_timestamps(t, source=source, lines=lines)
    extra = {
        h: np.asarray(v) for h, v in cols.items() if h not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS
    }
    return Trajectory(
        t_s=t,
        x_px=np.asarray(cols["x_px"]),
        y_px=np.asarray(cols["y_px"]),
        size_px=np.asarray(cols["size_px"]) if "size_px" in cols else None,
        valid=np.asarray(cols["valid"]) > 0.5 if "valid" in cols else None,
        meta=table.meta,
        extra=extra,
        source=source,
    )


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


def _parse_plain_numeric(text: str, source: str) -> Trajectory | None:
    """A comma-separated trajectory whose every cell is a number, read by numpy.

    None for anything else (semicolons, quotes, empty cells, a bad ``valid`` value,
    timestamps that do not increase): the per-cell path then reads the file and its
    message names the line.
    """
    meta: dict[str, str] = {}
    pos = 0
    while True:
        end = text.find("\n", pos)
        if end < 0:
            return None
        line = text[pos:end].rstrip("\r")
        if line.startswith("#"):
            key, sep, value = line[1:].strip().partition(":")
            if sep and key.strip():
                meta[key.strip()] = value.strip()
        elif line.strip():
            break
        pos = end + 1
    header = [h.strip() for h in line.split(",")]
    if (
        ";" in line
        or '"' in line
        or not all(header)
        or len(set(header)) != len(header)
        or any(c not in header for c in REQUIRED_COLUMNS)
    ):
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.loadtxt(
                io.StringIO(text[end + 1 :]), delimiter=",", comments="#", ndmin=2, dtype=float
            )
    except ValueError:
        return None
    if arr.shape[0] == 0 or arr.shape[1] != len(header):
        return None
    cols = {h: arr[:, i].copy() for i, h in enumerate(header)}
    del arr
    t = cols["t_s"]
    if np.isnan(t).any():
        return None
    if "valid" in cols and not np.isin(cols["valid"], (0.0, 1.0)).all():
        return None
    try:
        check_timestamps(t, source=source)
    except InputError:
        return None
    extra = {h: v for h, v in cols.items() if h not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS}
    return Trajectory(
        t_s=t,
        x_px=cols["x_px"],
        y_px=cols["y_px"],
        size_px=cols.get("size_px"),
        valid=cols["valid"] > 0.5 if "valid" in cols else None,
        meta=meta,
        extra=extra,
        source=source,
    )
