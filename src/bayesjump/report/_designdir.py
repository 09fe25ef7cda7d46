"""A design folder (``bayesjump design -o DIR``) as one HTML report."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from bayesjump.errors import InputError

__all__ = ["DesignDir", "read_design_dir", "render_design_report"]

_FILES = ("design.json", "jumps.csv")


def _num(v):
    if v is None or v == "":
        return math.nan
    return v


@dataclass(frozen=True)
class DesignDir:
    """What ``bayesjump design`` wrote (the fields :mod:`bayesjump.plots.design` reads)."""

    path: Path
    factors: tuple[str, ...]
    rows: list[dict]
    jumps: list[dict]
    settings: dict
    sample_size: list[dict]
    decomposition: dict
    notes: list[str] = field(default_factory=list)
    sample_size_method: str = ""


def is_design_dir(path: str | Path) -> bool:
    return (Path(path) / "design.json").is_file()


def read_design_dir(path: str | Path) -> DesignDir:
    """Read and check a design folder.

    Raises
    ------
    InputError
        A missing file, or a design.json that ``bayesjump design`` did not write.
    """
    p = Path(path)
    if not p.is_dir():
        raise InputError("no such folder; give the -o folder of bayesjump design", path=p)
    missing = [f for f in _FILES if not (p / f).is_file()]
    if missing:
        raise InputError(
            f"not a design folder: {', '.join(missing)} missing (run bayesjump design -o DIR)",
            path=p,
        )
    try:
        doc = json.loads((p / "design.json").read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"is not valid JSON ({exc})", path=p / "design.json") from None
    if not isinstance(doc, dict) or doc.get("kind") != "bayesjump design":
        raise InputError("was not written by bayesjump design", path=p / "design.json")
    for key in ("metrics", "settings", "sample_size"):
        if key not in doc:
            raise InputError(f"has no {key!r}; rerun bayesjump design", path=p / "design.json")
    with (p / "jumps.csv").open(newline="", encoding="utf-8") as fh:
        jumps = list(csv.DictReader(fh))
    rows = [{k: _num(v) for k, v in r.items()} for r in doc["metrics"]]
    return DesignDir(
        path=p,
        factors=tuple(doc.get("factors", {})),
        rows=rows,
        jumps=jumps,
        settings=doc["settings"],
        sample_size=[{k: _num(v) for k, v in r.items()} for r in doc["sample_size"]],
        decomposition=doc.get("decomposition", {}),
        notes=list(doc.get("notes", [])),
        sample_size_method=str(doc.get("sample_size_method", "")),
    )


def render_design_report(design_dir: str | Path) -> str:
    """The report of one design folder as HTML text: sweep figures, tables, sample size."""
    from bayesjump.plots.design import design_svgs
    from bayesjump.report._html import _env

    d = read_design_dir(design_dir)
    figures = design_svgs(d)
    methods = list(dict.fromkeys(r["method"] for r in d.rows))
    jcols = [
        c for c in (d.sample_size[0] if d.sample_size else {}) if c.startswith("subjects_for_")
    ]
    return (
        _env()
        .get_template("design.html.j2")
        .render(
            title=f"bayesjump design: {d.path.name}",
            d=d,
            figures=figures,
            methods=methods,
            jump_columns=[
                (c, c.removeprefix("subjects_for_").removesuffix("_jumps")) for c in jcols
            ],
            settings_json=json.dumps(
                {k: v for k, v in d.settings.items() if k != "base"}, indent=1
            ),
            base_json=json.dumps(d.settings.get("base", {}), indent=1),
        )
    )
