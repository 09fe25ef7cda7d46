"""`bayesjump batch` on a 2-worker LocalCluster: the merged tables are the one-by-one
runs' tables, the heights are the rendered and simulated truth, and a rerun skips."""

from __future__ import annotations

import json
import subprocess
import sys

from batchstudy import read_rows

from bayesjump.cli import main


def _batch(study, out, cluster, *extra):
    c, _ = cluster
    argv = ["batch", str(study.manifest), "-o", str(out), "--fit", "none", "--no-progress"]
    return main([*argv, "--scheduler", c.scheduler_address, *extra])


def _one_by_one(study, tmp_path) -> list[dict]:
    """`bayesjump analyze PATH -o` per manifest row, with subject and trial in front."""
    rows = []
    for i, m in enumerate(read_rows(study.manifest)):
        out = tmp_path / f"one_{i}.csv"
        assert main(["analyze", str(study.folder / m["path"]), "-o", str(out)]) == 0
        rows += [{"subject": m["subject"], "trial": m["trial"], **r} for r in read_rows(out)]
    return rows


def test_merged_tables_equal_one_by_one_and_truth(study, batch_out, tmp_path, capsys):
    out = batch_out
    merged = read_rows(out / "jumps.csv")
    assert merged == _one_by_one(study, tmp_path)  # every column, as text
    for (subject, trial), heights in study.truth_m.items():
        got = [
            float(r["height_m"]) for r in merged if (r["subject"], r["trial"]) == (subject, trial)
        ]
        assert len(got) == len(heights)
        # rendered videos: tracking noise of a 360 x 640 frame; simulated: exact
        tol = 0.01 if subject == "V" else 1e-6
        assert all(abs(g - h) < tol for g, h in zip(got, heights, strict=True))
    for subject, trial in study.videos:
        folder = out / "recordings" / subject / trial
        assert (folder / "overlay.mp4").stat().st_size > 1000
        assert (folder / "trajectory.csv").is_file()
    assert read_rows(out / "failures.csv") == []
    subj = {r["subject"]: r for r in read_rows(out / "subjects.csv")}
    assert subj["V"]["n_trials"] == "2" and subj["V"]["n_jumps"] == "3"
    info = json.loads((out / "batch.json").read_text())
    assert info["n_items"] == 4 and info["n_failed"] == 0
    assert {"bayesjump", "dask", "distributed"} <= set(info["versions"])
    assert all(i["seconds"] > 0 and i["status"] == "ok" for i in info["items"])


def test_rerun_skips_unchanged_and_redoes_changed(study, batch_out, cluster, tmp_path, capsys):
    """The keys are of the files' contents: a moved study and its output rerun as is."""
    import shutil

    src = tmp_path / "study"
    shutil.copytree(study.folder, src)
    moved = type(study)(src, src / "manifest.csv", study.truth_m, study.videos)
    out = tmp_path / "out"
    shutil.copytree(batch_out, out)
    first = (out / "jumps.csv").read_text()
    assert _batch(moved, out, cluster) == 0
    info = json.loads((out / "batch.json").read_text())
    assert info["n_skipped"] == 4
    assert (out / "jumps.csv").read_text() == first
    # a changed file: only its item runs again; its rows are replaced, not added
    sim = sorted((src / "sim" / "trials").glob("*.csv"))[0]
    text = sim.read_text()
    sim.write_text(
        text.replace("# source", "# note: edited\n# source", 1)
        if "# source" in text
        else "# note: edited\n" + text
    )
    assert _batch(moved, out, cluster) == 0
    info = json.loads((out / "batch.json").read_text())
    assert info["n_skipped"] == 3
    assert (out / "jumps.csv").read_text() == first


def test_batch_modules_import_no_jax():
    code = "import sys, bayesjump.batch, bayesjump.batch.work; print('jax' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "False"  # a worker sets JAX's devices before it loads it
