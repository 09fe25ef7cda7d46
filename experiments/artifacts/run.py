"""Injected-artifact study: does the outlier score find bad jumps better than RMSE?

Simulates trials (:func:`bayesjump.simulate.artifacts.artifact_trial`: camera
:func:`bayesjump.camera.project`, fractal tracking noise), injects one artifact into
some jumps (head nod: smooth bump; marker slip: step or sway; stepping: depth drift;
tracker glitch: frames displaced), runs the classic algorithm
(:func:`bayesjump.classic.analyze_trajectory`) and the checks
(:func:`bayesjump.checks.check_trajectory_jumps`: conjugate parabola + replicated
standing noise), and reports ROC AUC per artifact type and size for our score and for
the classic fit's RMSE.

Usage: ``python experiments/artifacts/run.py [--config config.toml] [--out DIR]
[--n-trials N] [--workers N]`` (``--workers``: the trials on a LocalCluster,
``bayesjump.batch``; the same rows as one after the other).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from bayesjump.agreement import markdown_table
from bayesjump.batch import map_tasks
from bayesjump.simulate.artifacts import STUDY_ARTIFACTS, artifact_trial

HERE = Path(__file__).resolve().parent


def _auc(pos, neg):
    """P(score of an artifact jump > score of a clean jump), ties counted half."""
    pos = np.asarray(pos, float)
    neg = np.asarray(neg, float)
    if pos.size == 0 or neg.size == 0:
        return math.nan
    gt = (pos[:, None] > neg[None, :]).mean()
    eq = (pos[:, None] == neg[None, :]).mean()
    return float(gt + 0.5 * eq)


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
    ap.add_argument("--workers", type=int, default=1, help="worker processes (default 1: here)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    cfg = tomllib.loads(args.config.read_text())
    if args.n_trials is not None:
        cfg["n_trials"] = args.n_trials
    if args.n_draws is not None:
        cfg["n_draws"] = args.n_draws

    from bayesjump._io import atomic_write
    from bayesjump.checks._score import SCORE_THRESHOLD

    t0 = time.time()
    rows = []
    for trial_rows, note in map_tasks(
        artifact_trial, [(cfg, t) for t in range(int(cfg["n_trials"]))], workers=args.workers
    ):
        rows += trial_rows
        if note:
            print(note, file=sys.stderr)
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
    for k in STUDY_ARTIFACTS:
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
