"""Held-out validation of the body term on real drop jumps: see README.md (issue 24).

Two people's opencap-dj rebounds (Subject4: 6, OpenCapUnfiltered: 3), two tracked
points (the sacrum and the hip-centre midpoint), filmed by a virtual phone
(:func:`bayesjump.simulate.real.project_motion`) front and side at 1.5-3.5 m with 1-2 px
of fractal tracking noise. Per person and point one MAP + Laplace fit of the
``hierarchical`` model over 12 clips (each clip its own camera), with the point's
take-off height prior learned on the *other* person, gives the draws of the heights
*without* the body term.

Each fit has the body block on but no deficit and no apex term; the body term's
deficit and apex term are then applied to the draws, ``h (1 - eps) + a``, with ``eps``
and ``a`` drawn from the prior (one person offset shared by the person's jumps; ``a``
enters nothing the rows see). This is
the model with its body block, not an approximation of it up to the priors' tilt: the
rows depend on eps only through the point's apparent gravity ``g (1 - eps)``, and with
g scaled every length of the fit (distance, heights, drift, standing height) scales
with it while the rows stay the same (``tests/bayes/test_body_block.py`` checks the
scaling on fits with the block on); the lognormal distance and height priors, 0.5-0.6
wide in log, move by eps (a few per cent) in log. It saves a fit per body setting on
the shared cores. Settings:

- ``none``: no body term (the point is taken for the centre of mass);
- ``held_out``: the body term learned on the *other* person only (its mean deficit and
  jump scatter; the people SD, which one person cannot give, is the shipped prior's);
- ``shipped``: the shipped prior (learned on both people: in-sample for both).

References: the point's own apex above its standing height (paper 000's estimand), and
the force plates' g T^2 / 8 for the CoM's rise from take-off to the apex
(``height_takeoff_m``; the same with and without the body term). Writes ``out/heldout.csv`` and
``out/heldout.json``; prints the tables.

Usage: ``python experiments/realdata/heldout.py [--out DIR] [--points ...] [--bodies ...]``.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from bayesjump.agreement import differences, markdown_table
from bayesjump.body import load_body_prior

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
G = 9.81
SUBJECTS = {
    "Subject4": ["DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3"],
    "OpenCapUnfiltered": ["DJ1", "DJ4", "DJ5"],
}
POINTS = {"sacrum": "sacrum", "hip_centre": "hjc"}  # body prior -> simulate.real point
# (view, distance m, noise px); every fit holds 12 clips, so all fits share one shape
SETUPS = {
    "Subject4": [("front", 1.5, 1.0), ("side", 3.5, 2.0)],
    "OpenCapUnfiltered": [
        ("front", 1.5, 1.0),
        ("side", 3.5, 2.0),
        ("front", 2.5, 1.0),
        ("side", 2.5, 1.0),
    ],
}
BODIES = ("none", "held_out", "shipped")
SETTLE_S = 0.8  # simulate.real's smooth return to standing after the last frame


def data_dir() -> Path:
    from bayesjump.simulate.real import real_data_dir

    d = ROOT.parent / "shared" / "data"
    return d if d.is_dir() else (real_data_dir() or d)


def motions(data: Path, point: str):
    """Per person, the trials' real motions of ``point`` (standing appended after)."""
    from bayesjump.reference import read_trc
    from bayesjump.simulate.real import marker_motion, marker_point

    s4 = data / "opencap-dj" / "Subject4"
    static = s4 / "static1.trc"
    stand_s4 = float(np.nanmedian(marker_point(read_trc(static), point)[:, 1]))
    box = np.mean(
        [
            np.nanmedian(marker_point(read_trc(s4 / f"{t}.trc"), point)[:20, 1]) - stand_s4
            for t in SUBJECTS["Subject4"]
        ]
    )
    out = {}
    for subject, trials in SUBJECTS.items():
        ms = []
        for t in trials:
            trc = data / "opencap-dj" / subject / f"{t}.trc"
            if subject == "Subject4":
                standing = stand_s4
            else:  # no static trial: the height on the box less Subject4's box height
                standing = float(np.nanmedian(marker_point(read_trc(trc), point)[:20, 1]) - box)
            # the appended standing sways as Subject4's static trial does
            m = marker_motion(
                trc, point=point, static=static, standing_m=standing, append_standing_s=0.6
            )
            ms.append((t, m))
        out[subject] = ms
    return out


def priors(out_dir: Path) -> dict[tuple[str, str], str]:
    """Body prior files per (point, body setting, test person)."""
    from bayesjump.body import load_body_prior
    from bayesjump.reference.body_prior import learn, summarize, toml_text

    jumps, _, _ = learn(data_dir() / "opencap-dj")
    files = {}
    pdir = out_dir / "priors"
    pdir.mkdir(parents=True, exist_ok=True)
    for point in POINTS:
        shipped = load_body_prior(point)
        for test in SUBJECTS:
            train = [s for s in SUBJECTS if s != test]
            # the model does not use the wave: no REML fit of it
            s = summarize(jumps, point, subjects=train, wave=(0.01, 0.5))
            s["curvature_subject_sd"] = shipped.curvature_subject_sd
            s["apex_subject_sd_m"] = shipped.apex_subject_sd_m
            s["takeoff_offset_sd_m"] = shipped.takeoff_offset_sd_m
            path = pdir / f"{point}_without_{test}.toml"
            path.write_text(toml_text(s, f"learned on {', '.join(train)} only"))
            files[(point, "held_out", test)] = str(path)
            # the fit's: the body block on (its window bound) with no deficit and no apex
            # term, which are applied to the draws
            zero = {k: 0.0 for k in s if k.startswith(("curvature_", "apex_")) and "by" not in k}
            path = pdir / f"{point}_fit_without_{test}.toml"
            path.write_text(toml_text(s | zero, "the fit's: no deficit, no apex term"))
            files[(point, "fit", test)] = str(path)
            files[(point, "shipped", test)] = point
            files[(point, "none", test)] = "none"
    return files


def film(motion, view, dist, noise_px, rng):
    """The clip, its jump's classic fit and the standing frames (after the landing)."""
    from bayesjump.classic import ClassicConfig, analyze_trajectory
    from bayesjump.simulate.real import project_motion

    rt = project_motion(motion, fps=240.0, distance_m=dist, view=view, noise_px=noise_px, rng=rng)
    j = rt.jumps[-1]
    t, y = rt.traj.t_s, np.asarray(rt.traj.y_px, float)
    stand = t > j.t_landing_s + 0.3 + SETTLE_S  # quiet after the landing and the settle
    row = float(np.median(y[stand]))
    jumps = analyze_trajectory(rt.traj, g=G, config=ClassicConfig(standing=row))
    cj = min(jumps, key=lambda c: abs(c.t_apex_s - j.t_apex_s))
    return rt, j, cj, stand, row


def fit(inputs, body: str, subject: str, laplace_draws: int, seed: int):
    """MAP + Laplace draws of the heights and take-off offsets (``(draw, jump)``)."""
    import jax

    from bayesjump.bayes.data import JumpInput, TrialInfo, build_study_data
    from bayesjump.bayes.infer import BayesModel, InferenceConfig, run_map
    from bayesjump.bayes.spec import load_model_spec, with_body

    jumps, trials = [], []
    for name, rt, cj, stand, row in inputs:
        idx = cj.freefall_idx
        t, y = rt.traj.t_s, np.asarray(rt.traj.y_px, float)
        k = np.flatnonzero(stand)
        k = k[np.linspace(0, k.size - 1, 40).astype(int)]
        jumps.append(
            JumpInput(
                subject=subject,
                trial=name,
                jump=1,
                t_stand_s=t[k],
                y_stand_px=y[k],
                t_flight_s=t[idx],
                y_flight_px=y[idx],
                t_apex_s=cj.t_apex_s,
                standing_row_px=row,
                height_m=cj.height_m,
                k_m_per_px=cj.k_m_per_px,
                rmse_px=cj.rmse_px,
            )
        )
        cam = rt.camera
        trials.append(
            TrialInfo(
                subject=subject,
                trial=name,
                g=G,
                image_w_px=cam.image_w_px,
                image_h_px=cam.image_h_px,
                focal_px=cam.focal_px,
            )
        )
    # the body block (its take-off prior the model's default, the point's own take-off
    # height its prior), no curvature and no apex term: those are applied to the draws
    # (see the module docstring)
    spec = with_body(load_model_spec("hierarchical"), body)
    res = run_map(
        BayesModel(spec),
        build_study_data(jumps, trials, max_flight_frames=60),
        key=jax.random.key(seed),
        config=InferenceConfig(laplace_draws=laplace_draws),
    )
    h = res.draws("height_m")
    jt = np.asarray(res.data.jump_trial)
    h_to = res.draws("body_takeoff_m")[:, jt]  # the point's take-off height, its prior's
    return h, h_to


def with_body_term(h, prior, rng):
    """Draws of the heights with the body term: ``h (1 - eps) + a``, eps and the apex term
    a from ``prior``.

    One person: eps = mean + person_sd z_p + jump_sd z_j, z_p shared by all the jumps;
    a likewise.
    """
    n, J = h.shape

    def level(mean, person_sd, jump_sd):
        z_p, z_j = rng.standard_normal((n, 1)), rng.standard_normal((n, J))
        return mean + person_sd * z_p + jump_sd * z_j

    eps = level(prior.curvature_mean, prior.curvature_subject_sd, prior.curvature_jump_sd)
    a = level(prior.apex_mean_m, prior.apex_subject_sd_m, prior.apex_jump_sd_m)
    return h * (1.0 - eps) + a


def agreement(rows, est, lo, hi, ref):
    """``est`` against ``ref`` over ``rows`` (cm), with ``[lo, hi]``'s coverage of ``ref``."""

    def col(key):
        return None if key is None else [r[key] for r in rows]

    return differences(col(est), col(ref), col(lo), col(hi), scale=100, unit="cm")


def _cells(a, cov=True) -> list[str]:
    """Bias, SD, LoA (and coverage, median width) of an :func:`agreement`, or dashes."""
    if not a.get("n"):
        return ["-"] * (5 if cov else 3)
    lo, hi = a["loa_cm"]
    out = [f"{a['bias_cm']:+.2f}", f"{a['sd_cm']:.2f}", f"{lo:+.2f} .. {hi:+.2f}"]
    if cov:
        pc = 100 * a["coverage"]
        out += [f"{a['covered']}/{a['n']} ({pc:.0f} %)", f"{a['width_cm']:.2f}"]
    return out


def report(tables) -> str:
    """The three agreement tables (Markdown) of the per-point, per-person ``tables``."""
    cols = "point | person | body term | bias | SD | 95 % LoA | covered | median width"

    def rows(key):
        return [[t["point"], t["subject"], t["body"], *_cells(t[key])] for t in tables]

    classic = [
        [
            t["point"],
            t["subject"],
            *_cells(t["classic"], False),
            *_cells(t["classic_flight"], False),
        ]
        for t in tables
        if t["body"] == "none"
    ]
    return "\n".join(
        [
            "",
            "Height (the point's rise from standing to apex) vs the mocap reference, cm:",
            markdown_table(cols, rows("height")),
            "",
            "Take-off-to-apex height (height_takeoff_m) vs the force plates' g T^2/8, cm:",
            markdown_table(cols, rows("takeoff")),
            "",
            "Classic (paper 000) vs mocap, and its flight-time height vs the plates, cm:",
            markdown_table(
                "point | person | classic bias | SD | LoA | flight-time bias | SD | LoA", classic
            ),
        ]
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--seed", type=int, default=24)
    ap.add_argument("--bodies", nargs="+", choices=BODIES, default=list(BODIES))
    ap.add_argument("--points", nargs="+", choices=list(POINTS), default=list(POINTS))
    ap.add_argument(
        "--reuse-fits",
        action="store_true",
        help="read the fits' draws from OUT/draws_*.npz of a run with the same seed",
    )
    args = ap.parse_args(argv)
    data = data_dir()
    if not (data / "opencap-dj").is_dir():
        print(f"real data not found at {data}", file=sys.stderr)
        return 1
    t0 = time.time()
    bodies = args.bodies
    draws = 1000
    args.out.mkdir(parents=True, exist_ok=True)
    files = priors(args.out)
    rng = np.random.default_rng(args.seed)
    rows = []
    for point, real_point in ((p, POINTS[p]) for p in args.points):
        per_subject = motions(data, real_point)
        for subject, ms in per_subject.items():
            # one fit per person and body setting: every set-up's clips are trials of
            # that person (its own camera per clip), so the person's body term is shared
            inputs, base = [], []
            for view, dist, noise_px in SETUPS[subject]:
                for name, m in ms:
                    rt, j, cj, stand, row = film(m, view, dist, noise_px, rng)
                    inputs.append((f"{name}@{view}{dist:g}m{noise_px:g}px", rt, cj, stand, row))
                    base.append(
                        {
                            "subject": subject,
                            "point": point,
                            "trial": name,
                            "view": view,
                            "distance_m": dist,
                            "noise_px": noise_px,
                            "mocap_m": j.rise_m,
                            "plate_flight_m": j.flight_time_height_m,
                            "classic_m": cj.height_m,
                            "classic_flight_m": cj.height_flight_time_m,
                        }
                    )
            # the point's take-off height prior learned on the other person only (held out)
            cache = args.out / f"draws_{point}_{subject}.npz"
            if args.reuse_fits and cache.is_file():
                with np.load(cache) as z:
                    h, h_to = z["h"], z["h_to"]
            else:
                h, h_to = fit(inputs, files[(point, "fit", subject)], subject, draws, args.seed)
                np.savez(cache, h=h, h_to=h_to)
            print(f"  {point} {subject}: fitted, {time.time() - t0:.0f} s", flush=True)
            brng = np.random.default_rng([args.seed, len(rows)])
            for body in bodies:
                if body == "none":
                    hb = h
                else:
                    hb = with_body_term(h, load_body_prior(files[(point, body, subject)]), brng)
                # the CoM's rise after take-off, h - h_to of the fit calibrated with g, is
                # the same with the body term: (h (1-eps) - h_to (1-eps)) / (1-eps)
                ht = h - h_to
                for i, b in enumerate(base):
                    q = np.percentile(hb[:, i], [2.5, 97.5])
                    qt = np.percentile(ht[:, i], [2.5, 97.5])
                    rows.append(
                        {
                            **b,
                            "body": body,
                            "height_mean_m": float(np.mean(hb[:, i])),
                            "height_lo_m": float(q[0]),
                            "height_hi_m": float(q[1]),
                            "height_takeoff_mean_m": float(np.mean(ht[:, i])),
                            "height_takeoff_lo_m": float(qt[0]),
                            "height_takeoff_hi_m": float(qt[1]),
                        }
                    )
    with open(args.out / "heldout.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tables = []
    for point in args.points:
        for subject in [*SUBJECTS, "all"]:
            for body in bodies:
                sel = [
                    r
                    for r in rows
                    if r["point"] == point
                    and r["body"] == body
                    and (subject == "all" or r["subject"] == subject)
                ]
                tables.append(
                    {
                        "point": point,
                        "subject": subject,
                        "body": body,
                        "height": agreement(
                            sel, "height_mean_m", "height_lo_m", "height_hi_m", "mocap_m"
                        ),
                        "takeoff": agreement(
                            sel,
                            "height_takeoff_mean_m",
                            "height_takeoff_lo_m",
                            "height_takeoff_hi_m",
                            "plate_flight_m",
                        ),
                        "classic": agreement(sel, "classic_m", None, None, "mocap_m"),
                        "classic_flight": agreement(
                            sel, "classic_flight_m", None, None, "plate_flight_m"
                        ),
                    }
                )
    summary = {"tables": tables, "setups": SETUPS, "runtime_s": time.time() - t0}
    (args.out / "heldout.json").write_text(json.dumps(summary, indent=2, default=float))

    print(report(tables))
    print(f"runtime {summary['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
