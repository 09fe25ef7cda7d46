"""Learn the body term's priors from real motion capture (opencap-dj): see README.md.

The learning (per rebound and tracked point: curvature deficit, wave, take-off offset;
pooled over subjects) is :mod:`bayesjump.reference.body_prior`; this script prints the
subjects, the jumps and the priors and writes the prior files.

Usage: ``python experiments/body/learn.py [--write]`` (``--write`` rewrites
``models/body/{sacrum,hip_centre}.toml``; the face's file is derived from paper 000 and
written too).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bayesjump.reference.body_prior import face_from_paper, learn, summarize, toml_text

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = ROOT.parent / "shared" / "data" / "opencap-dj"  # --data DIR overrides


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite models/body/*.toml")
    ap.add_argument("--data", type=Path, help="the shared data folder (default ../shared/data)")
    args = ap.parse_args(argv)
    global DATA
    if args.data is not None:
        DATA = args.data / "opencap-dj"
    if not DATA.is_dir():
        print(f"real data not found at {DATA}", file=sys.stderr)
        return 1
    jumps, people, box = learn(DATA)
    print("## Who the subjects are")
    for s, d in people.items():
        seg = ", ".join(f"{k} {v * 100:.1f} cm" for k, v in d["segments_m"].items())
        w = d.get("static_weight_n")
        ws = f"static trial {w:.0f} N, " if w else ""
        print(
            f"- {s}: {seg}; body weight {ws}from the rebound's impulse "
            f"{d['impulse_weight_n']:.0f} N (SD {d['impulse_weight_sd_n']:.0f} over trials); "
            f"mean flight {d['flight_time_s']:.3f} s"
        )
    print(
        "box height (on-box minus static standing, Subject4): "
        + ", ".join(f"{p} {v:.3f} m" for p, v in box.items())
    )
    print("\n## Per jump (rebound flight from the force plates)")
    print(
        "| subject | trial | point | g_eff | eps flight % | eps window % | apex mm "
        "| window start, end ms | wave RMS mm | RMS g known mm "
        "| take-off offset cm | rise take-off-apex cm | plate g T^2/8 cm |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for j in jumps:
        print(
            f"| {j['subject']} | {j['trial']} | {j['point']} | {j['g_eff']:.2f} "
            f"| {100 * j['curvature']:.1f} | {100 * j['window_curvature']:.1f} "
            f"| {1000 * j['window_apex_m']:+.1f} "
            f"| {1000 * j['window_start_s']:+.0f}, {1000 * j['window_end_s']:+.0f} "
            f"| {1000 * j['wave_rms_m']:.1f} "
            f"| {1000 * j['rms_known_g_m']:.1f} | {100 * j['takeoff_offset_m']:.1f} | "
            f"{100 * j['rise_takeoff_apex_m']:.1f} | {100 * j['force_flight_m']:.1f} |"
        )
    print("\n## Priors (both subjects)")
    out = {}
    for p in ("sacrum", "hip_centre", "c7"):
        s = summarize(jumps, p)
        out[p] = s
        print(
            f"- {p}: eps over the window by subject "
            + ", ".join(f"{k} {100 * v:.2f} %" for k, v in s["curvature_by_subject"].items())
            + f"; mean {100 * s['curvature_mean']:.2f} %, "
            f"subject SD {100 * s['curvature_subject_sd']:.2f} %, "
            f"jump SD {100 * s['curvature_jump_sd']:.2f} % (over the flight: "
            + ", ".join(f"{k} {100 * v:.2f} %" for k, v in s["flight_curvature_by_subject"].items())
            + "); apex by subject "
            + ", ".join(f"{k} {1000 * v:+.1f} mm" for k, v in s["apex_by_subject_m"].items())
            + f" (subject SD {1000 * s['apex_subject_sd_m']:.1f}, "
            f"jump SD {1000 * s['apex_jump_sd_m']:.1f} mm); wave {1000 * s['wave_sd_m']:.1f} mm, "
            f"length {s['wave_length_rel']:.3f} flight (mean RMS {1000 * s['wave_rms_m']:.1f} mm); "
            f"take-off offset "
            + ", ".join(f"{k} {100 * v:.1f} cm" for k, v in s["takeoff_by_subject_m"].items())
            + f" (SD {100 * s['takeoff_offset_sd_m']:.1f} cm)"
        )
    face = face_from_paper(out["sacrum"])
    print(
        "- face (derived from paper 000, no head markers): "
        f"eps mean {100 * face['curvature_mean']:.2f} %, "
        f"subject SD {100 * face['curvature_subject_sd']:.2f} %, "
        f"jump SD {100 * face['curvature_jump_sd']:.2f} %, "
        f"wave {1000 * face['wave_sd_m']:.1f} mm"
    )
    if args.write:
        src = (
            "opencap-dj rebounds, Subject4 (6) + OpenCapUnfiltered (3): paper 000's window; "
            "wave and take-off from the force-plate flights"
        )
        for p in ("sacrum", "hip_centre"):
            (ROOT / "models" / "body" / f"{p}.toml").write_text(toml_text(out[p], src))
        face_src = (
            "the sacrum's, scaled by paper 000's face/marker error ratios (bias x1.79, SD x2.64)"
        )
        (ROOT / "models" / "body" / "face.toml").write_text(toml_text(face, face_src))
        print("wrote models/body/{sacrum,hip_centre,face}.toml")
    return 0


if __name__ == "__main__":
    sys.exit(main())
