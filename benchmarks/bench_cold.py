"""Time of `bayesjump fit --method map` in a fresh process: cold and warm compile cache.

Each run is a new Python process (as a user's first command is): once with an empty
persistent compile cache (cold), then twice more with the cache that run filled (warm).
Every child runs the CLI's own fit (``bayesjump fit MANIFEST --method map``) and reports
its wall time from interpreter start, the fit's time, and JAX's compile events per
function: tracing to a jaxpr, lowering to MLIR, the backend compile (or its load from
the persistent cache), and the cache's hits and misses.

    python benchmarks/bench_cold.py                    # 2 subjects x 11 jumps, simulated
    python benchmarks/bench_cold.py --manifest sim/manifest.csv --warm 1
    python benchmarks/bench_cold.py --child MANIFEST OUT   # one process (what the runs call)

A second study of another size (``--other-jumps``) is fitted warm after the first, to
show whether its compiled code is reused.
"""

from __future__ import annotations

import time

_T_START = time.perf_counter()

import argparse  # noqa: E402
import contextlib  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402

STUDY = """
[study]
n_subjects = {subjects}
n_trials = 1
n_jumps = {jumps}
fps = 240
seed = {seed}

[perturbations]
noise = "fractal"
noise_px = 2.0
size_noise_px = 0.3
drift_m = 0.0

[spread]
distance_sd_m = 0.1
drift_subject_sd_m = 0.03
drift_jump_sd_m = 0.02
"""


def child(manifest: str, out: str, method: str = "map") -> dict:
    """One fit in this process, with JAX's compile events recorded per function."""
    import jax

    events: dict[str, dict] = defaultdict(lambda: defaultdict(float))
    counts: dict[str, int] = defaultdict(int)
    short = {
        "/jax/core/compile/jaxpr_trace_duration": "trace_s",
        "/jax/core/compile/jaxpr_to_mlir_module_duration": "lower_s",
        "/jax/core/compile/backend_compile_duration": "compile_s",
        "/jax/compilation_cache/cache_retrieval_time_sec": "cache_load_s",
    }

    def on_duration(event, duration, **kw):
        if event in short:
            name = kw.get("fun_name", "?")
            events[name][short[event]] += float(duration)
            if event.endswith("backend_compile_duration"):
                events[name]["n"] += 1

    def on_event(event, **kw):
        if event.startswith("/jax/compilation_cache/"):
            counts[event.rsplit("/", 1)[1]] += 1

    jax.monitoring.register_event_duration_secs_listener(on_duration)
    jax.monitoring.register_event_listener(on_event)
    t_import = time.perf_counter()
    from bayesjump.cli import main as cli_main

    t_imported = time.perf_counter()
    rc = cli_main(["fit", manifest, "--method", method, "-o", out])
    t_end = time.perf_counter()
    run = json.loads((Path(out) / "run.json").read_text())
    totals = defaultdict(float)
    for v in events.values():
        for k, x in v.items():
            totals[k] += x
    top = sorted(events.items(), key=lambda kv: -sum(x for k, x in kv[1].items() if k != "n"))
    return {
        "rc": rc,
        "wall_s": t_end - _T_START,
        "import_s": t_imported - t_import + (t_import - _T_START),
        "fit_s": run["diagnostics"]["runtime_s"],
        "compile_clock_s": run["diagnostics"]["compile_s"],
        **{k: round(v, 3) for k, v in totals.items()},
        "cache": dict(counts),
        "functions": len(events),
        "top": [(name, {k: round(x, 3) for k, x in v.items()}) for name, v in top],
    }


def _run_child(manifest: Path, out: Path, cache: Path, method: str) -> dict:
    env = {**os.environ, "BAYESJUMP_JAX_CACHE": str(cache)}
    cmd = [sys.executable, __file__, "--child", str(manifest), str(out), "--method", method]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-3000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def _simulate(work: Path, subjects: int, jumps: int, seed: int) -> Path:
    toml = work / f"study_{subjects}x{jumps}.toml"
    toml.write_text(STUDY.format(subjects=subjects, jumps=jumps, seed=seed))
    sim = work / f"sim_{subjects}x{jumps}"
    from bayesjump.cli import main as cli_main

    with contextlib.redirect_stdout(sys.stderr):  # stdout carries the JSON alone
        cli_main(["simulate", str(toml), "--seed", str(seed), "-o", str(sim), "--no-progress"])
    return sim / "manifest.csv"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--child", nargs=2, metavar=("MANIFEST", "OUT"))
    ap.add_argument("--manifest", help="a study manifest (default: simulate one)")
    ap.add_argument("--subjects", type=int, default=2)
    ap.add_argument("--jumps", type=int, default=11)
    ap.add_argument("--other-jumps", type=int, default=9, help="second study: jumps per subject")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--warm", type=int, default=2, help="warm runs after the cold one")
    ap.add_argument("--method", default="map")
    ap.add_argument("--work", help="folder for studies, caches and outputs (default: temp)")
    args = ap.parse_args(argv)
    if args.child:
        res = child(*args.child, method=args.method)
        print(json.dumps(res))
        return res
    work = Path(args.work or tempfile.mkdtemp(prefix="bench_cold_"))
    work.mkdir(parents=True, exist_ok=True)
    manifest = (
        Path(args.manifest)
        if args.manifest
        else _simulate(work, args.subjects, args.jumps, args.seed)
    )
    other = _simulate(work, args.subjects, args.other_jumps, args.seed + 1)
    cache = work / f"cache_{time.time_ns()}"
    out: dict = {"manifest": str(manifest), "cache": str(cache)}
    runs = [("cold", manifest)] + [(f"warm{i + 1}", manifest) for i in range(args.warm)]
    runs.append(("other_size_warm", other))
    for label, m in runs:
        r = _run_child(m, work / f"out_{label}", cache, args.method)
        out[label] = r
        print(
            f"{label}: wall {r['wall_s']:.1f} s (import {r['import_s']:.1f}, fit "
            f"{r['fit_s']:.1f}, compiling {r['compile_clock_s']:.1f}: trace "
            f"{r.get('trace_s', 0):.1f} lower {r.get('lower_s', 0):.1f} backend "
            f"{r.get('compile_s', 0):.1f}), cache {r['cache']}, {r['functions']} functions",
            file=sys.stderr,
        )
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
