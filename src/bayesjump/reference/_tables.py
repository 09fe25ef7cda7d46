"""Lab export files as rows of text cells: plain text, CSV (comma, tab, semicolon), xlsx.

Every reader of :mod:`bayesjump.reference` goes through :func:`read_rows`, so an
unreadable file (binary, a legacy ``.xls``, a broken workbook, an encoding that is not
text) gives one :class:`~bayesjump.errors.InputError` line naming the file, never a raw
``UnicodeDecodeError`` or a zip error.
"""

from __future__ import annotations

import atexit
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


_C3D_WORKER = r"""
import sys

import numpy as np
import ezc3d


def values(par, group, key):
    try:
        return [str(v).strip() for v in par[group][key]["value"]]
    except (KeyError, TypeError):
        return []


for line in sys.stdin:
    src, dst = line.rstrip("\n").split("\t")
    try:
        c = ezc3d.c3d(src)
        par = c["parameters"]
        an = np.asarray(c["data"]["analogs"], float)
        np.savez(
            dst,
            points=np.asarray(c["data"]["points"], float),
            point_labels=np.asarray(values(par, "POINT", "LABELS"), dtype=str),
            point_units=np.asarray(values(par, "POINT", "UNITS"), dtype=str),
            point_rate=float(c["header"]["points"]["frame_rate"]),
            analogs=an.reshape(an.shape[-2], -1) if an.size else np.zeros((0, 0)),
            analog_labels=np.asarray(values(par, "ANALOG", "LABELS"), dtype=str),
            analog_units=np.asarray(values(par, "ANALOG", "UNITS"), dtype=str),
            analog_rate=float(c["header"]["analogs"]["frame_rate"]),
        )
        print("OK", flush=True)
    except Exception as exc:
        msg = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
        print("ERR " + msg, flush=True)
"""


class _C3DWorker:
    """One child process that reads C3D files through ezc3d, restarted after a crash.

    ezc3d aborts the whole interpreter (segmentation fault) on some damaged files, so
    it never runs in ours; one long-lived child keeps a read at milliseconds.
    """

    def __init__(self):
        self.proc = None

    def _start(self):
        import subprocess
        import sys

        self.proc = subprocess.Popen(
            [sys.executable, "-c", _C3D_WORKER],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            bufsize=1,
        )

    def stop(self):
        if self.proc is not None:
            for stream in (self.proc.stdin, self.proc.stdout):
                stream.close()
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            self.proc = None

    def read(self, src: Path, dst: Path) -> str:
        """'OK', 'ERR <message>', or '' when the child crashed."""
        if self.proc is None or self.proc.poll() is not None:
            self.stop()
            self._start()
        import select

        try:
            self.proc.stdin.write(f"{src}\t{dst}\n")
            self.proc.stdin.flush()
            ready, _, _ = select.select([self.proc.stdout], [], [], C3D_TIMEOUT_S)
            answer = self.proc.stdout.readline().strip() if ready else "TIMEOUT"
        except (BrokenPipeError, OSError):
            answer = ""
        if answer in ("", "TIMEOUT"):
            self.stop()  # crashed, or stuck on the file (a damaged size field)
        return answer


C3D_TIMEOUT_S = 60.0
_WORKER = _C3DWorker()
atexit.register(_WORKER.stop)


def open_c3d(path: Path) -> dict:
    """The points and analog channels of a C3D file, read by ezc3d in a child process.

    Returns
    -------
    dict
        ``points`` (4, marker, frame), ``point_labels``, ``point_units``,
        ``point_rate``, ``analogs`` (channel, sample), ``analog_labels``,
        ``analog_units``, ``analog_rate``.

    Raises
    ------
    InputError
        ezc3d missing, not a C3D file, or one that ezc3d rejects or crashes on.
    """
    import importlib.util
    import tempfile

    import numpy as np

    if importlib.util.find_spec("ezc3d") is None:
        msg = "reading C3D needs the optional package ezc3d (pip install bayesjump[c3d])"
        raise InputError(msg, path=path)
    path = Path(path)
    try:
        with path.open("rb") as fh:
            head = fh.read(512)
    except OSError as exc:
        msg = f"cannot read the C3D file ({exc.strerror or one_line(exc)}); check the path"
        raise InputError(msg, path=path) from None
    # byte 2 of every C3D file is 0x50 (the header's format key)
    if len(head) < 512 or head[1] != 0x50:
        raise InputError("not a C3D file (no C3D header)", path=path)
    if "\t" in str(path.resolve()) or "\n" in str(path.resolve()):
        raise InputError("a C3D path may not contain tabs or line breaks", path=path)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "c3d.npz"
        answer = _WORKER.read(path.resolve(), out)
        if answer != "OK" or not out.exists():
            why = answer[4:] if answer.startswith("ERR ") else "the reader crashed on it"
            if answer == "TIMEOUT":
                why = f"the reader did not finish in {C3D_TIMEOUT_S:g} s"
            raise InputError(f"cannot read the C3D file ({why})", path=path)
        with np.load(out) as z:
            return {k: z[k] for k in z.files}
