"""Studies at scale: many independent solves on local worker processes or a Dask cluster, with a resumable store.

``Task`` (what to run) → ``run_batch`` (where: ``local`` processes by default, ``dask`` with ``scheduler=``) →
``Store`` (SQLite rows, one per finished task) → ``BatchResult`` (records and a table).
"""

from .cache import worker_cache as worker_cache
from .runner import BatchInterrupted as BatchInterrupted
from .runner import BatchResult as BatchResult
from .runner import run_batch as run_batch
from .store import Store as Store
from .store import TaskRecord as TaskRecord
from .store import UnstorableResult as UnstorableResult
from .task import CRASHED as CRASHED
from .task import ERROR as ERROR
from .task import FAILED as FAILED
from .task import SOLVED as SOLVED
from .task import STATUSES as STATUSES
from .task import TIMEOUT as TIMEOUT
from .task import Outcome as Outcome
from .task import Task as Task
from .task import outcome_from_solution as outcome_from_solution

__all__ = ["CRASHED", "ERROR", "FAILED", "SOLVED", "BatchInterrupted", "BatchResult", "Outcome", "Store", "Task",
           "TaskRecord", "outcome_from_solution", "run_batch", "worker_cache"]
