"""Small I/O helpers shared by every layer (stdlib only).

Atomic writes, the check that an output can be written before any work starts, and the
one reader of comment-headed CSV files (``# key: value`` lines, then a header and rows;
comma- or semicolon-separated, the latter with decimal commas as European spreadsheet
exports write them).
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import re
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from bayesjump.errors import InputError


def _umask_mode() -> int:
    """The mode a plain ``open()`` would give a new file (0o666 minus the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file next to ``path`` and move it into place on success.

    A crash or an exception half-way leaves the previous file (or nothing) in place,
    never a truncated one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _umask_mode())  # mkstemp makes 0600 files; users expect 0644
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_path(path: str | Path) -> contextlib.AbstractContextManager[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    For writers that insist on a file name (NetCDF, video encoders, matplotlib).
    """

    @contextlib.contextmanager
    def _cm() -> Iterator[Path]:
        target = Path(path)
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent
        )
        os.close(fd)
        try:
            yield Path(tmp)
            os.chmod(tmp, _umask_mode())
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise

    return _cm()


VIDEO_SUFFIXES = (".mp4", ".mov", ".m4v", ".avi", ".mkv", ".webm", ".3gp", ".mts", ".mpg")
"""File name endings treated as video by every command (the one list)."""


def looks_like_video(path: str | Path) -> bool:
    """True when ``path`` has a video suffix or starts like an MP4/MOV/AVI/MKV file.

    Routes a file to the tracker instead of the CSV reader; cheap (reads 12 bytes) and
    free of OpenCV, so the CLI can decide without loading it.
    """
    p = Path(path)
    if p.suffix.lower() in VIDEO_SUFFIXES:
        return True
    try:
        with p.open("rb") as fh:
            head = fh.read(12)
    except OSError:
        return False
    return head[4:8] == b"ftyp" or head[:4] in (b"RIFF", b"\x1a\x45\xdf\xa3")


def check_writable(path: str | Path, *, folder: bool = False) -> Path:
    """Check, before any work, that ``path`` can be written; returns it as a Path.

    ``folder``: the output is a folder (created later if missing) rather than a file.
    The nearest existing ancestor must be a folder in which a file can be created; the
    check makes and removes a temporary file there and creates nothing else. Being root
    does not make a path under a regular file, or on a read-only file system, writable,
    and this check sees both.

    Raises
    ------
    InputError
        The path is (or lies under) something that is not a folder, or the folder
        cannot be written; the message names the path.
    """
    p = Path(path)
    if str(path) == "":
        raise InputError("the output path is empty; give a file or folder name")
    if p.exists():
        if folder and not p.is_dir():
            raise InputError("exists and is not a folder; give a folder for the output", path=p)
        if not folder and p.is_dir():
            raise InputError("is a folder; give a file name for the output", path=p)
    base = p if folder else p.parent
    existing = base
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(
            f"cannot be written: {existing} is a file, not a folder; choose another output",
            path=p,
        )
    try:
        fd, tmp = tempfile.mkstemp(prefix=".bayesjump-write-check.", dir=existing)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise InputError(
            f"cannot be written ({why} in {existing}); choose another output", path=p
        ) from None
    os.close(fd)
    os.unlink(tmp)
    return p


# -- comment-headed CSV ------------------------------------------------------------------
@dataclass(frozen=True)
class CommentedCSV:
    """A comment-headed CSV file split into its parts (cells kept as text).

    Attributes
    ----------
    meta
        ``# key: value`` lines before the header (other ``#`` lines are ignored).
    header
        Column names, stripped.
    rows
        ``(line, cells)`` of every non-blank data row; ``line`` is the 1-based line of
        the file where the row starts.
    header_line
        1-based line of the header.
    delimiter
        ``","`` or ``";"`` (detected from the header line).
    source
        The file, for messages.
    """

    meta: dict[str, str]
    header: list[str]
    rows: list[tuple[int, list[str]]] = field(default_factory=list)
    header_line: int = 1
    delimiter: str = ","
    source: str = "file"

    @property
    def decimal_comma(self) -> bool:
        """Semicolon-separated files (European spreadsheets) write decimal commas."""
        return self.delimiter == ";"

    def text(self, cell: str) -> str:
        """A cell as text, stripped; a decimal comma becomes a point in such files."""
        s = cell.strip()
        if self.decimal_comma and _DECIMAL_COMMA.fullmatch(s):
            s = s.replace(",", ".")
        return s

    def number(self, text: str, *, row: int, column: str) -> float:
        """A cell as a float (NaN when empty, ``nan`` or ``na``); InputError otherwise."""
        s = text.strip()
        if s == "" or s.lower() in {"nan", "na"}:
            return math.nan
        if self.decimal_comma:
            s = s.replace(",", ".")
        try:
            return float(s)
        except ValueError:
            raise InputError(
                f"column {column!r} holds {s[:40]!r}, which is not a number",
                path=self.source,
                row=row,
            ) from None


_DECIMAL_COMMA = re.compile(r"[-+]?\d*,\d+(?:[eE][-+]?\d+)?")


def _delimiter(header_line: str) -> str:
    return ";" if header_line.count(";") > header_line.count(",") else ","


def parse_commented_csv(
    text: str, *, source: str = "file", strict_fields: bool = True
) -> CommentedCSV:
    """Split the text of a comment-headed CSV into metadata, header and rows.

    Leading blank lines and ``#`` lines are the header block (``# key: value`` lines
    become ``meta``); later ``#`` lines are skipped. The delimiter is detected from the
    header line: more semicolons than commas means a semicolon-separated file with
    decimal commas (:meth:`CommentedCSV.number` reads those).

    Raises
    ------
    InputError
        No header line, a malformed CSV line, duplicate column names, or (with
        ``strict_fields``) a row whose field count differs from the header's.
    """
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
        raise InputError("is empty: expected a header line followed by data rows", path=source)
    delimiter = _delimiter(lines[first])
    body = lines[first:]
    reader = csv.reader(body, delimiter=delimiter)
    rows: list[tuple[int, list[str]]] = []
    try:
        header = [h.strip() for h in next(reader)]
        start = reader.line_num
        for rec in reader:
            lineno = first + start + 1
            start = reader.line_num
            if not rec or all(not c.strip() for c in rec) or rec[0].lstrip().startswith("#"):
                continue
            rows.append((lineno, rec))
    except csv.Error as exc:
        raise InputError(
            f"is not valid CSV ({exc})", path=source, row=first + reader.line_num
        ) from None
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise InputError(
            f"duplicate column(s) {', '.join(repr(d) for d in dup)}", path=source, row=first + 1
        )
    if strict_fields:
        for lineno, rec in rows:
            if len(rec) != len(header):
                raise InputError(
                    f"has {len(rec)} fields, the header has {len(header)}"
                    + (
                        " (a semicolon-separated file?)"
                        if delimiter == "," and ";" in "".join(rec)
                        else ""
                    ),
                    path=source,
                    row=lineno,
                )
    return CommentedCSV(meta, header, rows, first + 1, delimiter, source)


def read_text_file(path: str | Path, *, what: str) -> str:
    """The UTF-8 text of a file; InputError naming ``what`` it should be otherwise."""
    p = Path(path)
    if not p.exists():
        raise InputError("no such file; check the path", path=path)
    if p.is_dir():
        raise InputError(f"is a folder, not {what}", path=path)
    try:
        return p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"is not a text file; expected {what}", path=path) from None
    except OSError as exc:
        raise InputError(f"cannot be read ({exc.strerror or exc})", path=path) from None
