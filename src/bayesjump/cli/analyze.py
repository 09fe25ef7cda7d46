"""``bayesjump analyze``: jump heights from a trajectory (or a video) by paper 000's method."""

from __future__ import annotations

import argparse
import math
import sys

from bayesjump.classic import analyze_trajectory
from bayesjump.cli._common import (
    add_classic_options,
    add_gravity_options,
    classic_config_from_args,
    gravity_from_args,
    print_table,
)
from bayesjump.errors import SegmentationError, TrackingError
from bayesjump.jumptable import write_jump_table
from bayesjump.trajectory import Trajectory, read_trajectory

HELP = "measure every jump in a trajectory CSV or a video (paper 000's method)"

DESCRIPTION = """\
Detect each jump in a tracked trajectory, fit its free-fall parabola and turn pixels
into metres with known gravity (Webering et al., paper 000). Prints a table and writes
the jump table CSV: one row per jump with the height from the parabola (height_m), the
calibration k (m/px), the fit RMSE, and the flight-time height that phone apps report.
A jump that cannot be measured is kept with the reason in the `flag` column.
"""

TABLE = (
    ("jump", "jump", "d"),
    ("t_apex_s", "apex [s]", ".3f"),
    ("height_m", "height [cm]", ".2f", 100.0),
    ("height_flight_time_m", "flight-time [cm]", ".2f", 100.0),
    ("k_m_per_px", "k [mm/px]", ".4f", 1000.0),
    ("rmse_px", "RMSE [px]", ".2f"),
    ("n_points", "frames", "d"),
    ("flag", "flag", ""),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT", help="trajectory CSV (t_s, x_px, y_px) or a video")
    p.add_argument("-o", "--output", metavar="JUMPS.csv", help="write the jump table here (CSV)")
    p.add_argument(
        "--no-checks",
        action="store_true",
        help="leave the outlier-check columns of --output empty (skips the posterior "
        "predictive check of every jump: faster on long recordings)",
    )
    add_gravity_options(p)
    add_classic_options(p)
    from bayesjump.cli.track import add_track_options  # video input: track, then analyse

    add_track_options(p, analyze=True)
    from bayesjump.cli.fit import add_bayes_analyze_options  # --method bayes (issue 5)

    add_bayes_analyze_options(p)
    p.set_defaults(handler=run)


def load_input(path: str, args: argparse.Namespace) -> Trajectory:
    """A trajectory from a CSV, or tracked from a video."""
    from bayesjump._io import looks_like_video

    if looks_like_video(path):
        from bayesjump.cli.track import track_from_args  # video support lives in `track`

        # a fault part-way keeps the frames before it (header: decode_fault)
        return track_from_args(path, args, keep_partial=True)
    traj = read_trajectory(path)
    if getattr(args, "stabilise", False):  # a tracked CSV carries the camera's motion
        from bayesjump.track.camera import stabilise

        traj = stabilise(traj)
    return traj


def run(args: argparse.Namespace) -> int:
    cfg = classic_config_from_args(args)
    gravity_from_args(args)  # bad gravity options fail before any tracking
    traj = load_input(args.input, args)
    g, g_source = gravity_from_args(args, traj.meta)
    if getattr(args, "method", "classic") == "bayes":
        from bayesjump.cli.fit import analyze_bayes

        return analyze_bayes(args, traj, g)
    from bayesjump._io import looks_like_video

    fault = traj.meta.get("decode_fault") if looks_like_video(args.input) else None
    try:
        results = analyze_trajectory(traj, g=g, config=cfg)
    except SegmentationError:
        if fault:  # the video stopped before any jump was complete
            raise TrackingError(f"{fault}; no complete jump before it") from None
        raise
    print(f"{traj.name}: {len(results)} jump(s), g = {g:.5f} m/s² ({g_source})")
    print_table([r.row() for r in results], TABLE)
    n_bad = sum(not r.ok for r in results)
    if n_bad:
        print(f"{n_bad} jump(s) flagged: see the flag column", file=sys.stderr)
    if args.output:
        from bayesjump.checks import CHECK_COLUMNS, check_rows  # outlier score (issue 6)

        if args.no_checks:
            rows = [r.row() | dict.fromkeys(CHECK_COLUMNS, math.nan) for r in results]
            for row in rows:
                row["outlier_flag"] = "not checked (--no-checks)"
        else:
            rows = check_rows(traj, results)
        write_jump_table(rows, args.output)
        print(f"wrote {args.output}")
    if getattr(args, "overlay", None):
        from bayesjump.cli.track import write_overlay_from_args

        write_overlay_from_args(args.input, traj, args.overlay, args, results=results)
    if fault:  # the results so far are out; the fault ends the command (exit 2)
        n_ok = sum(r.ok for r in results)
        where = f" in {args.output}" if args.output else ""
        raise TrackingError(f"{fault}; the {n_ok} jump(s) measured before it are kept{where}")
    return 0
