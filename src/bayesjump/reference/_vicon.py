"""Vicon Nexus CSV exports: the ``Devices`` / ``Trajectories`` blocks.

Nexus writes each block as: its title (``Devices``, ``Trajectories``, ``Model
Outputs``, ...) alone on a line; the block's rate in Hz; a row of group labels (a force
plate's ``... #1 - Force`` or a marker's ``Subject:LASI``) written once above the
group's first column; the column names (``Frame,Sub Frame,Fx,Fy,Fz,...`` or
``X,Y,Z``); the units (``N``, ``mm``); then one row per sample (devices: one per
sub-frame) until a blank line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError
from bayesjump.reference._tables import is_number, split_line, to_float

BLOCK_TITLES = ("devices", "trajectories", "model outputs", "joints", "segments")


@dataclass(frozen=True)
class ViconBlock:
    """One block: ``data[:, k]`` is the column ``groups[k]`` / ``names[k]`` in ``units[k]``
    (the leading ``Frame`` / ``Sub Frame`` columns removed)."""

    title: str
    rate_hz: float
    groups: list[str]
    names: list[str]
    units: list[str]
    data: np.ndarray

    @property
    def labels(self) -> list[str]:
        return [f"{g} {n}".strip() for g, n in zip(self.groups, self.names, strict=True)]


def _title(cells: list[str]) -> str | None:
    filled = [c for c in cells if c]
    if len(filled) == 1 and cells[0] and cells[0].lower() in BLOCK_TITLES:
        return cells[0].lower()
    return None


def vicon_blocks(path: Path, lines: list[str]) -> dict[str, ViconBlock]:
    """Every block of a Nexus CSV export, by lower-case title.

    Raises
    ------
    InputError
        A block whose header rows are missing or malformed, or a non-numeric sample.
    """
    sep = "\t" if any("\t" in ln for ln in lines[:10]) else ","
    rows = [split_line(ln, sep) for ln in lines]
    out: dict[str, ViconBlock] = {}
    i = 0
    n = len(rows)
    while i < n:
        title = _title(rows[i])
        if title is None:
            if any(rows[i]) and not out:
                msg = "not a Vicon Nexus export (expected a block title such as Devices)"
                raise InputError(msg, path=path, row=i + 1)
            i += 1
            continue
        if i + 4 >= n:
            raise InputError(f"the {title} block is cut short", path=path, row=i + 1)
        rate_cell = rows[i + 1][0] if rows[i + 1] else ""
        if not is_number(rate_cell) or not 0 < float(rate_cell) < 1e7:
            msg = f"the {title} block's second line is not its rate in Hz: {rate_cell[:30]!r}"
            raise InputError(msg, path=path, row=i + 2)
        rate = float(rate_cell)
        grp_row, name_row, unit_row = rows[i + 2], rows[i + 3], rows[i + 4]
        if not name_row or name_row[0].lower() != "frame":
            msg = f"the {title} block has no 'Frame' column-name row"
            raise InputError(msg, path=path, row=i + 4)
        skip = 2 if len(name_row) > 1 and name_row[1].lower() == "sub frame" else 1
        names = name_row[skip:]
        while names and not names[-1]:
            names.pop()
        if not names:
            raise InputError(f"the {title} block has no data columns", path=path, row=i + 4)
        width = len(names)
        groups, cur = [], ""
        for k in range(width):
            g = grp_row[skip + k] if skip + k < len(grp_row) else ""
            cur = g or cur
            groups.append(cur)
        units = [unit_row[skip + k] if skip + k < len(unit_row) else "" for k in range(width)]
        data = []
        j = i + 5
        while j < n and any(rows[j]) and _title(rows[j]) is None:
            r = rows[j][skip : skip + width]
            try:
                vals = [to_float(c) for c in r]
            except ValueError:
                bad = next(c for c in r if c and not is_number(c))
                msg = f"non-numeric value {bad[:30]!r} in the {title} block"
                raise InputError(msg, path=path, row=j + 1) from None
            data.append(vals + [np.nan] * (width - len(vals)))
            j += 1
        if not data:
            raise InputError(f"the {title} block has no samples", path=path, row=i + 5)
        out[title] = ViconBlock(
            title=title,
            rate_hz=rate,
            groups=groups,
            names=names,
            units=units,
            data=np.asarray(data, float),
        )
        i = j
    if not out:
        raise InputError("not a Vicon Nexus export (no Devices or Trajectories block)", path=path)
    return out
