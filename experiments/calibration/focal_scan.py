"""Is the focal length (and so the distance) calibrated in one cell? A quick MAP scan.

The misses of the 1 px / 15 cm / pitch 5 / 1 m corner run along the focal x distance
ridge (``README.md``): the px-per-metre scale f/d is right, f and d are
off together. A NUTS fit of a paper-shaped study takes minutes, the MAP with its Laplace
draws seconds (plus a compilation per new study shape), so this script fits many
studies of one cell with the MAP and reports, per trial, the z of the log focal length,
``(posterior mean - log true f) / posterior SD``, and the header's own error in units
of the prior SD (``header_z``: N(0, 1) by design). Calibrated: z has SD 1 and ~4.6 % of
|z| > 2; regressed on ``header_z`` the slope is ``(posterior SD / prior SD)`` and the
residual SD ``sqrt(1 - slope^2)`` (the prior's pull and the data's own error as
stated). The Laplace approximation is only a proxy for the NUTS posterior; studies
whose MAP did not converge cleanly (status "warning") are summarised apart.

    nice -n 5 .venv/bin/python experiments/calibration/focal_scan.py \\
        --config experiments/calibration/grid_quick.toml --cell 3 --studies 30

The studies are those of ``calibrate.py`` (same seeds). Writes OUT/focal_scan.csv (one
row per trial) and prints the summary as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError
from bayesjump.simulate.calibration import (
    cell_arguments,
    cell_study,
    grid_cell,
    header_focal_error,
    study_seed,
    write_rows,
)

HERE = Path(__file__).resolve().parent


def summarise(rows: list[dict]) -> dict:
    """z SD, share beyond 2 and the regression on the header's z, of ``rows``."""
    if len(rows) < 3:
        return {"trials": len(rows)}
    z = np.array([r["focal_z"] for r in rows])
    hz = np.array([r["header_z"] for r in rows])
    slope, icept = np.polyfit(hz, z, 1)
    ratio = float(np.median([r["sd_log_focal"] for r in rows])) / rows[0]["prior_sd"]
    return {
        "trials": len(rows),
        "z_mean": float(z.mean()),
        "z_sd": float(z.std()),
        "share_abs_z_gt_2": float(np.mean(np.abs(z) > 2.0)),
        "slope_on_header_z": float(slope),
        "slope_expected": ratio,
        "residual_sd": float(np.std(z - (slope * hz + icept))),
        "residual_sd_expected": math.sqrt(max(0.0, 1.0 - ratio**2)),
        "median_sd_log_focal": float(np.median([r["sd_log_focal"] for r in rows])),
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    cell_arguments(ap, config=HERE / "grid_quick.toml", subjects=6, jumps=11)
    ap.add_argument("--studies", type=int, default=20)
    ap.add_argument(
        "--noise",
        choices=("fractal", "gaussian"),
        default="fractal",
        help="the simulator's tracking noise (default: the grid's fractal noise)",
    )
    ap.add_argument("--out", default=str(HERE / "out_focal_scan"))
    args = ap.parse_args(argv)

    import jax

    from bayesjump.bayes import load_model_spec
    from bayesjump.bayes.study import fit_study, prepare_study

    run, c, cell = grid_cell(args.config, args.cell)
    if args.noise != "fractal":
        cell = {**cell, "noise": args.noise}
    model_name = args.model or run["model"]
    spec = load_model_spec(model_name)
    focal_error = header_focal_error(args.focal_error, model_name)
    if focal_error <= 0:
        sys.exit("--focal-error must be > 0 here: the header's z is its error over it")
    prior_sd = spec.prior("focal_rel").scale
    rows = []
    for r in range(args.studies):
        rng = study_seed(run["seed"], c, r)
        items, truth = cell_study(
            cell, n_subjects=args.subjects, n_jumps=args.jumps, rng=rng, focal_error=focal_error
        )
        prep = prepare_study(items)
        res = fit_study(prep, spec, method="map", key=jax.random.key(r))
        log_f = np.log(res.draws("focal_px"))
        jt = np.asarray(prep.data.jump_trial)
        for t in range(prep.data.n_trials):
            j = prep.data.jumps[int(np.flatnonzero(jt == t)[0])]
            tr = truth[(j.subject, j.trial)][0]
            rows.append(
                {
                    "replicate": r,
                    "subject": j.subject,
                    "trial": j.trial,
                    "status": res.status,
                    "focal_z": (log_f[:, t].mean() - math.log(tr["focal_px"])) / log_f[:, t].std(),
                    "header_z": math.log(tr["focal_header_px"] / tr["focal_px"]) / focal_error,
                    "sd_log_focal": float(log_f[:, t].std()),
                    "prior_sd": prior_sd,
                }
            )
        got = " ".join(f"{x['focal_z']:+.2f}" for x in rows[-prep.data.n_trials :])
        print(f"study {r + 1}/{args.studies} ({res.status}): focal z {got}", file=sys.stderr)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "focal_scan.csv", rows)
    summary = {
        "cell": cell,
        "studies": args.studies,
        "all": summarise(rows),
        "clean_map": summarise([x for x in rows if x["status"] == "ok"]),
    }
    print(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    try:
        main()
    except InputError as exc:  # a bad --cell or --focal-error: one line, no traceback
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
