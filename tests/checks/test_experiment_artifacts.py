"""Smoke run of experiments/artifacts on a tiny budget (the full run is in its README)."""

from __future__ import annotations

import json

import pytest

from experiments.artifacts import run as artifacts


def test_auc_counts_ties_half():
    assert artifacts._auc([2.0, 3.0], [1.0, 2.0]) == pytest.approx((1 + 1 + 1 + 0.5) / 4)


def test_artifact_study_smoke(tmp_path):
    rc = artifacts.main(["--n-trials", "2", "--n-draws", "100", "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["n_clean"] >= 1 and s["cells"]
    assert (tmp_path / "jumps.csv").exists() and (tmp_path / "roc.png").exists()
