"""Fixtures of the batch tests: a small study and one shared 2-worker LocalCluster
(started once: worker start-up costs seconds)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # tests/batch/batchstudy.py

from batchstudy import Study, read_rows, render_video

from bayesjump.cli import main


@pytest.fixture(scope="session")
def study(tmp_path_factory) -> Study:
    """Two rendered videos of subject V and two simulated trajectories (subjects 1, 2)."""
    folder = tmp_path_factory.mktemp("study")
    assert main(["simulate", "--n", "2", "--seed", "7", "--quiet", "-o", str(folder / "sim")]) == 0
    truth: dict = {}
    rows = []
    for r in read_rows(folder / "sim" / "manifest.csv"):
        rows.append((r["subject"], r["trial"], f"sim/{r['path']}"))
    for t in read_rows(folder / "sim" / "truth.csv"):
        truth.setdefault((t["subject"], t["trial"]), []).append(float(t["height_true_m"]))
    videos = []
    for trial, (heights, seed) in enumerate((((0.30,), 1), ((0.22, 0.35), 2)), start=1):
        name = f"V_{trial}.mp4"
        truth[("V", str(trial))] = render_video(folder / name, heights, seed=seed)
        rows.append(("V", str(trial), name))
        videos.append(("V", str(trial)))
    manifest = folder / "manifest.csv"
    manifest.write_text("subject,trial,path\n" + "".join(f"{s},{t},{p}\n" for s, t, p in rows))
    return Study(folder, manifest, truth, tuple(videos))


@pytest.fixture(scope="session")
def cluster():
    """A LocalCluster of 2 worker processes (one thread each), as `bayesjump batch` makes."""
    from distributed import Client

    from bayesjump.batch.engine import local_cluster

    c = local_cluster(2)
    client = Client(c)
    yield c, client
    client.close()
    c.close()


@pytest.fixture(scope="session")
def batch_out(study, cluster, tmp_path_factory) -> Path:
    """The study run once by `bayesjump batch --fit none` on the shared cluster."""
    out = tmp_path_factory.mktemp("batch") / "out"
    c, _ = cluster
    argv = ["batch", str(study.manifest), "-o", str(out), "--fit", "none", "--no-progress"]
    assert main([*argv, "--scheduler", c.scheduler_address]) == 0
    return out
