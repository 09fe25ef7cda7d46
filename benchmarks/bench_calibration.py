"""A calibration cell's studies through ``bayesjump.batch.run_tasks`` on 2 workers
against the present loop (``workers=1``: one after the other in this process).

The same :class:`~bayesjump.simulate.calibration.StudyTask` list (the grid's first cell,
``--replicates`` studies of ``--subjects`` x ``--jumps``, MAP) runs twice each way, in
one process: serial twice, then one LocalCluster that runs it twice (the first pass pays
the workers' imports and compilations, the second is warm). Prints each pass's wall
time, each study's seconds and the worker that ran it, and the load average.

Measured: see ``experiments/calibration/README.md`` ("On several processes").

Usage: ``python benchmarks/bench_calibration.py [--replicates 12] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from bayesjump.batch import connect, run_tasks
from bayesjump.simulate.calibration import StudyTask, grid_cell, header_focal_error, run_study

GRID = Path(__file__).resolve().parents[1] / "experiments" / "calibration" / "grid.toml"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=12)
    ap.add_argument("--subjects", type=int, default=2)
    ap.add_argument("--jumps", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    run, c, cell = grid_cell(GRID, 1)
    study = dict(seed=run["seed"], cell_index=c, cell=cell, n_subjects=args.subjects)
    study |= dict(n_jumps=args.jumps, model=run["model"], method="map", draws=run["draws"])
    study |= dict(chains=run["chains"], focal_error=header_focal_error("prior", run["model"]))
    tasks = [StudyTask(replicate=r, **study) for r in range(args.replicates)]
    walls = {}

    def show(name: str, t0: float, res, on_workers: bool) -> None:
        walls[name] = time.perf_counter() - t0
        assert all(r.ok for r in res), [r.reason for r in res if not r.ok]
        pid = (lambda r: "@" + r.worker.split(":")[-1]) if on_workers else (lambda r: "")
        each = " ".join(f"{r.seconds:.1f}{pid(r)}" for r in res)
        print(f"{name}: {walls[name]:.1f} s; each study (s{'@pid' if on_workers else ''}): {each}")

    print(f"load average before: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for p in ("serial 1", "serial 2"):
        show(p, time.perf_counter(), run_tasks(run_study, tasks, workers=1), False)
    t0 = time.perf_counter()
    with connect(None, workers=args.workers) as engine:
        _ = engine.client
        print(f"cluster of {args.workers} started in {time.perf_counter() - t0:.1f} s")
        for p in ("workers 1", "workers 2"):
            show(p, time.perf_counter(), run_tasks(run_study, tasks, engine=engine), True)
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    first = walls["serial 1"] / walls["workers 1"]
    warm = walls["serial 2"] / walls["workers 2"]
    print(f"ratio serial / workers: first pass {first:.2f} (no cluster start), warm {warm:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
