"""A subject who lands nearer or farther than at take-off: never a silently wrong height.

Issue 24, item 3. Real subjects often land 5-15 cm nearer or farther from the camera
than they took off. Squat and drop jumps have their quiet standing only after the
landing, where the subject then stands: at the take-off distance plus the drift. The
CoM's vertical motion is the simulator's (:func:`bayesjump.simulate.simulate_trial`,
no noise, no drift); the depth and the noise are written here and the camera is the
tests' upright pinhole (``tests/helpers.py``: ``row = cy - f (Y - H_cam) / Z``,
``size = f side / Z``), independent of the model. Each fitted height must be covered
by its 95 % interval, or lie within :data:`Z_SILENT` posterior SDs of the truth, or
carry a flag (a reason the fit cannot vouch for it).
"""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest

from bayesjump.bayes import InferenceConfig, load_model_spec
from bayesjump.bayes.study import fit_study, jump_rows, prepare_study
from bayesjump.classic import ClassicConfig
from bayesjump.simulate import Perturbations, simulate_trial
from bayesjump.trajectory import Trajectory

from helpers import pinhole_row_px, pinhole_size_px

G = 9.81
W, H = 1080, 1920
F = (H / 2) / math.tan(math.radians(63.0) / 2)
CAM_H = 1.4  # above the standing CoM: the standing row depends on the distance
SIDE = 0.1
Z_SILENT = 4.0
"""A height off the truth by more than this many posterior SDs, with no flag, is silently
wrong. A calibrated 95 % interval misses 1 height in 20 (these tests check 8 per
method), 4 SD 6 in 100,000; the noise that absorbed a jump gave 135.8 cm [111, 167] for
42.8 cm, 6.5 SD off."""


def _trial(height_m, drift_m, *, standing, size, distance_m=2.0, seed=0):
    """One jump: the depth ramps by ``drift_m`` over the flight and stays there."""
    rng = np.random.default_rng(seed)
    traj, truth = simulate_trial(
        [height_m],
        standing_m=1.0,
        rng=rng,
        perturbations=Perturbations(distance_m=distance_m, noise="none"),
        fps=240.0,
        g=G,
    )
    t, Y = traj.t_s, traj.extra["Y_m"]
    tr = truth[0]
    frac = np.clip((t - tr["t_takeoff_s"]) / (tr["t_landing_s"] - tr["t_takeoff_s"]), 0.0, 1.0)
    Z = distance_m + drift_m * frac
    y = pinhole_row_px(Y - CAM_H, Z, focal_px=F, cy_px=H / 2) + 0.5 * rng.standard_normal(t.size)
    sz = None
    if size:
        sz = pinhole_size_px(Y - CAM_H, Z, side_m=SIDE, focal_px=F) + 0.2 * rng.standard_normal(
            t.size
        )
    keep = t >= (tr["t_takeoff_s"] - 0.45 if standing == "after" else 0.0)
    meta = {"image_w_px": str(W), "image_h_px": str(H), "focal_px": repr(F)}
    out = Trajectory(
        t_s=t[keep] - t[keep][0],
        x_px=np.full(int(keep.sum()), W / 2),
        y_px=y[keep],
        size_px=None if sz is None else sz[keep],
        meta=meta,
    )
    return out, tr["height_true_m"]


# (subject, standing side, drift): nearer and farther, 5-15 cm, squat-style and standing
CASES = (
    ("A", "after", -0.11),
    ("B", "after", +0.15),
    ("C", "before", -0.05),
    ("D", "before", +0.12),
)


def _study(size, cases=CASES):
    items, truth = [], {}
    for i, (subject, standing, drift) in enumerate(cases):
        traj, h = _trial(0.30 + 0.04 * i, drift, standing=standing, size=size, seed=i)
        items.append((subject, standing, traj, G))
        truth[subject] = h
    return items, truth


def _fit(method, size, cases=CASES, **cfg):
    items, truth = _study(size, cases)
    # the side the standing frames are on is the trial name (one classic config each)
    rows = []
    for standing in ("after", "before"):
        sel = [it for it in items if it[1] == standing]
        if not sel:
            continue
        prep = prepare_study(sel, classic_config=ClassicConfig(standing=standing))
        res = fit_study(
            prep,
            load_model_spec("hierarchical"),
            method=method,
            key=jax.random.key(3),
            config=InferenceConfig(**cfg),
            retry=True,
        )
        rows += jump_rows(prep, res)
    return rows, truth


def _check(rows, truth):
    assert len(rows) == len(truth)
    silent = []
    for r in rows:
        h = truth[r["subject"]]
        covered = r["height_lo_m"] <= h <= r["height_hi_m"]
        near = abs(r["height_mean_m"] - h) <= Z_SILENT * r["height_sd_m"]
        if not (covered or near or r["flag"]):
            silent.append(
                (
                    r["subject"],
                    h,
                    r["height_mean_m"],
                    r["height_sd_m"],
                    r["height_lo_m"],
                    r["height_hi_m"],
                )
            )
    assert not silent, f"silently wrong heights (subject, truth, mean, sd, lo, hi): {silent}"


def test_map_forward_travel_with_size_is_covered_or_flagged():
    _check(*_fit("map", True))


@pytest.mark.slow
def test_map_forward_travel_rows_only_is_covered_or_flagged():
    _check(*_fit("map", False))


@pytest.mark.slow
def test_svi_forward_travel_with_size_is_covered_or_flagged():
    _check(*_fit("svi", True, svi_steps=3000))


@pytest.mark.slow
def test_svi_forward_travel_rows_only_is_covered_or_flagged():
    # SVI's mean-field SD (1 mm) is far too narrow around the mode's 4 mm error on
    # subject B (rows only, pitch weakly pinned); the variational check flags it
    rows, truth = _fit("svi", False, svi_steps=3000)
    assert all("variational approximation fails its check" in r["flag"] for r in rows)
    _check(rows, truth)


@pytest.mark.slow
def test_nuts_squat_jump_landing_nearer_with_size_is_covered_or_flagged():
    # the case: standing only after the landing, 11 cm nearer, sizes tracked
    cfg = dict(num_warmup=150, num_samples=150, num_chains=2)
    _check(*_fit("nuts", True, CASES[:1], **cfg))


@pytest.mark.slow
@pytest.mark.parametrize("size", [False, True], ids=["rows", "rows+size"])
def test_nuts_forward_travel_is_covered_or_flagged(size):
    _check(*_fit("nuts", size, num_warmup=400, num_samples=400, num_chains=2))
