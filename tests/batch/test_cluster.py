"""A cluster the way one runs: `dask scheduler` and `dask worker` as separate processes,
used through `bayesjump batch --scheduler`."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from batchstudy import read_rows

from bayesjump.cli import main

DASK = str(Path(sys.executable).parent / "dask")


def _start(argv, log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    with log.open("w") as fh:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, env=env)


def test_batch_through_separate_scheduler_and_workers(study, tmp_path, capsys):
    sched_file = tmp_path / "scheduler.json"
    procs = [
        _start(
            [
                DASK,
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(sched_file),
            ],
            tmp_path / "scheduler.log",
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for i in range(2):
            procs.append(
                _start(
                    [
                        DASK,
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--name",
                        f"w{i}",
                    ],
                    tmp_path / f"worker{i}.log",
                )
            )
        from distributed import Client

        with Client(address, timeout=60) as client:  # workers start in seconds, or more
            client.wait_for_workers(2, timeout=120)
        out = tmp_path / "out"
        argv = ["batch", str(study.manifest), "-o", str(out), "--fit", "none", "--no-overlay"]
        assert main([*argv, "--scheduler", address, "--no-progress"]) == 0
        info = json.loads((out / "batch.json").read_text())
        assert info["engine"] == f"scheduler {address}"
        jumps = read_rows(out / "jumps.csv")
        got = {}
        for r in jumps:
            got.setdefault((r["subject"], r["trial"]), []).append(float(r["height_m"]))
        assert set(got) == set(study.truth_m)
        for k, heights in study.truth_m.items():
            assert all(abs(g - h) < 0.01 for g, h in zip(got[k], heights, strict=True))
        assert len({i["worker"] for i in info["items"]}) >= 1
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
