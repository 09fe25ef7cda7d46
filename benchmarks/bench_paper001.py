"""Paper 001's whole sweep: batched JAX vs a plain NumPy/SciPy per-jump loop.

    nice -n 10 .venv/bin/python benchmarks/bench_paper001.py [--n 2000] [--loop-jumps 400]

The batched path simulates every sweep point of experiments/paper001/config.toml
(N jumps each) with :func:`bayesjump.simulate.batch.window_renderer` and reconstructs
with :func:`bayesjump.classic.batched.analyze_windows`. The baseline runs the lead's
NumPy/SciPy :func:`bayesjump.classic.analyze_trajectory` jump by jump on the same
simulated rows; because a full loop would take many minutes it runs on a subsample
(``--loop-jumps`` jumps spread over all points) and is extrapolated per jump to the
whole sweep. Both run in this process, on the same machine, one after the other.
"""

from __future__ import annotations

import argparse
import os
import time
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401
from bayesjump.camera import CameraSpec
from bayesjump.classic import ClassicConfig, analyze_trajectory
from bayesjump.classic.batched import analyze_windows
from bayesjump.simulate.batch import jump_windows, window_renderer
from bayesjump.simulate.sweep import SWEEP_SETTINGS, sweep_points
from bayesjump.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="jumps per sweep point")
    ap.add_argument("--loop-jumps", type=int, default=400, help="jumps the NumPy loop runs")
    ap.add_argument("--all-points", action="store_true", help="also the convention sweeps")
    args = ap.parse_args(argv)
    cfg = tomllib.loads((ROOT / "experiments/paper001/config.toml").read_text(encoding="utf-8"))
    points = sweep_points(cfg)
    if not args.all_points:  # the paper's own sweeps, without our convention variants
        extra = ("cam_", "low_", "move_", "_window", "neg_", "combinedlow")
        points = [p for p in points if not any(e in p["sweep"] + "_" for e in extra)]
    g, fps, n = float(cfg["g"]), float(cfg["fps"]), args.n
    cam = CameraSpec.from_vfov(
        cfg["vfov_deg"],
        cfg["image_w_px"],
        cfg["image_h_px"],
        camera_height_m=cfg["camera_height_m"],
    )
    w = jump_windows(
        n,
        rng=np.random.default_rng(cfg["seed"]),
        g=g,
        fps=fps,
        quiet_before_s=cfg["quiet_before_s"],
    )
    render = window_renderer(w, g=g, camera=cam, fps=fps, fractal_base_hz=cfg["fractal_base_hz"])
    n_quiet = int(np.searchsorted(w.t_s, cfg["quiet_before_s"]))
    max_ff = int(np.ceil(np.sqrt(2 * w.height_m.max() / g) * fps)) + 40  # half flight + margin
    classic = ClassicConfig.paper000()  # the batched reconstruction is paper 000
    key = jax.random.key(0)

    def settings(p):
        return {k: np.full(n, float(p.get(k, 0.0))) for k in SWEEP_SETTINGS}

    # Warm-up: compile both programs once (reported separately).
    t0 = time.perf_counter()
    y = render(key, standing_m=w.standing_m, **settings(points[0])).block_until_ready()
    h0 = jnp.mean(y[:, :n_quiet], axis=1)
    analyze_windows(
        w.t_s, y, g=g, config=classic, standing_row_px=h0, max_freefall_frames=max_ff
    ).height_m.block_until_ready()
    compile_s = time.perf_counter() - t0

    sim_s = rec_s = search_s = 0.0
    sample = np.linspace(0, len(points) * n - 1, args.loop_jumps).astype(int)
    kept: dict[int, list[tuple[int, np.ndarray]]] = {}
    t_all = time.perf_counter()
    for i, p in enumerate(points):
        ta = time.perf_counter()
        y = render(jax.random.fold_in(key, i), standing_m=w.standing_m, **settings(p))
        y.block_until_ready()
        tb = time.perf_counter()
        if p.get("standing", "quiet") == "quiet":
            h0 = jnp.mean(y[:, :n_quiet], axis=1)
            r = analyze_windows(
                w.t_s, y, g=g, config=classic, standing_row_px=h0, max_freefall_frames=max_ff
            )
        else:
            h0 = None
            r = analyze_windows(w.t_s, y, g=g, config=classic, max_freefall_frames=max_ff)
        r.height_m.block_until_ready()
        tc = time.perf_counter()
        # Paper 000's own standing search on the same rows (the full algorithm).
        rs = analyze_windows(w.t_s, y, g=g, config=classic, max_freefall_frames=max_ff)
        rs.height_m.block_until_ready()
        search_s += time.perf_counter() - tc
        sim_s += tb - ta
        rec_s += tc - tb
        mine = sample[(sample >= i * n) & (sample < (i + 1) * n)] - i * n
        if mine.size:
            yy = np.asarray(y)
            kept[i] = [
                (
                    int(j),
                    yy[j],
                    None if h0 is None else float(h0[j]),
                    float(r.height_m[j]),
                    float(rs.height_m[j]),
                )
                for j in mine
            ]
    total_s = time.perf_counter() - t_all - search_s

    # Baseline: the NumPy/SciPy algorithm, one jump at a time.
    n_loop, worst = 0, 0.0
    t0 = time.perf_counter()
    for _, items in kept.items():
        for _, row, h0, h_batched, _ in items:
            c = classic if h0 is None else ClassicConfig(standing=h0)
            res = analyze_trajectory(Trajectory(w.t_s, np.zeros_like(row), row), g=g, config=c)
            n_loop += 1
            if res[0].flag == "" and np.isfinite(h_batched):
                worst = max(worst, abs(res[0].height_m - h_batched))
    loop_per_jump = (time.perf_counter() - t0) / n_loop
    # The same sampled jumps through the NumPy version's own standing search.
    t0 = time.perf_counter()
    for _, items in kept.items():
        for _, row, _, _, h_search in items:
            res = analyze_trajectory(
                Trajectory(w.t_s, np.zeros_like(row), row), g=g, config=classic
            )
            if res[0].flag == "" and np.isfinite(h_search):
                worst = max(worst, abs(res[0].height_m - h_search))
    loop_search_per_jump = (time.perf_counter() - t0) / n_loop
    n_total = len(points) * n
    loop_total = loop_per_jump * n_total
    out = {
        "points": len(points),
        "jumps": n_total,
        "compile_s": compile_s,
        "batched_sim_s": sim_s,
        "batched_rec_s": rec_s,
        "batched_total_s": total_s,
        "loop_per_jump_ms": 1e3 * loop_per_jump,
        "loop_total_s_extrapolated": loop_total,
        "ratio_reconstruction": loop_total / rec_s,
        "ratio_whole": (sim_s + loop_total) / total_s,
        "batched_search_rec_s": search_s,
        "loop_search_per_jump_ms": 1e3 * loop_search_per_jump,
        "ratio_search": loop_search_per_jump * n_total / search_s,
        "max_height_diff_m": worst,
        "loop_jumps": n_loop,
    }
    print(f"sweep: {len(points)} points x {n} jumps = {n_total} jumps")
    print("mode 1, as experiments/paper001 runs: standing row = mean of the known quiet phase")
    print(
        f"batched JAX: simulate {sim_s:.1f} s + reconstruct {rec_s:.1f} s = whole sweep "
        f"{total_s:.1f} s (compilation once: {compile_s:.1f} s)"
    )
    print(
        f"NumPy/SciPy loop: {1e3 * loop_per_jump:.2f} ms per jump on {n_loop} sampled jumps "
        f"-> {loop_total:.0f} s for the sweep (extrapolated)"
    )
    print(f"ratio (reconstruction, loop / batched): {out['ratio_reconstruction']:.0f}x")
    print(f"ratio (whole sweep, same simulation + loop vs batched): {out['ratio_whole']:.0f}x")
    print(
        f"paper 000's own standing search (1 s window, 0.02 phi), same rows: batched "
        f"{search_s:.1f} s, loop {1e3 * loop_search_per_jump:.2f} ms per jump -> "
        f"{loop_search_per_jump * n_total:.0f} s; ratio {out['ratio_search']:.0f}x"
    )
    print(f"largest |height difference| batched vs loop: {worst:.2e} m")
    print(f"load average: {os.getloadavg()[0]:.1f} (2 cores shared)")
    return out


if __name__ == "__main__":
    main()
