"""Accuracy: the same simulated data through the classic algorithm and the model.

Two questions of issue 5:

1. Noise: at fractal noise A = 2 px and d = 2.5 m (paper 001: classic 95 % LOA
   +-0.43 cm), are the model's limits of agreement at most half the classic ones?
2. Drift: with depth drift Δd and the marker's size_px tracked, is the drift bias
   (paper 001: +0.51 cm per 10 cm of Δd for the classic method) reduced below
   0.1 cm per 10 cm?

    nice -n 10 .venv/bin/python experiments/accuracy/accuracy.py

Writes out/noise.csv, out/drift.csv (one row per jump) and out/summary.json.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from bayesjump.simulate.oracle import noise_study as _noise_study

HERE = Path(__file__).resolve().parent


def noise_study(conf: dict, run: dict, study: int):
    """Noise study number ``study`` of the noise part (items, truth); seeded by the config."""
    return _noise_study(
        run["subjects"],
        run["jumps"],
        noise_px=conf["noise"]["noise_px"],
        size_noise_px=conf["noise"]["size_noise_px"],
        rng=np.random.default_rng([run["seed"], 1, study]),
    )


def _fit(items, truth, run, seed):
    import jax

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_study, prepare_study

    prep = prepare_study(items)
    cfg = InferenceConfig(
        num_warmup=run["draws"], num_samples=run["draws"], num_chains=run["chains"]
    )
    res = fit_study(
        prep,
        load_model_spec(run["model"]),
        method=run["method"],
        key=jax.random.key(seed),
        config=cfg,
    )
    h = res.draws("height_m").mean(axis=0)
    rows = []
    for i, j in enumerate(res.data.jumps):
        t = truth[(j.subject, j.trial, j.jump)]
        rows.append(
            {
                "subject": j.subject,
                "jump": j.jump,
                "true_m": t["height_true_m"],
                "drift_m": t["drift_m"],
                "classic_m": j.height_m,
                "model_m": float(h[i]),
            }
        )
    return rows


def _loa_cm(err_m):
    e = 100 * np.asarray(err_m)
    return float(np.mean(e)), float(1.96 * np.std(e, ddof=1))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--config", default=str(HERE / "config.toml"))
    ap.add_argument("--out", default=str(HERE / "out"))
    ap.add_argument("--studies", type=int, help="override the number of noise studies")
    ap.add_argument("--draws", type=int)
    ap.add_argument("--chains", type=int)
    ap.add_argument("--subjects", type=int)
    ap.add_argument("--jumps", type=int)
    ap.add_argument("--method", choices=("nuts", "map", "svi"), help="override the method")
    args = ap.parse_args(argv)
    conf = tomllib.loads(Path(args.config).read_text())
    run = conf["run"]
    for k in ("draws", "chains", "subjects", "jumps", "method"):
        if getattr(args, k):
            run[k] = getattr(args, k)
    n_studies = args.studies or run["studies"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    noise_rows = []
    for s in range(n_studies):
        items, truth = noise_study(conf, run, s)
        noise_rows += _fit(items, truth, run, seed=s)
        print(f"noise study {s + 1}/{n_studies}", file=sys.stderr)
    cb, cl = _loa_cm([r["classic_m"] - r["true_m"] for r in noise_rows])
    mb, ml = _loa_cm([r["model_m"] - r["true_m"] for r in noise_rows])
    # drift: every jump its own Δd from the grid, size_px tracked, no other noise source
    grid = np.asarray(conf["drift"]["drift_m"], float)
    n = run["subjects"] * run["jumps"]
    rng = np.random.default_rng([run["seed"], 2])
    drifts = rng.choice(grid, size=n)
    items, truth = _noise_study(
        run["subjects"],
        run["jumps"],
        noise_px=conf["drift"]["noise_px"],
        drift_m=drifts,
        size_noise_px=conf["drift"]["size_noise_px"],
        rng=rng,
    )
    drift_rows = _fit(items, truth, run, seed=99)
    d = np.array([r["drift_m"] for r in drift_rows])
    slope_c = np.polyfit(d, [100 * (r["classic_m"] - r["true_m"]) for r in drift_rows], 1)[0]
    slope_m = np.polyfit(d, [100 * (r["model_m"] - r["true_m"]) for r in drift_rows], 1)[0]
    summary = {
        "noise_jumps": len(noise_rows),
        "classic_bias_cm": cb,
        "classic_loa_cm": cl,
        "model_bias_cm": mb,
        "model_loa_cm": ml,
        "loa_ratio_model_over_classic": ml / cl,
        "drift_jumps": len(drift_rows),
        "classic_drift_bias_cm_per_10cm": float(slope_c) * 0.1,
        "model_drift_bias_cm_per_10cm": float(slope_m) * 0.1,
        "seconds": time.perf_counter() - t0,
        "run": {**run, "studies": n_studies},
    }
    for name, rows in (("noise", noise_rows), ("drift", drift_rows)):
        with (out / f"{name}.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    main()
