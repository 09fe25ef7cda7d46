"""What a batch runs: its items (one recording each), their options and content keys.

An item is a manifest row (:class:`~bayesjump.manifest.ManifestRow`: subject,
trial, path and the per-trial settings) whatever the input was: a manifest, or a
folder whose file names give subject and trial through a pattern. Its key is a
SHA-256 of the file's bytes, the row's settings, the batch options that change its
result and the bayesjump version: a rerun redoes an item only when that key changed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from bayesjump import __version__
from bayesjump._io import VIDEO_SUFFIXES
from bayesjump.errors import InputError
from bayesjump.manifest import ManifestRow, is_manifest, read_manifest

__all__ = [
    "DEFAULT_PATTERN",
    "BatchOptions",
    "FitOptions",
    "fit_groups",
    "fit_key",
    "item_key",
    "read_items",
    "slug",
]

DEFAULT_PATTERN = "{subject}_{trial}"
"""Folder input: a file's name without its suffix is ``SUBJECT_TRIAL``."""

TRAJECTORY_SUFFIXES = (".csv",)


@dataclass(frozen=True)
class FitOptions:
    """The model fit after the recordings (``method`` "none": no fit)."""

    method: str = "nuts"
    by: str = "study"
    model: str = "hierarchical"
    ci: float = 0.95
    seed: int = 0
    chains: int = 4
    draws: int = 1000
    target_accept: float | None = None
    body: str | None = None


@dataclass(frozen=True)
class BatchOptions:
    """Everything that shapes an item's result (hashed into its key) plus the fit.

    ``classic`` holds :class:`~bayesjump.classic.ClassicConfig` field overrides as
    ``(name, value)`` pairs (a manifest row's own settings override them in turn).
    """

    tracker: str = "aruco"
    dictionary: str = "DICT_4X4_50"
    marker_id: int | None = None
    face_model: str | None = None
    stabilise: bool = False
    protocol: str = "default"
    classic: tuple[tuple[str, object], ...] = ()
    g: float | None = None
    latitude_deg: float | None = None
    altitude_m: float | None = None
    overlay: bool = True
    fit: FitOptions = field(default_factory=FitOptions)

    def item_options(self) -> dict[str, object]:
        """The options an item's result depends on (not the fit's)."""
        d = dataclasses.asdict(self)
        d.pop("fit")
        d["classic"] = [list(p) for p in self.classic]
        return d


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _row_settings(row: ManifestRow) -> dict[str, object]:
    d = dataclasses.asdict(row)
    for k in ("subject", "trial", "path", "line"):
        d.pop(k)
    return d


def item_key(row: ManifestRow, options: BatchOptions) -> str:
    """SHA-256 of the item's file, its settings, the options and the version.

    A missing or unreadable file gets a key of its name only (the item fails, and is
    tried again on the next run).
    """
    try:
        content = _digest(row.path)
    except OSError:
        content = f"unreadable:{row.path}"
    blob = json.dumps(
        {
            "version": __version__,
            "subject": row.subject,
            "trial": row.trial,
            "content": content,
            "settings": _row_settings(row),
            "options": options.item_options(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def fit_key(item_keys: Sequence[str], options: BatchOptions) -> str:
    """SHA-256 of a fit's items (their keys, in order) and the fit options."""
    blob = json.dumps(
        {
            "version": __version__,
            "items": list(item_keys),
            "fit": dataclasses.asdict(options.fit),
            "classic": options.item_options(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def slug(*parts: str) -> str:
    """A file-system-safe folder name of subject and trial (``S1/2`` -> ``S1_2``)."""
    return "/".join(_UNSAFE.sub("_", p).strip("._") or "_" for p in parts)


def _pattern_regex(pattern: str) -> re.Pattern[str]:
    if "{subject}" not in pattern or "{trial}" not in pattern:
        raise InputError(
            f"--pattern {pattern!r} must contain {{subject}} and {{trial}}, e.g. "
            f"{DEFAULT_PATTERN!r} for files named S01_3.mp4"
        )
    out = ""
    for piece in re.split(r"(\{subject\}|\{trial\})", pattern):
        if piece == "{subject}":
            out += r"(?P<subject>[^/]+?)"
        elif piece == "{trial}":
            out += r"(?P<trial>[^/]+?)"
        else:
            out += re.escape(piece)
    try:
        return re.compile(out)
    except re.error as exc:  # {subject} twice
        raise InputError(f"--pattern {pattern!r} is not usable ({exc})") from None


def _folder_rows(
    folder: Path, pattern: str, *, exclude: Path | None
) -> tuple[list[ManifestRow], list[Path]]:
    """Rows of the videos and trajectory CSVs under ``folder`` whose names match."""
    rx = _pattern_regex(pattern)
    suffixes = {*VIDEO_SUFFIXES, *TRAJECTORY_SUFFIXES}
    rows: list[ManifestRow] = []
    unmatched: list[Path] = []
    seen: dict[tuple[str, str], Path] = {}
    ex = exclude.resolve() if exclude is not None else None
    for f in sorted(folder.rglob("*")):
        if not f.is_file() or f.suffix.lower() not in suffixes:
            continue
        rel = f.relative_to(folder)
        if any(part.startswith(".") for part in rel.parts):
            continue
        if ex is not None and f.resolve().is_relative_to(ex):
            continue
        m = rx.fullmatch(rel.with_suffix("").as_posix())
        if m is None:
            unmatched.append(rel)
            continue
        key = (m["subject"], m["trial"])
        if key in seen:
            raise InputError(
                f"subject {key[0]}, trial {key[1]} matches both {seen[key]} and {rel}; "
                "give a --pattern that tells them apart, or a manifest",
                path=folder,
            )
        seen[key] = rel
        rows.append(ManifestRow(key[0], key[1], f, line=len(rows) + 1))
    if not rows:
        raise InputError(
            f"holds no video or trajectory CSV whose name matches --pattern {pattern!r}",
            path=folder,
        )
    return rows, unmatched


def read_items(
    source: str | Path, *, pattern: str = DEFAULT_PATTERN, exclude: Path | None = None
) -> tuple[list[ManifestRow], list[Path]]:
    """The batch's rows from a manifest CSV or a folder, and the folder's unmatched files.

    A manifest's missing files are kept (each fails as an item); its other faults
    (missing columns, duplicate trials, bad settings) raise before any work.
    ``exclude``: a folder left out of a folder's search (the batch's own output).
    """
    p = Path(source)
    if p.is_dir():
        return _folder_rows(p, pattern, exclude=exclude)
    if not p.exists():
        raise InputError("no such manifest or folder; check the path", path=p)
    if not is_manifest(p):
        raise InputError(
            "is neither a folder nor a manifest CSV (columns subject, trial, path)", path=p
        )
    rows = read_manifest(p, missing="keep")
    seen: dict[str, tuple[str, str]] = {}
    for r in rows:
        s = slug(r.subject, r.trial)
        if s in seen and seen[s] != (r.subject, r.trial):
            raise InputError(
                f"subject {r.subject}, trial {r.trial} and subject {seen[s][0]}, trial "
                f"{seen[s][1]} share the output folder {s}; rename one",
                path=p,
                row=r.line,
            )
        seen[s] = (r.subject, r.trial)
    return rows, []


def fit_groups(rows: Sequence[ManifestRow], by: str) -> list[tuple[str, list[ManifestRow]]]:
    """The fits: one of the whole study, or one per subject (first-seen order)."""
    if by == "study":
        return [("study", list(rows))]
    groups: dict[str, list[ManifestRow]] = {}
    for r in rows:
        groups.setdefault(r.subject, []).append(r)
    return list(groups.items())
