"""Side check of experiments/realdata: how the free-fall window changes the bias.

Noise-free projection of the six Subject4 rebounds (side view, 2.5 m), classic method
with the static-trial standing row and free-fall thresholds standing + 0.1 / 0.15 /
0.2 / 0.25 φ; prints the window against the force plates' flight and the bias against
the marker's apex-minus-standing height. Usage:
``python experiments/realdata/freefall_window.py``.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from bayesjump.camera import CameraSpec
from bayesjump.classic import ClassicConfig, analyze_trajectory
from bayesjump.simulate.real import film_points, real_data_dir, rebound_references
from bayesjump.trajectory import Trajectory

HERE = Path(__file__).resolve().parent
G = 9.81  # as experiments/realdata/run.py


def main() -> int:
    cfg = tomllib.loads((HERE / "config.toml").read_text())
    data = real_data_dir() or HERE.parents[1].parent / "shared" / "data"
    refs, ref, st_t, st_p = rebound_references(
        data / cfg["subject_dir"], cfg["static"], cfg["trials"], g=G
    )
    cam, fps, dist = CameraSpec(), 240.0, 2.5
    ts = np.arange(0, st_t[-1], 1 / fps)
    _, ys, _ = film_points(st_t, st_p, ref, ts, view="side", distance_m=dist, camera=cam)
    h0 = float(np.median(ys))
    for ff in (0.1, 0.15, 0.2, 0.25):
        errs, npts, rmse = [], [], []
        for name, r in refs.items():
            t = np.arange(r["t_s"][0], r["t_s"][-1], 1 / fps)
            x, y, _ = film_points(
                r["t_s"], r["p"], ref, t, view="side", distance_m=dist, camera=cam
            )
            config = ClassicConfig(standing=h0, freefall_frac=ff)
            jumps = analyze_trajectory(Trajectory(t_s=t, x_px=x, y_px=y), g=G, config=config)
            j = min(jumps, key=lambda j: abs(j.t_apex_s - r["t_apex_s"]))
            errs.append(j.height_m - r["mocap_m"])
            npts.append(j.n_points)
            rmse.append(j.rmse_px)
            if ff == 0.1:
                print(
                    f"{name:8s} window {t[j.freefall_idx[0]]:.3f}-{t[j.freefall_idx[-1]]:.3f} s, "
                    f"force-plate flight {r['t_takeoff_s']:.3f}-{r['t_landing_s']:.3f} s"
                )
        print(
            f"freefall_frac {ff}: bias {100 * np.mean(errs):+.2f} cm, SD "
            f"{100 * np.std(errs, ddof=1):.2f} cm, frames {npts}, RMSE px {np.round(rmse, 2)}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
