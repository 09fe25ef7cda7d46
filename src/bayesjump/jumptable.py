"""The jump table: one row per detected jump, as CSV (DESIGN.md §4). NumPy/stdlib only.

Core columns, in order: ``jump, t_takeoff_s, t_apex_s, t_landing_s, height_m,
k_m_per_px, rmse_px, n_points, flight_time_s, height_flight_time_m, flag``. Producers
may add columns (``subject, trial`` first when present; Bayesian runs add
``height_mean_m, height_sd_m, height_lo_m, height_hi_m`` and outlier scores); readers
keep every column.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from bayesjump._io import atomic_write, parse_commented_csv, read_text_file
from bayesjump.errors import InputError

__all__ = [
    "JUMP_COLUMNS",
    "LEADING_COLUMNS",
    "column_order",
    "format_jump_table",
    "read_jump_table",
    "seen_columns",
    "write_jump_table",
]

JUMP_COLUMNS = (
    "jump",
    "t_takeoff_s",
    "t_apex_s",
    "t_landing_s",
    "height_m",
    "k_m_per_px",
    "rmse_px",
    "n_points",
    "flight_time_s",
    "height_flight_time_m",
    "flag",
)
"""The columns every jump table has, in this order."""

LEADING_COLUMNS = ("subject", "trial")


def _cell(v: object) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.10g}"
    try:  # numpy scalars
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(v)
    if f.is_integer() and "int" in type(v).__name__:
        return str(int(f))
    return "" if not math.isfinite(f) else f"{f:.10g}"


def seen_columns(rows: Sequence[Mapping[str, object]]) -> list[str]:
    """The rows' own columns in first-seen order (tables other than the jump table)."""
    seen: list[str] = []
    for r in rows:
        for k in r:
            if k not in seen:
                seen.append(k)
    return seen


def column_order(rows: Sequence[Mapping[str, object]]) -> list[str]:
    """Leading ids, the core columns, then any extra columns in first-seen order."""
    seen = seen_columns(rows)
    lead = [c for c in LEADING_COLUMNS if c in seen]
    extra = [c for c in seen if c not in JUMP_COLUMNS and c not in LEADING_COLUMNS]
    return lead + list(JUMP_COLUMNS) + extra


def format_jump_table(
    rows: Sequence[Mapping[str, object]], columns: Iterable[str] | None = None
) -> str:
    """CSV text of a jump table."""
    cols = list(columns) if columns is not None else column_order(rows)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return out.getvalue()


def write_jump_table(
    rows: Sequence[Mapping[str, object]], path: str | Path, columns: Iterable[str] | None = None
) -> Path:
    """Write a jump table CSV atomically."""
    p = Path(path)
    with atomic_write(p, "w", encoding="utf-8", newline="") as fh:
        fh.write(format_jump_table(rows, columns))
    return p


def read_jump_table(path: str | Path) -> list[dict[str, str]]:
    """Read any jump-table-like CSV into a list of rows (values kept as text).

    Raises
    ------
    InputError
        Missing file, empty file, or a row whose field count differs from the header.
    """
    text = read_text_file(path, what="a CSV table")
    try:
        table = parse_commented_csv(text, source=str(path))
    except InputError as exc:
        if "is empty" in exc.reason:
            raise InputError(
                "is empty; expected a header line and one row per jump", path=path
            ) from None
        raise
    return [
        dict(zip(table.header, (table.text(c) for c in cells), strict=True))
        for _, cells in table.rows
    ]
