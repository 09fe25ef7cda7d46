"""Speed of `bayesjump design`: a 3-point sweep of replicate 6 x 11-jump studies.

    nice -n 10 .venv/bin/python benchmarks/bench_design.py [--replicates 50] [--method map]

Goal (issue 25): distance_m = 1.5, 2.5, 3.5 with 50 replicate studies of paper 000's
6 subjects x 11 jumps each (150 studies, 9900 jumps), classic and MAP, under 5 minutes
on 2 cores. On a shared machine run fewer replicates: the script times the first study
of the sweep (compilation included) apart from the rest and extrapolates the rest per
study to ``--target-replicates`` (default 50), saying so. Baseline in the same process:
the same sweep with the classic method alone.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import time

import numpy as np


def _timed(method: str, replicates: int, seed: int) -> dict:
    from bayesjump.design import default_study, parse_vary, run_design

    base = default_study()
    vary = parse_vary(["distance_m=1.5,2.5,3.5"])
    from bayesjump.bayes._potential import _compiled

    stamps: list[float] = []
    misses: list[int] = []  # compiled-potential cache misses before each study

    def progress(jobs):
        for j in jobs:
            stamps.append(time.perf_counter())
            misses.append(_compiled.cache_info().misses)
            yield j
        stamps.append(time.perf_counter())
        misses.append(_compiled.cache_info().misses)

    t0 = time.perf_counter()
    res = run_design(base, vary, replicates=replicates, method=method, seed=seed, progress=progress)
    total = time.perf_counter() - t0
    per = [b - a for a, b in itertools.pairwise(stamps)]
    compiled = [b > a for a, b in itertools.pairwise(misses)]
    warm = [t for t, c in zip(per, compiled, strict=True) if not c]
    rest = per[1:]
    return {
        "studies_compiling": int(sum(compiled)),
        "compiling_studies_s": float(sum(t for t, c in zip(per, compiled, strict=True) if c)),
        "warm_median_s": float(np.median(warm)) if warm else float("nan"),
        "method": method,
        "studies": len(per),
        "total_s": total,
        "first_study_s": per[0],
        "per_study_s": sum(rest) / len(rest) if rest else float("nan"),
        "summary_s": total - (stamps[-1] - stamps[0]),
        "loa_cm": {f"{r['distance_m']:g} m {r['method']}": round(r["loa_cm"], 3) for r in res.rows},
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=50)
    ap.add_argument("--target-replicates", type=int, default=50)
    ap.add_argument("--method", default="map", choices=("map", "nuts"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    base = _timed("classic", args.replicates, args.seed)
    model = _timed(args.method, args.replicates, args.seed)
    n_target = 3 * args.target_replicates
    out = {"classic": base, args.method: model, "target_studies": n_target}
    for r in (base, model):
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
    measured = 3 * args.replicates
    for name, r in (("classic", base), (args.method, model)):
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
    print(f"load average {out['load_average_1min']:.1f} on {os.cpu_count()} cores (shared)")
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
