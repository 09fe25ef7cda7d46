"""The Dask side of a batch: the cluster, the worker set-up, and the run itself.

A ``LocalCluster`` of worker processes (one per core, one thread each) by default, or
an existing cluster through its scheduler's address. Every worker gets one XLA CPU
device and single-threaded XLA, BLAS and OpenCV, so that N workers on N cores do not
oversubscribe them (:data:`WORKER_ENV`); the JAX persistent compilation cache
(``bayesjump._jax``) is shared by the workers of one machine, so a fit compiled once
is loaded by the others.

:func:`run_batch` hands the recordings to the workers, the fit of a study (or of a
subject) as soon as its recordings are done, reports progress, and merges the tables
from the per-task folders at the end: a rerun, or a task that ran twice because its
worker died, gives the same tables, with no row twice and none lost.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from bayesjump import __version__
from bayesjump.batch.items import BatchOptions, fit_groups, fit_key, item_key, slug
from bayesjump.batch.work import (
    FIT_RECORD,
    ITEM_RECORD,
    JUMPS,
    process_fit,
    process_item,
    read_record,
)
from bayesjump.errors import InputError
from bayesjump.manifest import ManifestRow

__all__ = ["WORKER_ENV", "BatchSummary", "Engine", "connect", "run_batch", "worker_env"]

WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENCV_FOR_THREADS_NUM": "1",
}
"""Thread limits of a worker process (besides ``XLA_FLAGS``, see :func:`worker_env`)."""

XLA_WORKER_FLAGS = (
    "--xla_force_host_platform_device_count=1",
    "--xla_cpu_multi_thread_eigen=false",
    "intra_op_parallelism_threads=1",
)

WORKER_CONFIG = {
    "distributed": {
        "worker": {"profile": {"enabled": False}},
        "admin": {"system-monitor": {"interval": "5s"}},
    }
}
"""Dask settings of a local worker (why: :func:`local_cluster`), handed to its nanny,
which keeps them for a worker it restarts."""

CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a scheduler given by address."""


def worker_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment of a worker process: one XLA device, one thread everywhere.

    ``XLA_FLAGS`` keeps the caller's own flags; a device count already set is kept
    (the one the user set: not the one ``bayesjump._jax`` sets for this process, one
    device per core, which a worker on one core must not inherit).
    The JAX cache folder (``BAYESJUMP_JAX_CACHE``) is passed on where it is set.
    """
    env = dict(base if base is not None else os.environ)
    jax_setup = sys.modules.get("bayesjump._jax")
    if base is None and jax_setup is not None:
        # this process set its own device count (one per core) on importing JAX
        env["XLA_FLAGS"] = jax_setup.CALLER_XLA_FLAGS
    flags = env.get("XLA_FLAGS", "")
    for f in XLA_WORKER_FLAGS:
        if f.split("=")[0] not in flags:
            flags = f"{flags} {f}".strip()
    out = {**WORKER_ENV, "XLA_FLAGS": flags}
    if "BAYESJUMP_JAX_CACHE" in env:
        out["BAYESJUMP_JAX_CACHE"] = env["BAYESJUMP_JAX_CACHE"]
    return out


def local_cluster(n_workers: int):
    """A ``LocalCluster`` of ``n_workers`` processes, one thread each, set up for bayesjump.

    Without Dask's default ``MALLOC_TRIM_THRESHOLD_=65536`` in the workers' environment:
    setting it turns off glibc's adaptive mmap threshold, so every decoded frame is
    mapped and unmapped again, and tracking a video ran 2.5-3.5 times slower (0.4-0.7 s
    against 1.3-1.6 s for one 360 x 640 clip). Without the workers' statistical
    profiler (a stack sample every 10 ms, for a dashboard nobody watches here) and with
    the system monitor every 5 s instead of 0.5 s: an idle worker then takes 1.9-2.0 %
    of a core instead of 3.5 % (0.38-0.41 s against 0.71 s of CPU in 20 s).
    """
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        return LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            # a port the OS picks: even without a dashboard the scheduler serves HTTP,
            # and on Dask's fixed 8787 two batches started at once collide
            dashboard_address=":0",
            silence_logs=logging.ERROR,
            env=worker_env(),
            # the whole configuration: the workers' own, and kept on a restart
            config=dask.config.merge(dask.config.config, WORKER_CONFIG),
        )


def usable_cores() -> int:
    """The CPU cores this process may run on (as ``bayesjump._jax`` counts them)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _setup_worker(env: dict[str, str]) -> dict[str, str]:
    """On a worker: apply :func:`worker_env` unless JAX is already imported there."""
    if "jax" in sys.modules:
        return {"jax": "already imported: device count and threads left as they were"}
    for k, v in env.items():
        if k == "XLA_FLAGS" or k not in os.environ:
            os.environ[k] = v
    return {"jax": "set up", "XLA_FLAGS": os.environ["XLA_FLAGS"]}


def _worker_facts() -> dict[str, object]:
    import bayesjump

    return {"bayesjump": bayesjump.__version__, "pid": os.getpid()}


class Engine:
    """Where a batch runs: a running cluster (by address) or a LocalCluster started on
    first use (a rerun with nothing to do starts none).

    ``client`` is the Dask client (the cluster is started or joined, the workers
    checked and set up, when it is first asked for); ``close`` ends what was started.
    """

    def __init__(self, scheduler: str | None = None, *, workers: int | None = None):
        self.scheduler = scheduler
        self.n_workers = workers or usable_cores()
        self._client = None
        self._cluster = None
        if scheduler:
            self.description = f"scheduler {scheduler}"
            self._connect()  # an unreachable scheduler fails before any work
        else:
            self.description = f"LocalCluster of {self.n_workers} worker process(es)"

    def _connect(self) -> None:
        from distributed import Client

        logging.getLogger("distributed").setLevel(logging.ERROR)
        if self.scheduler:
            try:
                client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError, ValueError) as exc:
                why = " ".join(str(exc).split())[:200] or type(exc).__name__
                raise InputError(
                    f"cannot reach the Dask scheduler at {self.scheduler} ({why}); start one "
                    "with `dask scheduler` and workers with `dask worker ADDRESS`, or leave "
                    "out --scheduler to run on this machine"
                ) from None
            try:
                client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            except TimeoutError:
                client.close()
                raise InputError(
                    f"the Dask scheduler at {self.scheduler} has no workers; start some with "
                    f"`dask worker {self.scheduler}`"
                ) from None
        else:
            self._cluster = local_cluster(self.n_workers)
            client = Client(self._cluster)
        self._client = client
        try:
            facts = client.run(_worker_facts)
            other = {a: f["bayesjump"] for a, f in facts.items() if f["bayesjump"] != __version__}
            if other:
                raise InputError(
                    f"{len(other)} worker(s) run another bayesjump version "
                    f"({', '.join(sorted(set(other.values())))}) than this one "
                    f"({__version__}); install the same version on every worker"
                )
            self.worker_setup = client.run(_setup_worker, worker_env())
        except BaseException:
            self.close()
            raise

    @classmethod
    def of_client(cls, client, description: str = "given Dask client") -> Engine:
        """An engine on a client the caller made (and closes), its workers set up."""
        engine = cls.__new__(cls)
        engine.scheduler, engine.n_workers = None, len(client.scheduler_info()["workers"])
        engine._client, engine._cluster, engine.description = client, None, description
        engine.worker_setup = client.run(_setup_worker, worker_env())
        return engine

    @property
    def client(self):
        if self._client is None:
            self._connect()
        return self._client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


@contextlib.contextmanager
def connect(scheduler: str | None = None, *, workers: int | None = None) -> Iterator[Engine]:
    """The :class:`Engine` of ``scheduler`` (or of a local cluster), closed at the end.

    Raises
    ------
    InputError
        The scheduler cannot be reached, has no workers, or runs another bayesjump
        version than this one (before any work).
    """
    engine = Engine(scheduler, workers=workers)
    try:
        yield engine
    finally:
        engine.close()


@dataclass
class BatchSummary:
    """What a batch did: per-task records, failures, timings."""

    items: list[dict] = field(default_factory=list)
    fits: list[dict] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def failures(self) -> list[dict]:
        return [r for r in [*self.items, *self.fits] if r.get("status") != "ok"]


def _fmt_s(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = round(s)
    return (
        f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


class _Progress:
    """Done, failed, skipped and time left for the whole batch (items and fits)."""

    def __init__(self, total: int, say: Callable[[str], None]):
        self.total, self.say = total, say
        self.done = self.failed = self.skipped = 0
        self.t0 = time.perf_counter()

    def tick(self, record: dict, *, skipped: bool = False) -> None:
        if skipped:
            self.skipped += 1
        elif record.get("status") == "ok":
            self.done += 1
        else:
            self.failed += 1
        finished = self.done + self.failed
        n = finished + self.skipped
        left = self.total - n
        rate = (time.perf_counter() - self.t0) / finished if finished else math.nan
        what = (
            f"fit {record['fit']}"
            if "fit" in record
            else f"subject {record['subject']}, trial {record['trial']}"
        )
        status = "skipped (unchanged)" if skipped else record.get("status", "?")
        self.say(
            f"[{n}/{self.total}] {what}: {status} | done {self.done}, failed {self.failed}, "
            f"skipped {self.skipped}, about {_fmt_s(rate * left if left else 0.0)} left"
        )


def _fresh(record: dict | None, key: str, folder: Path) -> bool:
    if not record or record.get("key") != key or record.get("status") != "ok":
        return False
    return all((folder / f).is_file() for f in record.get("outputs", [JUMPS]))


def _lost(exc: BaseException, what: dict) -> dict:
    why = " ".join(str(exc).split())[:300] or type(exc).__name__
    return {**what, "status": "failed", "reason": f"{type(exc).__name__}: {why}"}


def run_batch(
    rows: Sequence[ManifestRow],
    options: BatchOptions,
    out_dir: str | Path,
    engine: Engine,
    *,
    say: Callable[[str], None] = lambda s: None,
) -> BatchSummary:
    """Run every recording, then each fit, on the engine's cluster.

    Returns the records (the merged files are written by
    :func:`bayesjump.batch.merge.write_outputs`).
    """
    from distributed import as_completed

    out = Path(out_dir)
    t0 = time.perf_counter()
    fo = options.fit
    groups = fit_groups(rows, fo.by) if fo.method != "none" else []
    n_total = len(rows) + len(groups)
    progress = _Progress(n_total, say)
    run_id = uuid.uuid4().hex[:8]

    keys: dict[tuple[str, str], str] = {}
    records: dict[tuple[str, str], dict] = {}
    futures = {}
    for r in rows:
        k = item_key(r, options)
        folder = out / "recordings" / slug(r.subject, r.trial)
        keys[(r.subject, r.trial)] = k
        old = read_record(folder / ITEM_RECORD)
        if _fresh(old, k, folder):
            records[(r.subject, r.trial)] = {**old, "skipped": True}
            progress.tick(old, skipped=True)
            continue
        fut = engine.client.submit(
            process_item,
            r,
            k,
            options,
            str(folder),
            key=f"item-{slug(r.subject, r.trial).replace('/', '-')}-{run_id}",
            pure=False,
        )
        futures[fut] = ("item", r)

    fit_records: dict[str, dict] = {}
    pending = {name: members for name, members in groups}

    def submit_ready_fits(ac) -> None:
        for name in list(pending):
            members = pending[name]
            if not all((m.subject, m.trial) in records for m in members):
                continue
            del pending[name]
            recs = [records[(m.subject, m.trial)] for m in members]
            fk = fit_key(
                [
                    keys[(m.subject, m.trial)] + ":" + str(rec.get("status"))
                    for m, rec in zip(members, recs, strict=True)
                ],
                options,
            )
            folder = out / "fits" / slug(name)
            old = read_record(folder / FIT_RECORD)
            if _fresh(old, fk, folder):
                fit_records[name] = {**old, "skipped": True}
                progress.tick(old, skipped=True)
                continue
            plain = [{k: v for k, v in rec.items() if k != "skipped"} for rec in recs]
            dirs = [(m, str(out / "recordings" / slug(m.subject, m.trial))) for m in members]
            fut = engine.client.submit(
                process_fit,
                name,
                dirs,
                plain,
                fk,
                options,
                str(folder),
                key=f"fit-{slug(name).replace('/', '-')}-{run_id}",
                pure=False,
            )
            futures[fut] = ("fit", name)
            ac.add(fut)

    ac = as_completed(list(futures))
    submit_ready_fits(ac)
    for fut in ac:
        kind, what = futures[fut]
        try:
            rec = fut.result()
        except Exception as exc:  # the worker died too often, or the scheduler went away
            base = (
                {"subject": what.subject, "trial": what.trial, "path": str(what.path)}
                if kind == "item"
                else {"fit": what}
            )
            rec = _lost(exc, base)
        if kind == "item":
            records[(what.subject, what.trial)] = rec
        else:
            fit_records[what] = rec
        progress.tick(rec)
        fut.release()
        submit_ready_fits(ac)

    summary = BatchSummary(
        items=[records[(r.subject, r.trial)] for r in rows],
        fits=[fit_records[name] for name, _ in groups],
        wall_s=time.perf_counter() - t0,
    )
    return summary
