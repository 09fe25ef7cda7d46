"""The batch's fit stage is `bayesjump fit`'s: same tables from the same trajectories."""

from __future__ import annotations

import math

import pytest
from batchstudy import read_rows

from bayesjump.cli import main


def _same(a: list[dict], b: list[dict]) -> None:
    """Equal tables: text cells exactly, numbers to 1e-6 relative (the worker's XLA runs
    single-threaded, the reference on this process's devices: sums in another order)."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert list(ra) == list(rb)
        for k in ra:
            try:
                x, y = float(ra[k]), float(rb[k])
            except ValueError:
                assert ra[k] == rb[k], k
                continue
            assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-6), k


@pytest.mark.slow  # the MAP compiles for about 60 s on 2 cores, in a worker and here
def test_fit_by_study_equals_bayesjump_fit(study, cluster, tmp_path, capsys):
    sim = [r for r in read_rows(study.manifest) if r["subject"] != "V"]
    manifest = tmp_path / "m.csv"
    manifest.write_text(
        "subject,trial,path\n"
        + "".join(f"{r['subject']},{r['trial']},{study.folder / r['path']}\n" for r in sim)
    )
    c, _ = cluster
    out = tmp_path / "out"
    argv = ["batch", str(manifest), "-o", str(out), "--fit", "map", "--no-progress"]
    assert main([*argv, "--scheduler", c.scheduler_address]) == 0
    ref = tmp_path / "ref"
    assert main(["fit", str(manifest), "--method", "map", "-o", str(ref), "--no-progress"]) == 0
    _same(read_rows(out / "jumps.csv"), read_rows(ref / "jumps.csv"))
    _same(read_rows(out / "subjects.csv"), read_rows(ref / "subjects.csv"))
    assert (out / "fits" / "study" / "posterior.nc").stat().st_size > 0
    for r in read_rows(out / "jumps.csv"):  # and the simulated truth
        truth = study.truth_m[(r["subject"], r["trial"])][int(r["jump"]) - 1]
        assert abs(float(r["height_mean_m"]) - truth) < 0.01
