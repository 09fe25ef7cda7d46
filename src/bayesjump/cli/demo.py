"""``bayesjump demo``: render a synthetic jump video, track it, analyse it, compare."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

HELP = "render, track and analyse a built-in example video (known jump heights)"

DESCRIPTION = """\
Show the whole pipeline on a video whose truth is known: render a short synthetic
phone video (240 fps, 1080 x 1920 portrait by default, subject 2.5 m away with an 8 cm
ArUco marker at the sacrum and a face), track the marker, find the three jumps, measure
them with paper 000's method and print each estimate next to the true height. Writes
the video, the trajectory, the jump table, an annotated video and a figure to the
output folder. Takes one to two minutes (--size 540x960 is about four times faster).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        default="bayesjump-demo",
        help="folder for the demo's files (default ./bayesjump-demo)",
    )
    p.add_argument(
        "--tracker",
        choices=("aruco", "face", "pose"),
        default="aruco",
        help="follow the marker (default), the face, or the pelvis of the pose model "
        "(optional extra: ./dev setup --pose)",
    )
    p.add_argument(
        "--heights",
        default="0.25,0.32,0.40",
        metavar="H1,H2,...",
        help="true jump heights in metres (default 0.25,0.32,0.40)",
    )
    p.add_argument(
        "--size",
        default="1080x1920",
        metavar="WxH",
        help="video size in pixels, portrait (default 1080x1920; smaller is faster)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed of the rendering")
    p.add_argument("--no-overlay", action="store_true", help="skip the annotated video")
    p.add_argument("--no-progress", action="store_true", help="do not show progress bars")
    p.set_defaults(handler=run)


def _heights(text: str) -> tuple[float, ...]:
    from bayesjump.errors import InputError

    try:
        hs = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(
            f"--heights must be numbers in metres, e.g. 0.25,0.32; got {text!r}"
        ) from None
    if not hs or any(not (0.05 < h < 1.2) for h in hs):
        raise InputError(f"--heights must be between 0.05 and 1.2 m, got {text!r}")
    return hs


def _size(text: str) -> tuple[int, int]:
    from bayesjump.errors import InputError

    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"--size must look like 1080x1920, got {text!r}") from None
    if not (160 <= w <= 4320 and 160 <= h <= 7680) or w % 2 or h % 2:
        raise InputError(f"--size must be even numbers between 160 and 7680 px, got {text!r}")
    return w, h


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from bayesjump.camera import CameraSpec
    from bayesjump.classic import analyze_trajectory
    from bayesjump.cli._common import print_table
    from bayesjump.cli.track import write_overlay_from_args
    from bayesjump.gravity import resolve_gravity
    from bayesjump.jumptable import write_jump_table
    from bayesjump.plots.trajectory import plot_trajectory
    from bayesjump.simulate.render import cmj_motion, render_motion
    from bayesjump.track import track_video
    from bayesjump.trajectory import write_trajectory

    if args.tracker == "pose":  # before the render: the extra may be missing
        from bayesjump.errors import InputError
        from bayesjump.track.pose import INSTALL_HINT, pose_available

        if not pose_available():
            raise InputError(INSTALL_HINT)

    t_start = time.perf_counter()
    heights = _heights(args.heights)
    w, h = _size(args.size)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print(f"bayesjump demo: writing to {out.resolve()}")
    g = resolve_gravity(None, None, None)
    motion = cmj_motion(heights, g=g, lead_s=1.1, pause_s=1.1, tail_s=0.3)
    video = out / "demo.mp4"
    print(
        f"1/4 rendering {motion.t_s.size} frames ({motion.t_s[-1]:.1f} s at 240 fps, "
        f"{w} x {h}, subject at 2.5 m) ..."
    )
    render = render_motion(
        video,
        motion,
        rng=np.random.default_rng(args.seed),
        camera=CameraSpec.from_vfov(63.0, w, h),
        heights_m=heights,
        progress=not args.no_progress,
    )
    print(f"    rendered in {time.perf_counter() - t_start:.1f} s")
    t_track = time.perf_counter()
    what = {"aruco": "ArUco marker", "face": "face", "pose": "pelvis (pose model)"}
    print(f"2/4 tracking the {what[args.tracker]} ...")
    traj = track_video(video, args.tracker, progress=not args.no_progress)
    traj_path = write_trajectory(traj, out / "trajectory.csv")
    truth = render.truth_trajectory
    if args.tracker == "aruco":
        err = np.hypot(traj.x_px - truth.x_px, traj.y_px - truth.y_px)[traj.valid]
        print(
            f"    found in {traj.n_valid}/{traj.n_frames} frames; centre error vs the true "
            f"projected marker: {math.sqrt(float(np.mean(err**2))):.3f} px RMS"
        )
    elif args.tracker == "pose":
        d = (traj.y_px - truth.extra["pelvis_y_px"])[traj.valid]
        print(
            f"    pelvis found in {traj.n_valid}/{traj.n_frames} frames; row error vs the "
            f"figure's hip joints: {float(np.median(d)):+.1f} px median, "
            f"{float(np.std(d)):.1f} px SD"
        )
    else:
        print(f"    face found in {traj.n_valid}/{traj.n_frames} frames")
    print(f"    tracked in {time.perf_counter() - t_track:.1f} s")
    print(f"3/4 analysing (paper 000's method, g = {g:.5f} m/s²) ...")
    results = analyze_trajectory(traj, g=g)
    rows = []
    for r in results:
        true_h = heights[r.jump - 1] if r.jump - 1 < len(heights) else math.nan
        rows.append(
            {
                "jump": r.jump,
                "true": 100 * true_h,
                "est": 100 * r.height_m,
                "err": 10 * (r.height_m - true_h) * 100,
                "rmse": r.rmse_px,
                "flag": r.flag,
            }
        )
    print_table(
        rows,
        (
            ("jump", "jump", "d"),
            ("true", "true [cm]", ".2f"),
            ("est", "measured [cm]", ".2f"),
            ("err", "error [mm]", "+.2f"),
            ("rmse", "fit RMSE [px]", ".2f"),
            ("flag", "flag", ""),
        ),
    )
    if len(results) != len(heights):
        print(f"    note: {len(results)} jump(s) detected, {len(heights)} rendered")
    table = []
    for r in results:
        row = r.row()
        row["height_true_m"] = heights[r.jump - 1] if r.jump - 1 < len(heights) else math.nan
        table.append(row)
    jumps_path = write_jump_table(table, out / "jumps.csv")
    fig_path = out / "trajectory.png"
    plot_trajectory(traj, results, truth_heights_m=heights, path=fig_path, title="bayesjump demo")
    print("4/4 writing the annotated video ..." if not args.no_overlay else "4/4 done")
    written = [video, render.truth, traj_path, jumps_path, fig_path]
    if not args.no_overlay:
        overlay = out / "overlay.mp4"
        write_overlay_from_args(video, traj, overlay, args, results=results)
        written.append(overlay)
    print("files:")
    for p in written:
        print(f"  {p}")
    print(f"demo finished in {time.perf_counter() - t_start:.0f} s")
    return 0
