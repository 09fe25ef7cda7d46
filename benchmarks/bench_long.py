"""Memory and time of ``bayesjump analyze`` on a long recording (issue 23 item 11).

One hour at 240 fps (864 000 frames) with a countermovement jump every 20 s (180 jumps),
1 px Gaussian tracking noise, written as a trajectory CSV; then ``bayesjump analyze``
runs in a subprocess, and its peak resident memory is read with
``resource.getrusage(RUSAGE_CHILDREN)`` (Linux: kilobytes), its wall time with a clock.
The goal: < 1 GB and < 60 s, and memory flat in the recording's length (the same run on
a 10-minute recording for comparison).

Usage: ``python benchmarks/bench_long.py [--minutes 60] [--fps 240] [--checks]``
(``--checks`` also runs the outlier checks that ``-o`` adds by default).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

G = 9.81
K_M_PER_PX = 0.0016


def long_trajectory(minutes: float, fps: float, *, every_s: float = 20.0, seed: int = 0):
    """Rows of a long session: stand, countermovement, push-off, flight, land, stand."""
    rng = np.random.default_rng(seed)
    n = round(minutes * 60 * fps)
    t = np.arange(n) / fps
    y_m = np.zeros(n)
    heights = []
    for start in np.arange(5.0, minutes * 60 - every_s + 5.0, every_s):
        h = float(rng.uniform(0.2, 0.4))
        v = math.sqrt(2 * G * (h - 0.03))
        T = 2 * v / G
        t_cm, t_to = start, start + 0.8  # countermovement: 0.3 m down and back up
        t_ld = t_to + T
        u = (t - t_cm) / 0.8
        m = (u >= 0) & (u < 1)
        y_m[m] = -0.3 * np.sin(np.pi * u[m]) ** 2 + 0.03 * u[m] ** 3
        m = (t >= t_to) & (t < t_ld)
        tau = t[m] - t_to
        y_m[m] = 0.03 + v * tau - 0.5 * G * tau**2
        u = (t - t_ld) / 0.6  # landing: down 0.25 m and back to standing
        m = (u >= 0) & (u < 1)
        y_m[m] = 0.03 * (1 - u[m]) - 0.25 * np.sin(np.pi * u[m]) ** 2
        heights.append(h)
    rows = 960.0 - y_m / K_M_PER_PX + rng.normal(0.0, 1.0 / 1.96, n)
    return t, rows, heights


def write_csv(path: Path, t: np.ndarray, rows: np.ndarray, fps: float) -> None:
    with path.open("w") as fh:
        fh.write(f"# fps: {fps}\n# g: {G}\nt_s,x_px,y_px\n")
        np.savetxt(
            fh, np.column_stack([t, np.full_like(t, 540.0), rows]), fmt="%.6f", delimiter=","
        )


def run_analyze(csv: Path, out: Path, *, checks: bool) -> tuple[float, float, str]:
    """Wall seconds and peak RSS (MB) of ``bayesjump analyze`` in a child process."""
    code = (
        "import resource, sys, runpy\n"
        "sys.argv = ['bayesjump', 'analyze', *sys.argv[1:]]\n"
        "try:\n"
        "    runpy.run_module('bayesjump', run_name='__main__')\n"
        "finally:\n"
        "    print('PEAK_RSS_KB', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "
        "file=sys.stderr)\n"
    )
    args = [str(csv), "-o", str(out), "--no-progress"]
    if not checks:
        args.append("--no-checks")
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    kb = [ln for ln in p.stderr.splitlines() if ln.startswith("PEAK_RSS_KB")]
    peak = int(kb[-1].split()[1]) / 1024 if kb else math.nan
    if p.returncode != 0:
        raise SystemExit(f"analyze failed ({p.returncode}): {p.stderr[-2000:]}")
    return wall, peak, p.stdout


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--fps", type=float, default=240.0)
    ap.add_argument("--checks", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        results = []
        for minutes in (args.minutes / 6, args.minutes):
            t, rows, heights = long_trajectory(minutes, args.fps)
            csv = Path(d) / f"long_{minutes:g}min.csv"
            write_csv(csv, t, rows, args.fps)
            wall, peak, _ = run_analyze(csv, Path(d) / "jumps.csv", checks=args.checks)
            from bayesjump.jumptable import read_jump_table

            table = read_jump_table(Path(d) / "jumps.csv")
            got = np.array([float(r["height_m"] or "nan") for r in table])
            err = got - np.array(heights) if got.size == len(heights) else np.array([np.nan])
            results.append((minutes, t.size, len(heights), len(table), wall, peak, err))
        for minutes, n, nj, nt, wall, peak, err in results:
            print(
                f"{minutes:5.1f} min, {n} frames, {nj} jumps ({nt} found): {wall:5.1f} s, "
                f"peak RSS {peak:6.0f} MB, height error max {np.nanmax(np.abs(err)) * 100:.2f} cm"
            )
        (_, _, _, _, w_s, p_s, _), (_, _, _, _, w_l, p_l, _) = results
        print(f"long / short: time x{w_l / w_s:.2f}, peak RSS x{p_l / p_s:.2f} (6x the frames)")
        print(f"cpu count {os.cpu_count()}; load {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
