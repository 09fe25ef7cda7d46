"""Render a fit folder as one self-contained HTML file (Jinja2, figures inline as SVG)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from bayesjump._io import atomic_path
from bayesjump.errors import InputError
from bayesjump.jumptable import read_jump_table
from bayesjump.report._fitdir import FitDir, number, read_fit_dir

__all__ = ["render_fit_report", "write_report"]

_TEMPLATES = Path(__file__).resolve().parent / "templates"
#: the reference table's apex time must lie this close to the fit's to be the same jump
_MATCH_S = 0.25
RHAT_MAX = 1.01
ESS_MIN = 400.0


def _env():
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(_TEMPLATES),
        autoescape=jinja2.select_autoescape(("html", "j2")),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["cm"] = lambda v, nd=1: _fmt(number(v) * 100.0, nd)
    env.filters["num"] = lambda v, nd=2: _fmt(number(v), nd)
    return env


def _fmt(v: float, nd: int) -> str:
    return f"{v:.{nd}f}" if math.isfinite(v) else "–"


def _diagnostics(fit: FitDir) -> list[dict[str, str]]:
    """Each diagnostic as (what, value, verdict in plain words, ok)."""
    out = []
    if fit.method == "nuts" or (fit.n_chains >= 2 and not fit.method):
        r, eb, et = fit.rhat_max, fit.ess_bulk_min, fit.ess_tail_min
        out.append(
            {
                "what": "R-hat (largest over the heights)",
                "value": _fmt(r, 3),
                "ok": r <= RHAT_MAX,
                "say": "the chains agree"
                if r <= RHAT_MAX
                else "the chains disagree: run longer (--draws) or with another --seed and compare",
            }
        )
        ess_ok = min(eb, et) >= ESS_MIN
        out.append(
            {
                "what": "effective sample size (smallest, bulk / tail)",
                "value": f"{_fmt(eb, 0)} / {_fmt(et, 0)}",
                "ok": ess_ok,
                "say": f"enough draws for the interval ends (at least {ESS_MIN:.0f})"
                if ess_ok
                else "too few independent draws for trustworthy interval ends: run longer "
                "(--draws)",
            }
        )
        out.append(
            {
                "what": "divergent transitions",
                "value": str(fit.n_divergent),
                "ok": fit.n_divergent == 0,
                "say": "none: the sampler explored the posterior without trouble"
                if not fit.n_divergent
                else "the sampler hit regions it could not follow; treat the intervals with care "
                "and re-run with another --seed",
            }
        )
    elif fit.method == "map":
        out.append(
            {
                "what": "method",
                "value": "MAP + Laplace",
                "ok": False,
                "say": "a quick look: the intervals are a Gaussian approximation at the mode, "
                "wider than the posterior's on small studies; fit with NUTS (the default) for "
                "intervals you report",
            }
        )
    else:
        out.append(
            {
                "what": "method",
                "value": fit.method or "unknown",
                "ok": False,
                "say": "variational intervals are often too narrow; fit with NUTS for intervals "
                "you report",
            }
        )
    return out


def _flags(rows: Sequence[Mapping[str, str]]) -> list[dict[str, str]]:
    out = []
    for r in rows:
        reasons = [x for x in (r.get("flag", ""), r.get("outlier_flag", "")) if x]
        if reasons:
            out.append({"id": _jump_id(r), "label": _label(r), "reason": "; ".join(reasons)})
    return out


def _label(r: Mapping[str, str]) -> str:
    return f"subject {r.get('subject', '')}, trial {r.get('trial', '')}, jump {r.get('jump', '')}"


def _jump_id(r: Mapping[str, str]) -> str:
    raw = f"j-{r.get('subject', '')}-{r.get('trial', '')}-{r.get('jump', '')}"
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in raw)


def _trajectories(fit: FitDir) -> tuple[dict, list[str]]:
    """(subject, trial) -> Trajectory for every input ``run.json`` names and still exists."""
    from bayesjump.trajectory import read_trajectory

    out, notes = {}, []
    if not fit.run.get("inputs"):
        notes.append("this fit folder records no inputs (run.json), so no trajectories are drawn")
        return out, notes
    for item in fit.run["inputs"]:
        path = Path(str(item.get("path", "")))
        key = (str(item.get("subject", "")), str(item.get("trial", "")))
        if path.suffix.lower() != ".csv" or not path.is_file():
            notes.append(f"{path}: not found as a trajectory CSV; its jumps are drawn without rows")
            continue
        try:
            out[key] = read_trajectory(path)
        except InputError as exc:
            notes.append(f"{path}: {exc}")
    return out, notes


def _reference(
    fit: FitDir, column: str, table: str | Path | None
) -> tuple[np.ndarray, np.ndarray, list]:
    """Model heights and reference values of the jumps both have, with subject labels."""
    rows = fit.jumps
    if table is None:
        if column not in rows[0]:
            cols = ", ".join(rows[0])
            raise InputError(f"{fit.path / 'jumps.csv'}: no column {column!r}; it has {cols}")
        ref = [number(r[column]) for r in rows]
    else:
        ref_rows = read_jump_table(table)
        if not ref_rows or column not in ref_rows[0]:
            raise InputError(f"{table}: no column {column!r}")
        ref = [_match(r, ref_rows, column) for r in rows]
    a = np.array([number(r["height_mean_m"]) for r in rows])
    b = np.array(ref, dtype=float)
    keep = np.isfinite(a) & np.isfinite(b)
    if keep.sum() < 3:
        msg = f"only {int(keep.sum())} jumps have both a posterior height and {column!r}; need 3"
        raise InputError(msg)
    subj = [r["subject"] for r, k in zip(rows, keep, strict=True) if k]
    return a[keep], b[keep], subj


def _match(row: Mapping[str, str], ref_rows: Sequence[Mapping[str, str]], column: str) -> float:
    """The reference value of one jump: same subject and trial, then nearest apex time."""
    same = [
        r
        for r in ref_rows
        if r.get("subject", "") == row["subject"] and r.get("trial", "") == row["trial"]
    ]
    t = number(row.get("t_apex_s", ""))
    if same and "t_apex_s" in same[0] and math.isfinite(t):
        best = min(same, key=lambda r: abs(number(r["t_apex_s"]) - t))
        return number(best[column]) if abs(number(best["t_apex_s"]) - t) <= _MATCH_S else math.nan
    for r in same:
        if r.get("jump", "") == row["jump"]:
            return number(r[column])
    return math.nan


def render_fit_report(
    fit_dir: str | Path,
    *,
    reference: str | None = None,
    reference_table: str | Path | None = None,
) -> str:
    """The report of one fit folder as HTML text.

    Parameters
    ----------
    fit_dir
        The ``-o`` folder of ``bayesjump fit``.
    reference
        A column of reference heights in metres (force plate, motion capture, the
        simulator's truth): adds a Bland–Altman plot and the agreement table.
    reference_table
        A CSV holding ``reference`` (rows matched by subject, trial and apex time, or
        jump number); without it the column is read from the fit's ``jumps.csv``.
    """
    from bayesjump.agreement import summarize
    from bayesjump.plots.report import bland_altman_svg, forest_svg, jump_svg

    fit = read_fit_dir(fit_dir)
    agreement = None
    if reference:
        a, b, subj = _reference(fit, reference, reference_table)
        summary = summarize(a, b, subject=subj)
        agreement = {
            "column": reference,
            "n": len(a),
            "summary": summary,
            "svg": bland_altman_svg(a, b, summary, subject=subj, label_b=reference),
        }
    trajs, notes = _trajectories(fit)
    jumps = []
    for r in fit.jumps:
        traj = trajs.get((r["subject"], r["trial"]))
        svg = None
        if traj is not None and math.isfinite(number(r.get("t_apex_s", ""))):
            svg = jump_svg(traj.t_s, traj.y_px, traj.valid, r)
        jumps.append({"row": r, "id": _jump_id(r), "label": _label(r), "svg": svg})
    versions = fit.run.get("versions", {})
    return (
        _env()
        .get_template("fit.html.j2")
        .render(
            title=f"bayesjump fit: {fit.path.name}",
            fit=fit,
            jumps=jumps,
            n_fitted=sum(math.isfinite(number(r["height_mean_m"])) for r in fit.jumps),
            forest_svg=forest_svg(fit.jumps),
            diagnostics=_diagnostics(fit),
            flags=_flags(fit.jumps),
            subjects=fit.subjects,
            subject_columns=[
                c for c in (fit.subjects[0] if fit.subjects else {}) if c != "subject"
            ],
            agreement=agreement,
            notes=notes,
            run=fit.run,
            versions=versions,
        )
    )


def write_report(html: str, path: str | Path) -> Path:
    """Write the HTML atomically; returns the path."""
    p = Path(path)
    with atomic_path(p) as tmp:
        Path(tmp).write_text(html, encoding="utf-8")
    return p
