"""``bayesjump track``: follow an ArUco marker, the face or the pelvis through a video."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

HELP = "track a marker, the face or the pelvis in a video and write the trajectory CSV"

DESCRIPTION = """\
Follow a printed ArUco marker (on the lower back or a belt, near the body's centre of
mass), the face, or the pelvis (mean of the hips of MediaPipe's pose model; needs the
optional pose extra) through a video, frame by frame, and write its image position per
frame as a trajectory CSV (t_s, x_px, y_px, size_px, valid) that `bayesjump analyze`
reads. Timestamps come from the video file itself, so variable-frame-rate phone videos
are handled. Frames where the marker or face is not found are kept as gaps (valid = 0).
"""

EPILOG = """\
examples:
  bayesjump track clip.mp4 -o trial.csv
  bayesjump track clip.mp4 --dictionary 5x5_100 --marker-id 7 -o trial.csv
  bayesjump track clip.mp4 --tracker face -o face.csv --overlay annotated.mp4
  bayesjump track clip.mp4 --tracker pose -o pose.csv --overlay annotated.mp4
"""


def add_track_options(
    p: argparse.ArgumentParser, *, analyze: bool = False, overlay: bool = True
) -> None:
    """Tracker options shared by `track`, `analyze VIDEO` and `fit VIDEO` (no overlay)."""
    t = p.add_argument_group("tracking (for video input)")
    if analyze:
        t.add_argument(
            "--save-trajectory",
            metavar="TRAJECTORY.csv",
            help="also write the tracked trajectory here (kept even if tracking fails part-way)",
        )
    t.add_argument(
        "--tracker",
        choices=("aruco", "face", "pose"),
        default="aruco",
        help="what to follow: an ArUco marker (default, more accurate), the face, or the "
        "pelvis of a pose model (MediaPipe, offline; optional extra: ./dev setup --pose)",
    )
    t.add_argument(
        "--dictionary",
        default="DICT_4X4_50",
        metavar="D",
        help="ArUco dictionary the marker was printed from (default DICT_4X4_50)",
    )
    t.add_argument(
        "--marker-id",
        type=int,
        metavar="N",
        help="follow the marker with this id (default: the first marker seen)",
    )
    t.add_argument(
        "--face-model",
        metavar="PATH",
        help="OpenCV DNN face detector file (YuNet .onnx, or res10 .caffemodel) instead of "
        "the built-in Haar detector",
    )
    if overlay:
        t.add_argument(
            "--overlay",
            metavar="ANNOTATED.mp4",
            help="also write a half-size copy of the video showing the tracked point and, for "
            "each jump, the standing level, the fitted free-fall parabola and the height",
        )
    t.add_argument(
        "--stabilise",
        action="store_true",
        help="subtract the camera's own motion (measured on the background) from the "
        "tracked point: for a handheld phone; a tripod is better",
    )
    t.add_argument("--no-progress", action="store_true", help="do not show a progress bar")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "track",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("video", metavar="VIDEO", help="the video (MP4/MOV, H.264 or HEVC)")
    p.add_argument(
        "-o",
        "--output",
        metavar="TRAJECTORY.csv",
        help="where to write the trajectory (default: VIDEO name with .csv)",
    )
    add_track_options(p)
    p.set_defaults(handler=run)


def _default_csv(video: str) -> Path:
    v = Path(video)
    return v.with_suffix(".csv") if v.suffix else v.with_name(v.name + ".csv")


def track_from_args(
    path: str,
    args: argparse.Namespace,
    *,
    partial_to: str | Path | None = None,
    keep_partial: bool = False,
):
    """Track ``path`` with the options in ``args``; report what decoding left out.

    Prints one line each on stderr for: fewer frames decoded than announced (an edit
    list), damaged frames skipped, and tracking gaps. When tracking fails part-way,
    whatever was tracked is written to ``partial_to`` (if given); with
    ``keep_partial`` it is returned (its header's ``decode_fault`` says why; the
    caller reports it and exits 2 after writing its results), else the error
    propagates.
    """
    from bayesjump.errors import TrackingError
    from bayesjump.track import track_video
    from bayesjump.trajectory import write_trajectory

    if partial_to is None:
        partial_to = getattr(args, "save_trajectory", None)
    try:
        traj = track_video(
            path,
            getattr(args, "tracker", "aruco"),
            dictionary=getattr(args, "dictionary", "DICT_4X4_50"),
            marker_id=getattr(args, "marker_id", None),
            face_model=getattr(args, "face_model", None),
            progress=not getattr(args, "no_progress", False),
        )
    except TrackingError as exc:
        partial = getattr(exc, "partial", None)
        if partial is None or partial.n_valid == 0:
            raise
        traj = partial
        traj.meta.setdefault("decode_fault", str(exc))
    if getattr(args, "stabilise", False):
        from bayesjump.track.camera import stabilise

        traj = stabilise(traj)
    fault = traj.meta.get("decode_fault")
    if fault:
        if partial_to is not None:
            write_trajectory(traj, partial_to)
        if not keep_partial:
            if partial_to is not None:
                fault += f"; the {traj.n_frames} frames before it are in {partial_to}"
            raise TrackingError(fault)
    _report_decoding(path, traj)
    if traj.n_frames > traj.n_valid:
        print(f"{path}: {missing_message(traj)}", file=sys.stderr)
    if getattr(args, "save_trajectory", None) and not fault:
        write_trajectory(traj, args.save_trajectory)
        print(f"wrote {args.save_trajectory}")
    return traj


def _report_decoding(path: str, traj) -> None:
    """One line each: frames decoded of announced (edit list), damaged frames skipped."""
    meta = traj.meta
    if "n_frames_announced" in meta:
        why = " (edit list)" if meta.get("edit_list") == "yes" else ""
        if "decode_fault" in meta:
            why = ""
        print(
            f"{path}: {traj.n_frames} of {meta['n_frames_announced']} announced frames "
            f"decoded{why}",
            file=sys.stderr,
        )
    if meta.get("damaged_s"):
        spans = ", ".join(
            "{} to {} s".format(*(f"{float(v):.3f}" for v in part.split("-", 1)))
            for part in meta["damaged_s"].split()
        )
        print(
            f"{path}: {meta.get('n_frames_damaged', 'some')} damaged frame(s) could not be "
            f"decoded ({spans}); the jumps there are flagged",
            file=sys.stderr,
        )


def decode_fault_error(traj, kept: str):
    """The error that ends a command whose video stopped decoding part-way (exit 2)."""
    from bayesjump.errors import TrackingError

    return TrackingError(f"{traj.meta['decode_fault']}; {kept}")


def missing_message(traj) -> str:
    """Where the frames without a tracked point are: at the start, the end, in gaps.

    Frames before the first and after the last detection are no gap in the recording's
    middle, so they are counted apart (a clip whose subject walks in and out).
    """
    import numpy as np

    n, n_valid = traj.n_frames, traj.n_valid
    n_missing = n - n_valid
    idx = np.flatnonzero(traj.valid)
    lead = int(idx[0]) if idx.size else n
    trail = int(n - 1 - idx[-1]) if idx.size else 0
    inner = n_missing - lead - trail
    n_gaps = int(np.count_nonzero(np.diff(traj.valid[lead : n - trail].astype(int)) == -1))
    if lead == trail == 0:
        where = f"{n_missing} frames missing in {n_gaps} gap(s)"
    else:
        parts = []
        if lead:
            parts.append(f"{lead} before the first detection")
        if trail:
            parts.append(f"{trail} after the last")
        if inner:
            parts.append(f"{inner} in {n_gaps} gap(s) in between")
        where = f"{n_missing} frames missing: " + ", ".join(parts)
    rejected = int(traj.meta.get("face_rejected", "0") or 0)
    gate = (
        f"; {rejected} face detection(s) rejected (too far or too different in size from "
        "the face's track to be the face)"
        if rejected
        else ""
    )
    gate += _pose_note(traj.meta)
    return f"found in {n_valid} of {n} frames; {where} (kept as valid = 0){gate}"


def _pose_note(meta: dict[str, str]) -> str:
    """Why the pose tracker left frames invalid (its header counts), "" for other trackers."""
    if meta.get("tracker") != "pose":
        return ""
    n = {k: int(meta.get(f"pose_{k}", "0") or 0) for k in ("low_visibility", "outside", "rejected")}
    parts = []
    if n["low_visibility"]:
        parts.append(f"hips hardly visible in {n['low_visibility']}")
    if n["outside"]:
        parts.append(f"pelvis outside the frame in {n['outside']}")
    if n["rejected"]:
        parts.append(
            f"{n['rejected']} pose(s) rejected (too far from the tracked pelvis to be the "
            "same person: another person in view?)"
        )
    return "; " + ", ".join(parts) if parts else ""


def write_overlay_from_args(video, traj, path, args, results=None) -> None:
    """Write the annotated video; analyses the trajectory (default g) when not given."""
    from bayesjump.errors import SegmentationError
    from bayesjump.track import overlay_jumps, write_overlay

    if results is None:
        from bayesjump.classic import analyze_trajectory
        from bayesjump.gravity import resolve_gravity

        try:
            results = analyze_trajectory(traj, g=resolve_gravity(None, None, None))
        except SegmentationError:
            results = []  # nothing to draw but the tracked point
    write_overlay(video, traj, path, jumps=overlay_jumps(results), progress=not args.no_progress)
    print(f"wrote {path}")


def run(args: argparse.Namespace) -> int:
    from bayesjump.trajectory import write_trajectory

    out = Path(args.output) if args.output else _default_csv(args.video)
    traj = track_from_args(args.video, args, partial_to=out, keep_partial=True)
    if traj.meta.get("decode_fault"):  # the frames before the fault are written
        if args.overlay:
            write_overlay_from_args(args.video, traj, args.overlay, args)
        raise decode_fault_error(traj, f"the {traj.n_frames} frames before it are in {out}")
    write_trajectory(traj, out)
    fps = traj.fps
    print(
        f"{args.video}: {traj.n_frames} frames ({fps:.1f} fps median), tracked in "
        f"{traj.n_valid}; wrote {out}"
        if math.isfinite(fps)
        else f"{args.video}: {traj.n_frames} frame(s); wrote {out}"
    )
    if args.overlay:
        write_overlay_from_args(args.video, traj, args.overlay, args)
    return 0
