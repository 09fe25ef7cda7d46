"""Independent tasks on the batch engine: :func:`run_tasks` and :func:`map_tasks`.

The heavy loops of the project (the calibration grid, the artifact study, the sweeps
of ``bayesjump design``) are many independent calls of one function. They run here on
the same workers as ``bayesjump batch`` (one XLA device and one thread per worker, the
shared JAX compilation cache: :func:`bayesjump.batch.engine.worker_env`), or in this
process when one worker is asked for and no scheduler. Results come back in input order. In
:func:`run_tasks` an item that raises gives a failed :class:`TaskResult` and the
others go on; :func:`map_tasks` is the built-in ``map`` for loops where a failure is a
bug (it raises).

``fn`` must be importable on the workers (a module-level function of an installed
module): Dask sends functions defined in a script by value, and a worker cannot import
what they refer to unless it sees the same files.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["TaskResult", "map_tasks", "run_tasks"]


@dataclass(frozen=True)
class TaskResult:
    """One item's outcome: ``status`` "ok" with ``value``, or "failed" with ``error``
    (the exception's type name) and ``reason`` (its one-line message)."""

    index: int
    status: str
    value: Any = None
    error: str = ""
    reason: str = ""
    seconds: float = 0.0
    worker: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


def _call(fn: Callable, index: int, item: Any) -> TaskResult:
    """Run one item, turning its exception into a failed result (on the worker)."""
    where = f"{socket.gethostname()}:{os.getpid()}"
    t0 = time.perf_counter()
    try:
        value = fn(item)
    except Exception as exc:
        return TaskResult(
            index,
            "failed",
            error=type(exc).__name__,
            reason=_one_line(exc),
            seconds=time.perf_counter() - t0,
            worker=where,
        )
    return TaskResult(index, "ok", value, seconds=time.perf_counter() - t0, worker=where)


def run_tasks(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    engine=None,
    on_result: Callable[[TaskResult], None] | None = None,
) -> list[TaskResult]:
    """``fn(item)`` for every item, on a cluster or in this process; results in input order.

    Parameters
    ----------
    fn
        A module-level function of one argument (sent to the workers by reference).
    items
        Its arguments, one task each (picklable).
    workers, scheduler
        As ``bayesjump batch``: ``scheduler`` an address of a running cluster; else a
        LocalCluster of ``workers`` processes (None: one per usable core). ``workers=1``
        without a scheduler runs the items here, one after the other, with no Dask.
    engine
        An open :class:`bayesjump.batch.engine.Engine` to use instead (not closed here).
    on_result
        Called in this process with each result as it arrives (in completion order),
        e.g. for progress.

    Raises
    ------
    InputError
        The scheduler cannot be reached, has no workers, or runs another version (before
        any work).
    """
    items = list(items)
    say = on_result or (lambda r: None)
    if engine is None and scheduler is None and workers == 1:
        results = []
        for i, item in enumerate(items):
            results.append(_call(fn, i, item))
            say(results[-1])
        return results
    from bayesjump.batch.engine import connect

    if engine is not None:
        return _on_engine(engine, fn, items, say)
    with connect(scheduler, workers=workers) as eng:
        return _on_engine(eng, fn, items, say)


def _on_engine(engine, fn, items, say) -> list[TaskResult]:
    from distributed import as_completed

    if not items:
        return []
    client = engine.client
    futures = {client.submit(_call, fn, i, item, pure=False): i for i, item in enumerate(items)}
    results: list[TaskResult | None] = [None] * len(items)
    for fut in as_completed(list(futures)):
        i = futures[fut]
        try:
            res = fut.result()
        except Exception as exc:  # the worker died too often, or the scheduler went away
            res = TaskResult(i, "failed", error=type(exc).__name__, reason=_one_line(exc))
        results[i] = res
        say(res)
        fut.release()
    return results  # type: ignore[return-value]


def map_tasks(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    *,
    workers: int | None = 1,
    scheduler: str | None = None,
) -> Iterator[Any]:
    """``fn(item)`` for every item, in input order, like the built-in ``map``: on the
    workers of :func:`run_tasks`, or here, lazily, with one worker and no scheduler.

    For loops whose items do not fail (a failure is a bug): the first item that
    raises raises its exception here, and the rest are cancelled. Values are yielded
    as soon as they and the ones before them are done (for a progress bar).
    """
    if scheduler is None and workers == 1:
        yield from map(fn, items)
        return
    from bayesjump.batch.engine import connect

    with connect(scheduler, workers=workers) as eng:
        futures = [eng.client.submit(fn, item, pure=False) for item in items]
        try:
            for fut in futures:
                yield fut.result()
                fut.release()
        finally:
            eng.client.cancel(futures)
