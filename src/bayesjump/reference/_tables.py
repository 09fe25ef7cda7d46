"""Lab export files as rows of text cells: plain text, CSV (comma, tab, semicolon), xlsx.

Every reader of :mod:`bayesjump.reference` goes through :func:`read_rows`, so an
unreadable file (binary, a legacy ``.xls``, a broken workbook, an encoding that is not
text) gives one :class:`~bayesjump.errors.InputError` line naming the file, never a raw
``UnicodeDecodeError`` or a zip error.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

from bayesjump.errors import InputError

EXCEL_SUFFIXES = (".xlsx", ".xlsm")
MAX_BYTES = 512 * 2**20  # a lab export beyond this is not a single trial


def one_line(exc: BaseException) -> str:
    """An exception's text cut to its first line (messages stay one line)."""
    s = str(exc).strip().splitlines()
    return (s[0] if s else type(exc).__name__)[:200]


def read_text(path: Path, what: str) -> str:
    """The file's text (UTF-8 with or without BOM, else Latin-1), or an InputError."""
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            msg = f"the {what} file is {size / 2**20:.0f} MiB; expected one trial's export"
            raise InputError(msg, path=path)
        raw = path.read_bytes()
    except OSError as exc:
        msg = f"cannot read the {what} file ({exc.strerror or one_line(exc)}); check the path"
        raise InputError(msg, path=path) from None
    if raw[:4] == b"PK\x03\x04" or raw[:8] == b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1":
        msg = (
            f"the {what} file is an Excel workbook but its name does not end in .xlsx; "
            "rename it to .xlsx, or save the sheet as CSV"
        )
        if raw[:2] != b"PK":
            msg = f"the {what} file is a legacy Excel .xls workbook; save it as .xlsx or CSV"
        raise InputError(msg, path=path)
    if b"\x00" in raw[:65536]:
        msg = (
            f"the {what} file is binary, not text (a C3D file needs the .c3d suffix; "
            "other formats: export as CSV or text)"
        )
        raise InputError(msg, path=path)
    for enc in ("utf-8-sig", "cp1252"):
        try:
            return raw.decode(enc)
        except UnicodeDecodeError:
            continue
    return raw.decode("latin-1")  # every byte sequence decodes


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v).strip()


def read_xlsx_rows(path: Path, what: str) -> list[list[str]]:
    """Cells of the first worksheet that holds data, as strings, through openpyxl."""
    try:
        import openpyxl
    except ImportError:  # pragma: no cover - openpyxl is a dependency
        msg = "reading .xlsx needs the package openpyxl (pip install openpyxl)"
        raise InputError(msg, path=path) from None
    try:
        wb = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except OSError as exc:
        msg = f"cannot read the {what} file ({exc.strerror or one_line(exc)}); check the path"
        raise InputError(msg, path=path) from None
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, IndexError, EOFError) as exc:
        msg = f"not a readable .xlsx workbook ({one_line(exc)}); save it again from Excel"
        raise InputError(msg, path=path) from None
    except Exception as exc:  # openpyxl raises many types on damaged archives
        msg = f"not a readable .xlsx workbook ({one_line(exc)}); save it again from Excel"
        raise InputError(msg, path=path) from None
    try:
        for ws in wb.worksheets:
            rows = [[_cell(v) for v in row] for row in ws.iter_rows(values_only=True)]
            rows = [r for r in rows if any(r)]
            if rows:
                return rows
    except Exception as exc:  # damaged sheet XML
        msg = f"not a readable .xlsx workbook ({one_line(exc)}); save it again from Excel"
        raise InputError(msg, path=path) from None
    finally:
        wb.close()
    raise InputError("the workbook has no data", path=path)


def split_line(line: str, sep: str | None) -> list[str]:
    """Cells of one line; ``sep=None`` splits on runs of whitespace."""
    cells = line.split(sep) if sep else line.split()
    return [c.strip().strip('"').strip() for c in cells]


def guess_sep(lines: list[str]) -> tuple[str | None, bool]:
    """Separator of a text table and whether it uses decimal commas (European CSV)."""
    sample = [ln for ln in lines[:50] if ln.strip()]
    if not sample:
        return None, False
    if any("\t" in ln for ln in sample):
        return "\t", False
    if sum(";" in ln for ln in sample) > len(sample) / 2:
        return ";", True
    if any("," in ln for ln in sample):
        return ",", False
    return None, False


def to_float(tok: str, decimal_comma: bool = False) -> float:
    """A cell as a number (empty is NaN); ValueError when it is not one."""
    if not tok:
        return math.nan
    if decimal_comma:
        tok = tok.replace(",", ".")
    return float(tok)


def is_number(tok: str, decimal_comma: bool = False) -> bool:
    try:
        to_float(tok, decimal_comma)
    except ValueError:
        return False
    return bool(tok)


def open_c3d(path: Path):
    """An ezc3d object of a C3D file, or an InputError (ezc3d missing, unreadable file)."""
    try:
        import ezc3d
    except ImportError:
        msg = "reading C3D needs the optional package ezc3d (pip install bayesjump[c3d])"
        raise InputError(msg, path=path) from None
    path = Path(path)
    try:
        with path.open("rb") as fh:
            head = fh.read(512)
    except OSError as exc:
        msg = f"cannot read the C3D file ({exc.strerror or one_line(exc)}); check the path"
        raise InputError(msg, path=path) from None
    # byte 2 of a C3D file is 0x50; without this check ezc3d may abort the interpreter
    if len(head) < 512 or head[1] != 0x50:
        raise InputError("not a C3D file (no C3D header)", path=path)
    try:
        return ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError / IOError / MemoryError
        raise InputError(f"cannot read the C3D file ({one_line(exc)})", path=path) from None
