"""Which latent terms set the width of the height intervals in one calibration cell?

Fits the studies of one cell of a calibration grid (the same studies as
``calibrate.py``: same seeds) and, per jump, compares the posterior of the terms the
simulator knows the truth of with that truth, ``z = (posterior mean - truth) /
posterior SD``: the jump's drift over the flight, its distance at take-off, its apex
time, its standing CoM height above the camera, and the trial's pitch and focal
length. A term whose z scatter is well below 1 has intervals wider than its errors.
Also the posterior correlation of every jump's height with each term (mean r² over
jumps): which terms the height's uncertainty runs through.

    nice -n 5 .venv/bin/python experiments/calibration/diagnose.py --cell 3 --jumps 11 \\
        --replicates 2

Writes OUT/diagnose.csv (one row per jump) and prints the summary.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bayesjump.errors import InputError
from bayesjump.simulate.calibration import (
    cell_arguments,
    cell_study,
    fit_cell,
    grid_cell,
    header_focal_error,
    study_seed,
    true_jump,
    write_rows,
)

HERE = Path(__file__).resolve().parent

#: posterior term -> (its truth from the simulator's row and the detected jump, level)
TERMS = {
    "drift_m": (lambda tr, j: tr["drift_flight_m"], "jump"),
    "distance_m": (lambda tr, j: tr["distance_m"], "jump"),
    # the model's apex time is relative to the classic fit's
    "apex_time_offset_s": (lambda tr, j: tr["t_apex_s"] - j.t_apex_s, "jump"),
    "pitch_deg": (lambda tr, j: tr["pitch_deg"], "trial"),
    "focal_px": (lambda tr, j: tr["focal_px"], "trial"),
}
#: more terms the height's posterior may run through (no truth to compare with)
MORE = {
    "standing_row_px": "jump",
    "takeoff_offset_m": "trial",
    "noise_px": "trial",
    "noise_length_s": "trial",
}
LEVELS = {**{k: lv for k, (_, lv) in TERMS.items()}, **MORE}


def _standing_height(draws: dict, i: int, c: int, image_h_px: float) -> np.ndarray:
    """Draws of jump ``i``'s standing CoM height above the camera (trial ``c``): its
    standing row seen at its distance through the trial's pitched pinhole (the model's
    ``u``, :func:`bayesjump.bayes.model.predict_rows`)."""
    from bayesjump.camera import unproject

    _, u = unproject(
        0.0,
        draws["standing_row_px"][:, i],
        draws["distance_m"][:, i],
        focal_px=draws["focal_px"][:, c],
        image_w_px=0.0,  # the column does not matter for the height
        image_h_px=image_h_px,
        camera_height_m=0.0,  # relative to the camera
        pitch_deg=draws["pitch_deg"][:, c],
    )
    return np.asarray(u)


def diagnose(res, truth) -> list[dict]:
    """Per-jump z of the terms with a known truth, and height correlations."""
    post = res.tree["posterior"]
    draws = {k: res.draws(k) for k in (*TERMS, *MORE) if k in post}
    jt = np.asarray(res.data.jump_trial)
    heights = res.draws("height_m")
    rows = []
    for i, j in enumerate(res.data.jumps):
        tr = true_jump(truth, j.subject, j.trial, j.t_apex_s)
        if tr is None:
            continue
        h = heights[:, i]
        row = {"subject": j.subject, "trial": j.trial, "jump": j.jump}
        row["z_height"] = (h.mean() - tr["height_true_m"]) / h.std()
        row["sd_height_mm"] = 1e3 * h.std()
        for k, x in draws.items():
            col = x[:, i] if LEVELS[k] == "jump" else x[:, jt[i]]
            if k in TERMS:
                row["z_" + k] = (col.mean() - float(TERMS[k][0](tr, j))) / col.std()
            row["r_" + k] = float(np.corrcoef(h, col)[0, 1]) if col.std() > 0 else 0.0
        if all(k in draws for k in ("standing_row_px", "focal_px", "pitch_deg", "distance_m")):
            u = _standing_height(draws, i, jt[i], float(np.asarray(res.data.image_h_px)[jt[i]]))
            u_true = tr["standing_com_m"] - tr["camera_height_m"]
            row["z_standing_m"] = (u.mean() - u_true) / u.std()
            row["r_standing_m"] = float(np.corrcoef(h, u)[0, 1])
        rows.append(row)
    return rows


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    cell_arguments(ap, config=HERE / "grid_quick.toml")
    ap.add_argument("--replicates", type=int, default=2)
    ap.add_argument(
        "--first-replicate", type=int, default=0, help="skip replicates below this (0-based)"
    )
    ap.add_argument("--draws", type=int)
    ap.add_argument("--chains", type=int)
    ap.add_argument("--out", default=str(HERE / "out_diagnose"))
    args = ap.parse_args(argv)
    run, c, cell = grid_cell(args.config, args.cell)
    model = args.model or run["model"]
    focal_error = header_focal_error(args.focal_error, model)
    rows = []
    for r in range(args.first_replicate, args.replicates):
        rng = study_seed(run["seed"], c, r)
        items, truth = cell_study(
            cell,
            n_subjects=args.subjects or run["subjects"],
            n_jumps=args.jumps or run["jumps"],
            rng=rng,
            focal_error=focal_error,
        )
        _, res, _ = fit_cell(
            items,
            truth,
            model=model,
            method=run["method"],
            draws=args.draws or run["draws"],
            chains=args.chains or run["chains"],
            seed=r,
        )
        for row in diagnose(res, truth):
            rows.append({"replicate": r, **row})
        print(f"replicate {r + 1}/{args.replicates} done", file=sys.stderr)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "diagnose.csv", rows)
    z = {k: float(np.std([x[k] for x in rows], ddof=1)) for k in rows[0] if k.startswith("z_")}
    r2 = {k[2:]: float(np.mean([x[k] ** 2 for x in rows])) for k in rows[0] if k.startswith("r_")}
    summary = {"cell": cell, "focal_error": focal_error, "jumps": len(rows), "z_sd": z, "r2": r2}
    print(f"cell {args.cell} {cell}, header focal error {focal_error:g}, {len(rows)} jumps")
    print("SD of z (1 = calibrated): " + ", ".join(f"{k[2:]} {v:.2f}" for k, v in z.items()))
    print("mean r² with height: " + ", ".join(f"{k} {v:.2f}" for k, v in r2.items()))
    return summary


if __name__ == "__main__":
    try:
        main()
    except InputError as exc:  # a bad --cell or --focal-error: one line, no traceback
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
