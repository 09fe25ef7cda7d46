"""Is a badly covered trial a local mode? The MAP again, with that trial's camera at the truth.

For one study of a calibration cell (``calibrate.py``'s seeds), finds the MAP from the
default start (the classic fits) and again from a start whose pitch and focal length of
one trial are the simulator's true values, and prints both modes' potential (negative
log density, lower is better), that trial's pitch, focal length and distance, and per
jump the true and MAP heights and drifts. If the start at the truth ends in a better
mode, the sampler's start missed it; if it returns to the same mode, the data (and the
prior) put the posterior there.

    .venv/bin/python experiments/calibration/mode_check.py \\
        --config experiments/calibration/grid_quick.toml --cell 3 --replicate 4 --subject 5

``--replicate`` is 0-based, as ``calibrate.py``'s ``replicate`` column; ``--subject`` as
its ``subject`` column.
"""

from __future__ import annotations

import argparse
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
    true_jump,
)

HERE = Path(__file__).resolve().parent


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    cell_arguments(ap, config=HERE / "grid_quick.toml", subjects=6, jumps=11)
    ap.add_argument("--replicate", type=int, required=True, help="0-based")
    ap.add_argument("--subject", required=True)
    args = ap.parse_args(argv)

    import jax.numpy as jnp

    from bayesjump.bayes import BayesModel, InferenceConfig, load_model_spec
    from bayesjump.bayes.laplace import find_mode
    from bayesjump.bayes.model import focal_prior
    from bayesjump.bayes.study import prepare_study

    run, c, cell = grid_cell(args.config, args.cell)
    model_name = args.model or run["model"]
    rng = study_seed(run["seed"], c, args.replicate)
    items, truth = cell_study(
        cell,
        n_subjects=args.subjects,
        n_jumps=args.jumps,
        rng=rng,
        focal_error=header_focal_error(args.focal_error, model_name),
    )
    data = prepare_study(items).data
    jumps = list(data.jumps)
    idx = [i for i, j in enumerate(jumps) if j.subject == args.subject]
    if not idx:
        sys.exit(f"no jumps of subject {args.subject!r} in this study")
    spec = load_model_spec(model_name)
    model = BayesModel(spec)
    cfg = InferenceConfig()
    trial = int(np.asarray(data.jump_trial)[idx[0]])
    tr = truth[(args.subject, jumps[idx[0]].trial)][0]

    def mode(init):
        m = find_mode(model, data, cfg, init=init)
        s = m.fns.constrain(jnp.stack([m.x]), data)
        return float(m.fns.f(m.x, data)), {k: np.asarray(v)[0] for k, v in s.items()}, m.converged

    init = dict(model.init_values(data))
    pot0, s0, ok0 = mode(init)
    init["pitch_deg"] = init["pitch_deg"].at[trial].set(tr["pitch_deg"])
    f_ref, f_loc, f_sd = (float(v[trial]) for v in focal_prior(spec, data))
    z_true = (math.log(tr["focal_px"]) - math.log(f_ref) - f_loc) / f_sd
    init["focal_z"] = init["focal_z"].at[trial].set(z_true)
    pot1, s1, ok1 = mode(init)

    print(
        f"trial of subject {args.subject}: true pitch {tr['pitch_deg']:.2f} deg, focal "
        f"{tr['focal_px']:.1f} px (header {tr['focal_header_px']:.1f}), distance "
        f"{tr['distance_m']:.3f} m, scale f/d {tr['focal_px'] / tr['distance_m']:.1f} px/m"
    )
    for label, pot, s, ok in (
        ("default start", pot0, s0, ok0),
        ("camera at the truth", pot1, s1, ok1),
    ):
        print(
            f"{label:>20}: potential {pot:.3f} ({'' if ok else 'not '}converged), "
            f"pitch {s['pitch_deg'][trial]:.2f} deg, focal "
            f"{s['focal_px'][trial]:.1f} px, distance {s['distance_m'][idx[0]]:.3f} m, "
            f"scale f/d {s['focal_px'][trial] / s['distance_m'][idx[0]]:.1f} px/m"
        )
    print("jump  true h [m]  MAP h (default / truth start)  true drift  MAP drift [m]")
    for i in idx:
        j = jumps[i]
        t = true_jump(truth, j.subject, j.trial, j.t_apex_s)
        if t is None:
            continue
        print(
            f"{j.jump:4d}  {t['height_true_m']:.4f}  {s0['height_m'][i]:.4f} / "
            f"{s1['height_m'][i]:.4f}  {t['drift_flight_m']:+.3f}  {s0['drift_m'][i]:+.3f}"
        )
    return {"potential_default": pot0, "potential_truth_start": pot1}


if __name__ == "__main__":
    try:
        main()
    except InputError as exc:  # a bad --cell or --focal-error: one line, no traceback
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
