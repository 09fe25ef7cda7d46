"""Smoke run of experiments/paper001 with a tiny population (the full run is N = 2000)."""

from __future__ import annotations

import math

import pytest

from experiments.paper001 import run as paper001


def _load():
    return paper001


TINY = """
n = 40
seed = 1
fps = 240
g = 9.81
vfov_deg = 63
image_w_px = 1080
image_h_px = 1920
camera_height_m = 1.0
quiet_before_s = 1.5
fractal_base_hz = 5.0
standing = "quiet"
default_distance_m = 2.5
close_distance_m = 1.0
base_hz_sensitivity = []
noise_kinds = ["gaussian", "fractal"]
noise_px = [0, 2, 10]
distances_m = [1.0, 2.5]
distance_noise_px = 2.0
pitch_deg = [-10, 0, 10]
drift_cm = [-30, 0, 30]
distortion_pct = [-10, 0, 10]
combined = [0, 3, 10]
[com_conventions]
low = -0.20
"""


def test_paper001_smoke(tmp_path):
    mod = _load()
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    out = mod.main(["--config", str(cfg), "--out", str(tmp_path)])
    rows = {(r["sweep"], r["x"]): r for r in out["rows"]}
    # Unperturbed jumps reconstruct exactly (issue 3: < 1e-6 m for every jump).
    clean = rows[("noise_fractal", 0)]
    assert clean["n_ok"] == 40 and abs(clean["bias_cm"]) < 1e-4 and clean["loa_cm"] < 1e-4
    # Noise widens the limits of agreement; drift away from the camera overestimates.
    assert rows[("noise_fractal", 10)]["loa_cm"] > rows[("noise_fractal", 2)]["loa_cm"] > 0.1
    assert rows[("driftlow_d2.5", 30)]["bias_cm"] > 0.5
    names = {r["quantity"] for r in out["summary"]}
    assert {"loa_fractal2_d2.5", "icc_combined3", "icc_combined10"} <= names
    assert all(math.isfinite(r["ours"]) for r in out["summary"])
    for f in ("points.csv", "summary.csv", "fig3.png", "fig4.png", "conventions.png"):
        assert (tmp_path / f).stat().st_size > 0


@pytest.mark.slow
def test_paper001_full(tmp_path):
    out = _load().main(["--out", str(tmp_path)])
    s = {r["quantity"]: r for r in out["summary"]}
    assert 0.75 < s["loa_fractal2_d2.5"]["ratio"] < 1.25
