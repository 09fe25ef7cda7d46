"""Reading a paired-measurement table and summarising agreement in one dict."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bayesjump._io import parse_commented_csv, read_text_file
from bayesjump.agreement._bland_altman import bland_altman
from bayesjump.agreement._icc import icc_two_methods
from bayesjump.errors import InputError


def _float(text: str) -> float:
    text = text.strip()
    if text == "" or text.lower() in ("na", "nan", "none", "null"):
        return math.nan
    return float(text)


def read_paired_table(
    path: str | Path, col_a: str, col_b: str, subject_col: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, int]:
    """Read two numeric columns (and a subject label) from a CSV table.

    Lines starting with ``#`` are skipped. Rows where either method is empty or NaN
    are dropped (a jump the reference missed); their count is returned.

    Returns
    -------
    a, b, subject, n_dropped
        ``subject`` is None without ``subject_col``.
    """
    path = Path(path)
    table = parse_commented_csv(read_text_file(path, what="a CSV table"), source=str(path))
    header = table.header
    for col in (col_a, col_b, subject_col):
        if col is not None and col not in header:
            msg = f"no column {col!r}; the table has {', '.join(header) or 'no header'}"
            raise InputError(msg, path=path)
    ia, ib = header.index(col_a), header.index(col_b)
    isub = None if subject_col is None else header.index(subject_col)
    a, b, s = [], [], []
    dropped = 0
    for lineno, cells in table.rows:
        try:
            va, vb = _float(table.text(cells[ia])), _float(table.text(cells[ib]))
        except ValueError:
            msg = f"{col_a!r} or {col_b!r} is not a number"
            raise InputError(msg, path=path, row=lineno) from None
        if not (math.isfinite(va) and math.isfinite(vb)):
            dropped += 1
            continue
        a.append(va)
        b.append(vb)
        if isub is not None:
            s.append(cells[isub].strip())
    subject = np.asarray(s) if subject_col is not None else None
    return np.asarray(a), np.asarray(b), subject, dropped


def summarize(a, b, *, subject=None, ci_method: str = "exact") -> dict:
    """Bland–Altman and ICC numbers of ``a`` against ``b`` as one JSON-able dict.

    Keys include ``n, bias, sd, loa_low, loa_high`` and their ``*_ci``, the
    proportional-bias regression ``prop_*``, ``icc3_1``, ``icc2_1``, ``icc1_1`` with
    ``*_ci``, and with subjects the repeated-measures limits ``loa_*_repeated``.
    """
    ba = bland_altman(a, b, subject=subject, ci_method=ci_method)
    res = icc_two_methods(a, b)
    out = ba.to_dict()
    out.update(
        icc3_1=res.icc3_1,
        icc3_1_ci=list(res.icc3_1_ci),
        icc2_1=res.icc2_1,
        icc2_1_ci=list(res.icc2_1_ci),
        icc1_1=res.icc1_1,
        icc1_1_ci=list(res.icc1_1_ci),
    )
    return out
