"""The batch's merged outputs, rebuilt from the per-task folders on every run.

``jumps.csv`` (every jump of every analysed recording: the model's table where its
fit ran, else the classic table), ``subjects.csv``, ``failures.csv`` (one row per
failed recording or fit, with its one-line reason; a header only when none failed)
and ``batch.json`` (versions, options, engine, timings per task). Rebuilding them from
the folders of the current items, in input order, is what keeps a rerun or a retried
task from duplicating or losing rows.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

from bayesjump._io import atomic_write
from bayesjump.batch.engine import BatchSummary
from bayesjump.batch.items import BatchOptions, fit_groups, slug
from bayesjump.batch.work import JUMPS
from bayesjump.jumptable import read_jump_table, seen_columns, write_jump_table
from bayesjump.manifest import ManifestRow

__all__ = ["write_outputs"]

FAILURE_COLUMNS = ("item", "path", "reason")


def _item_rows(out: Path, row: ManifestRow) -> list[dict]:
    return read_jump_table(out / "recordings" / slug(row.subject, row.trial) / JUMPS)


def _number(text: object) -> float:
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def _classic_subjects(jumps: Sequence[dict], rows: Sequence[ManifestRow], items) -> list[dict]:
    """Per subject: recordings analysed, jumps found and measured, their mean height."""
    out: dict[str, dict] = {}
    for r, rec in zip(rows, items, strict=True):
        s = out.setdefault(
            r.subject, {"subject": r.subject, "n_trials": 0, "n_jumps": 0, "n_measured": 0}
        )
        s["n_trials"] += rec.get("status") == "ok"
    heights: dict[str, list[float]] = {}
    for j in jumps:
        s = out[j["subject"]]
        s["n_jumps"] += 1
        h = _number(j.get("height_m"))
        if not j.get("flag") and math.isfinite(h):
            s["n_measured"] += 1
            heights.setdefault(j["subject"], []).append(h)
    for name, s in out.items():
        hs = heights.get(name, [])
        s["height_classic_mean_m"] = sum(hs) / len(hs) if hs else math.nan
    return list(out.values())


def _versions() -> dict[str, str]:
    from bayesjump.report._runinfo import _versions as base

    v = base()
    for name in ("dask", "distributed"):
        try:
            v[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return v


def write_outputs(
    rows: Sequence[ManifestRow],
    summary: BatchSummary,
    options: BatchOptions,
    out_dir: str | Path,
    *,
    command: str = "bayesjump batch",
    engine: str = "",
    notes: Sequence[str] = (),
) -> dict[str, Path]:
    """Write the merged tables, ``failures.csv`` and ``batch.json``; returns their paths."""
    import time

    out = Path(out_dir)
    jumps: list[dict] = []
    subjects: list[dict] = []
    by_key = {(r.subject, r.trial): rec for r, rec in zip(rows, summary.items, strict=True)}
    if options.fit.method == "none":
        for r in rows:
            if by_key[(r.subject, r.trial)].get("status") == "ok":
                jumps += _item_rows(out, r)
        subjects = _classic_subjects(jumps, rows, summary.items)
    else:
        for (name, members), fit in zip(
            fit_groups(rows, options.fit.by), summary.fits, strict=True
        ):
            folder = out / "fits" / slug(name)
            if fit.get("status") == "ok":
                jumps += read_jump_table(folder / JUMPS)
                subjects += read_jump_table(folder / "subjects.csv")
                continue
            for r in members:  # the fit failed: the classic heights, said so
                if by_key[(r.subject, r.trial)].get("status") == "ok":
                    for j in _item_rows(out, r):
                        j["model_flag"] = f"not fitted: fit {name} failed (failures.csv)"
                        jumps.append(j)
            members_items = [by_key[(r.subject, r.trial)] for r in members]
            subjects += _classic_subjects(
                [j for j in jumps if j["subject"] in {m.subject for m in members}],
                members,
                members_items,
            )
    failures = [
        {
            "item": f"fit {rec['fit']}"
            if "fit" in rec
            else f"subject {rec['subject']}, trial {rec['trial']}",
            "path": rec.get("path", ""),
            "reason": rec.get("reason", ""),
        }
        for rec in summary.failures
    ]
    paths = {
        "jumps": write_jump_table(jumps, out / "jumps.csv"),
        "subjects": write_jump_table(
            subjects, out / "subjects.csv", columns=seen_columns(subjects) or ["subject"]
        ),
        "failures": write_jump_table(failures, out / "failures.csv", columns=FAILURE_COLUMNS),
    }
    info = {
        "command": command,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "versions": _versions(),
        "engine": engine,
        "options": dataclasses.asdict(options),
        "wall_s": summary.wall_s,
        "n_items": len(summary.items),
        "n_fits": len(summary.fits),
        "n_failed": len(summary.failures),
        "n_skipped": sum(bool(r.get("skipped")) for r in [*summary.items, *summary.fits]),
        "notes": list(notes),
        "items": summary.items,
        "fits": summary.fits,
    }
    paths["batch"] = out / "batch.json"
    with atomic_write(paths["batch"], "w", encoding="utf-8") as fh:
        fh.write(json.dumps(info, indent=1, default=str) + "\n")
    return paths
