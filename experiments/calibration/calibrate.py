"""Calibration of the posterior height intervals on simulated studies (issue 5).

For every cell of a grid (fractal noise A, jump-to-jump drift scatter around a
subject-level drift, unknown camera pitch, distance), simulate studies shaped like
paper 000 (6 subjects x 11 jumps; the model sees none of the truth), fit the model and
count how often the true height lies inside the central 95 % interval. Also records the
rank of each true height among its posterior draws (uniform when the intervals are
calibrated at every level: a simulation-based-calibration-style rank check under the
simulator).

    nice -n 10 .venv/bin/python experiments/calibration/calibrate.py

Writes out/cells.csv (one row per cell) and out/ranks.csv (one row per jump).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def simulate(
    cell: dict,
    *,
    n_subjects: int,
    n_jumps: int,
    rng: np.random.Generator,
    focal_error: float = 0.0,
):
    """One study of the cell; returns (items, truth): per (subject, trial) the
    simulator's truth rows of its jumps (``bayesjump.simulate`` TRUTH_COLUMNS). The
    tracking noise is fractal unless the cell names another kind (``cell["noise"]``).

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


def study_seed(run: dict, cell_index: int, replicate: int) -> np.random.Generator:
    """The random stream of study ``replicate`` (0-based) of cell ``cell_index`` (0-based):
    every script that refits a calibration study draws it from here."""
    return np.random.default_rng([run["seed"], cell_index, replicate])


def grid_cells(grid: dict) -> list[dict]:
    """The cells of a ``[grid]`` table, in grid order (the last key varies fastest)."""
    return [dict(zip(grid, v, strict=True)) for v in itertools.product(*grid.values())]


def grid_cell(config: str | Path, cell: int) -> tuple[dict, int, dict]:
    """``(run settings, 0-based cell index, cell)`` of cell ``cell`` (1-based, in grid
    order) of a grid file; exits with a one-line message naming the file if there is no
    such cell."""
    conf = tomllib.loads(Path(config).read_text())
    cells = grid_cells(conf["grid"])
    if not 1 <= cell <= len(cells):
        raise SystemExit(f"{config}: --cell must be 1..{len(cells)}, got {cell}")
    return conf["run"], cell - 1, cells[cell - 1]


def cell_arguments(
    ap: argparse.ArgumentParser, *, subjects: int | None = None, jumps: int | None = None
) -> None:
    """The options naming one cell's studies, shared by the scripts that take a cell
    apart: ``--config``, ``--cell``, ``--subjects`` / ``--jumps`` (None: the grid
    file's), ``--focal-error`` and ``--model``."""
    ap.add_argument("--config", default=str(HERE / "grid_quick.toml"))
    ap.add_argument("--cell", type=int, required=True, help="1-based, in grid order")
    ap.add_argument("--subjects", type=int, default=subjects)
    ap.add_argument("--jumps", type=int, default=jumps)
    ap.add_argument("--focal-error", default="prior", help="as calibrate.py")
    ap.add_argument("--model", help="override the model (a name or a TOML path)")


#: A detected jump is the true jump whose apex is nearest, within this (s).
MATCH_S = 0.15


def true_jump(truth, subject: str, trial: str, t_apex_s: float) -> dict | None:
    """Truth row of the jump nearest in apex time, None for a spurious detection."""
    row = min(truth[(subject, trial)], key=lambda r: abs(r["t_apex_s"] - t_apex_s))
    return row if abs(row["t_apex_s"] - t_apex_s) <= MATCH_S else None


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
    """Fit one study (``simulate``'s items) and match its jumps to the truth. ``body``
    turns the model's body term on for that tracked point (``bayesjump.bayes.with_body``;
    the studies of a cell with ``body`` draw the same point's term)."""
    import jax

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.spec import with_body
    from bayesjump.bayes.study import fit_study, prepare_study
    from bayesjump.classic import ClassicConfig

    classic = ClassicConfig(quiet_ptp_frac=quiet_ptp_frac) if quiet_ptp_frac else None
    prep = prepare_study(items, classic_config=classic)
    cfg = InferenceConfig(num_warmup=draws, num_samples=draws, num_chains=chains)
    spec = load_model_spec(model)
    if body != "none":
        spec = with_body(spec, body)
    res = fit_study(prep, spec, method=method, key=jax.random.key(seed), config=cfg)
    h = res.draws("height_m")
    post = res.tree["posterior"]
    pitch = res.draws("pitch_deg") if "pitch_deg" in post else None
    out = []
    for i, j in enumerate(res.data.jumps):
        row = true_jump(truth, j.subject, j.trial, j.t_apex_s)
        if row is None:  # the classic step found a jump the simulator did not make
            print(f"subject {j.subject} jump {j.jump}: no true jump, left out", file=sys.stderr)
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
    return out, res


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--config", default=str(HERE / "grid.toml"))
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--replicates", type=int, help="override studies per cell")
    ap.add_argument("--draws", type=int, help="override NUTS draws")
    ap.add_argument("--chains", type=int, help="override NUTS chains")
    ap.add_argument("--subjects", type=int)
    ap.add_argument("--jumps", type=int)
    ap.add_argument("--max-cells", type=int, help="only the first N cells (smoke runs)")
    ap.add_argument("--first-cell", type=int, default=1, help="start at this cell (1-based)")
    ap.add_argument(
        "--first-replicate",
        type=int,
        default=0,
        help="skip replicates below this index (0-based), to add studies to an earlier run",
    )
    ap.add_argument("--method", choices=("nuts", "map", "svi"), help="override the method")
    ap.add_argument("--model", help="override the model (a name in models/ or a TOML path)")
    ap.add_argument(
        "--body",
        default="none",
        help="a tracked point (sacrum, hip_centre, face): every study draws that point's "
        "learned body term (bayesjump.simulate, perturbation body) and the model fits "
        "with the same term on (models/body/POINT.toml); default none: ideal points",
    )
    ap.add_argument(
        "--cells", type=int, nargs="+", help="only these cells (1-based, in grid order)"
    )
    ap.add_argument(
        "--quiet-ptp",
        type=float,
        help="the classic step's quiet-standing threshold, a fraction of the trajectory's "
        "range (paper 000: 0.02; strong tracking noise needs more, as `bayesjump fit "
        "--quiet-ptp`)",
    )
    ap.add_argument(
        "--headers-only",
        action="store_true",
        help="simulate the studies without fitting them and print per cell the spread of "
        "the headers' focal-length errors in units of --focal-error (z: N(0, 1) by design)",
    )
    ap.add_argument(
        "--focal-error",
        default="prior",
        help="SD of the log error of the header's focal length: a number, or 'prior' "
        "(default): the model's focal_rel prior SD, i.e. the header is as far off as "
        "the model says it may be; 0: the header is exact (the runs before 15 Dec)",
    )
    args = ap.parse_args(argv)
    conf = tomllib.loads(Path(args.config).read_text())
    run = conf["run"]
    if args.method:
        run["method"] = args.method
    if args.model:
        run["model"] = args.model
    grid = conf["grid"]
    reps = args.replicates or run["replicates"]
    draws = args.draws or run["draws"]
    chains = args.chains or run["chains"]
    n_sub = args.subjects or run["subjects"]
    n_jmp = args.jumps or run["jumps"]
    focal_error = header_focal_error(args.focal_error, run["model"])
    cells = grid_cells(grid)
    if args.body != "none":
        cells = [{**c, "body": args.body} for c in cells]
    if args.max_cells:
        cells = cells[: args.max_cells]
    first = args.first_cell - 1
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary, ranks = [], []
    from bayesjump.errors import FitError

    for c, cell in enumerate(cells):
        if c < first or (args.cells and c + 1 not in args.cells):
            continue
        rows, t0, n_div, rhat, failed = [], time.perf_counter(), 0, 0.0, 0
        header_z = []
        for r in range(args.first_replicate, reps):
            rng = study_seed(run, c, r)
            items, truth = simulate(
                cell, n_subjects=n_sub, n_jumps=n_jmp, rng=rng, focal_error=focal_error
            )
            if args.headers_only:
                header_z += [
                    math.log(t[0]["focal_header_px"] / t[0]["focal_px"]) / focal_error
                    for t in truth.values()
                    if t and focal_error > 0
                ]
                continue
            try:
                got, res = fit_cell(
                    items,
                    truth,
                    model=run["model"],
                    method=run["method"],
                    draws=draws,
                    chains=chains,
                    seed=r,
                    quiet_ptp_frac=args.quiet_ptp,
                    body=cell.get("body", "none"),
                )
            except FitError as exc:  # e.g. the classic step finds no quiet standing phase
                failed += 1
                print(f"cell {c + 1} replicate {r + 1}: {str(exc)[:200]}", file=sys.stderr)
                continue
            n_div += res.diagnostics.n_divergent
            rhat = max(rhat, res.diagnostics.max_rhat if chains > 1 else 0.0)
            for g in got:
                g.update(cell=c, replicate=r, **cell, focal_error=focal_error)
            rows += got
        if args.headers_only:
            z = np.asarray(header_z)
            print(
                f"cell {c + 1} {cell}, replicates {args.first_replicate}..{reps - 1}: "
                f"{z.size} trials, header z mean {z.mean():+.2f}, SD {z.std(ddof=1):.2f}, "
                f"|z| > 2 in {int(np.sum(np.abs(z) > 2))} (expected {0.0455 * z.size:.1f})"
                if z.size > 1
                else f"cell {c + 1}: no header error (--focal-error 0)"
            )
            continue
        if not rows:
            summary.append(
                {
                    **cell,
                    "n_jumps": 0,
                    "coverage_95": math.nan,
                    "failed_studies": failed,
                    "seconds": time.perf_counter() - t0,
                }
            )
            _write(out / "cells.csv", summary)
            continue
        inside = np.array([g["inside"] for g in rows])
        p = float(inside.mean())
        err = np.array([g["mean_m"] - g["true_m"] for g in rows])
        cerr = np.array([g["classic_m"] - g["true_m"] for g in rows])
        summary.append(
            {
                **cell,
                "focal_error": focal_error,
                "n_jumps": len(rows),
                "coverage_95": p,
                # the trial as the unit: its jumps share scale, focal length, pitch, noise
                "coverage_se": _combine().clustered_se(
                    inside, [f"{g['replicate']}/{g['subject']}/{g['trial']}" for g in rows]
                ),
                "mean_sd_cm": 100 * float(np.mean([g["sd_m"] for g in rows])),
                "rmse_model_cm": 100 * float(np.sqrt(np.mean(err**2))),
                "rmse_classic_cm": 100 * float(np.sqrt(np.mean(cerr**2))),
                "divergences": n_div,
                "max_rhat": rhat,
                "seconds": time.perf_counter() - t0,
            }
        )
        summary[-1].update(_pitch_summary(rows, cell["pitch_deg"], run["model"]))
        ranks += rows
        print(
            f"cell {c + 1}/{len(cells)} {cell}: coverage {p:.3f} "
            f"({len(rows)} jumps, {summary[-1]['seconds']:.0f} s)",
            file=sys.stderr,
        )
        _write(out / "cells.csv", summary)
        _write(out / "ranks.csv", ranks)
    return summary


def _pitch_summary(rows: list[dict], pitch_true_deg: float, model: str) -> dict:
    """Pitch posterior against the true pitch, one count per trial (its jumps share it):
    how often the 95 % interval covers the truth, and how often the posterior is
    prior-dominated (:func:`bayesjump.bayes.study.pitch_prior_dominated`)."""
    from bayesjump.bayes import load_model_spec
    from bayesjump.bayes.study import pitch_prior_dominated

    trials = {}
    for g in rows:
        if "pitch_lo_deg" in g:
            trials[(g["replicate"], g["subject"], g["trial"])] = g
    if not trials:
        return {}
    prior_sd = load_model_spec(model).prior("pitch_deg").scale
    inside = [t["pitch_lo_deg"] <= pitch_true_deg <= t["pitch_hi_deg"] for t in trials.values()]
    dominated = [pitch_prior_dominated(t["pitch_sd_deg"], prior_sd) for t in trials.values()]
    err = np.array([t["pitch_mean_deg"] - pitch_true_deg for t in trials.values()])
    return {
        "pitch_trials": len(trials),
        "pitch_coverage_95": float(np.mean(inside)),
        "pitch_prior_dominated": float(np.mean(dominated)),
        "pitch_mean_sd_deg": float(np.mean([t["pitch_sd_deg"] for t in trials.values()])),
        "pitch_rmse_deg": float(np.sqrt(np.mean(err**2))),
    }


def _combine():
    from bayesjump._io import load_script

    return load_script(HERE / "combine.py")


def header_focal_error(value: str, model: str) -> float:
    """``--focal-error``: a number, or "prior" (the model's focal_rel prior SD)."""
    if value == "prior":
        from bayesjump.bayes import load_model_spec

        p = load_model_spec(model).prior("focal_rel")
        if p.dist != "lognormal":
            raise SystemExit(f"--focal-error prior needs a lognormal focal_rel, got {p.dist}")
        return float(p.scale)
    try:
        sd = float(value)
    except ValueError:
        raise SystemExit(f"--focal-error must be a number or 'prior', got {value!r}") from None
    if not sd >= 0.0:
        raise SystemExit(f"--focal-error must be >= 0, got {value!r}")
    return sd


def _write(path: Path, rows: list[dict]) -> None:
    cols = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
