"""Real-data validation on opencap-dj drop jumps (Subject4): sacrum markers through the camera.

For each drop jump the sacrum point (mean of L.PSIS and r.PSIS, 100 Hz motion capture)
is resampled to the phone's frame rate, placed at a distance from a virtual upright
camera (front view: the subject's forward travel is depth drift; side view: it is
lateral), projected with :func:`bayesjump.camera.project`, and given fractal tracking
noise. The classic method (standing row from the static trial, projected the same way:
drop jumps stand on the box before the rebound) and the Bayesian model (MAP + Laplace,
if it runs) measure the rebound. References: the marker's own apex-minus-standing
height (static-trial standing, :func:`bayesjump.reference.marker_jump_heights`) and the
force plates' flight-time height (:func:`bayesjump.reference.analyze_force`).

Usage: ``python experiments/realdata/run.py [--config config.toml] [--out DIR]
[--repeats N] [--no-model]``.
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

from bayesjump.agreement import markdown_table, summarize
from bayesjump.simulate.artifacts import ARTIFACT_KINDS, inject_artifact

HERE = Path(__file__).resolve().parent
DATA = HERE.parents[1].parent / "shared" / "data"
if not DATA.is_dir():  # $BAYESJUMP_DATA or ../shared/data above a checkout elsewhere
    from bayesjump.simulate.real import real_data_dir

    DATA = real_data_dir() or DATA
G = 9.81  # the lab's g is not given; 9.81 is used for every method alike


def noise(rng, t, amp, fps):
    from bayesjump.simulate.real import tracking_noise

    return tracking_noise(t, kind="fractal", amplitude_px=amp, fps=fps, rng=rng)


def references(cfg):
    """Marker apex-minus-standing and force-plate heights of each trial's rebound."""
    from bayesjump.simulate.real import rebound_references

    return rebound_references(DATA / cfg["subject_dir"], cfg["static"], cfg["trials"], g=G)


def run_config(
    cfg, refs, ref, st_t, st_p, view, dist, rep, rng, *, model, rng_art=None, rng_chk=None
):
    """Classic (+ model) heights of every trial for one camera set-up and noise draw."""
    from bayesjump.camera import CameraSpec
    from bayesjump.classic import ClassicConfig, analyze_trajectory
    from bayesjump.simulate.real import film_points
    from bayesjump.trajectory import Trajectory

    cam = CameraSpec(camera_height_m=cfg["camera_height_m"])
    fps = float(cfg["fps"])
    # the static trial through the same camera gives the standing row and the noise
    ts = np.arange(0, st_t[-1], 1 / fps)
    _, ys, _ = film_points(st_t, st_p, ref, ts, view=view, distance_m=dist, camera=cam)
    ys = ys + noise(rng, ts, cfg["noise_px"], fps)
    standing_row = float(np.median(ys))
    rows, inputs, session, arts = [], [], [], []
    for name, r in refs.items():
        t = np.arange(r["t_s"][0], r["t_s"][-1], 1 / fps)
        x, y, Z = film_points(r["t_s"], r["p"], ref, t, view=view, distance_m=dist, camera=cam)
        y = y + noise(rng, t, cfg["noise_px"], fps)
        traj = Trajectory(t_s=t, x_px=x, y_px=y, meta={"fps": str(fps)})
        row = {
            "trial": name,
            "view": view,
            "distance_m": dist,
            "repeat": rep,
            "mocap_m": r["mocap_m"],
            "force_flight_m": r["force_flight_m"],
            "drift_flight_m": float(np.ptp(Z[(t >= r["t_takeoff_s"]) & (t <= r["t_landing_s"])])),
        }
        try:
            jumps = analyze_trajectory(traj, g=G, config=ClassicConfig(standing=standing_row))
            j = min(jumps, key=lambda j: abs(j.t_apex_s - r["t_apex_s"]))
            row.update(
                classic_m=j.height_m,
                classic_flight_m=j.height_flight_time_m,
                classic_flag=j.flag,
                rmse_px=j.rmse_px,
                n_points=j.n_points,
            )
            session.append((name, traj, j, row))
            if not j.flag:
                inputs.append((name, j, traj, row))
            if rng_art is not None:
                arts.append((name, row, _with_artifact(traj, r, cam, dist, standing_row, rng_art)))
        except Exception as exc:  # the classic method failed on this trial: say so
            row.update(classic_m=math.nan, classic_flag=f"failed: {exc}")
        rows.append(row)
    _session_checks(session, arts, ts, ys, rng_chk, n_draws=int(cfg.get("n_draws", 500)))
    if model and inputs:
        try:
            heights = fit_model(cfg, inputs, cam, ts, ys, standing_row, model)
            for (_, _, _, row), h in zip(inputs, heights, strict=True):
                row.update(model_m=h[0], model_lo_m=h[1], model_hi_m=h[2], model_pareto_k=h[3])
        except Exception as exc:
            for *_, row in inputs:
                row["model_error"] = f"{type(exc).__name__}: {exc}"
    return rows


def _with_artifact(traj, r, cam, dist, standing_row, rng):
    """The same real jump with one 2 cm artifact injected
    (:func:`bayesjump.simulate.artifacts.inject_artifact`)."""
    import dataclasses

    from bayesjump.classic import ClassicConfig, analyze_trajectory

    kind = ARTIFACT_KINDS[int(rng.integers(0, len(ARTIFACT_KINDS)))]
    y = inject_artifact(
        traj.t_s,
        np.asarray(traj.y_px, float),
        kind,
        0.02,
        (r["t_takeoff_s"], r["t_landing_s"]),
        px_per_m=cam.focal_px / dist,
        rng=rng,
    )
    t2 = dataclasses.replace(traj, y_px=y)
    try:
        jumps = analyze_trajectory(t2, g=G, config=ClassicConfig(standing=standing_row))
        j = min(jumps, key=lambda j: abs(j.t_apex_s - r["t_apex_s"]))
        return kind, t2, j
    except Exception:  # the artifact broke the segmentation
        return kind, None, None


def _session_checks(session, arts, ts, ys, rng, *, n_draws):
    """Outlier checks of one set-up's jumps as one session (same subject and camera).

    Clean: all trials together. Artifact: the jump with its artifact among the other
    trials' clean jumps (one bad jump in a session of good ones), so the session stage
    of :func:`bayesjump.checks.check_flights` compares it with clean jumps only.
    """
    from bayesjump.checks import check_session

    if not session:
        return
    checks = check_session(
        [(traj, [j]) for _, traj, j, _ in session],
        rng=rng,
        noise_frames=(ts, ys),
        n_draws=n_draws,
    )
    for (_, _, _, row), (c,) in zip(session, checks, strict=True):
        row.update(
            outlier_score=c.score,
            outlier_score_abs=c.score_abs,
            outlier_flag=c.flag,
            outlier_basis=c.basis,
        )
    for name, row, (kind, t2, j2) in arts:
        if t2 is None:  # segmentation failed: as suspicious as it gets
            row.update(
                art_kind=kind,
                art_classic_m=math.nan,
                art_rmse_px=math.inf,
                art_outlier_score=math.inf,
                art_outlier_score_abs=math.inf,
            )
            continue
        others = [(traj, [j]) for n, traj, j, _ in session if n != name]
        c = check_session([*others, (t2, [j2])], rng=rng, noise_frames=(ts, ys), n_draws=n_draws)[
            -1
        ][0]
        row.update(
            art_kind=kind,
            art_classic_m=j2.height_m,
            art_rmse_px=j2.rmse_px,
            art_outlier_score=c.score,
            art_outlier_score_abs=c.score_abs,
            art_outlier_flag=c.flag,
        )


def artifact_auc(rows):
    """AUC of the scores and RMSE: real jumps with a 2 cm artifact vs the same jumps clean.

    ``score`` is the session score of :func:`bayesjump.checks.check_flights`;
    ``score_abs`` the same fit's score against tracking noise alone (before the
    session level); flag rates at the default threshold.
    """
    from bayesjump.checks._score import SCORE_THRESHOLD

    sel0 = [r for r in rows if "art_kind" in r]
    clean = {
        k: np.array([r[k] for r in sel0], float)
        for k in ("outlier_score", "outlier_score_abs", "rmse_px")
    }

    def auc(pos, neg):
        return float(
            (pos[:, None] > neg[None, :]).mean() + 0.5 * (pos[:, None] == neg[None, :]).mean()
        )

    out = []
    for kind in (*ARTIFACT_KINDS, "all"):
        sel = [r for r in sel0 if kind == "all" or r["art_kind"] == kind]
        if not sel:
            continue
        pos = {
            k: np.array([r[f"art_{k}"] for r in sel], float)
            for k in ("outlier_score", "outlier_score_abs", "rmse_px")
        }
        err = np.array([r["art_classic_m"] - r["classic_m"] for r in sel])
        out.append(
            {
                "artifact": kind,
                "n": len(sel),
                "auc_score": auc(pos["outlier_score"], clean["outlier_score"]),
                "auc_score_abs": auc(pos["outlier_score_abs"], clean["outlier_score_abs"]),
                "auc_rmse": auc(pos["rmse_px"], clean["rmse_px"]),
                "tpr_at_threshold": float(np.mean(pos["outlier_score"] > SCORE_THRESHOLD)),
                "height_change_cm_median_abs": float(np.nanmedian(np.abs(err)) * 100),
            }
        )
    if sel0:
        out[-1]["clean_false_flag_rate"] = float(np.mean(clean["outlier_score"] > SCORE_THRESHOLD))
        out[-1]["clean_score_max"] = float(np.max(clean["outlier_score"]))
        out[-1]["clean_false_flag_rate_abs"] = float(
            np.mean(clean["outlier_score_abs"] > SCORE_THRESHOLD)
        )
    return out


def fit_model(cfg, inputs, cam, ts, ys, standing_row, model_name):
    """MAP + Laplace fit of the Bayesian model over the trials of one set-up."""
    import jax

    from bayesjump.bayes import BayesModel, InferenceConfig, run_map
    from bayesjump.bayes.data import JumpInput, TrialInfo, build_study_data
    from bayesjump.bayes.spec import load_model_spec

    jumps, trials = [], []
    for name, j, traj, _ in inputs:
        idx = j.freefall_idx
        # standing frames: the static trial (drop jumps have no quiet standing nearby)
        k = np.linspace(0, ts.size - 1, 40).astype(int)
        jumps.append(
            JumpInput(
                subject="S4",
                trial=name,
                jump=1,
                t_stand_s=ts[k] - ts[-1] + traj.t_s[idx[0]] - 1.0,
                y_stand_px=ys[k],
                t_flight_s=traj.t_s[idx],
                y_flight_px=traj.y_px[idx],
                t_apex_s=j.t_apex_s,
                standing_row_px=standing_row,
                height_m=j.height_m,
                k_m_per_px=j.k_m_per_px,
                rmse_px=j.rmse_px,
            )
        )
        trials.append(
            TrialInfo(
                subject="S4",
                trial=name,
                g=G,
                image_w_px=cam.image_w_px,
                image_h_px=cam.image_h_px,
                focal_px=cam.focal_px,
            )
        )
    data = build_study_data(jumps, trials)
    spec = load_model_spec(model_name)
    fit = run_map(
        BayesModel(spec),
        data,
        key=jax.random.key(0),
        config=InferenceConfig(laplace_draws=int(cfg["laplace_draws"])),
    )
    from bayesjump.checks import pareto_k

    h = fit.draws("height_m")
    k, _ = pareto_k(fit.tree)  # jump-level PSIS-LOO: each jump's rows left out together
    return [
        (float(np.mean(h[:, i])), *map(float, np.percentile(h[:, i], [2.5, 97.5])), float(k[i]))
        for i in range(h.shape[1])
    ]


def agreement_tables(rows):
    out = []
    for method in ("classic_m", "model_m"):
        for ref in ("mocap_m", "force_flight_m"):
            for view in ("front", "side", "all"):
                sel = [
                    r
                    for r in rows
                    if (view == "all" or r["view"] == view) and np.isfinite(r.get(method, math.nan))
                ]
                if len(sel) < 3:
                    continue
                a = np.array([r[method] for r in sel])
                b = np.array([r[ref] for r in sel])
                s = summarize(a, b, subject=np.array([r["trial"] for r in sel]))
                out.append(
                    {
                        "method": method,
                        "reference": ref,
                        "view": view,
                        "n": len(sel),
                        **{
                            k: s[k]
                            for k in (
                                "bias",
                                "sd",
                                "loa_low",
                                "loa_high",
                                "icc3_1",
                                "icc2_1",
                                "prop_slope",
                                "prop_p",
                            )
                        },
                    }
                )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=HERE / "config.toml")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--repeats", type=int)
    ap.add_argument("--distances", type=float, nargs="+")
    ap.add_argument("--views", nargs="+", choices=("front", "side"))
    ap.add_argument("--trials", nargs="+", help="subset of the config's trials")
    ap.add_argument("--no-model", action="store_true")
    args = ap.parse_args(argv)
    cfg = tomllib.loads(args.config.read_text())
    if args.repeats is not None:
        cfg["repeats"] = args.repeats
    if args.distances:
        cfg["distances_m"] = args.distances
    if args.views:
        cfg["views"] = args.views
    if args.trials:
        cfg["trials"] = args.trials
    model = "" if args.no_model else cfg.get("model", "")
    if not (DATA / cfg["subject_dir"]).is_dir():
        print(f"real data not found at {DATA}", file=sys.stderr)
        return 1
    from bayesjump._io import atomic_write
    from bayesjump.plots.agreement import bland_altman_figure, save_figure

    t0 = time.time()
    rng = np.random.default_rng(int(cfg["seed"]))
    refs, ref, st_t, st_p = references(cfg)
    rng_art = np.random.default_rng(int(cfg["seed"]) + 1)  # apart: clean results unchanged
    rng_chk = np.random.default_rng(int(cfg["seed"]) + 2)  # the checks' replicated noise
    rows = []
    for view in cfg["views"]:
        for dist in cfg["distances_m"]:
            for rep in range(int(cfg["repeats"])):
                rows += run_config(
                    cfg,
                    refs,
                    ref,
                    st_t,
                    st_p,
                    view,
                    dist,
                    rep,
                    rng,
                    model=model,
                    rng_art=rng_art,
                    rng_chk=rng_chk,
                )

    tables = agreement_tables(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    keys = sorted(
        {k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99
    )
    with atomic_write(args.out / "heights.csv") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    ref_rows = [
        {
            "trial": n,
            "mocap_m": r["mocap_m"],
            "force_flight_m": r["force_flight_m"],
            "flight_time_s": r["flight_time_s"],
        }
        for n, r in refs.items()
    ]
    art_auc = artifact_auc(rows)
    summary = {
        "references": ref_rows,
        "agreement": tables,
        "artifacts_on_real": art_auc,
        "runtime_s": time.time() - t0,
        "config": cfg,
    }
    with atomic_write(args.out / "summary.json") as fh:
        json.dump(summary, fh, indent=2, default=float)
    for method in ("classic_m", "model_m"):
        sel = [r for r in rows if np.isfinite(r.get(method, math.nan))]
        if len(sel) >= 3:
            a = np.array([r[method] for r in sel])
            b = np.array([r["mocap_m"] for r in sel])
            fig = bland_altman_figure(
                a,
                b,
                summarize(a, b),
                subject=[r["trial"] for r in sel],
                label_a=method.removesuffix("_m"),
                label_b="MoCap",
                scale=100,
                unit="cm",
                legend_title="trial (Subject4)",
                title=f"{method.removesuffix('_m')} vs sacrum mocap",
            )
            save_figure(fig, args.out / f"bland_altman_{method.removesuffix('_m')}.png")
    print("references (m):")
    for r in ref_rows:
        print(f"  {r['trial']:8s} mocap {r['mocap_m']:.4f}  force flight {r['force_flight_m']:.4f}")
    cells = [
        [
            t["method"],
            t["reference"],
            t["view"],
            t["n"],
            f"{t['bias'] * 100:+.2f}",
            f"{t['sd'] * 100:.2f}",
            f"{t['loa_low'] * 100:+.2f} .. {t['loa_high'] * 100:+.2f}",
            f"{t['icc3_1']:.3f}",
            f"{t['icc2_1']:.3f}",
        ]
        for t in tables
    ]
    cols = "method | reference | view | n | bias cm | SD cm | LoA cm | ICC(3,1) | ICC(2,1)"
    print(markdown_table(cols, cells))
    print("2 cm artifacts injected into the real jumps (AUC vs the same jumps clean):")
    for a in art_auc:
        print(
            f"  {a['artifact']:10s} n {a['n']:3d}  AUC score {a['auc_score']:.3f}  "
            f"(vs noise alone {a['auc_score_abs']:.3f})  AUC RMSE {a['auc_rmse']:.3f}  "
            f"flagged {a['tpr_at_threshold']:.2f}  "
            f"height change {a['height_change_cm_median_abs']:.2f} cm"
        )
    if art_auc and "clean_false_flag_rate" in art_auc[-1]:
        a = art_auc[-1]
        print(
            f"  clean jumps flagged: {a['clean_false_flag_rate']:.3f} (vs noise alone "
            f"{a['clean_false_flag_rate_abs']:.3f}); largest clean score {a['clean_score_max']:.1f}"
        )
    errs = {r.get("model_error") for r in rows if r.get("model_error")}
    for e in errs:
        print(f"model failed: {e}")
    print(f"runtime {summary['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
