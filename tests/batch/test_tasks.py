"""`bayesjump.batch.run_tasks`: independent calls in input order, a failing item as a
record, the same results here and on a 2-worker LocalCluster; and the calibration grid
run through it equals its serial run."""

from __future__ import annotations

import math
import time

import pytest
from batchstudy import read_rows

from bayesjump.batch import run_tasks
from bayesjump.batch.engine import Engine

ITEMS = [4.0, -1.0, 9.0, 0.25]
ROOTS = [2.0, None, 3.0, 0.5]  # sqrt by hand; -1 has none (math.sqrt raises ValueError)


def _check(results):
    assert [r.index for r in results] == [0, 1, 2, 3]
    assert [r.value for r in results] == ROOTS
    assert [r.status for r in results] == ["ok", "failed", "ok", "ok"]
    bad = results[1]
    assert not bad.ok and bad.error == "ValueError" and "math domain error" in bad.reason


def test_serial_keeps_order_and_records_the_failure():
    seen = []
    results = run_tasks(math.sqrt, ITEMS, workers=1, on_result=seen.append)
    _check(results)
    assert seen == results  # one after the other, in this process


def test_on_cluster_same_results(cluster):
    _, client = cluster
    seen = []
    results = run_tasks(math.sqrt, ITEMS, engine=Engine.of_client(client), on_result=seen.append)
    _check(results)
    assert sorted(r.index for r in seen) == [0, 1, 2, 3]
    assert len({r.worker for r in results}) >= 1 and all(r.seconds >= 0 for r in results)
    assert run_tasks(math.sqrt, [], engine=Engine.of_client(client)) == []


# what a study's seed fixes to the bit: the simulated study, its classic fit, the scoring
EXACT = {"subject", "trial", "jump", "true_m", "classic_m", "focal_header_log_err"}
EXACT |= {"cell", "replicate", "inside", "n_jumps", "failed_studies", "coverage_95"}


def _same(got: list[dict], want: list[dict], *, skip=("seconds",)) -> None:
    """Equal rows: the seed's columns as text, the fit's to XLA's rounding (rel. 1e-4)."""
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.keys() == w.keys()
        for k in w:
            if k in skip:
                continue
            if k in EXACT or not w[k].replace(".", "").replace("-", "").replace("e", "").isdigit():
                assert g[k] == w[k], k
            else:
                assert float(g[k]) == pytest.approx(float(w[k]), rel=1e-4, abs=1e-9), k


@pytest.mark.slow  # two MAP fits in each run, compiled on each worker: ~1-2 min on 2 cores
def test_calibration_grid_on_cluster_equals_serial(cluster, tmp_path):
    """Same studies and same fits; the optimum agrees to XLA's rounding, which differs
    between a single-threaded one-device worker and this process (README)."""
    from experiments.calibration import calibrate

    c, _ = cluster
    tiny = ["--max-cells", "1", "--replicates", "2", "--subjects", "2", "--jumps", "2"]
    tiny += ["--method", "map"]
    serial, par = tmp_path / "serial", tmp_path / "par"
    calibrate.main([*tiny, "--out", str(serial)])
    calibrate.main([*tiny, "--out", str(par), "--scheduler", c.scheduler_address])
    ranks = read_rows(serial / "ranks.csv")
    assert len(ranks) == 2 * 2 * 2 and {r["replicate"] for r in ranks} == {"0", "1"}
    _same(read_rows(par / "ranks.csv"), ranks)
    cells = read_rows(serial / "cells.csv")
    assert cells[0]["n_jumps"] == "8" and cells[0]["failed_studies"] == "0"
    _same(read_rows(par / "cells.csv"), cells)


def test_worker_env_gives_workers_one_device_after_jax_is_loaded_here(monkeypatch):
    """On importing JAX this process set one device per core in its own ``XLA_FLAGS``;
    its workers must get one device each, and a count the user set stays theirs."""
    import bayesjump._jax as setup
    from bayesjump.batch import worker_env

    monkeypatch.setenv("XLA_FLAGS", "--xla_force_host_platform_device_count=2")
    monkeypatch.setattr(setup, "CALLER_XLA_FLAGS", "")
    assert "--xla_force_host_platform_device_count=1" in worker_env()["XLA_FLAGS"].split()
    monkeypatch.setattr(setup, "CALLER_XLA_FLAGS", "--xla_force_host_platform_device_count=3")
    flags = worker_env()["XLA_FLAGS"].split()
    assert "--xla_force_host_platform_device_count=3" in flags
    assert "--xla_force_host_platform_device_count=1" not in flags


def test_map_tasks_is_map_here_and_on_the_cluster(cluster):
    from bayesjump.batch import map_tasks

    c, _ = cluster
    good = [4.0, 9.0, 0.25]
    assert list(map_tasks(math.sqrt, good)) == [2.0, 3.0, 0.5]
    assert list(map_tasks(math.sqrt, good, scheduler=c.scheduler_address)) == [2.0, 3.0, 0.5]
    with pytest.raises(ValueError, match="math domain error"):  # a bug stops the loop
        list(map_tasks(math.sqrt, [4.0, -1.0], scheduler=c.scheduler_address))


def _bitwise_but_rounding(got: list[dict], want: list[dict]) -> None:
    """The same rows: every key and every non-float value equal, floats to 1e-12
    (relative): a worker's XLA and BLAS use one thread and one device, and sum in
    another order than this process (NaN equals NaN)."""
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.keys() == w.keys()
        for k in w:
            if isinstance(w[k], float):
                assert g[k] == pytest.approx(w[k], rel=1e-12, abs=0, nan_ok=True), k
            else:
                assert g[k] == w[k], k


def test_artifact_trials_on_cluster_equal_serial(cluster):
    """Each trial draws from its own seed: the same trials, jumps, artifacts, classic
    fits and scores on 2 workers."""
    import tomllib
    from pathlib import Path

    from bayesjump.batch import map_tasks
    from bayesjump.simulate.artifacts import artifact_trial

    conf = Path(__file__).parents[2] / "experiments" / "artifacts" / "config.toml"
    cfg = {**tomllib.loads(conf.read_text()), "n_draws": 50}
    tasks = [(cfg, t) for t in range(4)]
    serial = [artifact_trial(t) for t in tasks]
    rows = [r for rows, _ in serial for r in rows]
    assert len(rows) >= 8  # 4 jumps a trial, most detected
    c, _ = cluster
    par = list(map_tasks(artifact_trial, tasks, scheduler=c.scheduler_address))
    assert [note for _, note in par] == [note for _, note in serial]
    _bitwise_but_rounding([r for rows, _ in par for r in rows], rows)


def test_design_sweep_on_cluster_equals_serial(cluster):
    """Every replicate study has its own seed: the same jumps and metrics on 2 workers."""
    from functools import partial

    from bayesjump.batch import map_tasks
    from bayesjump.design import default_study, run_design

    c, _ = cluster
    base = default_study()
    vary = [("distance_m", [1.5, 3.0])]
    serial = run_design(base, vary, replicates=2, method="classic", seed=3)
    par = run_design(
        base,
        vary,
        replicates=2,
        method="classic",
        seed=3,
        map_studies=partial(map_tasks, scheduler=c.scheduler_address),
    )
    assert len(serial.jumps) == 2 * 2 * base.n_subjects * base.n_jumps
    _bitwise_but_rounding(par.jumps, serial.jumps)
    _bitwise_but_rounding(par.rows, serial.rows)
    _bitwise_but_rounding(par.sample_size, serial.sample_size)


def _worker_settings() -> tuple:
    import os

    import dask

    return (
        dask.config.get("distributed.worker.profile.enabled"),
        dask.config.get("distributed.admin.system-monitor.interval"),
        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
    )


def test_local_cluster_workers_run_without_profiler_and_malloc_trim(cluster):
    """As set, and still so in a worker its nanny restarts after a SIGKILL."""
    import os
    import signal

    _, client = cluster
    assert set(client.run(_worker_settings).values()) == {(False, "5s", None)}
    victim = next(iter(client.run(os.getpid).values()))
    os.kill(victim, signal.SIGKILL)
    deadline = time.monotonic() + 60
    while True:
        pids = client.run(os.getpid, on_error="ignore").values()
        if victim not in pids and len(pids) == 2:
            break
        assert time.monotonic() < deadline, "the nanny did not restart the worker"
        time.sleep(0.5)
    assert set(client.run(_worker_settings).values()) == {(False, "5s", None)}
