"""Paper 001's perturbation sweeps: the points a sweep configuration names.

Shared by the reproduction (``experiments/paper001/run.py``) and its benchmark
(``benchmarks/bench_paper001.py``), which render every point with
:func:`bayesjump.simulate.batch.window_renderer`. Plain Python.
"""

from __future__ import annotations

__all__ = ["SWEEP_SETTINGS", "sweep_points"]

SWEEP_SETTINGS = (
    "distance_m",
    "pitch_deg",
    "drift_m",
    "distortion",
    "uniform_px",
    "gaussian_px",
    "fractal_px",
    "rounding",
    "movement_drift",
)
"""The perturbation settings a sweep point may set (each 0 when it does not); the
settings of :func:`bayesjump.simulate.batch.window_renderer`."""


def sweep_points(cfg: dict) -> list[dict]:
    """Every sweep point of a sweep configuration (``experiments/paper001/config.toml``):
    a name (``sweep``), the x value and the perturbation settings of
    :data:`SWEEP_SETTINGS` it sets (plus ``standing`` and ``com_shift_m`` where a point
    changes them).

    Paper 001's sweeps (noise kinds, distance, pitch, drift, lens distortion at 2.5 m and
    1 m, the combined case), its fractal sweep with paper 000's standing window, and the
    conventions the paper does not state (the CoM's height relative to the camera, the
    pitch's sign) as extra sweeps.
    """
    d0, d1 = cfg["default_distance_m"], cfg["close_distance_m"]
    pts = []
    for kind in cfg["noise_kinds"]:
        for a in cfg["noise_px"]:
            pts.append(dict(sweep=f"noise_{kind}", x=a, distance_m=d0, **{f"{kind}_px": a}))
    # The same fractal sweep with paper 000's own standing search (1 s window, 0.02 φ).
    for a in cfg["noise_px"]:
        pts.append(
            dict(sweep="noise_fractal_window", x=a, distance_m=d0, fractal_px=a, standing="window")
        )
    for d in cfg["distances_m"]:
        pts.append(
            dict(sweep="distance_fractal", x=d, distance_m=d, fractal_px=cfg["distance_noise_px"])
        )
        pts.append(dict(sweep="distance_rounding", x=d, distance_m=d, rounding=1.0))
    for dist, tag in ((d0, "d2.5"), (d1, "d1")):
        for a in cfg["pitch_deg"]:
            pts.append(dict(sweep=f"pitch_{tag}", x=a, distance_m=dist, pitch_deg=a))
        for dd in cfg["drift_cm"]:
            pts.append(dict(sweep=f"drift_{tag}", x=dd, distance_m=dist, drift_m=dd / 100))
            pts.append(
                dict(
                    sweep=f"driftmove_{tag}",
                    x=dd,
                    distance_m=dist,
                    drift_m=dd / 100,
                    movement_drift=1.0,
                )
            )
        for k in cfg["distortion_pct"]:
            pts.append(dict(sweep=f"distortion_{tag}", x=k, distance_m=dist, distortion=k / 100))
        # Conventions the paper does not state: where the CoM sits relative to the camera.
        axes = (
            ("pitch", "pitch_deg", cfg["pitch_deg"], lambda a: a),
            ("drift", "drift_m", cfg["drift_cm"], lambda dd: dd / 100),
            ("distortion", "distortion", cfg["distortion_pct"], lambda k: k / 100),
        )
        for mode, shift in cfg.get("com_conventions", {}).items():
            for name, key, values, value in axes:
                pts += [
                    {
                        "sweep": f"{name}{mode}_{tag}",
                        "x": v,
                        "distance_m": dist,
                        key: value(v),
                        "com_shift_m": shift,
                    }
                    for v in values
                ]
    for v in cfg["combined"]:
        pts.append(
            dict(
                sweep="combined",
                x=v,
                distance_m=d0,
                fractal_px=v,
                drift_m=v / 100,
                pitch_deg=v,
                distortion=v / 100,
            )
        )
    # Combined cases under the other conventions: pitch sign reversed (the paper's
    # pitch numbers have the opposite sign to ours), CoM 0.2 m lower (its drift numbers).
    for mode, pitch_sign, shift in cfg.get("combined_conventions", []):
        for v in cfg["combined"]:
            pts.append(
                dict(
                    sweep=f"combined{mode}",
                    x=v,
                    distance_m=d0,
                    fractal_px=v,
                    drift_m=v / 100,
                    pitch_deg=pitch_sign * v,
                    distortion=v / 100,
                    com_shift_m=shift,
                )
            )
    return pts
