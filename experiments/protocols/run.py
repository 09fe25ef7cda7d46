"""Real-protocol corpus: real lab motion filmed by virtual phones, measured with the defaults.

Cases (issue 23's evidence): drop jumps of the real opencap sacrum and hip joint centres
(Subject4; the trials end at the landing, so each is extended by a 0.8 s return to
rest and 0.6 s of the static trial's real sway), and the force-plate centres of mass of
a countermovement, a squat and a drop jump (gidiel-fz) and three squat jumps
(acl-sj-force). Cameras at 1.5-3.5 m, 0.8-1.2 m high, pitched up to 3°, front and side
views, 60-240 fps, 1 px fractal tracking noise; forward travel of 5-15 cm during the
flight; quiet phases of 0.3-0.5 s before the jump, or still only after landing; clips
that end 0.5 s after the landing.

Expected: the tracked point's own rise from the standing level the clip holds (before
the jump when the clip has one, else after the landing) to its apex, from the motion
capture (sacrum, hips) or the force integrated twice (centre of mass). Measured: the
classic height of ``bayesjump.classic.analyze_trajectory`` with its defaults.

Usage: ``python experiments/protocols/run.py [--out DIR] [--protocol paper000]``; prints
the table (Markdown) and writes ``corpus.csv``.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bayesjump.agreement import markdown_table

HERE = Path(__file__).resolve().parent

DJ_TRIALS = ("DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3")


class Case(NamedTuple):
    """One clip: which motion, which camera, which protocol."""

    name: str
    motion: str  # key of bayesjump.simulate.real.corpus_motions
    fps: float
    distance_m: float
    view: str
    camera_height_m: float
    pitch_deg: float
    travel_m: float
    quiet_before_s: float | None  # None: the motion's whole start
    after_landing_s: float | None  # None: to the motion's end
    standing: str  # the standing the clip holds: "before" or "after"
    seed: int


def cases() -> list[Case]:
    """The corpus: a fixed, deterministic list (no draws)."""
    out = []
    dists = (1.5, 2.0, 2.5, 3.0, 3.5, 2.5)
    travel = (0.05, -0.10, 0.15, -0.05, 0.10, -0.15)
    fps = (240.0, 120.0, 60.0, 240.0, 120.0, 240.0)
    for i, trial in enumerate(DJ_TRIALS):
        for view in ("front", "side"):
            k = i if view == "front" else (i + 3) % 6
            out.append(
                Case(
                    name=f"sacrum {trial} {view} {dists[k]:g} m",
                    motion=f"Subject4/{trial}:sacrum",
                    fps=fps[k],
                    distance_m=dists[k],
                    view=view,
                    camera_height_m=(0.8, 1.0, 1.2)[k % 3],
                    pitch_deg=(0.0, 2.0, -1.0, 3.0, 0.0, 1.0)[k],
                    travel_m=travel[k],
                    quiet_before_s=(0.3, 0.4, 0.5)[k % 3],  # on the box
                    after_landing_s=None,
                    standing="after",
                    seed=100 + 2 * i + (view == "side"),
                )
            )
    for i, trial in enumerate(("DJ1", "DJAsym2")):
        out.append(
            Case(
                name=f"hips {trial} front {dists[i + 2]:g} m",
                motion=f"Subject4/{trial}:hjc",
                fps=240.0,
                distance_m=dists[i + 2],
                view="front",
                camera_height_m=1.0,
                pitch_deg=0.0,
                travel_m=travel[i + 2],
                quiet_before_s=0.3,
                after_landing_s=None,
                standing="after",
                seed=200 + i,
            )
        )
    for i, (q, d, tr) in enumerate(((0.3, 1.5, 0.10), (0.5, 3.5, -0.15))):
        out.append(
            Case(
                name=f"CoM CMJ quiet {q:g} s {d:g} m",
                motion="gidiel-fz/Single-CMJ-Fz:com",
                fps=240.0 if i == 0 else 60.0,
                distance_m=d,
                view="front",
                camera_height_m=1.0,
                pitch_deg=0.0,
                travel_m=tr,
                quiet_before_s=q,
                after_landing_s=0.5,
                standing="before",
                seed=300 + i,
            )
        )
    for i, (d, tr) in enumerate(((2.5, 0.05), (1.5, -0.10))):
        out.append(
            Case(
                name=f"CoM SJ after only {d:g} m",
                motion="gidiel-fz/Single-SJ-Fz:com",
                fps=120.0,
                distance_m=d,
                view="front",
                camera_height_m=1.0,
                pitch_deg=1.0,
                travel_m=tr,
                quiet_before_s=0.4,  # the squat hold: still, but not standing
                after_landing_s=None,
                standing="after",
                seed=400 + i,
            )
        )
        out.append(
            Case(
                name=f"CoM DJ after only {d:g} m",
                motion="gidiel-fz/Single-DJ-Fz:com",
                fps=240.0,
                distance_m=d,
                view="front",
                camera_height_m=1.2,
                pitch_deg=0.0,
                travel_m=-tr,
                quiet_before_s=0.3,  # on the box
                after_landing_s=None,
                standing="after",
                seed=500 + i,
            )
        )
    out.append(
        Case(
            name="CoM SJ x3 (acl) 2.5 m",
            motion="acl-sj-force/BFR010_squat_jump:com",
            fps=120.0,
            distance_m=2.5,
            view="front",
            camera_height_m=1.0,
            pitch_deg=0.0,
            travel_m=0.05,
            quiet_before_s=0.3,
            after_landing_s=None,
            standing="before",
            seed=600,
        )
    )
    return out


def film(case: Case, motions):
    """The case's clip: its real motion through its virtual phone (a ``RealTrial``)."""
    from bayesjump.camera import CameraSpec
    from bayesjump.simulate.real import project_motion

    cam = CameraSpec(camera_height_m=case.camera_height_m, pitch_deg=case.pitch_deg)
    return project_motion(
        motions[case.motion],
        fps=case.fps,
        distance_m=case.distance_m,
        view=case.view,
        camera=cam,
        travel_m=case.travel_m,
        noise_px=1.0,
        quiet_before_s=case.quiet_before_s,
        after_landing_s=case.after_landing_s,
        rng=np.random.default_rng(case.seed),
    )


def run_case(case: Case, motions, protocol: str = "default") -> list[dict]:
    """Film one case and measure it: one row per reference jump in the clip."""
    from bayesjump.classic import ClassicConfig, analyze_trajectory
    from bayesjump.errors import SegmentationError

    trial = film(case, motions)
    try:
        found = analyze_trajectory(trial.traj, g=9.81, config=ClassicConfig.protocol(protocol))
        error = ""
    except SegmentationError as exc:
        found, error = [], str(exc)
    rows = []
    for j in trial.jumps:
        expected = j.rise_before_m if case.standing == "before" else j.rise_after_m
        if not math.isfinite(expected):
            expected = j.rise_after_m if case.standing == "before" else j.rise_before_m
        near = [r for r in found if abs(r.t_peak_s - j.t_apex_s) < 0.15]
        r = near[0] if near else None
        g_app, own = _own_gravity(trial, r, j, protocol)
        rows.append(
            {
                "case": case.name,
                "point": trial.motion.point,
                "expected_m": expected,
                "measured_m": r.height_m if r else math.nan,
                "takeoff_height_m": j.takeoff_height_m,
                "window": r.standing_window if r else "",
                "window_s": r.standing_window_s if r else math.nan,
                "standing_change_m": r.standing_change_m if r else math.nan,
                "g_apparent_m_s2": g_app,
                "measured_own_g_m": own,
                "flag": (r.flag if r else error or "no jump found near the apex"),
                "n_found": len(found),
            }
        )
    return rows


def _own_gravity(trial, r, j, protocol: str) -> tuple[float, float]:
    """The point's apparent gravity over the classic's free-fall frames (from the world
    truth, the motion capture's own heights), and the classic height calibrated with it.

    Tells how much of an error is the point's departure from free fall (a pelvis
    marker's curvature deficit, which no segmentation can see in the pixels) and how
    much is the method's.
    """
    from bayesjump.classic import ClassicConfig, analyze_trajectory

    if r is None or r.freefall_idx is None or len(r.freefall_idx) < 5:
        return math.nan, math.nan
    t = trial.traj.t_s[r.freefall_idx]
    y_m = trial.traj.extra["Y_m"][r.freefall_idx]
    g_app = -2.0 * float(np.polyfit(t - t.mean(), y_m, 2)[0])
    again = analyze_trajectory(trial.traj, g=g_app, config=ClassicConfig.protocol(protocol))
    near = [x for x in again if abs(x.t_peak_s - j.t_apex_s) < 0.15]
    return g_app, (near[0].height_m if near else math.nan)


def run_corpus(data_dir=None, protocol: str = "default") -> list[dict]:
    from bayesjump.simulate.real import corpus_motions

    motions = corpus_motions(data_dir)
    return [row for case in cases() for row in run_case(case, motions, protocol)]


def markdown(rows: list[dict]) -> str:
    out = []
    for r in rows:
        err = (r["measured_m"] - r["expected_m"]) * 100
        own = (r["measured_own_g_m"] - r["expected_m"]) * 100
        exp = f"{r['expected_m'] * 100:.2f}" if math.isfinite(r["expected_m"]) else "n/a"
        out.append(
            [
                r["case"],
                exp,
                f"{r['measured_m'] * 100:.2f}",
                f"{err:+.2f}",
                r["window"],
                f"{r['window_s']:.2f}",
                f"{r['g_apparent_m_s2']:.2f}",
                f"{own:+.2f}",
                r["flag"][:60],
            ]
        )
    header = (
        "case | expected cm | measured cm | error cm | window | window s | point's g m/s² "
        "| error with it cm | flag"
    )
    return markdown_table(header, out)


def summary(rows: list[dict]) -> str:
    got = [r for r in rows if math.isfinite(r["measured_m"])]
    sac = [r for r in rows if r["point"] == "sacrum" and math.isfinite(r["measured_m"])]
    err = np.array([r["measured_m"] - r["expected_m"] for r in sac] or [np.nan])
    out = [
        f"jumps with a height: {len(got)} of {len(rows)} ({100 * len(got) / len(rows):.0f} %)",
        f"sacrum cases within 1.5 cm: {int(np.sum(np.abs(err) <= 0.015))} of {len(sac)}; "
        f"error mean {np.mean(err) * 100:+.2f} cm, max |error| {np.max(np.abs(err)) * 100:.2f} cm",
    ]
    own = np.array([r["measured_own_g_m"] - r["expected_m"] for r in sac] or [np.nan])
    out.append(
        f"sacrum cases with the marker's own apparent g: {int(np.sum(np.abs(own) <= 0.015))} "
        f"of {len(sac)} within 1.5 cm; error mean {np.nanmean(own) * 100:+.2f} cm, "
        f"max |error| {np.nanmax(np.abs(own)) * 100:.2f} cm"
    )
    other = [r for r in got if r["point"] != "sacrum" and math.isfinite(r["expected_m"])]
    if other:
        e2 = np.array([r["measured_m"] - r["expected_m"] for r in other])
        out.append(
            f"hip and centre-of-mass cases: error mean {np.mean(e2) * 100:+.2f} cm, max |error| "
            f"{np.max(np.abs(e2)) * 100:.2f} cm (n {len(other)})"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--protocol", choices=("default", "paper000"), default="default")
    args = ap.parse_args(argv)
    from bayesjump._io import atomic_write
    from bayesjump.errors import InputError

    try:
        rows = run_corpus(protocol=args.protocol)
    except InputError as exc:
        print(exc, file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_write(args.out / "corpus.csv") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(markdown(rows))
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
