"""Reproduce paper 001 (Figs. 3, 4, combined-case ICC) by batched simulation.

    python experiments/paper001/run.py [--config config.toml] [--n N] [--out DIR]

Writes DIR/points.csv (one row per sweep point: bias, 95 % LOA half-width, jumps
measured), DIR/summary.csv (every number the paper states: ours, the paper's, ratio),
DIR/fig3.png, DIR/fig4.png, DIR/conventions.png. DIR defaults to
experiments/paper001/out (git-ignored).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import bayesjump._jax  # noqa: F401
from bayesjump.agreement import icc_two_methods
from bayesjump.camera import CameraSpec
from bayesjump.classic import ClassicConfig
from bayesjump.classic.batched import analyze_windows
from bayesjump.simulate.batch import jump_windows, window_renderer
from bayesjump.simulate.sweep import SWEEP_SETTINGS, sweep_points

HERE = Path(__file__).resolve().parent

#: What paper 001 states (section 4), in cm per unit (or cm, or ICC).
PAPER = {
    "loa_fractal2_d2.5": 0.43,
    "loa_per_px_fractal": 0.22,
    "drift_bias_per_10cm_d2.5": 0.51,
    "drift_loa_per_10cm_d2.5": 0.25,
    "drift_bias_per_10cm_d1": 1.26,
    "drift_loa_per_10cm_d1": 0.61,
    "pitch_bias_per_10deg_d2.5": -0.31,
    "pitch_loa_per_10deg_d2.5": 0.20,
    "pitch_bias_per_10deg_d1": -0.76,
    "pitch_loa_per_10deg_d1": 0.49,
    "distortion_bias_per_10pct_d2.5": 0.01,
    "distortion_loa_per_10pct_d2.5": 0.03,
    "distortion_bias_per_10pct_d1": 0.07,
    "distortion_loa_per_10pct_d1": 0.23,
    "icc_combined3": 0.999,
    "icc_combined10": 0.988,
}


def load(path: Path) -> dict:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def run_points(cfg: dict, points: list[dict], *, n: int, progress: bool = True):
    """Simulate and reconstruct every point; returns per-point rows and raw errors."""
    g = float(cfg["g"])
    fps = float(cfg["fps"])
    cam = CameraSpec.from_vfov(
        cfg["vfov_deg"],
        cfg["image_w_px"],
        cfg["image_h_px"],
        camera_height_m=cfg["camera_height_m"],
    )
    rng = np.random.default_rng(cfg["seed"])
    w = jump_windows(n, rng=rng, g=g, fps=fps, quiet_before_s=cfg["quiet_before_s"])
    render = window_renderer(w, g=g, camera=cam, fps=fps, fractal_base_hz=cfg["fractal_base_hz"])
    n_quiet = int(np.searchsorted(w.t_s, cfg["quiet_before_s"]))
    max_ff = math.ceil(math.sqrt(2 * w.height_m.max() / g) * fps) + 40  # half flight + margin
    key = jax.random.key(cfg["seed"])
    rows, errors = [], {}
    classic = ClassicConfig.paper000()  # the batched reconstruction is paper 000
    for i, p in enumerate(points):
        # Every setting as a float64 array of one shape: one compiled program for all.
        settings = {k: np.full(n, float(p.get(k, 0.0))) for k in SWEEP_SETTINGS}
        shift = p.get("com_shift_m")
        if shift is None:
            standing = w.standing_m
        elif isinstance(shift, str):  # "camera": every standing CoM at the camera's height
            standing = np.full(n, cam.camera_height_m)
        else:
            standing = w.standing_m + float(shift)
        y = render(jax.random.fold_in(key, i), standing_m=standing, **settings)
        if p.get("standing", cfg.get("standing", "quiet")) == "quiet":
            h0 = jnp.mean(y[:, :n_quiet], axis=1)  # the known quiet phase's mean row
            r = analyze_windows(
                w.t_s, y, g=g, config=classic, max_freefall_frames=max_ff, standing_row_px=h0
            )
        else:
            r = analyze_windows(w.t_s, y, g=g, config=classic, max_freefall_frames=max_ff)
        e_cm = (np.asarray(r.height_m) - w.height_m) * 100.0
        ok = np.isfinite(e_cm)
        rows.append(
            dict(
                sweep=p["sweep"],
                x=p["x"],
                n_ok=int(ok.sum()),
                bias_cm=float(np.mean(e_cm[ok])) if ok.any() else math.nan,
                loa_cm=float(1.96 * np.std(e_cm[ok], ddof=1)) if ok.sum() > 1 else math.nan,
                icc3_1=_icc(w.height_m[ok], np.asarray(r.height_m)[ok]),
                max_abs_err_cm=float(np.max(np.abs(e_cm[ok]))) if ok.any() else math.nan,
            )
        )
        errors[(p["sweep"], p["x"])] = e_cm
        if progress and (i % 20 == 0 or i == len(points) - 1):
            print(f"  point {i + 1}/{len(points)} {p['sweep']} x={p['x']}", file=sys.stderr)
    return rows, errors, w


def _icc(truth, rec) -> float:
    if truth.size < 3:
        return math.nan
    if np.max(np.abs(truth - rec)) < 1e-12:  # exact reconstruction: no error variance
        return 1.0
    return float(icc_two_methods(truth, rec).icc3_1)


def _slope(x, y, *, through_origin=False):
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(y)
    x, y = x[m], y[m]
    if through_origin:
        return float(np.sum(x * y) / np.sum(x * x))
    return float(np.polyfit(x, y, 1)[0])


def summarize(rows: list[dict]) -> list[dict]:
    """Every number the paper states, from the sweep rows (conventions in README)."""
    by = {}
    for r in rows:
        by.setdefault(r["sweep"], []).append(r)

    def xs(s):
        return np.array([r["x"] for r in by[s]], float)

    def col(s, c):
        return np.array([r[c] for r in by[s]], float)

    def at(s, x, c):
        return next(r[c] for r in by[s] if r["x"] == x)

    ours = {}
    ours["loa_fractal2_d2.5"] = at("noise_fractal", 2, "loa_cm")
    ours["loa_per_px_fractal"] = _slope(
        xs("noise_fractal"), col("noise_fractal", "loa_cm"), through_origin=True
    )
    for s, unit, name in (
        ("drift", 10, "drift"),
        ("pitch", 10, "pitch"),
        ("distortion", 10, "distortion"),
    ):
        for tag in ("d2.5", "d1"):
            sw = f"{s}_{tag}"
            u = "10cm" if s == "drift" else ("10deg" if s == "pitch" else "10pct")
            x, b, lo = xs(sw), col(sw, "bias_cm"), col(sw, "loa_cm")
            ours[f"{name}_bias_per_{u}_{tag}"] = unit * _slope(x, b)
            ours[f"{name}_loa_per_{u}_{tag}"] = unit * _slope(np.abs(x), lo, through_origin=True)
    ours["icc_combined3"] = at("combined", 3, "icc3_1")
    ours["icc_combined10"] = at("combined", 10, "icc3_1")
    extra_icc = [
        (f"{sw}: ICC(3,1) at {v}", at(sw, v, "icc3_1"), PAPER[f"icc_combined{v}"])
        for sw in by
        if sw.startswith("combined") and sw != "combined"
        for v in (3, 10)
    ]
    out = []
    for k, paper in PAPER.items():
        v = ours[k]
        out.append(dict(quantity=k, ours=v, paper=paper, ratio=v / paper if paper else math.nan))
    for name, v, paper in extra_icc:
        out.append(dict(quantity=name, ours=v, paper=paper, ratio=math.nan))
    # Extra checks the issue asks for (no paper value).
    for s in ("distance_fractal", "distance_rounding"):
        x, lo = xs(s), col(s, "loa_cm")
        r2 = float(np.corrcoef(x, lo)[0, 1] ** 2)
        out.append(
            dict(
                quantity=f"{s}_loa_slope_per_m", ours=_slope(x, lo), paper=math.nan, ratio=math.nan
            )
        )
        out.append(dict(quantity=f"{s}_linearity_r2", ours=r2, paper=math.nan, ratio=math.nan))
    units = {"drift": "10cm", "pitch": "10deg", "distortion": "10pct"}
    for sw in by:
        base = next((u for u in units if sw.startswith(u)), None)
        if base is None or sw in (f"{base}_d2.5", f"{base}_d1"):
            continue
        tag = sw.rsplit("_", 1)[1]
        u = units[base]
        x, b, lo = xs(sw), col(sw, "bias_cm"), col(sw, "loa_cm")
        out.append(
            dict(
                quantity=f"{sw}: bias per {u}",
                ours=10 * _slope(x, b),
                paper=PAPER[f"{base}_bias_per_{u}_{tag}"],
                ratio=math.nan,
            )
        )
        out.append(
            dict(
                quantity=f"{sw}: LOA per {u}",
                ours=10 * _slope(np.abs(x), lo, through_origin=True),
                paper=PAPER[f"{base}_loa_per_{u}_{tag}"],
                ratio=math.nan,
            )
        )
    for r in out:
        if math.isfinite(r["paper"]) and r["paper"]:
            r["ratio"] = r["ours"] / r["paper"]
    return out


def _write_csv(path: Path, rows: list[dict]) -> None:
    from bayesjump._io import atomic_write

    with atomic_write(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def figures(rows: list[dict], out: Path) -> list[Path]:
    from bayesjump.plots.sweeps import save_figure, sweep_figure

    by = {}
    for r in rows:
        by.setdefault(r["sweep"], []).append(r)

    def series(s, label):
        if s not in by:
            return None
        rs = by[s]
        return dict(
            x=[r["x"] for r in rs],
            bias=[r["bias_cm"] for r in rs],
            loa=[r["loa_cm"] for r in rs],
            label=label,
        )

    def keep(panels):
        for p in panels:
            p["series"] = [q for q in p["series"] if q is not None]
        return [p for p in panels if p["series"]]

    fig3 = sweep_figure(
        keep(
            [
                dict(
                    title="noise amplitude A (d = 2.5 m)",
                    xlabel="A [px]",
                    series=[
                        series("noise_uniform", "uniform"),
                        series("noise_gaussian", "Gaussian"),
                        series("noise_fractal", "fractal"),
                    ],
                ),
                dict(
                    title="distance d",
                    xlabel="d [m]",
                    series=[
                        series("distance_fractal", "fractal 2 px"),
                        series("distance_rounding", "rounding"),
                    ],
                ),
            ]
        )
    )
    fig4 = sweep_figure(
        keep(
            [
                dict(
                    title="depth drift Δd",
                    xlabel="Δd [cm]",
                    series=[series("drift_d2.5", "d = 2.5 m"), series("drift_d1", "d = 1 m")],
                ),
                dict(
                    title="pitch α (positive = up)",
                    xlabel="α [deg]",
                    series=[series("pitch_d2.5", "d = 2.5 m"), series("pitch_d1", "d = 1 m")],
                ),
                dict(
                    title="radial distortion δ",
                    xlabel="δ [%]",
                    series=[
                        series("distortion_d2.5", "d = 2.5 m"),
                        series("distortion_d1", "d = 1 m"),
                    ],
                ),
                dict(
                    title="combined A = Δd = α = δ",
                    xlabel="value [px, cm, deg, %]",
                    series=[series("combined", "d = 2.5 m")],
                ),
            ]
        )
    )
    paths = [save_figure(fig3, out / "fig3.png"), save_figure(fig4, out / "fig4.png")]
    conv = []
    for sw in sorted(by):
        base = sw[: -len("_d2.5")] if sw.endswith("_d2.5") else None
        if base in (None, "drift", "pitch", "distortion") or f"{base}_d1" not in by:
            continue
        conv.append(
            dict(
                title=base,
                xlabel="x",
                series=[series(sw, "d = 2.5 m"), series(f"{base}_d1", "d = 1 m")],
            )
        )
    paths.append(save_figure(sweep_figure(conv), out / "conventions.png"))
    return paths


def base_hz_sensitivity(cfg: dict, *, n: int) -> list[dict]:
    """LOA at fractal 2 px, d = 2.5 m, for other lowest-octave frequencies f0."""
    out = []
    for f0 in cfg.get("base_hz_sensitivity", []):
        c = dict(cfg, fractal_base_hz=f0)
        pts = [
            dict(sweep="f0", x=a, distance_m=cfg["default_distance_m"], fractal_px=a)
            for a in (2, 10)
        ]
        rows, _, _ = run_points(c, pts, n=n, progress=False)
        out.append(
            dict(
                f0_hz=f0,
                loa_2px_cm=rows[0]["loa_cm"],
                loa_10px_cm=rows[1]["loa_cm"],
                n_ok_10px=rows[1]["n_ok"],
            )
        )
    return out


def markdown_table(summary: list[dict]) -> str:
    lines = ["| quantity | ours | paper | ratio |", "|---|---:|---:|---:|"]
    for r in summary:
        p = "" if not math.isfinite(r["paper"]) else f"{r['paper']:g}"
        q = "" if not math.isfinite(r["ratio"]) else f"{r['ratio']:.2f}"
        lines.append(f"| {r['quantity']} | {r['ours']:.4g} | {p} | {q} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=HERE / "config.toml")
    ap.add_argument("--n", type=int, help="persons per point (default: config n)")
    ap.add_argument("--out", type=Path, default=HERE / "out")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--no-sensitivity", action="store_true")
    args = ap.parse_args(argv)
    cfg = load(args.config)
    n = args.n or int(cfg["n"])
    points = sweep_points(cfg)
    t0 = time.perf_counter()
    rows, _, _ = run_points(cfg, points, n=n)
    elapsed = time.perf_counter() - t0
    summary = summarize(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    _write_csv(args.out / "points.csv", rows)
    _write_csv(args.out / "summary.csv", summary)
    sens = [] if args.no_sensitivity else base_hz_sensitivity(cfg, n=n)
    if sens:
        _write_csv(args.out / "fractal_f0.csv", sens)
    if not args.no_figures:
        figures(rows, args.out)
    table = markdown_table(summary)
    print(table)
    for s in sens:
        print(
            f"f0 = {s['f0_hz']:g} Hz: LOA(2 px) = {s['loa_2px_cm']:.3f} cm, "
            f"LOA(10 px) = {s['loa_10px_cm']:.3f} cm"
        )
    print(f"{len(points)} points x {n} jumps in {elapsed:.1f} s", file=sys.stderr)
    return {"rows": rows, "summary": summary, "sensitivity": sens, "elapsed_s": elapsed}


if __name__ == "__main__":
    main()
