"""The rows of an agreement table: paired differences, and the table in Markdown."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from bayesjump.errors import ConfigError

Z_95 = 1.96
"""The limits of agreement are ``bias -+ 1.96 SD`` (Bland & Altman 1986)."""


def differences(a, b, lo=None, hi=None, *, scale: float = 1.0, unit: str = "") -> dict:
    """Bias, SD and 95 % limits of agreement of ``a - b`` over the complete pairs.

    Parameters
    ----------
    a, b
        Paired measurements; a pair where either is NaN (a jump one method missed) is
        left out.
    lo, hi
        Optional interval of each ``a`` (e.g. its 95 % credible interval): the table
        then also says how many intervals cover ``b`` and their median width.
    scale, unit
        Every length is multiplied by ``scale`` and its key named with ``_unit``
        (``scale=100, unit="cm"``: ``bias_cm``, ``sd_cm``, ``loa_cm``, ``width_cm``).

    Returns
    -------
    dict
        ``n`` (complete pairs), ``bias``, ``sd`` (NaN with one pair), ``loa`` (low,
        high), and with ``lo``/``hi`` ``covered``, ``coverage`` and ``width``; only
        ``n`` when no pair is complete.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    d = (a - b)[ok]
    if d.size == 0:
        return {"n": 0}
    u = f"_{unit}" if unit else ""
    bias = scale * float(np.mean(d))
    sd = scale * float(np.std(d, ddof=1)) if d.size > 1 else float("nan")
    out = {"n": int(d.size), f"bias{u}": bias, f"sd{u}": sd}
    out[f"loa{u}"] = (bias - Z_95 * sd, bias + Z_95 * sd)
    if lo is not None:
        low, high, ref = np.asarray(lo, float)[ok], np.asarray(hi, float)[ok], b[ok]
        out["covered"] = int(np.sum((ref >= low) & (ref <= high)))
        out["coverage"] = out["covered"] / d.size
        out[f"width{u}"] = scale * float(np.median(high - low))
    return out


def markdown_table(header: str | Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A Markdown table: the header, its rule, and one line per row (each cell ``str``).

    ``header`` is the column names, or one string of them between ``|`` as the table's
    first line reads (``"tracker | bias cm | SD cm"``).

    Raises
    ------
    ConfigError
        A row with another number of cells than the header.
    """
    if isinstance(header, str):
        header = [h.strip() for h in header.strip().strip("|").split("|")]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        if len(row) != len(header):
            msg = f"a table row has {len(row)} cells, the header {len(header)}: {row!r}"
            raise ConfigError(msg)
        lines.append("| " + " | ".join(str(c) for c in row) + " |")
    return "\n".join(lines)
