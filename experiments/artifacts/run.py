"""Injected-artifact study: does the outlier score find bad jumps better than RMSE?

Simulates trials with :func:`bayesjump.simulate.simulate_trial` (camera
:func:`bayesjump.camera.project`, fractal tracking noise), injects one artifact into
some jumps (head nod: smooth bump; marker slip: step or sway; stepping: depth drift;
tracker glitch: frames displaced), runs the classic algorithm
(:func:`bayesjump.classic.analyze_trajectory`) and the checks
(:func:`bayesjump.checks.check_trajectory_jumps`: conjugate parabola + replicated
standing noise), and reports ROC AUC per artifact type and size for our score and for
the classic fit's RMSE.

Usage: ``python experiments/artifacts/run.py [--config config.toml] [--out DIR]
[--n-trials N]``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from bayesjump.agreement import markdown_table
from bayesjump.simulate.artifacts import ARTIFACT_KINDS, inject_artifact

HERE = Path(__file__).resolve().parent
ARTIFACTS = (*ARTIFACT_KINDS, "stepping")  # stepping: a depth drift, in the simulator


def _auc(pos, neg):
    """P(score of an artifact jump > score of a clean jump), ties counted half."""
    pos = np.asarray(pos, float)
    neg = np.asarray(neg, float)
    if pos.size == 0 or neg.size == 0:
        return math.nan
    gt = (pos[:, None] > neg[None, :]).mean()
    eq = (pos[:, None] == neg[None, :]).mean()
    return float(gt + 0.5 * eq)


def simulate_rows(cfg, rng):
    """Yield one result row per jump."""
    from bayesjump.checks import check_trajectory_jumps
    from bayesjump.classic import analyze_trajectory
    from bayesjump.simulate import Perturbations, sample_jump_heights, simulate_trial

    amps = [a / 100 for a in cfg["amplitudes_cm"]]
    cells = [(k, a) for k in ARTIFACTS if k != "stepping" for a in amps] + [("stepping", None)]
    n_j = int(cfg["jumps_per_trial"])
    for trial in range(int(cfg["n_trials"])):
        heights = sample_jump_heights(n_j, rng=rng)
        d = float(rng.uniform(*cfg["distance_m"]))
        noise = float(rng.uniform(*cfg["noise_px"]))
        labels = []
        for _ in range(n_j):
            if rng.random() < cfg["clean_fraction"]:
                labels.append(("clean", 0.0))
            else:
                labels.append(cells[int(rng.integers(0, len(cells)))])
        drift = np.zeros(n_j)
        for i, (k, _) in enumerate(labels):
            if k == "stepping":
                drift[i] = rng.choice([-1, 1]) * rng.uniform(*cfg["drift_m"])
        pert = Perturbations(distance_m=d, noise="fractal", noise_px=noise)
        traj, truth = simulate_trial(
            heights, standing_m=1.0, rng=rng, perturbations=pert, drift_m=drift, fps=cfg["fps"]
        )
        g = float(traj.meta["g"])
        focal = float(traj.meta["focal_px"])
        y = np.asarray(traj.y_px, float)
        for i, (k, a) in enumerate(labels):
            if k in ("clean", "stepping"):
                continue
            tj = (truth[i]["t_takeoff_s"], truth[i]["t_landing_s"])
            y = inject_artifact(traj.t_s, y, k, a, tj, px_per_m=focal / d, rng=rng)
        traj = dataclasses.replace(traj, y_px=y)
        try:
            jumps = analyze_trajectory(traj, g=g)
        except Exception as exc:  # segmentation failed for the whole trial
            print(f"trial {trial}: classic failed ({exc})", file=sys.stderr)
            continue
        try:
            checks = check_trajectory_jumps(
                traj, jumps, rng=rng, n_draws=int(cfg["n_draws"]), frame_pareto_k=True
            )
        except Exception as exc:
            print(f"trial {trial}: checks failed ({exc})", file=sys.stderr)
            continue
        # match detected jumps to simulated ones by apex time
        for j, c in zip(jumps, checks, strict=True):
            i = int(np.argmin([abs(tr["t_apex_s"] - j.t_apex_s) for tr in truth]))
            if abs(truth[i]["t_apex_s"] - j.t_apex_s) > 0.2:
                continue
            k, a = labels[i]
            yield {
                "trial": trial,
                "jump": j.jump,
                "artifact": k,
                "amplitude_m": a if a is not None else abs(drift[i]),
                "distance_m": d,
                "noise_px": noise,
                "height_true_m": truth[i]["height_true_m"],
                "height_m": j.height_m,
                "classic_flag": j.flag,
                "rmse_px": j.rmse_px,
                "outlier_score": c.score,
                "outlier_score_abs": c.score_abs,
                "outlier_basis": c.basis,
                "outlier_flag": c.flag,
                "pareto_k": c.pareto_k,
            }


def summarize(rows, *, threshold):
    """AUC and operating points per (artifact, size) for the score and for RMSE."""

    def score(r, key):
        v = r[key]
        return math.inf if not np.isfinite(v) else v  # no fit: as suspicious as it gets

    clean = [r for r in rows if r["artifact"] == "clean"]
    s_clean = np.array([score(r, "outlier_score") for r in clean])
    r_clean = np.array([score(r, "rmse_px") for r in clean])
    ffr = float(np.mean(s_clean > threshold)) if clean else math.nan
    thr5 = float(np.quantile(s_clean, 0.95)) if clean else math.nan
    rthr5 = float(np.quantile(r_clean, 0.95)) if clean else math.nan
    out = {
        "n_clean": len(clean),
        "session_stage_share_clean": float(
            np.mean([r["outlier_basis"] != "tracking noise" for r in clean])
        )
        if clean
        else math.nan,
        "threshold": threshold,
        "false_flag_rate": ffr,
        "score_q95_clean": thr5,
        "rmse_q95_clean": rthr5,
        "cells": [],
    }
    keys = sorted(
        {
            (r["artifact"], r["amplitude_m"] if r["artifact"] != "stepping" else None)
            for r in rows
            if r["artifact"] != "clean"
        },
        key=lambda x: (x[0], x[1] or 0),
    )
    for k, a in keys:
        pos = [r for r in rows if r["artifact"] == k and (a is None or r["amplitude_m"] == a)]
        sp = np.array([score(r, "outlier_score") for r in pos])
        rp = np.array([score(r, "rmse_px") for r in pos])
        err = np.array([r["height_m"] - r["height_true_m"] for r in pos])
        out["cells"].append(
            {
                "artifact": k,
                "amplitude_cm": None if a is None else round(a * 100, 2),
                "n": len(pos),
                "auc_score": _auc(sp, s_clean),
                "auc_rmse": _auc(rp, r_clean),
                "tpr_at_threshold": float(np.mean(sp > threshold)),
                "tpr_score_at_ffr5": float(np.mean(sp > thr5)),
                "tpr_rmse_at_ffr5": float(np.mean(rp > rthr5)),
                "height_error_cm_median_abs": float(np.nanmedian(np.abs(err)) * 100),
            }
        )
    return out


def _table(summary):
    rows = []
    for c in summary["cells"]:
        size = "20-40 cm drift" if c["amplitude_cm"] is None else f"{c['amplitude_cm']:g} cm"
        rows.append(
            [
                c["artifact"],
                size,
                c["n"],
                f"{c['auc_score']:.3f}",
                f"{c['auc_rmse']:.3f}",
                f"{c['tpr_at_threshold']:.2f}",
                f"{c['tpr_score_at_ffr5']:.2f}",
                f"{c['tpr_rmse_at_ffr5']:.2f}",
                f"{c['height_error_cm_median_abs']:.2f}",
            ]
        )
    header = (
        "artifact | size | n | AUC score | AUC RMSE | TPR @ score > thr | TPR @ 5 % FFR (score) "
        "| TPR @ 5 % FFR (RMSE) | median abs height error (cm)"
    )
    return markdown_table(header, rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=HERE / "config.toml")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--n-trials", type=int, help="override the config (smoke runs)")
    ap.add_argument("--n-draws", type=int, help="override the config (smoke runs)")
    args = ap.parse_args(argv)
    cfg = tomllib.loads(args.config.read_text())
    if args.n_trials is not None:
        cfg["n_trials"] = args.n_trials
    if args.n_draws is not None:
        cfg["n_draws"] = args.n_draws

    from bayesjump._io import atomic_write
    from bayesjump.checks._score import SCORE_THRESHOLD

    rng = np.random.default_rng(int(cfg["seed"]))
    t0 = time.time()
    rows = list(simulate_rows(cfg, rng))
    if not rows:
        print("no jumps", file=sys.stderr)
        return 1
    summary = summarize(rows, threshold=SCORE_THRESHOLD)
    summary["runtime_s"] = time.time() - t0
    summary["config"] = cfg
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_write(args.out / "jumps.csv") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with atomic_write(args.out / "summary.json") as fh:
        json.dump(summary, fh, indent=2)
    table = _table(summary)
    with atomic_write(args.out / "table.md") as fh:
        fh.write(table + "\n")
    _plot_roc(rows, args.out / "roc.png")
    print(table)
    print(
        f"clean jumps: {summary['n_clean']}, flagged at score > {SCORE_THRESHOLD:g}: "
        f"{summary['false_flag_rate']:.3f}; clean 95th percentile of the score "
        f"{summary['score_q95_clean']:.2f}; runtime {summary['runtime_s']:.0f} s"
    )
    return 0


def _plot_roc(rows, path):
    from bayesjump.plots.agreement import save_figure
    from bayesjump.plots.checks import roc_figure

    curves = {}
    clean = [r for r in rows if r["artifact"] == "clean"]
    for k in ARTIFACTS:
        pos = [
            r for r in rows if r["artifact"] == k and (k == "stepping" or r["amplitude_m"] >= 0.02)
        ]
        if pos:
            curves[k] = {
                key: (
                    np.array([r[key] if np.isfinite(r[key]) else np.inf for r in pos]),
                    np.array([r[key] if np.isfinite(r[key]) else np.inf for r in clean]),
                )
                for key in ("outlier_score", "rmse_px")
            }
    save_figure(roc_figure(curves, title="artifacts >= 2 cm (stepping: 20-40 cm drift)"), path)


if __name__ == "__main__":
    sys.exit(main())
