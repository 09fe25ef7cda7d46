"""``bayesjump reference``: jump heights from a force-plate or marker file."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

from bayesjump._io import atomic_write
from bayesjump.cli._common import add_gravity_options, gravity_from_args

HELP = "jump heights from a lab file: force plate (flight time, impulse) or a marker"

DESCRIPTION = """\
Reference jump heights from lab recordings, to compare with `bayesjump agree`.

Force plates (text, CSV, European CSV, .xlsx, OpenSim .mot, Vicon Nexus CSV, C3D):
each flight between two contacts gives its flight time, g T^2 / 8, and the take-off
velocity by impulse-momentum with v^2 / 2g. The flight threshold follows the unloaded
plate's noise; body weight comes from the quietest standing (refused when none is
quiet); a plate zeroed with the subject on it needs --mass-kg; drop jumps need the
box contact's speed (--drop-height-m) unless the subject stands still after landing.

Markers (--marker NAME; .trc, .c3d, Vicon Nexus CSV): apex minus standing height of
that marker, as paper 000 measured its motion-capture reference.
"""

EPILOG = """\
examples:
  bayesjump reference jump.mot -o force.csv
  bayesjump reference Fz.txt --fs-hz 1000 --mass-kg 71.5
  bayesjump reference DJ1_grf.mot --body-weight-n 588.9 --drop-height-m 0.31
  bayesjump reference DJ1.trc --marker L.PSIS --standing 1.011
"""

FORCE_COLUMNS = (
    "jump",
    "kind",
    "t_takeoff_s",
    "t_landing_s",
    "flight_time_s",
    "height_flight_time_m",
    "height_impulse_m",
    "v_takeoff_m_per_s",
    "body_weight_n",
    "body_weight_sd_n",
    "threshold_n",
    "impulse_method",
    "flag",
)
MARKER_COLUMNS = ("jump", "t_apex_s", "apex_m", "standing_m", "height_m", "standing_source", "flag")


def _standing(text: str) -> str | float:
    if text in ("before", "after"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'before', 'after' or a height in metres, got {text!r}"
        ) from None


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "reference",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", type=Path, help="force-plate or marker file")
    p.add_argument("-o", "--output", type=Path, help="write one row per jump to this CSV")
    f = p.add_argument_group("force plates")
    f.add_argument("--fs-hz", type=float, metavar="HZ", help="rate of a file without times")
    f.add_argument(
        "--columns", nargs="+", metavar="COL", help="force columns to sum (default: by name)"
    )
    f.add_argument("--kind", choices=("auto", "cmj", "sj", "dj"), default="auto")
    w = f.add_mutually_exclusive_group()
    w.add_argument("--mass-kg", type=float, metavar="KG", help="the subject's mass")
    w.add_argument("--body-weight-n", type=float, metavar="N", help="the subject's weight")
    d = f.add_mutually_exclusive_group()
    d.add_argument("--drop-height-m", type=float, metavar="M", help="drop jumps: the fall height")
    d.add_argument(
        "--v-touchdown",
        type=float,
        metavar="M_S",
        help="drop jumps: the centre of mass's velocity at first contact (negative)",
    )
    f.add_argument(
        "--threshold-n", type=float, metavar="N", help="flight threshold (default: from noise)"
    )
    m = p.add_argument_group("markers")
    m.add_argument("--marker", metavar="NAME", help="read a marker file; use this marker")
    m.add_argument(
        "--standing",
        type=_standing,
        default="before",
        help="marker standing height: before, after or metres (default before)",
    )
    add_gravity_options(p)
    p.set_defaults(handler=run)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def run(args: argparse.Namespace) -> int:
    from bayesjump.reference import analyze_force, marker_jump_heights, read_force, read_markers

    if args.marker:
        data = read_markers(args.file)
        up = {"Y": 1, "Z": 2}[data.meta.get("up_axis", "Y")]
        jumps = marker_jump_heights(
            data.t_s, data.marker(args.marker)[:, up], standing=args.standing
        )
        columns = MARKER_COLUMNS
        rows = [[getattr(j, c) for c in columns] for j in jumps]
        for j in jumps:
            h = "-" if math.isnan(j.height_m) else f"{100 * j.height_m:.1f} cm"
            print(f"jump {j.jump}: apex at {j.t_apex_s:.3f} s, height {h}  {j.flag}".rstrip())
    else:
        rec = read_force(args.file, fs_hz=args.fs_hz, columns=args.columns)
        g, _ = gravity_from_args(args)
        jumps = analyze_force(
            rec,
            g=g,
            kind=args.kind,
            body_weight_n=args.body_weight_n,
            mass_kg=args.mass_kg,
            drop_height_m=args.drop_height_m,
            v_touchdown_m_per_s=args.v_touchdown,
            threshold_n=args.threshold_n,
        )
        for note in jumps[0].meta.get("notes", ()) if jumps else ():
            print(f"note: {note}", file=sys.stderr)
        columns = FORCE_COLUMNS
        rows = [[getattr(j, c) for c in columns] for j in jumps]
        for j in jumps:
            hi = "-" if math.isnan(j.height_impulse_m) else f"{100 * j.height_impulse_m:.1f} cm"
            print(
                f"jump {j.jump} ({j.kind}): flight {j.flight_time_s:.3f} s, "
                f"{100 * j.height_flight_time_m:.1f} cm; impulse {hi}  {j.flag}".rstrip()
            )
    if args.output:
        with atomic_write(args.output, newline="") as fh:
            wr = csv.writer(fh)
            wr.writerow(columns)
            wr.writerows([[_fmt(v) for v in r] for r in rows])
    return 0
