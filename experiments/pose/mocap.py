"""The pose pelvis on a body driven by real motion capture (opencap-dj drop jumps).

Each trial's markers (100 Hz) pose a drawn body: limbs as thick segments between the
joint centres (hip joint centres, knees, ankles, heels, toes, shoulders, elbows,
wrists), a trunk between the shoulders and the hips, a head above C7 with a real face
photo, seen from 3 m in front by the renderer's phone camera (720 x 1280, 63° vertical
FOV, 1 m high) over the renderer's wall and floor, at the capture's 100 fps, with sensor
noise and H.264. The pose tracker follows the video; its pelvis is compared with the
projected hip-joint-centre midpoint (what it should find) and with the sacrum (PSIS
midpoint, what the marker tracker follows), over the whole trial and over the rebound's
flight (force plates). In the flight each point's height (the pose pelvis unprojected
at the hip centres' true depth) is fitted with a parabola
(:func:`bayesjump.body.fit_flight`): its apparent-g deficit and wave, as
``experiments/body`` learns them for the sacrum and hip centre.

Usage: ``python experiments/pose/mocap.py [--data ../shared/data] [--out DIR]``.
Needs the pose extra (``./dev setup --pose``) and scikit-image (the face photo).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from pathlib import Path

import cv2
import numpy as np

from bayesjump.body import fit_flight
from bayesjump.camera import CameraSpec
from bayesjump.errors import InputError
from bayesjump.reference import analyze_force, read_force, read_trc
from bayesjump.reference.body_prior import POINTS, SUBJECTS
from bayesjump.simulate.render import paste_face, scene_background
from bayesjump.track import VideoWriter, track_video
from bayesjump.track.pose import pose_available

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
G = 9.81  # as experiments/body
TRIALS = SUBJECTS  # the rebounds the body priors are learned from
W_PX, H_PX = 720, 1280
DISTANCE_M = 3.0
SKIN, SHIRT, TROUSERS, SHOE = (120, 150, 200), (150, 80, 40), (50, 45, 40), (30, 30, 30)
# (from, to, width m, colour); names are averaged pairs where a joint has two markers
LIMBS = [
    ("L_HJC", "L_knee", 0.15, TROUSERS),
    ("R_HJC", "r_knee", 0.15, TROUSERS),
    ("L_knee", "L_ankle", 0.11, TROUSERS),
    ("r_knee", "r_ankle", 0.11, TROUSERS),
    ("L_calc", "L_toe", 0.08, SHOE),
    ("r_calc", "r_toe", 0.08, SHOE),
    ("L_Shoulder", "L_elbow", 0.09, SHIRT),
    ("R_Shoulder", "R_elbow", 0.09, SHIRT),
    ("L_elbow", "L_wrist", 0.07, SKIN),
    ("R_elbow", "R_wrist", 0.07, SKIN),
]
PAIRS = {
    "L_elbow": ("L_elbow_lat", "L_elbow_med"),
    "R_elbow": ("R_elbow_lat", "R_elbow_med"),
    "L_wrist": ("L_wrist_radius", "L_wrist_ulna"),
    "R_wrist": ("R_wrist_radius", "R_wrist_ulna"),
    "hip_centre": POINTS["hip_centre"],
    "sacrum": POINTS["sacrum"],
    "asis": ("L.ASIS", "r.ASIS"),
    "shoulders": ("L_Shoulder", "R_Shoulder"),
}


def joint(m, name: str) -> np.ndarray:
    if name in PAIRS:
        a, b = PAIRS[name]
        return 0.5 * (m.marker(a) + m.marker(b))
    return m.marker(name)


def camera_frame(m):
    """World (lab) point -> (X lateral, Y height, Z distance) of a camera in front."""
    fwd = np.nanmean(joint(m, "asis") - joint(m, "sacrum"), axis=0)
    fwd[1] = 0.0
    fwd /= np.linalg.norm(fwd)
    up = np.array([0.0, 1.0, 0.0])
    right = np.cross(-fwd, up)  # image right (the subject's left)
    p0 = np.nanmedian(joint(m, "hip_centre"), axis=0)
    cam = p0 + DISTANCE_M * fwd
    heels = np.minimum(m.marker("L_calc")[:, 1], m.marker("r_calc")[:, 1])
    floor = float(np.nanpercentile(heels, 5))

    def to_cam(p):
        d = p - cam
        return d @ right, p[..., 1] - floor + 0.03, -(d @ fwd)  # heels 3 cm above floor

    return to_cam


def draw_frame(bg, camera: CameraSpec, pts: dict[str, tuple], scale_ppm) -> np.ndarray:
    """One frame: the body drawn from projected joints (x_px, y_px, ppm at their depth)."""
    S = 4  # fixed-point bits

    def P(name):
        x, y, _ = pts[name]
        return (round((x - 0.5) * (1 << S)), round((y - 0.5) * (1 << S)))

    img = bg.copy()
    # trunk: shoulders and hips widened outward, a quadrilateral
    ls, rs, lh, rh = (np.array(pts[k][:2]) for k in ("L_Shoulder", "R_Shoulder", "L_HJC", "R_HJC"))
    ppm = pts["hip_centre"][2]
    out_s = (ls - rs) / max(np.linalg.norm(ls - rs), 1e-6)
    out_h = (lh - rh) / max(np.linalg.norm(lh - rh), 1e-6)
    quad = np.array(
        [
            ls + 0.03 * ppm * out_s,
            rs - 0.03 * ppm * out_s,
            rh - 0.07 * ppm * out_h,
            lh + 0.07 * ppm * out_h,
        ]
    )
    # trousers from the hips to a little above them, shirt above
    mid_l, mid_r = lh + (ls - lh) * 0.12, rh + (rs - rh) * 0.12
    shirt = np.array([quad[0], quad[1], mid_r - 0.07 * ppm * out_h, mid_l + 0.07 * ppm * out_h])
    pants = np.array([mid_l + 0.07 * ppm * out_h, mid_r - 0.07 * ppm * out_h, quad[2], quad[3]])
    for poly, col in ((pants, TROUSERS), (shirt, SHIRT)):
        fp = np.round((poly - 0.5) * (1 << S)).astype(np.int32)
        cv2.fillConvexPoly(img, fp, col, cv2.LINE_AA, S)
    for a, b, width, col in LIMBS:
        if not all(math.isfinite(v) for k in (a, b) for v in pts[k]):
            continue  # a marker the capture lost in this frame: that limb is not drawn
        w = max(1, round(width * 0.5 * (pts[a][2] + pts[b][2])))
        cv2.line(img, P(a), P(b), col, w, cv2.LINE_AA, S)
        for k in (a, b):  # rounded joints
            cv2.circle(img, P(k), round(w / 2 * (1 << S)), col, -1, cv2.LINE_AA, S)
    # neck and head (above C7; the face photo blended in)
    c7 = np.array(pts["C7"][:2])
    hp = pts["C7"][2]
    head = c7 + np.array([0.0, -0.16 * hp])
    cv2.line(
        img,
        P("C7"),
        (round((head[0] - 0.5) * 16), round((head[1] - 0.5) * 16)),
        SKIN,
        max(1, round(0.1 * hp)),
        cv2.LINE_AA,
        S,
    )
    cv2.ellipse(
        img,
        (round((head[0] - 0.5) * 16), round((head[1] - 0.5) * 16)),
        (round(0.085 * hp * 16), round(0.115 * hp * 16)),
        0,
        0,
        360,
        SKIN,
        -1,
        cv2.LINE_AA,
        S,
    )
    with contextlib.suppress(InputError):  # the head partly out of the picture: no photo
        paste_face(img, head[0], head[1] + 0.01 * hp, 0.115 * hp)
    return img


def render_trial_video(m, path: Path, rng) -> dict:
    """Draw the trial to ``path``; the projected truth per frame."""
    camera = CameraSpec.from_vfov(63.0, W_PX, H_PX)
    to_cam = camera_frame(m)
    names = sorted({n for a, b, _, _ in LIMBS for n in (a, b)} | {"C7", "hip_centre", "sacrum"})
    names += ["L_HJC", "R_HJC", "L_Shoulder", "R_Shoulder"]
    proj = {}
    for n in set(names):
        X, Y, Z = to_cam(joint(m, n))
        x, y = camera.project(X, Y, Z)
        proj[n] = (np.asarray(x, float), np.asarray(y, float), camera.focal_px / np.asarray(Z))
    bg = scene_background(camera, rng=rng)
    t = m.t_s - m.t_s[0]
    ok = np.ones(t.size, bool)  # frames with the trunk and head (limbs may be missing)
    for n in ("L_HJC", "R_HJC", "L_Shoulder", "R_Shoulder", "C7"):
        ok &= np.isfinite(proj[n][0]) & np.isfinite(proj[n][1])
    with VideoWriter(path, width_px=W_PX, height_px=H_PX, fps=m.rate_hz, crf=20) as wr:
        for i in range(t.size):
            if ok[i]:
                pts = {n: (v[0][i], v[1][i], v[2][i]) for n, v in proj.items()}
                img = draw_frame(bg, camera, pts, None)
            else:
                img = bg.copy()
            noise = rng.normal(0.0, 2.0, img.shape)
            img = np.clip(img + noise, 0, 255).astype(np.uint8)
            wr.write(img, float(t[i]))
    _, _, Zh = to_cam(joint(m, "hip_centre"))
    return {
        "camera": camera,
        "proj": proj,
        "Z_hip": np.asarray(Zh),
        "to_cam": to_cam,
        "n_blank": int((~ok).sum()),
    }


def heights_m(camera, x_px, y_px, Z_m) -> np.ndarray:
    """World height of image points at known depths."""
    _, Y = camera.unproject(x_px, y_px, Z_m)
    return np.asarray(Y, float)


def run(args) -> dict:
    rows = []
    rng = np.random.default_rng(args.seed)
    todo = [(s, t) for s, ts in TRIALS.items() for t in ts][: args.trials]
    for subject, trials in TRIALS.items():
        for trial in trials:
            if (subject, trial) not in todo:
                continue
            m = read_trc(args.data / "opencap-dj" / subject / f"{trial}.trc")
            fr = read_force(args.data / "opencap-dj" / subject / f"{trial}_grf.mot")
            fj = analyze_force(fr, g=G)[-1]  # the rebound
            video = args.out / f"{subject}_{trial}.mp4"
            r = render_trial_video(m, video, rng)
            traj = track_video(video, "pose", camera_motion=False)
            t = traj.t_s + m.t_s[0]
            cam, proj = r["camera"], r["proj"]
            ok = traj.valid
            hx, hy, _ = proj["hip_centre"]
            _, sy, _ = proj["sacrum"]
            ppm = cam.focal_px / r["Z_hip"]
            d_hip = (traj.y_px - hy) / ppm  # m at the hips' depth, + = pose lower
            d_sac = (sy - hy) / ppm
            fl = ok & (t >= fj.t_takeoff_s) & (t <= fj.t_landing_s)
            row = {
                "trial": f"{subject}/{trial}",
                "tracked": f"{int(ok.sum())}/{ok.size}",
                "pose_minus_hip_cm": 100 * float(np.median(d_hip[ok])),
                "pose_minus_hip_sd_cm": 100 * float(np.std(d_hip[ok])),
                "flight_pose_minus_hip_cm": 100 * float(np.median(d_hip[fl])),
                "flight_pose_minus_hip_sd_cm": 100 * float(np.std(d_hip[fl])),
                "sacrum_minus_hip_sd_cm": 100 * float(np.nanstd(d_sac)),
                "flight_s": fj.flight_time_s,
                "plate_height_cm": 100 * fj.height_flight_time_m,
            }
            ys = {
                "pose": heights_m(cam, traj.x_px, traj.y_px, r["Z_hip"]),
                "hip_centre": heights_m(cam, hx, hy, r["Z_hip"]),
                "sacrum": joint(m, "sacrum")[:, 1],
            }
            for k, y in ys.items():
                try:
                    f = fit_flight(
                        t,
                        np.where(ok | (k != "pose"), y, np.nan),
                        fj.t_takeoff_s,
                        fj.t_landing_s,
                        g=G,
                    )
                except Exception as exc:  # too few frames in the flight
                    print(f"{row['trial']} {k}: {exc}", file=sys.stderr)
                    continue
                row[f"{k}_eps_pct"] = 100 * f.curvature
                row[f"{k}_wave_rms_mm"] = 1000 * float(np.sqrt(np.mean(f.wave_m**2)))
            row["frames_without_trunk"] = int(r["n_blank"])
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
    return {"rows": rows}


def _sd(x) -> float:
    """Sample SD; 0 for a single value (a smoke run of one trial)."""
    x = np.asarray(x, float)
    return float(np.std(x, ddof=1)) if x.size > 1 else 0.0


def report(res) -> str:
    rows = res["rows"]
    lines = [
        "| trial | tracked | pose - hip centre, cm (SD) | in flight, cm (SD) | eps % pose "
        "| eps % hip centre | eps % sacrum | wave RMS mm pose / hip / sacrum |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['trial']} | {r['tracked']} | {r['pose_minus_hip_cm']:+.1f} "
            f"({r['pose_minus_hip_sd_cm']:.1f}) | {r['flight_pose_minus_hip_cm']:+.1f} "
            f"({r['flight_pose_minus_hip_sd_cm']:.1f}) | {r.get('pose_eps_pct', math.nan):+.1f} "
            f"| {r.get('hip_centre_eps_pct', math.nan):+.1f} "
            f"| {r.get('sacrum_eps_pct', math.nan):+.1f} "
            f"| {r.get('pose_wave_rms_mm', math.nan):.1f} / "
            f"{r.get('hip_centre_wave_rms_mm', math.nan):.1f} / "
            f"{r.get('sacrum_wave_rms_mm', math.nan):.1f} |"
        )
    for k in ("pose", "hip_centre", "sacrum"):
        e = np.array([r[f"{k}_eps_pct"] for r in rows if f"{k}_eps_pct" in r])
        lines.append(f"{k}: eps mean {e.mean():+.2f} %, SD {_sd(e):.2f} % over {e.size}")
    return "\n".join(lines)


def pose_prior(rows) -> str:
    """``models/body/pose.toml``: the hip centre's body term plus the pose model's own slide.

    The pose pelvis = the hip centre + what the model adds (its estimate sliding on the
    body as the pose changes). Per rebound, the model's part of the curvature is
    ``eps_pose - eps_hip_centre`` and of the wave ``wave_pose^2 - wave_hip^2``; they are
    taken as independent of the body's: jump SDs and wave RMS add in quadrature, the mean
    shifts. The take-off offset's SD widens by the pelvis's slide over the whole trial
    (SD of pose minus hip centre).
    """
    from bayesjump.body import load_body_prior

    hip = load_body_prior("hip_centre")
    use = [r for r in rows if "pose_eps_pct" in r]
    d_eps = np.array([(r["pose_eps_pct"] - r["hip_centre_eps_pct"]) / 100 for r in use])
    d_wave2 = np.array(
        [(r["pose_wave_rms_mm"] ** 2 - r["hip_centre_wave_rms_mm"] ** 2) / 1e6 for r in use]
    )
    slide = float(np.sqrt(np.mean([(r["pose_minus_hip_sd_cm"] / 100) ** 2 for r in use])))
    wave_rms = math.sqrt(hip.wave_rms_m**2 + max(float(np.mean(d_wave2)), 0.0))
    wave_sd = hip.wave_sd_m * wave_rms / hip.wave_rms_m
    src = (
        f"hip_centre's, plus the MediaPipe pose model's own slide on {len(use)} opencap-dj "
        "rebounds drawn as a body and tracked (experiments/pose/mocap.py)"
    )
    return f"""# Body term of the pose pelvis: {src}
# Regenerate: python experiments/pose/mocap.py --write (experiments/pose/README.md)
point = "pose"
source = "{src}"

[curvature]  # eps = 1 - g_eff / g over paper 000's free-fall window: the hip centre's
# there, plus the pose model's part over the flight
mean = {hip.curvature_mean + float(np.mean(d_eps)):.4f}
subject_sd = {hip.curvature_subject_sd:.4f}
jump_sd = {math.hypot(hip.curvature_jump_sd, _sd(d_eps)):.4f}

[apex]  # the hip centre's: the point's highest position above the window's vertex (m)
mean_m = {hip.apex_mean_m:.4f}
subject_sd_m = {hip.apex_subject_sd_m:.4f}
jump_sd_m = {hip.apex_jump_sd_m:.4f}

[wave]  # Matérn-3/2 in normalised flight time, after the parabola
sd_m = {wave_sd:.4f}  # of the process before the parabola is projected out
rms_m = {wave_rms:.4f}  # after: the waves' RMS
length_rel = {hip.wave_length_rel:.3f}

[takeoff]  # the point's height above standing when the feet leave the ground
offset_mean_m = {hip.takeoff_offset_mean_m:.4f}
offset_sd_m = {math.hypot(hip.takeoff_offset_sd_m, slide):.4f}
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--data",
        type=Path,
        default=Path(os.environ.get("BAYESJUMP_DATA") or ROOT.parent / "shared" / "data"),
        help="the shared data folder (default $BAYESJUMP_DATA, else ../shared/data)",
    )
    ap.add_argument("--out", type=Path, default=HERE / "out_mocap")
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--trials", type=int, default=None, help="only the first N trials")
    ap.add_argument("--write", action="store_true", help="rewrite models/body/pose.toml")
    ap.add_argument(
        "--from-json", type=Path, help="take the measurements from a former run's mocap.json"
    )
    args = ap.parse_args(argv)
    if not pose_available():
        print("the pose extra is not installed: ./dev setup --pose", file=sys.stderr)
        return 2
    if args.from_json is None and not (args.data / "opencap-dj").is_dir():
        print(f"no opencap-dj data in {args.data}", file=sys.stderr)
        return 2
    if args.from_json is not None:
        res = json.loads(args.from_json.read_text())
    else:
        args.out.mkdir(parents=True, exist_ok=True)
        res = run(args)
        (args.out / "mocap.json").write_text(json.dumps(res, indent=1))
    print(report(res))
    toml = pose_prior(res["rows"])
    print(toml)
    if args.write:
        (ROOT / "models" / "body" / "pose.toml").write_text(toml)
    return 0


if __name__ == "__main__":
    sys.exit(main())
