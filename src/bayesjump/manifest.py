"""Study manifests: ``subject, trial, path`` CSV plus optional per-trial settings (stdlib only).

Optional columns, each read per row (an empty cell keeps the command line's setting),
so trials recorded under different protocols pool in one fit: ``latitude``,
``altitude`` or ``g`` (gravity), ``protocol`` (``default`` / ``paper000``),
``standing`` (``auto`` / ``before`` / ``after`` / a row in pixels), ``quiet_window_s``
(a fixed quiet window in seconds, or ``adaptive``), ``tracker`` (for video paths) and
``image_w_px``, ``image_h_px`` (the frame size, where the trajectory's header lacks it).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from bayesjump._io import parse_commented_csv, read_text_file
from bayesjump.errors import BayesJumpError, InputError

__all__ = [
    "SETTING_COLUMNS",
    "BadTrial",
    "ManifestRow",
    "bad_trials_error",
    "is_manifest",
    "read_manifest",
    "read_trials",
]


@dataclass(frozen=True)
class ManifestRow:
    """One recording of a study; ``path`` is resolved against the manifest's folder."""

    subject: str
    trial: str
    path: Path
    latitude_deg: float | None = None
    altitude_m: float | None = None
    line: int = 0
    g: float | None = None
    protocol: str | None = None
    standing: str | float | None = None
    quiet_window_s: float | str | None = None
    tracker: str | None = None
    image_w_px: int | None = None
    image_h_px: int | None = None

    def classic_overrides(self) -> dict[str, object]:
        """This row's segmentation settings as ``ClassicConfig`` fields (may be empty)."""
        over: dict[str, object] = {}
        if self.standing is not None:
            over["standing"] = self.standing
        if self.quiet_window_s == "adaptive":
            over["quiet"] = "adaptive"
        elif self.quiet_window_s is not None:
            over["quiet"] = "fixed"
            over["quiet_window_s"] = self.quiet_window_s
        return over


#: The optional per-trial columns (besides latitude and altitude).
SETTING_COLUMNS = (
    "g",
    "protocol",
    "standing",
    "quiet_window_s",
    "tracker",
    "image_w_px",
    "image_h_px",
)
PROTOCOL_NAMES = ("default", "paper000")
TRACKER_NAMES = ("aruco", "face", "pose")


def _settings(r: dict[str, str], *, name: str, lineno: int, number=float) -> dict[str, object]:
    """The optional per-trial settings of one row, checked (``number`` parses a cell:
    decimal commas in semicolon-separated files)."""

    def bad(msg: str):
        return InputError(msg, path=name, row=lineno)

    out: dict[str, object] = {}
    s = r.get("g", "")
    if s:
        try:
            v = number(s)
        except (ValueError, InputError):
            raise bad(f"g {s!r} is not a number (m/s², e.g. 9.81)") from None
        if not (math.isfinite(v) and 9.7 < v < 9.9):
            raise bad(f"g {s!r} is not an Earth surface gravity (9.7-9.9 m/s²)")
        out["g"] = v
    s = r.get("protocol", "")
    if s:
        if s not in PROTOCOL_NAMES:
            raise bad(f"protocol {s!r} is unknown; use {' or '.join(PROTOCOL_NAMES)}")
        out["protocol"] = s
    s = r.get("standing", "")
    if s:
        if s in ("auto", "before", "after"):
            out["standing"] = s
        else:
            try:
                out["standing"] = number(s)
            except (ValueError, InputError):
                raise bad(
                    f"standing {s!r} must be auto, before, after or a row in pixels"
                ) from None
    s = r.get("quiet_window_s", "")
    if s:
        if s == "adaptive":
            out["quiet_window_s"] = s
        else:
            try:
                v = number(s)
            except (ValueError, InputError):
                raise bad(f"quiet_window_s {s!r} must be seconds or 'adaptive'") from None
            if not (math.isfinite(v) and v > 0):
                raise bad(f"quiet_window_s {s!r} must be positive")
            out["quiet_window_s"] = v
    s = r.get("tracker", "")
    if s:
        if s not in TRACKER_NAMES:
            raise bad(f"tracker {s!r} is unknown; use {' or '.join(TRACKER_NAMES)}")
        out["tracker"] = s
    for col in ("image_w_px", "image_h_px"):
        s = r.get(col, "")
        if s:
            try:
                v = number(s)
            except (ValueError, InputError):
                raise bad(f"{col} {s!r} is not a number of pixels") from None
            if not (v.is_integer() and v > 0):
                raise bad(f"{col} {s!r} must be a positive whole number of pixels")
            out[col] = int(v)
    if ("image_w_px" in out) != ("image_h_px" in out):
        raise bad("give both image_w_px and image_h_px, or neither")
    if "g" in out and (r.get("latitude") or r.get("altitude")):
        raise bad("give g or latitude/altitude, not both")
    return out


def is_manifest(path: str | Path) -> bool:
    """True when the file is a CSV whose header has ``subject`` and ``path`` columns."""
    p = Path(path)
    if p.suffix.lower() != ".csv" or not p.is_file():
        return False
    try:
        with p.open(encoding="utf-8-sig") as fh:
            for line in fh:
                if line.strip() and not line.startswith("#"):
                    sep = ";" if line.count(";") > line.count(",") else ","
                    cols = {c.strip() for c in line.strip().split(sep)}
                    return {"subject", "path"} <= cols
    except (OSError, UnicodeDecodeError):
        return False
    return False


def read_manifest(path: str | Path, *, missing: str = "error") -> list[ManifestRow]:
    """Read and check a manifest; every missing file is listed in one error.

    ``missing="keep"`` returns the rows of missing files too (a batch lists them as
    failed items and goes on with the rest).

    Raises
    ------
    InputError
        Missing columns, empty cells, bad latitude/altitude, duplicate (subject, trial),
        or files that do not exist (all of them named at once; not with ``missing="keep"``).
    """
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise InputError("no such manifest; check the path", path=name)
    text = read_text_file(p, what="a manifest CSV (subject, trial, path)")
    try:
        table = parse_commented_csv(text, source=name)
    except InputError as exc:
        if "is empty" not in exc.reason:
            raise
        table = None
    header = [] if table is None else table.header
    lacking = [c for c in ("subject", "trial", "path") if c not in header]
    if lacking:
        raise InputError(
            f"manifest lacks column(s) {', '.join(lacking)}; it needs subject, trial, path "
            "(optional latitude, altitude, g, protocol, standing, quiet_window_s, tracker, "
            "image_w_px, image_h_px)"
            + ("; the file is semicolon-separated" if table and table.delimiter == ";" else ""),
            path=name,
        )
    rows: list[ManifestRow] = []
    seen: set[tuple[str, str]] = set()
    absent: list[str] = []
    for lineno, cells in table.rows:
        r = {h: c.strip() for h, c in zip(header, cells, strict=True) if h}
        subj, trial, rel = r.get("subject", ""), r.get("trial", ""), r.get("path", "")
        if not subj or not trial or not rel:
            raise InputError("subject, trial and path must not be empty", path=name, row=lineno)
        if (subj, trial) in seen:
            raise InputError(
                f"subject {subj}, trial {trial} is listed twice", path=name, row=lineno
            )
        seen.add((subj, trial))
        geo = {}
        for col in ("latitude", "altitude"):
            s = r.get(col, "")
            if s:
                v = table.number(s, row=lineno, column=col)
                if not math.isfinite(v):
                    raise InputError(f"{col} is not finite", path=name, row=lineno)
                geo[col] = v
        f = Path(rel)
        if not f.is_absolute():
            f = p.parent / f
        if not f.is_file():
            absent.append(f"line {lineno}: {rel}")
        settings = _settings(
            r,
            name=name,
            lineno=lineno,
            number=lambda c, _n=lineno: table.number(c, row=_n, column="setting"),
        )
        rows.append(
            ManifestRow(
                subj, trial, f, geo.get("latitude"), geo.get("altitude"), lineno, **settings
            )
        )
    if absent and missing != "keep":
        raise InputError(
            f"{len(absent)} file(s) named in the manifest do not exist (paths are relative to "
            f"the manifest's folder): " + "; ".join(absent),
            path=name,
        )
    if not rows:
        raise InputError("manifest lists no recordings", path=name)
    return rows


@dataclass(frozen=True)
class BadTrial:
    """A recording of the manifest that could not be read, with the reason."""

    subject: str
    trial: str
    path: Path
    line: int
    reason: str

    def describe(self) -> str:
        """``subject S, trial T (manifest line N): reason`` for messages and flags."""
        return f"subject {self.subject}, trial {self.trial} (line {self.line}): {self.reason}"


def read_trials[T](
    rows: Sequence[ManifestRow], read: Callable[[Path], T]
) -> tuple[list[tuple[ManifestRow, T]], list[BadTrial]]:
    """Read every recording of a manifest; collect the unreadable ones instead of stopping.

    ``read`` turns a path into a trajectory (a CSV reader, or a tracker for videos);
    any :class:`~bayesjump.errors.BayesJumpError` it raises makes the trial a
    :class:`BadTrial` carrying the one-line message (which names the file and line).
    """
    good: list[tuple[ManifestRow, T]] = []
    bad: list[BadTrial] = []
    for r in rows:
        try:
            good.append((r, read(r.path)))
        except BayesJumpError as exc:
            bad.append(BadTrial(r.subject, r.trial, r.path, r.line, str(exc)))
    return good, bad


def bad_trials_error(manifest: str | Path, bad: Sequence[BadTrial], n_rows: int) -> InputError:
    """One error naming every unreadable trial, and the option that fits the rest."""
    listed = "; ".join(b.describe() for b in bad)
    return InputError(
        f"{len(bad)} of {n_rows} trial(s) cannot be read: {listed}. Fix or remove them, or "
        "fit the rest with --skip-bad-trials (the bad ones are then listed in jumps.csv "
        "with the reason)",
        path=manifest,
    )
