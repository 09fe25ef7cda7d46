"""Simulate replicate studies at every design point, measure them, summarise."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump._io import atomic_write
from bayesjump.design._factors import FACTORS, apply_factor
from bayesjump.design._metrics import (
    METRICS,
    loa_ci_halfwidth,
    point_metrics,
    subjects_needed,
    variance_decomposition,
)
from bayesjump.errors import FitError, InputError, SegmentationError
from bayesjump.simulate import StudyConfig, simulate_study

__all__ = ["JUMPS_FOR_TABLE", "METHODS", "DesignResult", "run_design", "write_design"]

METHODS = ("classic", "map", "nuts")
#: jumps per subject the sample-size table lists
JUMPS_FOR_TABLE = (1, 3, 5, 8, 11, 15, 20)
#: a detected jump belongs to the true jump whose apex is this close (same trial)
MATCH_S = 0.25
#: metrics the variance decomposition and the figures use
SUMMARY_METRICS = ("bias_cm", "loa_cm", "icc3_1", "interval_width_cm", "interval_coverage")


@dataclass(frozen=True, eq=False)
class DesignResult:
    """Everything ``bayesjump design`` writes."""

    factors: tuple[str, ...]
    points: list[dict]
    rows: list[dict]
    jumps: list[dict]
    decomposition: dict
    sample_size: list[dict]
    settings: dict
    notes: list[str] = field(default_factory=list)


def design_points(base: StudyConfig, vary: Sequence[tuple[str, list]]):
    """Full-factorial grid: ``[(values dict, StudyConfig)]`` (one point when nothing varies)."""
    names = [n for n, _ in vary]
    out = []
    for combo in itertools.product(*[v for _, v in vary]):
        cfg = base
        for n, v in zip(names, combo, strict=True):
            cfg = apply_factor(cfg, n, v)
        out.append((dict(zip(names, combo, strict=True)), cfg))
    return out


def _classic_only(items):
    from bayesjump.classic import ClassicConfig, analyze_trajectory

    out = {}
    for s, t, traj, g in items:
        try:
            out[(s, t)] = analyze_trajectory(traj, g=g, config=ClassicConfig())
        except SegmentationError:
            out[(s, t)] = []
    return out


def _match(truth_rows: Sequence[Mapping], found: Sequence[Mapping]):
    """Pair each true jump with the detected jump nearest its apex (or None)."""
    pairs = []
    used = set()
    for tr in truth_rows:
        best, best_dt = None, MATCH_S
        for i, r in enumerate(found):
            dt = abs(float(r["t_apex_s"]) - tr["t_apex_s"])
            if i not in used and math.isfinite(dt) and dt <= best_dt:
                best, best_dt = i, dt
        if best is not None:
            used.add(best)
        pairs.append((tr, None if best is None else found[best]))
    return pairs


def simulate_and_measure(
    cfg: StudyConfig,
    *,
    seed: int,
    study: int,
    method: str,
    spec=None,
    inference=None,
    reference: str = "com",
) -> tuple[list[dict], list[str]]:
    """One replicate study: simulate, classic, model; one row per true jump.

    ``reference``: the true height the measurements are compared with, ``"com"`` (the
    centre of mass's rise from standing to apex: what a force plate's CoM gives) or
    ``"point"`` (the tracked point's own rise: what motion capture of the marker gives,
    paper 000's reference). The two differ only with a body term."""
    rng = np.random.default_rng([seed, study])
    sims = simulate_study(cfg, rng=rng)
    items = [(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims]
    notes: list[str] = []
    model_rows: dict = {}
    classic: Mapping
    if method == "classic":
        classic = _classic_only(items)
    else:
        import jax

        from bayesjump.bayes.study import fit_study, jump_rows, prepare_study

        try:
            prep = prepare_study(items)
        except FitError as exc:
            notes.append(f"no jump could be fitted ({exc})")
            classic = _classic_only(items)
        else:
            classic = prep.classic
            key = jax.random.fold_in(jax.random.key(seed), study)
            try:
                res = fit_study(prep, spec, method=method, key=key, config=inference)
            except FitError as exc:
                notes.append(f"the {method} fit failed ({exc})")
            else:
                notes += list(res.warnings)
                for r in jump_rows(prep, res):
                    model_rows.setdefault((r["subject"], r["trial"]), []).append(r)
    rows = []
    for s in sims:
        key = (str(s.subject), str(s.trial))
        found = [r.row() for r in classic.get(key, []) if r.ok]
        mfound = [r for r in model_rows.get(key, []) if math.isfinite(float(r["height_mean_m"]))]
        cpair = _match(s.truth, found)
        mpair = dict((id(t), m) for t, m in _match(s.truth, mfound))
        for tr, c in cpair:
            m = mpair.get(id(tr))
            rows.append(
                {
                    "study": study,
                    "subject": s.subject,
                    "trial": s.trial,
                    "jump": tr["jump"],
                    "height_true_m": tr[REFERENCE_COLUMNS[reference]],
                    "classic_m": math.nan if c is None else float(c["height_m"]),
                    "model_m": math.nan if m is None else float(m["height_mean_m"]),
                    "model_lo_m": math.nan if m is None else float(m["height_lo_m"]),
                    "model_hi_m": math.nan if m is None else float(m["height_hi_m"]),
                }
            )
    return rows, notes


def design_inference():
    """The model's settings in a design: `bayesjump fit`'s (the design predicts what the
    user's fit gives) with the compiled MAP solver.

    The replicate studies of a design point share one padded shape
    (:func:`~bayesjump.bayes.data.pad_study`), so the solver's and the exact Hessian's
    compilation is paid once per sweep and each study then runs the compiled BFGS:
    the same algorithm as `fit`'s Python loop to the solver's tolerance, several times
    faster per study (``benchmarks/bench_design.py``; experiments/design/README.md).
    """
    from bayesjump.bayes import InferenceConfig

    return InferenceConfig(map_solver="compiled")


def _measure_job(job: tuple, **kwargs) -> tuple[list[dict], list[str]]:
    """:func:`simulate_and_measure` of ``job = (cfg, seed, study)`` (one task)."""
    cfg, seed, study = job
    return simulate_and_measure(cfg, seed=seed, study=study, **kwargs)


REFERENCE_COLUMNS = {"com": "height_com_m", "point": "height_true_m"}
"""The simulator's truth column of each ``reference`` of :func:`run_design`."""


def run_design(
    base: StudyConfig,
    vary: Sequence[tuple[str, list]] = (),
    *,
    reference: str = "com",
    replicates: int = 50,
    method: str = "map",
    seed: int = 0,
    model: str = "hierarchical",
    target_loa_ci_cm: float = 0.1,
    progress: Callable[[Iterable], Iterable] | None = None,
    extra_settings: Mapping[str, object] | None = None,
    inference=None,
    map_studies: Callable[[Callable, list], Iterable] = map,
) -> DesignResult:
    """Simulate ``replicates`` studies at every point of the sweep and summarise them.

    Parameters
    ----------
    base
        The study set-up (e.g. :func:`bayesjump.design.default_study`).
    vary
        ``[(factor, values)]`` (:func:`bayesjump.design.parse_vary`); the points are
        their full-factorial grid.
    method
        ``"map"`` or ``"nuts"`` (the model, beside the classic), or ``"classic"``.
    seed
        Replicate ``r`` uses the same random stream at every point (common random
        numbers: the same persons and jumps where the set-up allows), so differences
        between points are the factor's, not the draw's.
    target_loa_ci_cm
        Target half-width of the 95 % CI of the limits of agreement for the
        sample-size table.
    reference
        ``"com"`` (default): heights against the centre of mass's rise from standing to
        apex (a force plate's); ``"point"``: against the tracked point's own rise (motion
        capture of the marker, paper 000's reference). They differ with a body term.
    inference
        The model's :class:`~bayesjump.bayes.InferenceConfig`; default :func:`design_inference`.
    progress
        Wraps the iterable of finished studies (a progress bar).
    map_studies
        How the replicate studies run: ``map_studies(fn, jobs)`` yields ``fn(job)`` for
        every job, in order. Default the built-in ``map``, one after the other here;
        ``bayesjump design --workers N`` passes :func:`bayesjump.batch.map_tasks` (the
        same rows: every study has its own seed). Each worker process compiles the
        MAP solver for itself (or loads it from JAX's persistent cache).
    """
    if reference not in REFERENCE_COLUMNS:
        raise InputError(f"the reference must be com or point, got {reference!r}")
    if method not in METHODS:
        raise InputError(f"the method must be one of {', '.join(METHODS)}, got {method!r}")
    if replicates < 2:
        raise InputError(f"--replicates must be at least 2, got {replicates}")
    if not (math.isfinite(target_loa_ci_cm) and target_loa_ci_cm > 0):
        raise InputError(f"--target-loa-ci must be a positive number of cm, got {target_loa_ci_cm}")
    t0 = time.perf_counter()
    spec = None
    if method != "classic":
        from bayesjump.bayes import load_model_spec

        spec = load_model_spec(model)
        inference = inference or design_inference()
    factors = tuple(n for n, _ in vary)
    grid = design_points(base, vary)
    jobs = [(i, r) for i in range(len(grid)) for r in range(replicates)]
    measure = functools.partial(
        _measure_job, method=method, spec=spec, inference=inference, reference=reference
    )
    done = map_studies(measure, [(grid[i][1], seed, r) for i, r in jobs])
    per_point: dict[int, list[dict]] = {i: [] for i in range(len(grid))}
    counts: dict[tuple[int, str], int] = {}
    for (i, _), (rows, n) in zip(jobs, progress(done) if progress else done, strict=True):
        per_point[i] += [{**row, "point": i} for row in rows]
        for x in dict.fromkeys(n):
            counts[(i, x)] = counts.get((i, x), 0) + 1
    methods = ("classic",) if method == "classic" else ("classic", method)
    points, out_rows, jumps = [], [], []
    for i, (values, cfg) in enumerate(grid):
        rows = per_point[i]
        jumps += rows
        pt = {
            "point": i,
            **values,
            "n_subjects": cfg.n_subjects,
            "n_jumps_per_subject": cfg.n_jumps,
        }
        points.append(pt)

        def col(k, rows=rows):
            return np.array([r[k] for r in rows], float)

        truth = col("height_true_m")
        st = [r["study"] for r in rows]
        sj = [r["subject"] for r in rows]
        for m in methods:
            if m == "classic":
                met = point_metrics(col("classic_m"), truth, study=st, subject=sj, n_true=len(rows))
            else:
                met = point_metrics(
                    col("model_m"),
                    truth,
                    study=st,
                    subject=sj,
                    lo_m=col("model_lo_m"),
                    hi_m=col("model_hi_m"),
                    n_true=len(rows),
                )
            out_rows.append({"point": i, **values, "method": m, **met})
    decomposition = {}
    if factors:
        for m in methods:
            sel = [r for r in out_rows if r["method"] == m]
            decomposition[m] = {}
            for metric in ("bias_cm", "loa_cm"):
                shares = variance_decomposition(sel, factors, metric)
                finite = {f: v for f, v in shares.items() if f in factors and math.isfinite(v)}
                top = max(finite, key=finite.get) if finite else None
                decomposition[m][metric] = {"shares": shares, "dominant": top}
    sample = []
    for r, pt in zip(out_rows, [p for p in points for _ in methods], strict=True):
        sd = r["loa_cm"] / 1.959963984540054 if math.isfinite(r["loa_cm"]) else math.nan
        rho = r["error_icc"] if math.isfinite(r["error_icc"]) else 0.0
        row = {
            "point": r["point"],
            **{f: r[f] for f in factors},
            "method": r["method"],
            "target_loa_ci_cm": target_loa_ci_cm,
            "sd_cm": sd,
            "error_icc": rho,
        }
        for J in JUMPS_FOR_TABLE:
            row[f"subjects_for_{J}_jumps"] = subjects_needed(target_loa_ci_cm, sd, rho, J)
        S, J = pt["n_subjects"], pt["n_jumps_per_subject"]
        row["design_loa_ci_cm"] = float(loa_ci_halfwidth(sd, rho, S, J))
        # the formula's SE against the simulated studies' own spread of the upper limit
        row["design_loa_se_formula_cm"] = row["design_loa_ci_cm"] / 1.959963984540054
        row["design_loa_se_simulated_cm"] = r["loa_high_sd_cm"]
        sample.append(row)
    settings = {
        "replicates": replicates,
        "method": method,
        "model": model if method != "classic" else None,
        "seed": seed,
        "reference": reference,
        "vary": {n: list(v) for n, v in vary},
        "factor_meaning": {n: FACTORS[n].what for n in factors},
        "target_loa_ci_cm": target_loa_ci_cm,
        "base": _config_dict(base),
        "elapsed_s": time.perf_counter() - t0,
        **dict(extra_settings or {}),
    }
    notes = [
        f"point {i} ({_label(grid[i][0])}), {k} of {replicates} studies: {x}"
        for (i, x), k in counts.items()
    ]
    if method != "classic":
        notes.insert(
            0,
            "classic: paper 000's least squares gives no interval, so its "
            "interval_width_cm and interval_coverage are empty",
        )
    return DesignResult(factors, points, out_rows, jumps, decomposition, sample, settings, notes)


def _label(values: Mapping) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items()) or "base"


def _config_dict(cfg: StudyConfig) -> dict:
    d = dataclasses.asdict(cfg)
    d["subjects"] = [dict(s) for s in cfg.subjects]
    return d


def _cell(v):
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return v


def _jsonable(v):
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.generic):
        return _jsonable(v.item())
    return v


def _write_csv(path: Path, rows: Sequence[Mapping]) -> None:
    import csv

    cols = list(dict.fromkeys(k for r in rows for k in r))
    with atomic_write(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(r.get(k, "")) for k in cols})


def write_design(result: DesignResult, out_dir: str | Path) -> dict[str, Path]:
    """Write design.csv, sample_size.csv, jumps.csv and design.json into ``out_dir``."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder; give a folder for the output", path=out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "design": out / "design.csv",
        "sample_size": out / "sample_size.csv",
        "jumps": out / "jumps.csv",
        "summary": out / "design.json",
    }
    _write_csv(paths["design"], result.rows)
    _write_csv(paths["sample_size"], result.sample_size)
    _write_csv(paths["jumps"], result.jumps)
    doc = {
        "kind": "bayesjump design",
        "factors": {f: FACTORS[f].what for f in result.factors},
        "settings": result.settings,
        "points": result.points,
        "metrics": result.rows,
        "metric_columns": list(METRICS),
        "decomposition": result.decomposition,
        "sample_size": result.sample_size,
        "sample_size_method": (
            "subjects needed for the target half-width of the 95 % CI of the limits of "
            "agreement, from the large-sample variance of bias + 1.96 SD with errors "
            "clustered within subjects (bayesjump.design.loa_ci_halfwidth; Bland & Altman "
            "1999, 2007; Lu et al. 2016 for the exact independent-pairs case), with the SD "
            "and the between-subject share of the simulated errors"
        ),
        "notes": result.notes,
    }
    with atomic_write(paths["summary"], "w", encoding="utf-8") as fh:
        json.dump(_jsonable(doc), fh, indent=1)
    return paths
