"""Smoke runs of the calibration and accuracy experiments with a tiny budget."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _load(rel: str):
    spec = importlib.util.spec_from_file_location(Path(rel).stem, REPO / rel)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_calibration_smoke(tmp_path):
    mod = _load("experiments/calibration/calibrate.py")
    cells = mod.main(
        [
            "--out",
            str(tmp_path),
            "--max-cells",
            "1",
            "--replicates",
            "1",
            "--subjects",
            "1",
            "--jumps",
            "2",
            "--method",
            "map",
        ]
    )
    assert len(cells) == 1 and cells[0]["n_jumps"] == 2
    assert 0.0 <= cells[0]["coverage_95"] <= 1.0
    assert (tmp_path / "cells.csv").is_file() and (tmp_path / "ranks.csv").is_file()


@pytest.mark.slow  # ~45 s of compilation on two cores; the calibration smoke run stays
def test_accuracy_smoke(tmp_path):
    mod = _load("experiments/accuracy/accuracy.py")
    s = mod.main(
        [
            "--out",
            str(tmp_path),
            "--studies",
            "1",
            "--subjects",
            "1",
            "--jumps",
            "3",
            "--method",
            "map",
        ]
    )
    assert s["noise_jumps"] == 3 and s["drift_jumps"] == 3
    assert json.loads((tmp_path / "summary.json").read_text())["classic_loa_cm"] > 0
