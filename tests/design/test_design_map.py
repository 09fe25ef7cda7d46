"""The model half of a design (MAP): slow, it compiles the model (`-m slow`)."""

from __future__ import annotations

import dataclasses

import pytest

from bayesjump.design import default_study, run_design
from bayesjump.simulate import Perturbations, Spread


@pytest.mark.slow
def test_map_design_beats_classic_and_covers():
    # paper 001's default case (fractal 2 px, 2.5 m): the model's LoA is about half the
    # classic's (experiments/accuracy), its 95 % intervals cover the simulated truth
    base = dataclasses.replace(
        default_study(),
        n_subjects=4,
        n_jumps=6,
        perturbations=Perturbations(noise="fractal", noise_px=2.0, size_noise_px=0.3),
        spread=Spread(),
    )
    res = run_design(base, replicates=3, method="map", seed=5)
    by = {r["method"]: r for r in res.rows}
    assert by["map"]["n_measured"] >= 0.9 * by["map"]["n_jumps"]
    assert by["map"]["loa_cm"] < 0.8 * by["classic"]["loa_cm"]
    assert 0.8 <= by["map"]["interval_coverage"] <= 1.0
    assert abs(by["map"]["bias_cm"]) < 0.1
