"""experiments/design/run.py runs (tiny) and compares against paper 001's numbers."""

from __future__ import annotations

import math

from experiments.design import run as design_run


def test_paper001_comparison_runs_tiny(tmp_path):
    exp = design_run
    rows = exp.main(["--quick", "--replicates", "2", "--out", str(tmp_path)])
    names = {r["quantity"] for r in rows}
    assert set(exp.PAPER) <= names
    for r in rows:
        if r["quantity"] in exp.PAPER:
            assert r["paper"] == exp.PAPER[r["quantity"]]
            assert math.isfinite(r["design"]) and r["design"] > 0
    assert (tmp_path / "comparison.csv").is_file()
