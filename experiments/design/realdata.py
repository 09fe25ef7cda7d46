"""`bayesjump design`'s prediction for the opencap set-ups against the real measurement.

``experiments/realdata`` films Subject4's six drop jumps (sacrum markers, motion
capture) through a phone camera at 1.5, 2.5 and 3.5 m (1080 x 1920, f = 1566.6 px:
vertical FOV 63 deg, 1 m high, 240 fps, fractal tracking noise 1 px) and measures the
classic method against the marker's own apex above standing. This script asks
`bayesjump design` (classic only) what that set-up will measure, for a tracked point
that is the centre of mass (``body = none``) and for a sacrum marker (``body =
sacrum``: the learned body term), and sets the prediction beside the measurement:
bias, within-subject SD of the error, and 95 % limits of agreement.

    nice -n 10 .venv/bin/python experiments/realdata/run.py --no-model     # the measurement
    nice -n 10 .venv/bin/python experiments/design/realdata.py             # ~2 min

Reads ``experiments/realdata/out/heights.csv`` (``--measured``), writes
``experiments/design/out/realdata.csv``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DISTANCES_M = (1.5, 2.5, 3.5)


def predicted(replicates: int, seed: int) -> list[dict]:
    """Classic-method rows of the design sweep (distance x body)."""
    from bayesjump.design import parse_vary, run_design
    from bayesjump.simulate import load_config

    base, _ = load_config(HERE / "paper001.toml")
    # one trial of six countermovement jumps per subject, 1 px fractal noise, six people
    base = dataclasses.replace(
        base,
        n_subjects=6,
        n_jumps=6,
        population=dataclasses.replace(base.population, jump_kind="cmj"),
        perturbations=dataclasses.replace(base.perturbations, noise_px=1.0),
    )
    vary = parse_vary([f"distance_m={','.join(str(d) for d in DISTANCES_M)}", "body=none,sacrum"])
    res = run_design(
        base, vary, replicates=replicates, method="classic", seed=seed, reference="point"
    )
    return [r for r in res.rows if r["method"] == "classic"]


def measured(path: Path) -> dict[float, dict]:
    """Per distance (both views pooled): bias, SD and LoA of classic - mocap, cm."""
    with path.open(newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("classic_m") not in (None, "", "nan")]
    out = {}
    for d in DISTANCES_M:
        e = np.array(
            [
                100 * (float(r["classic_m"]) - float(r["mocap_m"]))
                for r in rows
                if abs(float(r["distance_m"]) - d) < 1e-9
            ]
        )
        if e.size < 2:
            continue
        m, s = float(e.mean()), float(e.std(ddof=1))
        lo, hi = m - 1.96 * s, m + 1.96 * s
        out[d] = {"n": int(e.size), "bias_cm": m, "sd_cm": s, "lo": lo, "hi": hi}
    return out


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--measured",
        type=Path,
        default=HERE.parent / "realdata" / "out" / "heights.csv",
        help="experiments/realdata/run.py's heights.csv",
    )
    ap.add_argument("--replicates", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    if not args.measured.is_file():
        sys.exit(
            f"{args.measured}: not found; run `python experiments/realdata/run.py --no-model` "
            "first (or pass --measured)"
        )
    meas = measured(args.measured)
    table = []
    for r in predicted(args.replicates, args.seed):
        m = meas.get(float(r["distance_m"]), {})
        table.append(
            {
                "distance_m": r["distance_m"],
                "body": r["body"],
                "pred_bias_cm": r["bias_cm"],
                "pred_sd_within_cm": r["sd_within_cm"],
                "pred_sd_between_cm": r["sd_between_cm"],
                "pred_loa_low_cm": r["loa_low_cm"],
                "pred_loa_high_cm": r["loa_high_cm"],
                "meas_n": m.get("n", 0),
                "meas_bias_cm": m.get("bias_cm", np.nan),
                "meas_sd_cm": m.get("sd_cm", np.nan),
                "meas_loa_low_cm": m.get("lo", np.nan),
                "meas_loa_high_cm": m.get("hi", np.nan),
            }
        )
    args.out.mkdir(parents=True, exist_ok=True)
    from bayesjump._io import atomic_write

    with atomic_write(args.out / "realdata.csv") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    print(
        "distance  body    predicted: bias  SD within  SD between  LoA         "
        "measured: bias  SD    LoA"
    )
    for t in table:
        print(
            f"{t['distance_m']:>5} m  {t['body']:<7} {t['pred_bias_cm']:+6.2f}  "
            f"{t['pred_sd_within_cm']:6.2f}  {t['pred_sd_between_cm']:6.2f}  "
            f"{t['pred_loa_low_cm']:+.2f}..{t['pred_loa_high_cm']:+.2f}   "
            f"{t['meas_bias_cm']:+6.2f}  {t['meas_sd_cm']:.2f}  "
            f"{t['meas_loa_low_cm']:+.2f}..{t['meas_loa_high_cm']:+.2f} (n {t['meas_n']})"
        )
    return table


if __name__ == "__main__":
    main()
