"""Three trackers (ArUco marker, face, pose pelvis) on the same rendered recordings.

Renders ``--clips`` recordings (two counter-movement jumps each, heights drawn from
U(15, 45) cm, camera 2.2-3.0 m away, 720 x 1280 at ``--fps``), tracks each with the
marker, the face and the pose tracker, analyses every trajectory the classic way (default
g) and compares the heights with the rendered truth: bias, SD and 95 % limits of
agreement, ICC(3,1), share of frames tracked, and tracking speed against decoding
alone. For the pose tracker also: the pelvis against the figure's rendered hip joints,
how ``size_px`` (hip-to-shoulder length) follows a change of distance, and how often
the person is found with detection on every frame (``static_image_mode``).

Needs the optional pose extra (``./dev setup --pose``). The rendered figure is a rigid
billboard (no knees bend): its hips move exactly with the centre of mass, so the
heights test the trackers, not the body (see ``experiments/body`` for that).

Usage: ``python experiments/pose/compare.py [--clips 6] [--fps 60] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from bayesjump.agreement import bland_altman, icc, markdown_table
from bayesjump.camera import CameraSpec
from bayesjump.classic import analyze_trajectory
from bayesjump.errors import BayesJumpError
from bayesjump.gravity import resolve_gravity
from bayesjump.simulate.render import cmj_motion, render_motion, render_trial
from bayesjump.track import VideoReader, track_video
from bayesjump.track.pose import load_pose_model, pose_available
from bayesjump.trajectory import write_trajectory

HERE = Path(__file__).resolve().parent
TRACKERS = ("aruco", "face", "pose")
W_PX, H_PX = 720, 1280


def decode_s(video: Path) -> tuple[float, int]:
    """Seconds to decode every frame (as the trackers get them), and the frame count."""
    t0 = time.perf_counter()
    n = 0
    with VideoReader(video) as v:
        for _ in v:
            n += 1
    return time.perf_counter() - t0, n


def match(results, apex_t_s) -> list[float]:
    """The measured height of each true jump (NaN: not found or flagged)."""
    out = []
    for ta in apex_t_s:
        near = [r for r in results if r.ok and abs(r.t_peak_s - ta) < 0.2]
        out.append(near[0].height_m if near else math.nan)
    return out


def run_clips(args, out: Path) -> dict:
    rng = np.random.default_rng(args.seed)
    g = resolve_gravity(None, None, None)
    camera = CameraSpec.from_vfov(63.0, W_PX, H_PX)
    rows = {k: {"est": [], "true": [], "valid": 0, "frames": 0, "track_s": 0.0} for k in TRACKERS}
    decode_total = 0.0
    pelvis = {"dy": [], "dx": []}
    for c in range(args.clips):
        heights = tuple(float(h) for h in rng.uniform(0.15, 0.45, 2))
        d = float(rng.uniform(2.2, 3.0))
        motion = cmj_motion(heights, fps=args.fps, distance_m=d, lead_s=1.2, tail_s=0.5)
        video = out / f"clip{c}.mp4"
        res = render_motion(
            video,
            motion,
            rng=np.random.default_rng(args.seed * 100 + c),
            camera=camera,
            heights_m=heights,
        )
        dt, n = decode_s(video)
        decode_total += dt
        for k in TRACKERS:
            t0 = time.perf_counter()
            try:
                traj = track_video(video, k)
            except BayesJumpError as exc:
                print(f"clip {c} {k}: {exc}", file=sys.stderr)
                traj = None
            rows[k]["track_s"] += time.perf_counter() - t0
            rows[k]["frames"] += n
            rows[k]["true"] += list(heights)
            if traj is None:
                rows[k]["est"] += [math.nan] * len(heights)
                continue
            rows[k]["valid"] += traj.n_valid
            write_trajectory(traj, out / f"clip{c}.{k}.csv")  # for `bayesjump fit`
            try:
                results = analyze_trajectory(traj, g=g)
            except BayesJumpError:
                results = []
            rows[k]["est"] += match(results, motion.apex_t_s)
            if k == "pose":
                truth = res.truth_trajectory
                ok = traj.valid
                pelvis["dy"] += list((traj.y_px - truth.extra["pelvis_y_px"])[ok])
                pelvis["dx"] += list((traj.x_px - truth.extra["pelvis_x_px"])[ok])
        print(f"clip {c}: d = {d:.2f} m, heights {heights}", file=sys.stderr)
    table = {}
    for k, r in rows.items():
        est, true = np.array(r["est"]), np.array(r["true"])
        ok = np.isfinite(est)
        ba = bland_altman(est[ok], true[ok])
        ic = icc(np.c_[est[ok], true[ok]])
        table[k] = {
            "jumps_measured": f"{int(ok.sum())}/{ok.size}",
            "mae_cm": 100 * float(np.mean(np.abs(est[ok] - true[ok]))),
            "bias_cm": 100 * ba.bias,
            "sd_cm": 100 * ba.sd,
            "loa_cm": (100 * ba.loa_low, 100 * ba.loa_high),
            "icc3_1": ic.icc3_1,
            "tracked_share": r["valid"] / r["frames"],
            "track_fps": r["frames"] / r["track_s"],
            "decode_fps": r["frames"] / decode_total,
            "x_decode": (r["frames"] / r["track_s"]) / (r["frames"] / decode_total),
        }
    dy, dx = np.array(pelvis["dy"]), np.array(pelvis["dx"])
    table["pelvis_px"] = {
        "dy_median": float(np.median(dy)),
        "dy_sd": float(np.std(dy)),
        "dx_median": float(np.median(dx)),
        "dx_sd": float(np.std(dx)),
        "px_per_cm_at_2_6_m": camera.focal_px / 2.5 / 100,
    }
    return table


def distance_check(args, out: Path) -> dict:
    """size_px against distance: the subject stands while the distance goes 2.8 -> 2.2 m."""
    fps = args.fps
    t = np.arange(round(4.0 * fps)) / fps
    Z = 2.8 - 0.6 * np.clip((t - 0.5) / 3.0, 0, 1)
    camera = CameraSpec.from_vfov(63.0, W_PX, H_PX)
    video = out / "distance.mp4"
    render_trial(
        video, t, 0 * t, np.full_like(t, 0.96), Z, rng=np.random.default_rng(7), camera=camera
    )
    zf = Z - 0.10  # the figure's plane
    res = {}
    for k in ("aruco", "pose"):
        traj = track_video(video, k)
        ok = traj.valid & np.isfinite(traj.size_px)
        x, y = np.log(1.0 / zf[ok]), np.log(traj.size_px[ok])
        slope, icpt = np.polyfit(x, y, 1)
        resid = y - (slope * x + icpt)
        res[k] = {"slope": float(slope), "resid_sd_pct": float(100 * np.std(resid))}
    return res


def speed_and_detection(args, out: Path) -> dict:
    """Pose ms/frame at 1080 x 1920, and the person found with detection every frame."""
    import cv2

    camera = CameraSpec.from_vfov(63.0, 1080, 1920)
    motion = cmj_motion((0.30,), fps=30.0, lead_s=1.2, tail_s=0.4)
    video = out / "full_hd.mp4"
    render_motion(
        video,
        motion,
        rng=np.random.default_rng(3),
        camera=camera,
    )
    dt, n = decode_s(video)
    t0 = time.perf_counter()
    traj = track_video(video, "pose", camera_motion=False)
    tr = time.perf_counter() - t0
    static = load_pose_model(static_image_mode=True)
    found = total = 0
    with VideoReader(video) as v:
        for i, fr in enumerate(v):
            if i % 3:
                continue
            total += 1
            r = static.process(cv2.cvtColor(fr.image, cv2.COLOR_BGR2RGB))
            found += r.pose_landmarks is not None
    static.close()
    return {
        "frames": n,
        "decode_ms": 1000 * dt / n,
        "track_ms": 1000 * tr / n,
        "tracking_mode_found": f"{traj.n_valid}/{traj.n_frames}",
        "detect_every_frame_found": f"{found}/{total}",
    }


def report(t: dict) -> str:
    rows = []
    for k in TRACKERS:
        r = t["clips"][k]
        rows.append(
            [
                k,
                r["jumps_measured"],
                f"{r['bias_cm']:+.2f}",
                f"{r['sd_cm']:.2f}",
                f"{r['mae_cm']:.2f}",
                f"{r['loa_cm'][0]:+.2f} to {r['loa_cm'][1]:+.2f}",
                f"{r['icc3_1']:.4f}",
                f"{100 * r['tracked_share']:.1f} %",
                f"{r['track_fps']:.0f}",
                f"{r['decode_fps']:.0f}",
                f"{r['x_decode']:.2f}",
            ]
        )
    header = (
        "tracker | jumps | bias cm | SD cm | MAE cm | 95 % LoA cm | ICC(3,1) | frames tracked "
        "| tracking fps | decode fps | x decode"
    )
    lines = [markdown_table(header, rows)]
    p = t["clips"]["pelvis_px"]
    lines.append("")
    lines.append(
        f"pose pelvis - rendered hip joints: rows {p['dy_median']:+.1f} px median, SD "
        f"{p['dy_sd']:.2f} px; columns {p['dx_median']:+.1f} px, SD {p['dx_sd']:.2f} px "
        f"(about {p['px_per_cm_at_2_6_m']:.1f} px per cm at 2.6 m)"
    )
    for k, r in t["distance"].items():
        lines.append(
            f"size_px vs 1/distance ({k}): log-log slope {r['slope']:.3f} (1 = exact), "
            f"residual SD {r['resid_sd_pct']:.2f} %"
        )
    s = t["full_hd"]
    lines.append(
        f"1080 x 1920 ({s['frames']} frames): decode {s['decode_ms']:.1f} ms/frame, pose "
        f"tracking {s['track_ms']:.1f} ms/frame (decode included); found in tracking mode "
        f"{s['tracking_mode_found']}, with detection on every frame "
        f"{s['detect_every_frame_found']}"
    )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clips", type=int, default=6)
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=HERE / "out")
    args = ap.parse_args(argv)
    if not pose_available():
        print("the pose extra is not installed: ./dev setup --pose", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    t = {
        "clips": run_clips(args, args.out),
        "distance": distance_check(args, args.out),
        "full_hd": speed_and_detection(args, args.out),
    }
    (args.out / "compare.json").write_text(json.dumps(t, indent=1))
    # a manifest of the pose trajectories with their true heights, for `bayesjump fit`
    lines = ["subject,trial,path"]
    lines += [f"clip{c},1,clip{c}.pose.csv" for c in range(args.clips)]
    (args.out / "pose_manifest.csv").write_text("\n".join(lines) + "\n")
    print(report(t))
    return 0


if __name__ == "__main__":
    sys.exit(main())
