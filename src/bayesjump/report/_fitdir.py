"""Reading a fit folder (``bayesjump fit -o DIR``) into one object, checked up front."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError
from bayesjump.jumptable import read_jump_table
from bayesjump.report._runinfo import RUN_INFO

__all__ = ["FitDir", "read_fit_dir"]

#: columns without which a jumps.csv is not a fit's
_FIT_COLUMNS = (
    "subject",
    "trial",
    "jump",
    "height_m",
    "height_mean_m",
    "height_lo_m",
    "height_hi_m",
)


@dataclass(frozen=True)
class FitDir:
    """What a fit wrote: the jump table, the subject table, diagnostics, run record.

    Attributes
    ----------
    path
        The folder.
    jumps
        ``jumps.csv`` rows (strings as written; see :func:`number`).
    subjects
        ``subjects.csv`` rows.
    run
        ``run.json`` (command, inputs, options, versions); empty for folders written
        before fits recorded it.
    method
        ``nuts``, ``map`` or ``svi`` (from ``run.json``, else from the posterior's groups).
    rhat_max, ess_bulk_min, ess_tail_min
        Over the jumps' heights (NaN where the method gives no chains).
    n_divergent
        Divergent transitions (0 for MAP/SVI).
    n_chains, n_draws
        The posterior's shape.
    """

    path: Path
    jumps: list[dict[str, str]]
    subjects: list[dict[str, str]]
    run: dict = field(default_factory=dict)
    method: str = ""
    rhat_max: float = math.nan
    ess_bulk_min: float = math.nan
    ess_tail_min: float = math.nan
    n_divergent: int = 0
    n_chains: int = 0
    n_draws: int = 0


def number(text: object) -> float:
    """A jump-table cell as a float (NaN for empty or non-numeric cells)."""
    try:
        return float(str(text))
    except ValueError:
        return math.nan


def _posterior_summary(path: Path) -> dict:
    import arviz as az

    try:
        tree = az.from_netcdf(str(path))
    except Exception as exc:  # h5py/xarray raise many kinds for a foreign file
        msg = f"{path}: not a posterior written by bayesjump fit ({type(exc).__name__})"
        raise InputError(msg) from None
    groups = set(tree.children)
    if "posterior" not in groups or "height_m" not in tree["posterior"]:
        raise InputError(f"{path}: no posterior of height_m; is this a bayesjump fit folder?")
    h = tree["posterior"]["height_m"]
    n_chains, n_draws = int(h.sizes["chain"]), int(h.sizes["draw"])
    out = {"n_chains": n_chains, "n_draws": n_draws, "n_divergent": 0}
    if "sample_stats" in groups and "diverging" in tree["sample_stats"]:
        out["n_divergent"] = int(np.asarray(tree["sample_stats"]["diverging"]).sum())
    if n_chains >= 2:
        rhat = az.rhat(tree, var_names=["height_m"])
        ess_b = az.ess(tree, var_names=["height_m"], method="bulk")
        ess_t = az.ess(tree, var_names=["height_m"], method="tail")
        out["rhat_max"] = float(np.nanmax(np.asarray(_var(rhat, "height_m"))))
        out["ess_bulk_min"] = float(np.nanmin(np.asarray(_var(ess_b, "height_m"))))
        out["ess_tail_min"] = float(np.nanmin(np.asarray(_var(ess_t, "height_m"))))
    out["method_guess"] = "nuts" if "sample_stats" in groups and n_chains >= 2 else ""
    return out


def _var(obj, name: str):
    """``obj[name]`` for both an xarray Dataset and a DataTree result of arviz-stats."""
    try:
        return obj[name].values
    except (KeyError, TypeError):
        return obj["posterior"][name].values


def read_fit_dir(path: str | Path) -> FitDir:
    """Read and check a fit folder; one ``InputError`` naming everything that is missing.

    Raises
    ------
    InputError
        The folder does not exist, lacks ``jumps.csv``, ``subjects.csv`` or
        ``posterior.nc``, or its ``jumps.csv`` is not a fit's jump table.
    """
    d = Path(path)
    if not d.is_dir():
        raise InputError(f"{d}: no such folder; give the -o folder of `bayesjump fit`")
    missing = [n for n in ("jumps.csv", "subjects.csv", "posterior.nc") if not (d / n).is_file()]
    if missing:
        msg = f"{d}: not a fit folder: missing {', '.join(missing)} (written by `bayesjump fit -o`)"
        raise InputError(msg)
    try:
        jumps = read_jump_table(d / "jumps.csv")
        subjects = read_jump_table(d / "subjects.csv")
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{d}: cannot read its tables ({exc})") from None
    cols = set(jumps[0]) if jumps else set()
    lacking = [c for c in _FIT_COLUMNS if c not in cols]
    if lacking:
        msg = f"{d / 'jumps.csv'}: not a fit's jump table: no column {', '.join(lacking)}"
        raise InputError(msg)
    run = {}
    if (d / RUN_INFO).is_file():
        try:
            run = json.loads((d / RUN_INFO).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"{d / RUN_INFO}: not readable JSON ({exc})") from None
        if not isinstance(run, dict):
            raise InputError(f"{d / RUN_INFO}: expected a JSON object")
    post = _posterior_summary(d / "posterior.nc")
    method = str(run.get("options", {}).get("method", "") or post.pop("method_guess"))
    post.pop("method_guess", None)
    return FitDir(path=d, jumps=jumps, subjects=subjects, run=run, method=method, **post)
