"""Calibration studies: simulated studies of a grid cell, fitted, scored against the truth.

A calibration grid (``experiments/calibration/grid.toml``) names cells of perturbations
(tracking noise, drift scatter, pitch, distance); every replicate study of a cell is
drawn from its own stream (:func:`study_seed`) by :func:`cell_study`, fitted by
:func:`fit_cell`, and each fitted jump is scored against the simulator's truth (its
jump found by :func:`true_jump`): inside the central 95 % interval or not, and the
rank of the true height among the draws; :func:`run_study` is one study as a task.
:func:`cell_summary` gives a cell's coverage, errors and pitch; :func:`clustered_se`
the covered share's standard error with the trial as the unit. The scripts of
``experiments/calibration`` share these.

Layering: part of ``simulate``; it fits through :mod:`bayesjump.bayes` (imported
inside the functions).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError

__all__ = [
    "MATCH_S",
    "StudyOutcome",
    "StudyTask",
    "cell_arguments",
    "cell_study",
    "cell_summary",
    "clustered_se",
    "fit_cell",
    "grid_cell",
    "grid_cells",
    "header_focal_error",
    "run_study",
    "study_seed",
    "true_jump",
    "write_rows",
]

MATCH_S = 0.15
"""A detected jump is the true jump whose apex is nearest, within this (s)."""


def true_jump(
    truth: Mapping, subject: str, trial: str, t_apex_s: float, *, within_s: float = MATCH_S
) -> dict | None:
    """Truth row of the jump of ``(subject, trial)`` nearest in apex time to ``t_apex_s``;
    None for a spurious detection (no true apex within ``within_s``)."""
    row = min(truth[(subject, trial)], key=lambda r: abs(r["t_apex_s"] - t_apex_s))
    return row if abs(row["t_apex_s"] - t_apex_s) <= within_s else None


def cell_study(
    cell: Mapping,
    *,
    n_subjects: int,
    n_jumps: int,
    rng: np.random.Generator,
    focal_error: float = 0.0,
):
    """One study of the cell; returns (items, truth): per (subject, trial) the
    simulator's truth rows of its jumps (``bayesjump.simulate`` TRUTH_COLUMNS). The
    tracking noise is fractal unless the cell names another kind (``cell["noise"]``);
    ``cell["body"]`` (default none) draws that tracked point's learned body term.

    ``focal_error``: SD of the log error of the focal length the trajectory's header
    states (the simulator's ``Perturbations.focal_header_sd_rel``: a phone's field of
    view is nominal, stabilisation and slow-motion crops change it). 0 gives the header
    the true focal length; the model's prior (``focal_rel``, 3 % in the shipped models)
    says the header is off by about that much, so a truth that always sits at the
    prior's centre makes the intervals look too wide. One draw per trial, from its own
    stream: the study is otherwise the same.
    """
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=n_subjects,
        n_jumps=n_jumps,
        perturbations=Perturbations(
            noise=cell.get("noise", "fractal"),
            noise_px=cell["noise_px"],
            distance_m=cell["distance_m"],
            pitch_deg=cell["pitch_deg"],
            size_noise_px=cell.get("size_noise_px", 0.3),
            focal_header_sd_rel=focal_error,
            body=cell.get("body", "none"),
        ),
        spread=Spread(
            drift_subject_sd_m=cell.get("drift_subject_sd_m", 0.1),
            drift_jump_sd_m=cell["drift_jump_sd_m"],
            distance_sd_m=cell.get("distance_sd_m", 0.0),
        ),
    )
    sims = simulate_study(cfg, rng=rng)
    items = [(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims]
    truth = {(str(s.subject), str(s.trial)): s.truth for s in sims}
    return items, truth


def study_seed(seed: int, cell_index: int, replicate: int) -> np.random.Generator:
    """The random stream of study ``replicate`` (0-based) of cell ``cell_index`` (0-based)
    of a grid seeded ``seed``: every script that refits a calibration study draws it
    from here."""
    return np.random.default_rng([seed, cell_index, replicate])


def grid_cells(grid: Mapping) -> list[dict]:
    """The cells of a ``[grid]`` table, in grid order (the last key varies fastest)."""
    return [dict(zip(grid, v, strict=True)) for v in itertools.product(*grid.values())]


def grid_cell(config: str | Path, cell: int) -> tuple[dict, int, dict]:
    """``(run settings, 0-based cell index, cell)`` of cell ``cell`` (1-based, in grid
    order) of a grid file.

    Raises
    ------
    InputError
        No such cell; the message names the file.
    """
    conf = tomllib.loads(Path(config).read_text())
    cells = grid_cells(conf["grid"])
    if not 1 <= cell <= len(cells):
        raise InputError(f"{config}: the grid has cells 1..{len(cells)}, not {cell}")
    return conf["run"], cell - 1, cells[cell - 1]


def cell_arguments(
    ap: argparse.ArgumentParser,
    *,
    config: str | Path,
    subjects: int | None = None,
    jumps: int | None = None,
) -> None:
    """The options naming one cell's studies, shared by the scripts that take a cell
    apart: the grid file (default ``config``), the cell, the subjects and jumps per study
    (None: the grid file's), the header's focal-length error and the model."""
    ap.add_argument("--config", default=str(config))
    ap.add_argument("--cell", type=int, required=True, help="1-based, in grid order")
    ap.add_argument("--subjects", type=int, default=subjects)
    ap.add_argument("--jumps", type=int, default=jumps)
    ap.add_argument("--focal-error", default="prior", help="as calibrate.py")
    ap.add_argument("--model", help="override the model (a name or a TOML path)")


def header_focal_error(value: str, model: str) -> float:
    """The header's focal-length error: a number >= 0, or "prior" (the model's focal_rel
    prior SD).

    Raises
    ------
    InputError
        Not a number, negative, or "prior" with a focal_rel prior that is not lognormal.
    """
    if value == "prior":
        from bayesjump.bayes import load_model_spec

        p = load_model_spec(model).prior("focal_rel")
        if p.dist != "lognormal":
            raise InputError(f"focal error 'prior' needs a lognormal focal_rel, got {p.dist}")
        return float(p.scale)
    try:
        sd = float(value)
    except ValueError:
        raise InputError(f"the focal error must be a number or 'prior', got {value!r}") from None
    if not sd >= 0.0:
        raise InputError(f"the focal error must be >= 0, got {value!r}")
    return sd


def fit_cell(
    items,
    truth,
    *,
    model: str,
    method: str,
    draws: int,
    chains: int,
    seed: int,
    quiet_ptp_frac: float | None = None,
    body: str = "none",
):
    """Fit one study (:func:`cell_study`'s items) and score every fitted jump against
    its true jump. ``body`` turns the model's body term on for that tracked point
    (:func:`bayesjump.bayes.spec.with_body`; the studies of a cell with ``body`` draw
    the same point's term).

    Returns ``(rows, result, notes)``: per jump the true height, the posterior mean,
    SD and central 95 % interval, whether it covers the truth, whether the fit flags it
    (:func:`~bayesjump.bayes.study.fit_flags`), the rank of the truth
    among the draws, the classic height, the header's log focal error and (with pitch)
    the trial's pitch posterior; the :class:`~bayesjump.bayes.result.FitResult`; and a
    note per spurious detection (a jump with no true jump, left out).
    """
    import jax

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.spec import with_body
    from bayesjump.bayes.study import fit_flags, fit_study, prepare_study
    from bayesjump.classic import ClassicConfig

    classic = ClassicConfig(quiet_ptp_frac=quiet_ptp_frac) if quiet_ptp_frac else None
    prep = prepare_study(items, classic_config=classic)
    cfg = InferenceConfig(num_warmup=draws, num_samples=draws, num_chains=chains)
    spec = load_model_spec(model)
    if body != "none":
        spec = with_body(spec, body)
    res = fit_study(prep, spec, method=method, key=jax.random.key(seed), config=cfg)
    flags = fit_flags(res)
    h = res.draws("height_m")
    post = res.tree["posterior"]
    pitch = res.draws("pitch_deg") if "pitch_deg" in post else None
    out, notes = [], []
    for i, j in enumerate(res.data.jumps):
        row = true_jump(truth, j.subject, j.trial, j.t_apex_s)
        if row is None:  # the classic step found a jump the simulator did not make
            notes.append(f"subject {j.subject} jump {j.jump}: no true jump, left out")
            continue
        t = row["height_true_m"]
        lo, hi = np.quantile(h[:, i], [0.025, 0.975])
        out.append(
            {
                "subject": j.subject,
                "trial": j.trial,
                "jump": j.jump,
                "true_m": t,
                "mean_m": float(h[:, i].mean()),
                "sd_m": float(h[:, i].std()),
                "lo_m": float(lo),
                "hi_m": float(hi),
                "inside": int(lo <= t <= hi),
                # the fit's own flag: a height it cannot vouch for (bayes.study.fit_flags)
                "flagged": int(i in flags),
                "rank": float(np.mean(h[:, i] < t)),
                "classic_m": j.height_m,
                # log(header / true focal length): how far off the model's prior centre was
                "focal_header_log_err": math.log(row["focal_header_px"] / row["focal_px"]),
            }
        )
        if pitch is not None:  # the jump's trial's pitch posterior (one per trial)
            c = int(res.data.jump_trial[i])
            plo, phi = np.quantile(pitch[:, c], [0.025, 0.975])
            out[-1].update(
                pitch_mean_deg=float(pitch[:, c].mean()),
                pitch_sd_deg=float(pitch[:, c].std()),
                pitch_lo_deg=float(plo),
                pitch_hi_deg=float(phi),
            )
    return out, res, notes


@dataclass(frozen=True)
class StudyTask:
    """One calibration study: replicate ``replicate`` of cell ``cell_index`` (0-based) of
    a grid seeded ``seed``, and how to fit it (:func:`run_study`)."""

    seed: int
    cell_index: int
    replicate: int
    cell: Mapping
    n_subjects: int
    n_jumps: int
    model: str
    method: str
    draws: int
    chains: int
    focal_error: float = 0.0
    quiet_ptp_frac: float | None = None


@dataclass(frozen=True)
class StudyOutcome:
    """:func:`run_study`'s scored jumps (:func:`fit_cell` rows with the cell's settings,
    ``cell`` and ``replicate``), the fit's divergences and largest R-hat (0 with one
    chain), and its notes."""

    rows: list[dict] = field(default_factory=list)
    n_divergent: int = 0
    max_rhat: float = 0.0
    notes: tuple[str, ...] = ()


def run_study(task: StudyTask) -> StudyOutcome:
    """Draw one study (:func:`cell_study` from :func:`study_seed`), fit it with key
    ``replicate`` (:func:`fit_cell`) and score it: the same numbers wherever it runs.

    Raises
    ------
    FitError
        The study cannot be fitted (e.g. the classic step finds no quiet standing).
    """
    cell = task.cell
    items, truth = cell_study(
        cell,
        n_subjects=task.n_subjects,
        n_jumps=task.n_jumps,
        rng=study_seed(task.seed, task.cell_index, task.replicate),
        focal_error=task.focal_error,
    )
    got, res, notes = fit_cell(
        items,
        truth,
        model=task.model,
        method=task.method,
        draws=task.draws,
        chains=task.chains,
        seed=task.replicate,
        quiet_ptp_frac=task.quiet_ptp_frac,
        body=cell.get("body", "none"),
    )
    for g in got:
        g.update(
            cell=task.cell_index, replicate=task.replicate, **cell, focal_error=task.focal_error
        )
    d = res.diagnostics
    return StudyOutcome(
        got, int(d.n_divergent), float(d.max_rhat) if task.chains > 1 else 0.0, tuple(notes)
    )


def clustered_se(inside: Sequence, cluster: Sequence) -> float:
    """SE of the covered share with clusters as the independent units (sandwich form):
    :math:`\\sqrt{\\tfrac{k}{k-1} \\sum_c (\\sum_{i \\in c} (y_i - p))^2} / N`, k clusters
    (NaN with fewer than two)."""
    y = np.asarray(inside, float)
    cluster = np.asarray(cluster)
    p = y.mean()
    labels = np.unique(cluster)
    k = labels.size
    if k < 2:
        return float("nan")
    sums = np.array([np.sum(y[cluster == c] - p) for c in labels])
    return float(np.sqrt(k / (k - 1) * np.sum(sums**2)) / y.size)


def write_rows(path: str | Path, rows: Sequence[Mapping]) -> None:
    """Rows as a CSV file, the columns in order of first appearance (missing: empty)."""
    cols: list = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with Path(path).open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows(rows)


def cell_summary(
    cell: Mapping,
    outcomes: Sequence[StudyOutcome],
    *,
    failed: int,
    focal_error: float,
    model: str,
) -> dict:
    """One row of ``cells.csv``: a cell's coverage of the 95 % intervals (with its SE,
    the trial as the unit: its jumps share scale, focal length, pitch and noise), the
    model's and the classic method's RMSE, the fits' divergences and largest R-hat, and
    the pitch posterior against the true pitch (:func:`pitch_summary`)."""
    rows = [g for o in outcomes for g in o.rows]
    if not rows:
        return {**cell, "n_jumps": 0, "coverage_95": math.nan, "failed_studies": failed}
    inside = np.array([g["inside"] for g in rows])
    err = np.array([g["mean_m"] - g["true_m"] for g in rows])
    cerr = np.array([g["classic_m"] - g["true_m"] for g in rows])
    trials = [f"{g['replicate']}/{g['subject']}/{g['trial']}" for g in rows]
    return {
        **cell,
        "focal_error": focal_error,
        "n_jumps": len(rows),
        "failed_studies": failed,
        "coverage_95": float(inside.mean()),
        "coverage_se": clustered_se(inside, trials),
        "mean_sd_cm": 100 * float(np.mean([g["sd_m"] for g in rows])),
        "rmse_model_cm": 100 * float(np.sqrt(np.mean(err**2))),
        "rmse_classic_cm": 100 * float(np.sqrt(np.mean(cerr**2))),
        "divergences": sum(o.n_divergent for o in outcomes),
        "max_rhat": max([0.0, *(o.max_rhat for o in outcomes)]),
        **pitch_summary(rows, cell["pitch_deg"], model),
    }


def pitch_summary(rows: Sequence[Mapping], pitch_true_deg: float, model: str) -> dict:
    """Pitch posterior against the true pitch, one count per trial (its jumps share it):
    how often the 95 % interval covers the truth, and how often the posterior is
    prior-dominated (:func:`bayesjump.bayes.study.pitch_prior_dominated`); empty
    without pitch in the rows."""
    from bayesjump.bayes import load_model_spec
    from bayesjump.bayes.study import pitch_prior_dominated

    trials = {(g["replicate"], g["subject"], g["trial"]): g for g in rows if "pitch_lo_deg" in g}
    if not trials:
        return {}
    prior_sd = load_model_spec(model).prior("pitch_deg").scale
    t = list(trials.values())
    err = np.array([g["pitch_mean_deg"] - pitch_true_deg for g in t])
    return {
        "pitch_trials": len(t),
        "pitch_coverage_95": float(
            np.mean([g["pitch_lo_deg"] <= pitch_true_deg <= g["pitch_hi_deg"] for g in t])
        ),
        "pitch_prior_dominated": float(
            np.mean([pitch_prior_dominated(g["pitch_sd_deg"], prior_sd) for g in t])
        ),
        "pitch_mean_sd_deg": float(np.mean([g["pitch_sd_deg"] for g in t])),
        "pitch_rmse_deg": float(np.sqrt(np.mean(err**2))),
    }
