"""MAP (Laplace) against NUTS intervals on one simulated study, with or without drift.

Without drift scatter the MAP falls back to non-centred drifts, where its Laplace
approximation follows the ridge between the subject mean drift and the jumps' offsets
linearly: its height intervals come out far too wide (and the run warns). With drift
scatter both agree. Prints, per jump, the true height's error and the 95 % interval
width of either method.

    .venv/bin/python experiments/calibration/map_vs_nuts.py --drift-jump-sd 0
    .venv/bin/python experiments/calibration/map_vs_nuts.py --drift-jump-sd 0.05
    .venv/bin/python experiments/calibration/map_vs_nuts.py --drift-jump-sd 0.05 \
        --subjects 6 --jumps 11 --draws 300

Measured with the current model (2 cores): median width ratio MAP / NUTS 3.59 without
drift (the run warns), 1.53 with 5 cm drift scatter; 1.58 on the 6 x 11-jump study
(docs/fit.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from bayesjump.simulate.calibration import true_jump


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--subjects", type=int, default=2)
    ap.add_argument("--jumps", type=int, default=4)
    ap.add_argument("--noise-px", type=float, default=1.0)
    ap.add_argument("--drift-jump-sd", type=float, default=0.0, help="m (0: no drift)")
    ap.add_argument("--draws", type=int, default=400, help="NUTS warm-up and draws per chain")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    import jax

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_study, prepare_study
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study

    drift = args.drift_jump_sd > 0
    cfg = StudyConfig(
        n_subjects=args.subjects,
        n_jumps=args.jumps,
        perturbations=Perturbations(noise="fractal", noise_px=args.noise_px, size_noise_px=0.3),
        spread=Spread(
            drift_subject_sd_m=0.05 if drift else 0.0, drift_jump_sd_m=args.drift_jump_sd
        ),
    )
    sims = simulate_study(cfg, rng=np.random.default_rng(args.seed))
    prep = prepare_study([(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims])
    truth = {(str(s.subject), str(s.trial)): s.truth for s in sims}
    spec = load_model_spec("hierarchical")
    out = {}
    for method, icfg in (
        ("map", InferenceConfig()),
        ("nuts", InferenceConfig(num_warmup=args.draws, num_samples=args.draws, num_chains=2)),
    ):
        res = fit_study(prep, spec, method=method, key=jax.random.key(args.seed), config=icfg)
        h = res.draws("height_m")
        lo, hi = np.quantile(h, [0.025, 0.975], axis=0)
        rows = [true_jump(truth, j.subject, j.trial, j.t_apex_s) for j in res.data.jumps]
        true = np.asarray([np.nan if r is None else r["height_true_m"] for r in rows])
        out[method] = dict(
            width_cm=(hi - lo) * 100,
            error_cm=(h.mean(axis=0) - true) * 100,
            covered=int(np.sum((lo < true) & (true < hi))),
            warnings=res.warnings,
        )
    for method, r in out.items():
        w, e = r["width_cm"], r["error_cm"]
        print(
            f"{method}: 95 % widths {np.min(w):.2f}-{np.max(w):.2f} cm (median "
            f"{np.median(w):.2f}); RMSE {np.sqrt(np.nanmean(e**2)):.3f} cm; covered "
            f"{r['covered']}/{w.size}"
        )
        if w.size <= 12:
            print(f"      widths {np.array2string(w, precision=2)} cm")
            print(f"      errors {np.array2string(e, precision=3)} cm")
        for w in r["warnings"]:
            print(f"      warning: {w}")
    ratio = np.median(out["map"]["width_cm"] / out["nuts"]["width_cm"])
    print(f"median width ratio MAP / NUTS: {ratio:.2f}")
    return out


if __name__ == "__main__":
    main()
