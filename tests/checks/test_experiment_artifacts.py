"""Smoke run of experiments/artifacts on a tiny budget (the full run is in its README)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bayesjump._io import load_script

RUN = Path(__file__).resolve().parents[2] / "experiments" / "artifacts" / "run.py"


def _load():
    return load_script(RUN)


def test_injected_artifacts_are_where_they_were_put():
    """A 2 cm head nod adds exactly 2 cm * px_per_m at its centre, nothing far away."""
    np = pytest.importorskip("numpy")
    mod = _load()
    t = np.arange(0, 2, 1 / 240)
    y0 = np.zeros_like(t)
    y = mod.inject(
        t, y0, "head_nod", 0.02, (0.5, 1.0), px_per_m=600.0, rng=np.random.default_rng(1)
    )
    assert np.max(np.abs(y)) == pytest.approx(12.0, rel=0.01)
    assert np.all(y[(t < 0.2) | (t > 1.4)] == pytest.approx(0.0, abs=1e-6))
    g = mod.inject(t, y0, "glitch", 0.01, (0.5, 1.0), px_per_m=600.0, rng=np.random.default_rng(2))
    assert 1 <= np.count_nonzero(g) <= 3 and np.max(np.abs(g)) == pytest.approx(6.0)
    assert mod._auc([2.0, 3.0], [1.0, 2.0]) == pytest.approx((1 + 1 + 1 + 0.5) / 4)


def test_artifact_study_smoke(tmp_path):
    mod = _load()
    rc = mod.main(["--n-trials", "2", "--n-draws", "100", "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["n_clean"] >= 1 and s["cells"]
    assert (tmp_path / "jumps.csv").exists() and (tmp_path / "roc.png").exists()
