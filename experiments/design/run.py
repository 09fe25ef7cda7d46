"""`bayesjump design` against paper 001's published sweeps (noise, distance, pitch).

    nice -n 10 .venv/bin/python experiments/design/run.py [--replicates 5] [--out DIR]

Runs three classic-only designs on paper 001's set-up (paper001.toml): fractal noise
A = 0..4 px at 2.5 m; distance 1, 2.5, 4 m at A = 2 px; pitch -10, 0, 10 deg at 2.5 m
and 1 m without noise. Prints (and writes DIR/comparison.csv) each number paper 001
states beside the design's prediction and their ratio. DIR defaults to
experiments/design/out (git-ignored).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

#: paper 001, section 4 (cm, or cm per unit)
PAPER = {
    "loa at fractal 2 px, d 2.5 m": 0.43,
    "loa per px of fractal noise": 0.22,
    "loa at d 2.5 m (distance sweep, 2 px)": 0.43,
    "|pitch bias| per 10 deg, d 2.5 m": 0.31,
    "pitch loa per 10 deg, d 2.5 m": 0.20,
    "|pitch bias| per 10 deg, d 1 m": 0.76,
    "pitch loa per 10 deg, d 1 m": 0.49,
}


def sweeps(replicates: int, seed: int, quick: bool = False):
    from bayesjump.design import parse_vary, run_design
    from bayesjump.simulate import load_config

    base, _ = load_config(HERE / "paper001.toml")
    if quick:
        base = dataclasses.replace(base, n_subjects=2, n_jumps=2)
    noise = run_design(
        base,
        parse_vary(["noise_px=0,1,2,3,4"]),
        replicates=replicates,
        method="classic",
        seed=seed,
    )
    dist = run_design(
        base,
        parse_vary(["distance_m=1,2.5,4"]),
        replicates=replicates,
        method="classic",
        seed=seed,
    )
    clean = dataclasses.replace(
        base, perturbations=dataclasses.replace(base.perturbations, noise="none", noise_px=0.0)
    )
    pitch = run_design(
        clean,
        parse_vary(["pitch_deg=-10,0,10", "distance_m=2.5,1"]),
        replicates=replicates,
        method="classic",
        seed=seed,
    )
    return noise, dist, pitch


def compare(noise, dist, pitch) -> list[dict]:
    def col(res, key, **where):
        return [r for r in res.rows if all(r[k] == v for k, v in where.items())]

    ours = {}
    nr = col(noise, "loa_cm")
    a = np.array([r["noise_px"] for r in nr])
    lo = np.array([r["loa_cm"] for r in nr])
    ours["loa at fractal 2 px, d 2.5 m"] = float(lo[a == 2][0])
    ours["loa per px of fractal noise"] = float(np.sum(a * lo) / np.sum(a * a))
    dr = col(dist, "loa_cm")
    d = np.array([r["distance_m"] for r in dr])
    dl = np.array([r["loa_cm"] for r in dr])
    ours["loa at d 2.5 m (distance sweep, 2 px)"] = float(dl[d == 2.5][0])
    extra = {
        "distance: LoA slope per m (ours only; batched run 0.181)": float(np.polyfit(d, dl, 1)[0]),
        "distance: R^2 of LoA vs d (paper: linear)": float(np.corrcoef(d, dl)[0, 1] ** 2),
    }
    for dd, tag in ((2.5, "d 2.5 m"), (1.0, "d 1 m")):
        pr = col(pitch, "loa_cm", distance_m=dd)
        x = np.array([r["pitch_deg"] for r in pr])
        b = np.array([r["bias_cm"] for r in pr])
        lo = np.array([r["loa_cm"] for r in pr])
        ours[f"|pitch bias| per 10 deg, {tag}"] = abs(10 * float(np.polyfit(x, b, 1)[0]))
        ours[f"pitch loa per 10 deg, {tag}"] = 10 * float(np.sum(np.abs(x) * lo) / np.sum(x * x))
        extra[f"pitch bias sign per +10 deg, {tag} (paper: negative)"] = float(
            np.sign(np.polyfit(x, b, 1)[0])
        )
    out = []
    for k, p in PAPER.items():
        v = ours[k]
        out.append(
            {
                "quantity": k,
                "design": v,
                "paper": p,
                "ratio": v / p,
                "within_25pct": abs(v / p - 1) <= 0.25,
            }
        )
    for k, v in extra.items():
        out.append(
            {"quantity": k, "design": v, "paper": math.nan, "ratio": math.nan, "within_25pct": ""}
        )
    return out


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=5)
    ap.add_argument("--seed", type=int, default=2022)
    ap.add_argument("--quick", action="store_true", help="2 x 2 jumps per study (smoke test)")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    noise, dist, pitch = sweeps(args.replicates, args.seed, quick=args.quick)
    rows = compare(noise, dist, pitch)
    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / "comparison.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(f"{r['quantity']:60s} {r['design']:8.3f} {r['paper']:6.2f} {r['ratio']:6.2f}")
    n = sum(p["n_measured"] for res in (noise, dist, pitch) for p in res.rows)
    print(f"{n} jumps measured in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return rows


if __name__ == "__main__":
    main()
