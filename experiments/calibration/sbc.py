"""Simulation-based calibration (SBC) of the model against its own prior.

For each of ``--fits`` replicates: draw every latent term from the model's prior and the
rows (and marker sizes) from its likelihood (``jump_model(..., observed=False)``, the
prior predictive) on the frames of one fixed design study, fit the model to those rows
with NUTS, and record the rank of each true value among thinned posterior draws. When
the sampler and the model code agree, every rank is uniform on ``0 .. L``
(Talts et al., "Validating Bayesian inference algorithms with simulation-based
calibration", arXiv:1804.06788, 2018).

The model centres its priors on the standing row, apex time and apex row on the
classic fit (DESIGN.md §3). The rows are drawn with the design study's centres, and each
replicate is fitted with the centres of a least-squares parabola through its own rows
(as ``prepare_study`` would): the sampler then starts near the replicate, not near the
design. The centred priors are wide against what the rows pin down (standing row
N(0, 20 px) vs ~0.1 px, apex time N(0, 50 ms) vs ~1 ms), so the re-centring moves the
posterior by a negligible amount; strictly the check is exact only up to it.

With drift the model carries a soft bound on the take-off offset (the fall from apex to
take-off height covers the free-fall frames, ``takeoff_window_log_density``): a factor
<= 0, so the joint it defines is drawn by rejection (a prior draw is kept with
probability exp(factor), else redrawn). The design's frames are fixed, so the kept draws
are the jumps tall enough for them (~1 in 60 prior draws is kept with the default design).

    nice -n 10 .venv/bin/python experiments/calibration/sbc.py --fits 60 \
        --out experiments/calibration/out_sbc

Writes ``ranks.csv`` (one row per replicate and quantity) and ``sbc.json`` (rank
histograms, chi-square uniformity p-values, 95 % interval coverage).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

QUANTITIES = (
    "height_m",
    "distance_m",
    "drift_m",
    "pitch_deg",
    "noise_px",
    "drift_mean_m",
    "standing_scatter_m",
)


def design(n_subjects: int, n_jumps: int, seed: int):
    """The frames (times, segmentation, classic centres) every replicate shares."""
    from bayesjump.bayes.study import prepare_study
    from bayesjump.simulate import Perturbations, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=n_subjects,
        n_jumps=n_jumps,
        perturbations=Perturbations(noise="fractal", noise_px=1.0, size_noise_px=0.3),
    )
    sims = simulate_study(cfg, rng=np.random.default_rng(seed))
    return prepare_study([(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims])


def prior_draw(prior, key, data0, spec, rng, max_tries: int = 10_000):
    """One draw of the model's joint (prior and factors): prior draws kept with
    probability exp(factor) (rejection sampling; the factor is <= 0). Returns the draw
    and the number of prior draws it took."""
    import jax
    import jax.numpy as jnp

    from bayesjump.bayes.model import takeoff_window_log_density

    jt = np.asarray(data0.jump_trial)
    for k in range(max_tries):
        kk = key if k == 0 else jax.random.fold_in(key, 10_000 + k)
        truth = {n: np.asarray(v)[0] for n, v in prior(kk, data0, observed=False).items()}
        if not spec.drift:  # no factor: every prior draw is a draw of the joint
            return truth, k + 1
        lp = takeoff_window_log_density(
            data0,
            jnp.asarray(truth["height_m"]),
            jnp.asarray(truth["apex_time_offset_s"]),
            jnp.asarray(truth["takeoff_offset_m"])[jt],
        )
        if np.log(rng.uniform()) < float(np.sum(lp)):
            return truth, k + 1
    raise RuntimeError(f"no prior draw kept in {max_tries} tries")


def read_ranks(folder: Path) -> list[dict]:
    """The rows of ``folder/ranks.csv`` (text values, as written)."""
    with (folder / "ranks.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def write_ranks(folder: Path, rows: list[dict]) -> None:
    """Write ``folder/ranks.csv`` atomically."""
    from bayesjump._io import atomic_write

    with atomic_write(folder / "ranks.csv", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def recentred(data0, rows, sizes):
    """The design's kept frames with new rows; classic-style centres from those rows."""
    from bayesjump.bayes.data import JumpInput, build_study_data
    from bayesjump.classic.fit import fit_parabola, jump_height_m, scale_m_per_px
    from bayesjump.errors import FitError

    jumps = []
    for j, ji in enumerate(data0.jumps):
        m, fl = np.asarray(data0.mask[j]), np.asarray(data0.flight[j])
        t = np.asarray(data0.t_rel_s[j]) + data0.init_t_apex_s[j]
        st, ff = m & ~fl, m & fl
        par = fit_parabola(t[ff], rows[j][ff])
        if not par.a_px_per_s2 > 0:  # rows grow downward
            raise FitError(f"jump {j + 1}: the rows do not curve like a free fall")
        r0 = float(np.median(rows[j][st]))
        k = scale_m_per_px(par.a_px_per_s2, float(data0.g[data0.jump_trial[j]]))
        jumps.append(
            JumpInput(
                subject=ji.subject,
                trial=ji.trial,
                jump=ji.jump,
                t_stand_s=t[st],
                y_stand_px=rows[j][st],
                t_flight_s=t[ff],
                y_flight_px=rows[j][ff],
                size_stand_px=None if sizes is None else sizes[j][st],
                size_flight_px=None if sizes is None else sizes[j][ff],
                t_apex_s=par.t_apex_s,
                standing_row_px=r0,
                height_m=jump_height_m(k, r0, par.apex_row_px),
                k_m_per_px=k,
                rmse_px=par.rmse_px,
            )
        )
    return build_study_data(jumps, data0.trials)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--model", default="hierarchical")
    ap.add_argument("--fits", type=int, default=60, help="replicates (prior draws)")
    ap.add_argument("--subjects", type=int, default=2)
    ap.add_argument("--jumps", type=int, default=2, help="jumps per subject")
    ap.add_argument("--draws", type=int, default=300, help="NUTS warm-up and draws per chain")
    ap.add_argument("--chains", type=int, default=2)
    ap.add_argument("--thin", type=int, default=6, help="keep every n-th draw for the ranks")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--first-fit", type=int, default=0, help="start at this replicate (resume)")
    ap.add_argument("--out", default=str(HERE / "out_sbc"))
    ap.add_argument(
        "--summarise",
        type=float,
        metavar="MAX_RHAT",
        help="fit nothing: summarise OUT/ranks.csv over the replicates with R-hat <= MAX_RHAT",
    )
    ap.add_argument(
        "--merge",
        nargs="+",
        metavar="DIR",
        help="fit nothing: write OUT/ranks.csv from the first DIR's ranks.csv, each "
        "replicate found in a later DIR (a longer rerun) taken from there",
    )
    args = ap.parse_args(argv)
    if args.merge:
        merged: dict[int, list[dict]] = {}
        for d in args.merge:  # a later folder's replicate replaces the earlier one's
            by_rep: dict[int, list[dict]] = {}
            for r in read_ranks(Path(d)):
                by_rep.setdefault(int(r["replicate"]), []).append(r)
            merged.update(by_rep)
        Path(args.out).mkdir(parents=True, exist_ok=True)
        write_ranks(Path(args.out), [r for rep in sorted(merged) for r in merged[rep]])
        print(f"{len(merged)} replicates -> {Path(args.out) / 'ranks.csv'}", file=sys.stderr)
        return {"replicates": len(merged)}
    if args.summarise is not None:
        kept = [r for r in read_ranks(Path(args.out)) if float(r["max_rhat"]) <= args.summarise]
        summary = summarise(kept)
        summary["replicates"] = len({r["replicate"] for r in kept})
        print(json.dumps(summary, indent=1))
        return summary

    import jax
    from numpyro.infer import Predictive

    from bayesjump._io import atomic_write
    from bayesjump.bayes import BayesModel, InferenceConfig, load_model_spec, run_nuts
    from bayesjump.errors import FitError

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spec = load_model_spec(args.model)
    data0 = design(args.subjects, args.jumps, args.seed).data
    smask = np.asarray(data0.size_mask)
    prior = Predictive(BayesModel(spec), num_samples=1)
    cfg = InferenceConfig(num_warmup=args.draws, num_samples=args.draws, num_chains=args.chains)
    rows, t0, skipped = [], time.perf_counter(), []
    if args.first_fit and (out / "ranks.csv").exists():  # resume: keep the earlier replicates
        rows = [r for r in read_ranks(out) if int(r["replicate"]) < args.first_fit]
    for i in range(args.first_fit, args.fits):
        key = jax.random.fold_in(jax.random.key(args.seed), i)
        truth, tries = prior_draw(prior, key, data0, spec, np.random.default_rng([args.seed, i]))
        sizes = np.where(smask, truth["size"], np.nan) if "size" in truth else None
        try:
            data = recentred(data0, np.asarray(truth["rows"]), sizes)
            res = run_nuts(BayesModel(spec), data, key=jax.random.fold_in(key, 1), config=cfg)
        except (FitError, ValueError) as exc:
            # e.g. a prior draw whose least-squares parabola opens the wrong way: a
            # selection of draws, so the count is reported
            skipped.append(i)
            print(f"replicate {i + 1}: not fitted ({str(exc)[:120]})", file=sys.stderr)
            continue
        d = res.diagnostics
        for q in QUANTITIES:
            if q not in truth or q not in res.tree["posterior"]:
                continue
            draws = res.draws(q)[:: args.thin]
            true = np.atleast_1d(truth[q])
            for k, tv in enumerate(true):
                x = draws.reshape(draws.shape[0], -1)[:, k]
                lo, hi = np.quantile(x, [0.025, 0.975])
                rows.append(
                    {
                        "replicate": i,
                        "quantity": q,
                        "index": k,
                        "true": float(tv),
                        "rank": int(np.sum(x < tv)),
                        "n_draws": int(x.size),
                        "inside_95": bool(lo <= tv <= hi),
                        "divergences": d.n_divergent,
                        "max_rhat": d.max_rhat,
                    }
                )
        write_ranks(out, rows)
        print(
            f"replicate {i + 1}/{args.fits}: {time.perf_counter() - t0:.0f} s, "
            f"prior draws {tries}, "
            f"divergences {d.n_divergent}, R-hat {d.max_rhat:.3f}",
            file=sys.stderr,
        )
    summary = summarise(rows)
    summary["skipped_replicates"] = skipped
    with atomic_write(out / "sbc.json") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps(summary, indent=1))
    return summary


def _as_bool(v) -> bool:
    """A flag from memory (bool) or read back from ranks.csv (the text "True"/"False")."""
    return v == "True" if isinstance(v, str) else bool(v)


def summarise(rows: list[dict], bins: int = 5) -> dict:
    """Per quantity: rank histogram in ``bins`` bins, chi-square p-value, coverage."""
    from scipy.stats import chisquare

    out = {}
    for q in dict.fromkeys(r["quantity"] for r in rows):
        rs = [r for r in rows if r["quantity"] == q]
        u = np.array([(float(r["rank"]) + 0.5) / (float(r["n_draws"]) + 1) for r in rs])
        hist = np.histogram(u, bins=bins, range=(0.0, 1.0))[0]
        out[q] = {
            "n": len(rs),
            "rank_histogram": hist.tolist(),
            "chisq_p": float(chisquare(hist).pvalue),
            "coverage_95": float(np.mean([_as_bool(r["inside_95"]) for r in rs])),
        }
    return out


if __name__ == "__main__":
    main()
