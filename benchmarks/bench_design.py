"""Speed of `bayesjump design`: a 3-point sweep of replicate 6 x 11-jump studies.

    nice -n 10 .venv/bin/python benchmarks/bench_design.py [--replicates 50] [--method map]
        [--baseline-replicates 3]

Goal (issue 25): distance_m = 1.5, 2.5, 3.5 with 50 replicate studies of paper 000's
6 subjects x 11 jumps each (150 studies, 9900 jumps), classic and MAP, under 5 minutes
on 2 cores. On a shared machine run fewer replicates: the script times the first study
of the sweep (compilation included) apart from the rest and extrapolates the rest per
study to ``--target-replicates`` (default 50), saying so. Baseline in the same process:
the same sweep with the classic method alone, and the model with `bayesjump fit`'s own
settings (``InferenceConfig()``: the Python BFGS, unpadded studies) on the first
``--baseline-replicates`` replicates of each point, whose heights are compared with the
design's own settings (:func:`bayesjump.design._run.design_inference`).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import time

import numpy as np


def _timed(method: str, replicates: int, seed: int, inference=None) -> dict:
    from bayesjump.bayes import _potential
    from bayesjump.design import default_study, parse_vary, run_design

    base = default_study()
    vary = parse_vary(["distance_m=1.5,2.5,3.5"])
    compiled_fns = _potential._compiled
    stamps: list[float] = []
    misses: list[int] = []  # compiled-potential cache misses before each study
    shapes: list[str] = []  # what each miss was

    def recording(sig):
        before = compiled_fns.cache_info().misses
        fns = compiled_fns(sig)
        if compiled_fns.cache_info().misses > before:
            d = sig.example
            shapes.append(
                f"{'centred' if sig.model.for_sampling else 'non-centred'} drifts, "
                f"{d.n_jumps} jumps x {d.y_px.shape[1]} frames, "
                f"{d.lag_pattern_s.shape[0]} patterns"
            )
        return fns

    def progress(jobs):
        for j in jobs:
            stamps.append(time.perf_counter())
            misses.append(compiled_fns.cache_info().misses)
            yield j
        stamps.append(time.perf_counter())
        misses.append(compiled_fns.cache_info().misses)

    _potential._compiled = recording
    t0 = time.perf_counter()
    try:
        res = run_design(
            base,
            vary,
            replicates=replicates,
            method=method,
            seed=seed,
            progress=progress,
            inference=inference,
        )
    finally:
        _potential._compiled = compiled_fns
    total = time.perf_counter() - t0
    per = [b - a for a, b in itertools.pairwise(stamps)]
    compiled = [b > a for a, b in itertools.pairwise(misses)]
    warm = [t for t, c in zip(per, compiled, strict=True) if not c]
    rest = per[1:]
    return {
        "studies_compiling": int(sum(compiled)),
        "compiled_shapes": shapes,
        "compiling_studies_s": float(sum(t for t, c in zip(per, compiled, strict=True) if c)),
        "warm_median_s": float(np.median(warm)) if warm else float("nan"),
        "method": method,
        "studies": len(per),
        "total_s": total,
        "first_study_s": per[0],
        "per_study_s": sum(rest) / len(rest) if rest else float("nan"),
        "summary_s": total - (stamps[-1] - stamps[0]),
        "loa_cm": {f"{r['distance_m']:g} m {r['method']}": round(r["loa_cm"], 3) for r in res.rows},
        "heights": {
            (r["point"], r["study"], r["subject"], r["jump"]): r["model_m"] for r in res.jumps
        },
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=50)
    ap.add_argument("--target-replicates", type=int, default=50)
    ap.add_argument("--method", default="map", choices=("map", "nuts"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--baseline-replicates",
        type=int,
        default=3,
        help="replicates per point with `fit`'s own settings (0: none)",
    )
    args = ap.parse_args(argv)
    from bayesjump.bayes import InferenceConfig

    base = _timed("classic", args.replicates, args.seed)
    model = _timed(args.method, args.replicates, args.seed)
    n_target = 3 * args.target_replicates
    out = {"classic": base, args.method: model, "target_studies": n_target}
    runs = [("classic", base), (args.method, model)]
    if args.baseline_replicates >= 2:
        old = _timed(args.method, args.baseline_replicates, args.seed, InferenceConfig())
        out["fit_settings"] = old
        runs.append(("fit's", old))
        diff = [
            abs(h - model["heights"][k])
            for k, h in old["heights"].items()
            if k in model["heights"] and np.isfinite(h) and np.isfinite(model["heights"][k])
        ]
        out["max_height_diff_m"] = float(max(diff)) if diff else float("nan")
        out["median_height_diff_m"] = float(np.median(diff)) if diff else float("nan")
        out["p99_height_diff_m"] = float(np.percentile(diff, 99)) if diff else float("nan")
        out["n_heights_compared"] = len(diff)
        out["warm_ratio_fit_over_design"] = old["warm_median_s"] / model["warm_median_s"]
    for _, r in runs:
        r.pop("heights")
    for r in [r for _, r in runs]:
        r["extrapolated_s"] = r["first_study_s"] + (n_target - 1) * r["per_study_s"]
        # the studies that compiled (new study shapes) as measured, every other study at
        # the median warm cost; assumes no further shapes (they repeat: a few per sweep)
        n_c = r["studies_compiling"]
        if np.isfinite(r["warm_median_s"]):
            r["extrapolated_warm_s"] = (
                r["compiling_studies_s"] + (n_target - n_c) * r["warm_median_s"]
            )
    out["ratio_model_over_classic"] = model["per_study_s"] / base["per_study_s"]
    out["load_average_1min"] = os.getloadavg()[0]
    for name, r in runs:
        measured = r["studies"]
        how = "measured" if measured == n_target else f"extrapolated from {measured} studies"
        print(
            f"{name:8s}: {r['studies']} studies in {r['total_s']:.1f} s (first, with "
            f"compilation, {r['first_study_s']:.1f} s; then {r['per_study_s']:.2f} s per study)"
            f" -> {n_target} studies: {r['extrapolated_s']:.0f} s ({how})"
        )
        if "extrapolated_warm_s" in r:
            print(
                f"{'':8s}  {r['studies_compiling']} studies compiled the model "
                f"({r['compiling_studies_s']:.0f} s); warm studies {r['warm_median_s']:.2f} s "
                f"(median) -> {n_target} studies: {r['extrapolated_warm_s']:.0f} s"
            )
    print(f"model / classic per study: {out['ratio_model_over_classic']:.1f}x")
    if "fit_settings" in out:
        print(
            f"fit's settings / design's, warm study: {out['warm_ratio_fit_over_design']:.2f}x; "
            f"heights differ by median {out['median_height_diff_m']:.1e}, 99th percentile "
            f"{out['p99_height_diff_m']:.1e}, at most {out['max_height_diff_m']:.1e} m over "
            f"{out['n_heights_compared']} jumps"
        )
    print(f"load average {out['load_average_1min']:.1f} on {os.cpu_count()} cores (shared)")
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
