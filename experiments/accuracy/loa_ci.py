"""Uncertainty of the LOA ratio of an accuracy run: bootstrap over jumps, per study.

    .venv/bin/python experiments/accuracy/loa_ci.py experiments/accuracy/out_octaves

Reads ``noise.csv`` (rows in study order, ``subjects x jumps`` per study as in
``summary.json``) and prints JSON: the model / classic ratio of the 95 % limits of
agreement, its bootstrap 95 % interval (jumps resampled with replacement, 2000 times,
seed 0) and the ratio in each study.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def ratio(classic_err, model_err) -> float:
    """Model / classic half-width of the 95 % limits of agreement (``accuracy.py``'s,
    1.96 SD of the errors): the ratio of the errors' SDs."""
    return float(np.std(model_err, ddof=1) / np.std(classic_err, ddof=1))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("out", help="output folder of accuracy.py")
    ap.add_argument("--resamples", type=int, default=2000)
    args = ap.parse_args(argv)
    out = Path(args.out)
    run = json.loads((out / "summary.json").read_text())["run"]
    with (out / "noise.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    c = np.array([float(r["classic_m"]) - float(r["true_m"]) for r in rows])
    m = np.array([float(r["model_m"]) - float(r["true_m"]) for r in rows])
    rng = np.random.default_rng(0)
    boot = [ratio(c[i], m[i]) for i in rng.integers(0, c.size, (args.resamples, c.size))]
    per = run["subjects"] * run["jumps"]
    res = {
        "jumps": int(c.size),
        "ratio": ratio(c, m),
        "bootstrap_95": [float(x) for x in np.quantile(boot, [0.025, 0.975])],
        "per_study": [ratio(c[s : s + per], m[s : s + per]) for s in range(0, c.size, per)],
    }
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
