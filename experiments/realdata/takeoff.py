"""Take-off-to-apex height against force plates (issue 24, item 6): see README.md.

The jump table's ``height_takeoff_mean_m`` (with ``height_takeoff_lo_m`` /
``height_takeoff_hi_m``) is the rise from take-off to the apex, what force plates
(impulse-momentum, ``v^2 / 2g``) and flight-time apps (``g T^2 / 8``) report; the
classic ``height_flight_time_m`` is the flight-time height of the video itself (the
free-fall threshold's crossings). This script checks both against the plates on the
force-only recordings of ``../shared/data``, whose centre of mass (CoM) is the force
integrated twice (:func:`bayesjump.simulate.real.force_motion`): gidiel-fz's
countermovement, squat and drop jump and acl-sj-force BFR010's three squat jumps. The
CoM is filmed by a virtual phone (front view, 1.5 / 2.5 / 3.5 m, 240 fps, 1 px fractal
tracking noise) and the clips go through the user's path: ``prepare_study`` (classic
segmentation), one MAP + Laplace fit of the ``hierarchical`` model, ``jump_rows``.

BFR013 is left out: its integrated CoM does not close (``v^2 / 2g`` 2.5-6.7 cm against
``g T^2 / 8`` 19 cm; its standing level drifts 5 cm between the jumps), so it has no
reference to check against.

Usage: ``python experiments/realdata/takeoff.py [--out DIR] [--body none hip_centre]``.
Writes ``takeoff.csv`` and prints the table (Markdown).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from bayesjump.agreement import differences, markdown_table

HERE = Path(__file__).resolve().parent
G = 9.81
MOTIONS = {  # name -> (file under ../shared/data, force_motion keywords)
    "gidiel CMJ": ("gidiel-fz/Single-CMJ-Fz.txt", {"fs_hz": 1000.0}),
    "gidiel SJ": ("gidiel-fz/Single-SJ-Fz.txt", {"fs_hz": 1000.0}),
    "gidiel DJ": ("gidiel-fz/Single-DJ-Fz.txt", {"fs_hz": 1000.0}),
    "acl BFR010": ("acl-sj-force/BFR010_squat_jump.csv", {"kind": "sj"}),
}
DISTANCES_M = (1.5, 2.5, 3.5)


def data_dir() -> Path:
    from bayesjump.simulate.real import real_data_dir

    d = HERE.parents[2] / "shared" / "data"
    return d if d.is_dir() else (real_data_dir() or d)


def clips(data: Path, seed: int):
    """``(subject, trial, RealTrial)`` per motion and distance."""
    from bayesjump.simulate.real import force_motion, project_motion

    rng = np.random.default_rng(seed)
    out = []
    for name, (rel, kw) in MOTIONS.items():
        m = force_motion(data / rel, **kw)
        for d in DISTANCES_M:
            rt = project_motion(
                m,
                fps=240.0,
                distance_m=d,
                view="front",
                noise_px=1.0,
                quiet_before_s=0.5,
                after_landing_s=1.5,
                rng=rng,
            )
            out.append((name, f"{d:g}m", rt))
    return out


def measure(data: Path, body: str, seed: int) -> list[dict]:
    """Fit the clips with the body setting ``body``; one row per reference jump."""
    import jax

    from bayesjump.bayes.infer import InferenceConfig
    from bayesjump.bayes.spec import load_model_spec, with_body
    from bayesjump.bayes.study import fit_study, jump_rows, prepare_study

    cs = clips(data, seed)
    prepared = prepare_study([(s, t, rt.traj, G) for s, t, rt in cs])
    spec = with_body(load_model_spec("hierarchical"), body)
    res = fit_study(
        prepared,
        spec,
        method="map",
        key=jax.random.key(seed),
        config=InferenceConfig(laplace_draws=1000),
    )
    table = jump_rows(prepared, res)
    rows = []
    for s, t, rt in cs:
        mine = [r for r in table if r["subject"] == s and r["trial"] == t]
        for j in rt.jumps:
            near = [r for r in mine if abs(float(r["t_apex_s"]) - j.t_apex_s) < 0.15]
            r = near[0] if near else {}
            get = lambda k, r=r: float(r.get(k, math.nan))  # noqa: E731
            rows.append(
                {
                    "motion": s,
                    "distance": t,
                    "body": body,
                    "plate_impulse_m": j.takeoff_height_m,
                    "plate_flight_m": j.flight_time_height_m,
                    # the CoM's rise above the standing level the fit used (the
                    # integrated CoM's levels before and after differ by up to 3 cm)
                    "rise_m": {"before": j.rise_before_m, "after": j.rise_after_m}.get(
                        str(r.get("standing_window", "")), math.nan
                    ),
                    "height_takeoff_mean_m": get("height_takeoff_mean_m"),
                    "height_takeoff_lo_m": get("height_takeoff_lo_m"),
                    "height_takeoff_hi_m": get("height_takeoff_hi_m"),
                    "height_flight_time_m": get("height_flight_time_m"),
                    "height_mean_m": get("height_mean_m"),
                    "height_lo_m": get("height_lo_m"),
                    "height_hi_m": get("height_hi_m"),
                    "flag": str(r.get("flag", "no jump found near the apex")),
                }
            )
    return rows


def agreement(rows, est, ref, lo=None, hi=None) -> dict:
    """``est`` against ``ref`` over ``rows`` (cm), with ``[lo, hi]``'s coverage of ``ref``."""

    def col(key):
        return None if key is None else [r[key] for r in rows]

    return differences(col(est), col(ref), col(lo), col(hi), scale=100, unit="cm")


def table(rows) -> str:
    pairs = [
        ("height_takeoff_mean_m", "plate_impulse_m", "height_takeoff_lo_m", "height_takeoff_hi_m"),
        ("height_takeoff_mean_m", "plate_flight_m", "height_takeoff_lo_m", "height_takeoff_hi_m"),
        ("height_flight_time_m", "plate_impulse_m", None, None),
        ("height_flight_time_m", "plate_flight_m", None, None),
        ("height_mean_m", "rise_m", "height_lo_m", "height_hi_m"),
    ]
    names = {
        "plate_impulse_m": "plate v²/2g",
        "plate_flight_m": "plate g T²/8",
        "rise_m": "CoM standing to apex",
    }
    out = []
    for body in dict.fromkeys(r["body"] for r in rows):
        sel = [r for r in rows if r["body"] == body]
        for est, ref, lo, hi in pairs:
            a = agreement(sel, est, ref, lo, hi)
            if a["n"] < 2:
                continue
            out.append(
                [
                    body,
                    f"`{est}`",
                    names[ref],
                    a["n"],
                    f"{a['bias_cm']:+.2f}",
                    f"{a['sd_cm']:.2f}",
                    f"{a['loa_cm'][0]:+.2f} .. {a['loa_cm'][1]:+.2f}",
                    f"{a['covered']}/{a['n']}" if lo else "-",
                    f"{a['width_cm']:.2f}" if lo else "-",
                ]
            )
    header = (
        "body term | estimate | reference | n | bias cm | SD cm | 95 % LoA cm | covered "
        "| median width cm"
    )
    return markdown_table(header, out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--seed", type=int, default=6)
    ap.add_argument("--body", nargs="+", default=["none"])
    args = ap.parse_args(argv)
    data = data_dir()
    if not (data / "gidiel-fz").is_dir():
        print(f"real data not found at {data}", file=sys.stderr)
        return 1
    t0 = time.time()
    rows = [r for b in args.body for r in measure(data, b, args.seed)]
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "takeoff.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(table(rows))
    print(f"runtime {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
