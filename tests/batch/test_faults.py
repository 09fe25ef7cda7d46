"""A batch under faults: bad inputs, a worker killed mid-item, an unreachable scheduler."""

from __future__ import annotations

import json
import os
import signal
import socket
import threading
import time

from batchstudy import read_rows

from bayesjump.batch import BatchOptions, FitOptions, read_items, run_batch, write_outputs
from bayesjump.batch.engine import Engine
from bayesjump.cli import main


def test_bad_inputs_land_in_failures_and_the_rest_finish(study, cluster, tmp_path, capsys):
    (tmp_path / "notes.mp4").write_text("not a video")
    (tmp_path / "bad.csv").write_text("t_s,x_px,y_px\n0,1,oops\n")
    sim = read_rows(study.manifest)[0]
    manifest = tmp_path / "m.csv"
    manifest.write_text(
        "subject,trial,path\n"
        f"1,1,{study.folder / sim['path']}\n"
        "X,1,missing.mp4\n"
        "X,2,notes.mp4\n"
        "X,3,bad.csv\n"
    )
    out = tmp_path / "out"
    c, _ = cluster
    argv = ["batch", str(manifest), "-o", str(out), "--fit", "none", "--no-progress"]
    code = main([*argv, "--scheduler", c.scheduler_address])
    err = capsys.readouterr().err
    assert code == 1 and "3 of 4 task(s) failed" in err
    failures = {r["item"]: r["reason"] for r in read_rows(out / "failures.csv")}
    assert set(failures) == {f"subject X, trial {t}" for t in (1, 2, 3)}
    assert "no such file" in failures["subject X, trial 1"]
    assert "notes.mp4" in failures["subject X, trial 2"]
    assert "bad.csv" in failures["subject X, trial 3"] and "oops" in failures["subject X, trial 3"]
    assert all("\n" not in r for r in failures.values())
    jumps = read_rows(out / "jumps.csv")
    assert {(r["subject"], r["trial"]) for r in jumps} == {("1", "1")}
    assert len(jumps) == len(study.truth_m[("1", "1")])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_one_line_exit_2_before_work(study, tmp_path, capsys):
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{_free_port()}"  # nothing listens there
    code = main(["batch", str(study.manifest), "-o", str(out), "--scheduler", address])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("bayesjump batch: error: cannot reach the Dask scheduler at")
    assert address in err[0]
    assert not out.exists() or not any(out.iterdir())


def test_killed_worker_item_retried_nothing_lost_or_twice(study, cluster, tmp_path):
    """SIGKILL the worker running a video item: the scheduler reruns it on a worker."""
    _, client = cluster
    rows, _ = read_items(study.manifest)
    options = BatchOptions(overlay=False, fit=FitOptions(method="none"))
    out = tmp_path / "out"
    engine = Engine.of_client(client, "test cluster")
    result = {}
    runner = threading.Thread(
        target=lambda: result.update(summary=run_batch(rows, options, out, engine))
    )
    runner.start()
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and time.monotonic() < deadline:
        for addr, keys in client.processing().items():
            if any(str(k).startswith("item-V-2-") for k in keys):  # a 2-jump video
                time.sleep(0.5)  # mid-item: tracking takes seconds
                pid = client.run(os.getpid, workers=[addr])[addr]
                os.kill(pid, signal.SIGKILL)
                killed = pid
                break
        time.sleep(0.05)
    runner.join(timeout=300)
    assert killed is not None and not runner.is_alive()
    summary = result["summary"]
    write_outputs(rows, summary, options, out)
    rec = next(r for r in summary.items if (r["subject"], r["trial"]) == ("V", "2"))
    assert rec["status"] == "ok" and not rec["worker"].endswith(f":{killed}")
    jumps = read_rows(out / "jumps.csv")
    keys = [(r["subject"], r["trial"], r["jump"]) for r in jumps]
    assert len(keys) == len(set(keys))  # nothing twice
    expected = {(s, t, str(j + 1)) for (s, t), hs in study.truth_m.items() for j in range(len(hs))}
    assert set(keys) == expected  # nothing lost
    assert json.loads((out / "batch.json").read_text())["n_failed"] == 0


def test_a_busy_dashboard_port_does_not_stop_the_local_cluster():
    # two batches started at once both wanted Dask's fixed port 8787
    import socket
    import warnings

    from bayesjump.batch.engine import local_cluster

    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        s.bind(("0.0.0.0", 8787))
        s.listen()
    except OSError:
        pass  # already taken by someone else: busy either way
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)  # "port 8787 is already in use"
            c = local_cluster(1)
        try:
            assert c.scheduler_address.startswith("tcp://")
        finally:
            c.close()
    finally:
        s.close()
