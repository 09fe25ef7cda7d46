"""The model's camera pitch on the real-protocol corpus: covered, or said to be the prior's.

Each clip of ``run.py``'s corpus (real lab motion through a virtual phone pitched -1 to
3°) is fitted with the default model, one study per clip (``--method`` map or nuts). Per
clip: the true pitch, the pitch posterior's mean and 95 % interval, whether it covers
the truth, and whether the posterior is prior-dominated
(:func:`bayesjump.bayes.study.pitch_prior_dominated`: the data removed less than half
of the prior's variance); beside it the height's interval against the point's own rise.

Usage: ``python experiments/protocols/pitch.py [--method map] [--cases 0 5 ...] [--out DIR]``;
prints one line per clip and the counts, writes ``pitch.csv``.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def fit_case(case, motions, *, method: str, seed: int = 0) -> list[dict]:
    import jax
    from run import film

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_study, pitch_prior_dominated, prepare_study
    from bayesjump.classic import ClassicConfig
    from bayesjump.errors import FitError

    trial = film(case, motions)
    spec = load_model_spec("hierarchical")
    try:
        prep = prepare_study(
            [("s", "t", trial.traj, 9.81)], classic_config=ClassicConfig(standing=case.standing)
        )
        cfg = InferenceConfig(num_warmup=300, num_samples=300, num_chains=2)
        res = fit_study(prep, spec, method=method, key=jax.random.key(seed), config=cfg)
    except FitError as exc:
        return [{"case": case.name, "error": str(exc)[:120]}]
    p = res.draws("pitch_deg")[:, 0]
    lo, hi = np.quantile(p, [0.025, 0.975])
    sd = float(np.std(p, ddof=1))
    h = res.draws("height_m")
    rows = []
    for i, j in enumerate(res.data.jumps):
        ref = min(trial.jumps, key=lambda r: abs(r.t_apex_s - j.t_apex_s))
        exp = ref.rise_before_m if case.standing == "before" else ref.rise_after_m
        hlo, hhi = np.quantile(h[:, i], [0.025, 0.975])
        rows.append(
            {
                "case": case.name,
                "pitch_true_deg": case.pitch_deg,
                "pitch_mean_deg": float(p.mean()),
                "pitch_lo_deg": float(lo),
                "pitch_hi_deg": float(hi),
                "pitch_sd_deg": sd,
                "pitch_covered": int(lo <= case.pitch_deg <= hi),
                "pitch_prior_dominated": int(
                    pitch_prior_dominated(sd, spec.prior("pitch_deg").scale)
                ),
                "expected_m": exp,
                "height_mean_m": float(h[:, i].mean()),
                "height_lo_m": float(hlo),
                "height_hi_m": float(hhi),
                "height_covered": int(hlo <= exp <= hhi) if math.isfinite(exp) else -1,
            }
        )
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--method", choices=("map", "nuts", "svi"), default="map")
    ap.add_argument("--cases", type=int, nargs="+", help="indices into run.cases()")
    args = ap.parse_args(argv)
    from run import cases

    from bayesjump.simulate.real import corpus_motions

    motions = corpus_motions()
    all_cases = cases()
    pick = [all_cases[i] for i in args.cases] if args.cases else all_cases
    rows, t0 = [], time.time()
    for case in pick:
        got = fit_case(case, motions, method=args.method)
        for r in got:
            if "error" in r:
                print(f"{r['case']}: {r['error']}")
                continue
            print(
                f"{r['case']}: pitch true {r['pitch_true_deg']:+.1f}, posterior "
                f"{r['pitch_mean_deg']:+.2f} [{r['pitch_lo_deg']:+.2f}, {r['pitch_hi_deg']:+.2f}] "
                f"SD {r['pitch_sd_deg']:.2f} {'covered' if r['pitch_covered'] else 'MISSED'}"
                f"{' (prior-dominated)' if r['pitch_prior_dominated'] else ''}; height "
                f"{100 * r['expected_m']:.1f} cm -> {100 * r['height_mean_m']:.1f} "
                f"[{100 * r['height_lo_m']:.1f}, {100 * r['height_hi_m']:.1f}]",
                flush=True,
            )
        rows += [r for r in got if "error" not in r]
    trials = {r["case"]: r for r in rows}.values()
    n = len(trials)
    cov = sum(r["pitch_covered"] for r in trials)
    dom = sum(r["pitch_prior_dominated"] for r in trials)
    miss_pinned = sum(
        1 for r in trials if not r["pitch_covered"] and not r["pitch_prior_dominated"]
    )
    print(
        f"{n} clips ({args.method}, {time.time() - t0:.0f} s): pitch covered {cov}/{n}; "
        f"prior-dominated {dom}/{n}; missed and not prior-dominated {miss_pinned}/{n}"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    if rows:
        with open(args.out / f"pitch_{args.method}.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
