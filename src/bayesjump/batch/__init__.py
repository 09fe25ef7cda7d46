"""Many recordings and fits at once, on Dask distributed: ``bayesjump batch``.

Each recording (a video to track, or a trajectory CSV) is one task: tracked,
analysed by paper 000's method, checked, written into its own folder with a record of
its content key; then each study (or subject) is fitted by the model, through the
same code as ``bayesjump fit``. A ``LocalCluster`` of processes by default, an
existing cluster by its scheduler's address. A rerun skips the tasks whose inputs and
options have not changed; the merged tables are rebuilt from the task folders.

Layer: above ``bayes``, ``checks``, ``track``, ``classic`` and ``report`` (it runs
them); only ``cli`` imports it. The only package that imports ``dask`` /
``distributed``.
"""

from bayesjump.batch.engine import WORKER_ENV as WORKER_ENV
from bayesjump.batch.engine import BatchSummary as BatchSummary
from bayesjump.batch.engine import connect as connect
from bayesjump.batch.engine import run_batch as run_batch
from bayesjump.batch.engine import worker_env as worker_env
from bayesjump.batch.items import DEFAULT_PATTERN as DEFAULT_PATTERN
from bayesjump.batch.items import BatchOptions as BatchOptions
from bayesjump.batch.items import FitOptions as FitOptions
from bayesjump.batch.items import read_items as read_items
from bayesjump.batch.merge import write_outputs as write_outputs
from bayesjump.batch.tasks import TaskResult as TaskResult
from bayesjump.batch.tasks import map_tasks as map_tasks
from bayesjump.batch.tasks import run_tasks as run_tasks

__all__ = [
    "DEFAULT_PATTERN",
    "WORKER_ENV",
    "BatchOptions",
    "BatchSummary",
    "FitOptions",
    "TaskResult",
    "connect",
    "map_tasks",
    "read_items",
    "run_batch",
    "run_tasks",
    "worker_env",
    "write_outputs",
]
