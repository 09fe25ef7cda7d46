"""Calibration of the posterior height intervals on simulated studies (issue 5).

For every cell of a grid (fractal noise A, jump-to-jump drift scatter around a
subject-level drift, unknown camera pitch, distance), simulate studies shaped like
paper 000 (6 subjects x 11 jumps; the model sees none of the truth), fit the model and
count how often the true height lies inside the central 95 % interval. Also records the
rank of each true height among its posterior draws (uniform when the intervals are
calibrated at every level: a simulation-based-calibration-style rank check under the
simulator).

    nice -n 10 .venv/bin/python experiments/calibration/calibrate.py [--workers N]

With ``--workers N`` (or ``--scheduler ADDRESS``) each cell's studies run at once on
``bayesjump.batch`` workers; every study keeps its seed, wherever it runs.

Writes out/cells.csv (one row per cell) and out/ranks.csv (one row per jump).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import tomllib
from contextlib import nullcontext
from pathlib import Path

import numpy as np

from bayesjump.batch import connect, run_tasks
from bayesjump.errors import InputError
from bayesjump.simulate.calibration import (
    StudyTask,
    cell_study,
    cell_summary,
    grid_cells,
    header_focal_error,
    run_study,
    study_seed,
    write_rows,
)

HERE = Path(__file__).resolve().parent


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
    ap.add_argument(
        "--workers",
        type=int,
        default=1,
        help="run the studies of a cell on a LocalCluster of N worker processes "
        "(bayesjump.batch; default 1: one after the other in this process, no Dask)",
    )
    ap.add_argument(
        "--scheduler",
        help="run the studies on a running Dask cluster (tcp://HOST:8786), as `bayesjump batch`",
    )
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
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
    try:
        focal_error = header_focal_error(args.focal_error, run["model"])
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    cells = grid_cells(grid)
    if args.body != "none":
        cells = [{**c, "body": args.body} for c in cells]
    if args.max_cells:
        cells = cells[: args.max_cells]
    first = args.first_cell - 1
    distributed = args.workers != 1 or args.scheduler
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary, ranks, broken = [], [], []
    study = dict(seed=run["seed"], n_subjects=n_sub, n_jumps=n_jmp, model=run["model"])
    study |= dict(method=run["method"], draws=draws, chains=chains, focal_error=focal_error)
    study["quiet_ptp_frac"] = args.quiet_ptp
    with connect(args.scheduler, workers=args.workers) if distributed else nullcontext() as eng:
        for c, cell in enumerate(cells):
            if c < first or (args.cells and c + 1 not in args.cells):
                continue
            t0 = time.perf_counter()
            reps_c = range(args.first_replicate, reps)
            tasks = [StudyTask(cell_index=c, replicate=r, cell=cell, **study) for r in reps_c]
            if args.headers_only:
                _headers(c, cell, tasks, args.first_replicate, reps)
                continue
            done = run_tasks(run_study, tasks, workers=args.workers, engine=eng)
            for t, d in zip(tasks, done, strict=True):
                why = d.value.notes if d.ok else [f"{d.error}: {d.reason}"]
                for note in why:
                    print(f"cell {c + 1} replicate {t.replicate + 1}: {note}", file=sys.stderr)
                if not d.ok and d.error != "FitError":  # a bug, not a study that cannot fit
                    broken.append(f"cell {c + 1} replicate {t.replicate + 1}: {d.reason}")
            ok = [d.value for d in done if d.ok]
            failed = len(done) - len(ok)
            row = cell_summary(cell, ok, failed=failed, focal_error=focal_error, model=run["model"])
            summary.append({**row, "seconds": time.perf_counter() - t0})
            write_rows(out / "cells.csv", summary)
            if row["n_jumps"]:
                ranks += [g for o in ok for g in o.rows]
                print(
                    f"cell {c + 1}/{len(cells)} {cell}: coverage {row['coverage_95']:.3f} "
                    f"({row['n_jumps']} jumps, {summary[-1]['seconds']:.0f} s)",
                    file=sys.stderr,
                )
                write_rows(out / "ranks.csv", ranks)
    if broken:
        raise SystemExit(f"{len(broken)} stud(ies) failed unexpectedly; first: {broken[0]}")
    return summary


def _headers(c: int, cell: dict, tasks: list[StudyTask], first: int, reps: int) -> None:
    """--headers-only: the cell's studies drawn, not fitted; the spread of the headers'
    focal-length errors in units of --focal-error."""
    z = []
    for t in tasks:
        _, truth = cell_study(
            cell,
            n_subjects=t.n_subjects,
            n_jumps=t.n_jumps,
            rng=study_seed(t.seed, c, t.replicate),
            focal_error=t.focal_error,
        )
        z += [
            math.log(r[0]["focal_header_px"] / r[0]["focal_px"]) / t.focal_error
            for r in truth.values()
            if r and t.focal_error > 0
        ]
    z = np.asarray(z)
    print(
        f"cell {c + 1} {cell}, replicates {first}..{reps - 1}: "
        f"{z.size} trials, header z mean {z.mean():+.2f}, SD {z.std(ddof=1):.2f}, "
        f"|z| > 2 in {int(np.sum(np.abs(z) > 2))} (expected {0.0455 * z.size:.1f})"
        if z.size > 1
        else f"cell {c + 1}: no header error (--focal-error 0)"
    )


if __name__ == "__main__":
    main()
