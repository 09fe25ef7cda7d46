"""``bayesjump batch`` on 2 workers against one process doing the same recordings in turn.

N rendered videos (ArUco marker, 360 x 640, 120 fps, one to three jumps each) are
tracked and analysed (``--fit none``, no overlays unless ``--overlay``):

- **serial**: one fresh Python process runs :func:`bayesjump.batch.work.process_item` on
  every video in turn (the batch's own task function, so the work is the same);
- **batch**: ``run_batch`` on a new ``LocalCluster`` of ``--workers`` processes.

Both walls include the start-up (imports; for the batch also the cluster), and are also
given without it (from the first item's start to the last item's end). The goal: serial
/ batch >= 1.7 on 2 cores. The per-item overhead of Dask is measured two ways: the round
trip of a task that does nothing (submit to result, one at a time), and the batch's
core-seconds beyond the items' own time, per item. The load average is printed before
and after: on a shared machine other processes take cores too.

The CPU each side used is printed too (the serial process's, the workers' and the
caller's, which runs the scheduler), and with ``--own-sessions`` both are run again with
the serial process and each worker in a session of its own: Linux gives every session
one fair share of the CPU (autogroup), so by default the two workers share one share
between them, as much as the serial process alone gets.

Measured 2026-12-25 on 2 cores shared with 4-6 other busy sessions (``--n 20
--own-sessions``): in one session, at load 6-10, serial 99.3 s, batch 105.3 s (ratio
0.94 with start-up, 0.97 without); the serial process got 0.49 cores, the two workers
0.55 between them. Each in its own session, at load 10-12: serial 72.8 s, batch 70.9 s
(1.03, 1.06), 0.62 cores against 0.75. CPU: serial 45.3-48.6 s, workers 51.0-55.7 s,
caller 3.8-5.0 s. No-op round trip 15-26 ms, cluster start 2.8-4.0 s. On this machine
the ratio measures the other sessions, not the batch: it needs 2 free cores.

Usage: ``python benchmarks/bench_batch.py [--n 20] [--workers 2] [--keep DIR]
[--serial-one-thread] [--own-sessions]`` (``--keep`` renders into DIR once and reuses the videos;
``--serial-one-thread`` gives the serial process the workers' one-thread limits).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bayesjump.batch import WORKER_ENV

SERIAL = """
import json, sys, time
t0 = time.perf_counter()
from bayesjump.batch.items import BatchOptions, FitOptions
from bayesjump.batch.work import process_item
from bayesjump.manifest import read_manifest
rows = read_manifest(sys.argv[1])
opts = BatchOptions(overlay=sys.argv[3] == "1", fit=FitOptions(method="none"))
t1 = time.perf_counter()
recs = [process_item(r, "serial", opts, f"{sys.argv[2]}/{r.subject}_{r.trial}") for r in rows]
t2 = time.perf_counter()
print(json.dumps({"start_s": t1 - t0, "items_s": t2 - t1,
                  "item_seconds": [r["seconds"] for r in recs],
                  "ok": sum(r["status"] == "ok" for r in recs)}))
"""


def render_study(folder: Path, n: int, *, seed: int = 0) -> Path:
    """``n`` rendered videos and their manifest (kept when already there)."""
    from bayesjump.camera import CameraSpec
    from bayesjump.simulate.render import cmj_motion, render_motion

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    camera = CameraSpec.from_vfov(63.0, 360, 640)
    lines = ["subject,trial,path"]
    for i in range(n):
        path = folder / f"S{i % 5}_{i}.mp4"
        lines.append(f"S{i % 5},{i},{path.name}")
        if path.is_file():
            continue
        heights = tuple(rng.uniform(0.2, 0.4, size=1 + i % 3))
        motion = cmj_motion(heights, fps=120.0, lead_s=1.0, pause_s=1.0, tail_s=0.4)
        render_motion(
            path,
            motion,
            rng=np.random.default_rng(seed + i),
            camera=camera,
        )
    manifest = folder / "manifest.csv"
    manifest.write_text("\n".join(lines) + "\n")
    return manifest


def _autogroup() -> str:
    """This process's CPU scheduling group (Linux autogroup: one per session)."""
    try:
        return Path("/proc/self/autogroup").read_text().split()[0]
    except OSError:
        return "?"


def _cpu_s() -> float:
    """CPU seconds of this process, all its threads."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _own_session() -> str:
    """Start a new session here (a new autogroup: its own fair share of the CPU)."""
    with contextlib.suppress(OSError):  # already a session leader
        os.setsid()
    return _autogroup()


def run_serial(
    manifest: Path, out: Path, overlay: bool, *, one_thread: bool = False, own: bool = False
) -> dict:
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-c", SERIAL, str(manifest), str(out), "1" if overlay else "0"],
        capture_output=True,
        text=True,
        check=True,
        start_new_session=own,
        env={
            **os.environ,
            "PYTHONPATH": os.pathsep.join(sys.path),
            **(WORKER_ENV if one_thread else {}),
        },
    )
    info = json.loads(res.stdout.strip().splitlines()[-1])
    info["wall_s"] = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    info["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return info


def _noop() -> int:
    return 0


def run_dask(manifest: Path, out: Path, workers: int, overlay: bool, *, own: bool = False) -> dict:
    from bayesjump.batch import BatchOptions, FitOptions, connect, read_items, run_batch

    rows, _ = read_items(manifest)
    opts = BatchOptions(overlay=overlay, fit=FitOptions(method="none"))
    t0 = time.perf_counter()
    with connect(None, workers=workers) as engine:
        client = engine.client  # start the cluster and set the workers up
        groups = client.run(_own_session if own else _autogroup)
        t1 = time.perf_counter()
        cpu0, here0 = client.run(_cpu_s), _cpu_s()
        summary = run_batch(rows, opts, out, engine)
        t2 = time.perf_counter()
        cpu1, here1 = client.run(_cpu_s), _cpu_s()
        trips = []
        for _ in range(50):
            ts = time.perf_counter()
            engine.client.submit(_noop, pure=False).result()
            trips.append(time.perf_counter() - ts)
    seconds = [r["seconds"] for r in summary.items]
    return {
        "start_s": t1 - t0,
        "items_s": t2 - t1,
        "wall_s": t2 - t0,
        "item_seconds": seconds,
        "ok": sum(r["status"] == "ok" for r in summary.items),
        "noop_round_trip_ms": 1000 * statistics.median(trips),
        "overhead_per_item_ms": 1000 * ((t2 - t1) * workers - sum(seconds)) / len(seconds),
        "cpu_s": sum(cpu1[w] - cpu0[w] for w in cpu1),
        "caller_cpu_s": here1 - here0,
        "groups": sorted(set(groups.values())),
    }


def _report(args, serial: dict, dask: dict, loads, own: bool) -> None:
    where = (
        "each process in a session of its own"
        if own
        else f"all in this session's CPU group ({_autogroup()})"
    )
    print(f"--- {where}; workers' groups: {', '.join(dask['groups'])}")
    print(
        "load average (1 min) before / between / after: "
        f"{' / '.join(f'{x[0]:.1f}' for x in loads)} on {os.cpu_count()} cores"
    )
    for name, r in (("serial", serial), (f"batch ({args.workers} workers)", dask)):
        print(
            f"{name:>20}: wall {r['wall_s']:6.1f} s = start {r['start_s']:5.1f} s + items "
            f"{r['items_s']:6.1f} s; items ok {r['ok']}/{args.n}, item time sum "
            f"{sum(r['item_seconds']):6.1f} s"
        )
    print(
        f"CPU: serial process {serial['cpu_s']:.1f} s in {serial['wall_s']:.1f} s wall "
        f"({serial['cpu_s'] / serial['wall_s']:.2f} cores); workers {dask['cpu_s']:.1f} s in "
        f"{dask['items_s']:.1f} s ({dask['cpu_s'] / dask['items_s']:.2f} cores; caller "
        f"and scheduler {dask['caller_cpu_s']:.1f} s)"
    )
    print(
        f"ratio serial / batch: {serial['wall_s'] / dask['wall_s']:.2f} with start-up, "
        f"{serial['items_s'] / dask['items_s']:.2f} without"
    )
    print(
        f"Dask per item: no-op round trip {dask['noop_round_trip_ms']:.1f} ms (median of 50); "
        f"batch core-seconds beyond the items' own {dask['overhead_per_item_ms']:.0f} ms/item"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20, help="rendered videos (default 20)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--keep", type=Path, help="render into this folder once and reuse it")
    ap.add_argument("--overlay", action="store_true", help="also write the overlays")
    ap.add_argument(
        "--serial-one-thread",
        action="store_true",
        help="run the serial process with the workers' thread limits (one OpenCV/BLAS "
        "thread): the same thread budget per process, the scaling alone",
    )
    ap.add_argument(
        "--own-sessions",
        action="store_true",
        help="also run both with the serial process and each worker in a session of its "
        "own (Linux autogroup): each gets its own fair share of a shared machine, as on "
        "a machine of their own; by default they share this session's",
    )
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp) / "videos"
        t = time.perf_counter()
        manifest = render_study(folder, args.n)
        print(f"{args.n} videos ready in {time.perf_counter() - t:.0f} s ({folder})")
        runs = [False, True] if args.own_sessions else [False]
        for own in runs:
            load0 = os.getloadavg()
            serial = run_serial(
                manifest,
                Path(tmp) / f"serial{own}",
                args.overlay,
                one_thread=args.serial_one_thread,
                own=own,
            )
            load1 = os.getloadavg()
            dask = run_dask(
                manifest, Path(tmp) / f"batch{own}", args.workers, args.overlay, own=own
            )
            load2 = os.getloadavg()
            _report(args, serial, dask, (load0, load1, load2), own)
    return 0


if __name__ == "__main__":
    sys.exit(main())
