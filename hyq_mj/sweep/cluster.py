"""Where the tasks run: an embedded ``dask.distributed.LocalCluster`` by default, a running Dask cluster by
address, or this process alone; and ``Cluster.run``, which runs any picklable per-item task over a list of items
there with the same fault handling (a sweep's chunks today, one recording per task for a campaign's diagnosis).

Faults: a worker process that dies takes its tasks with it and Dask's scheduler runs them again on another worker
(up to ``distributed.scheduler.allowed-failures`` times, 3 by default, before it gives up with ``KilledWorker``).
Tasks are pure functions of their item, submitted under a key that names the item, so a re-run returns the same
result and each item is delivered once: ``run`` hands every result to ``on_result`` exactly once, in the order the
tasks finish.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import re
import signal
import threading
import time
import warnings
from types import TracebackType
from typing import Callable, Sequence, TypeVar

from hyq_mj.sweep.errors import SweepError, TaskError

Item = TypeVar("Item")
Result = TypeVar("Result")

LOOPBACK = "127.0.0.1"
CONNECT_TIMEOUT = 5.0  # s: how long an address may take to answer before it is called unreachable
POLL = 0.05  # s between looks at the finished tasks (and at Ctrl-C)
_ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss)://)?([A-Za-z0-9][A-Za-z0-9_.\-]*|\[[0-9A-Fa-f:.]+\]):([0-9]{1,5})$")


def check_address(address: object) -> str:
    """``address`` as ``protocol://host:port`` (tcp when none is given); a malformed one is a ``SweepError``."""
    match = _ADDRESS.match(address.strip()) if isinstance(address, str) else None
    if match is None or not 0 < int(match.group(3)) < 65536:
        raise SweepError(f"the scheduler address must look like tcp://host:8786, got {address!r}")
    return f"{match.group(1) or 'tcp'}://{match.group(2)}:{int(match.group(3))}"


@dataclasses.dataclass(frozen=True)
class ClusterOption:
    """Which cluster runs the tasks.

    Attributes:
      address: a running Dask scheduler (``tcp://host:8786``; one started by dask-jobqueue or dask-kubernetes
        too); None for an embedded cluster.
      workers: worker processes of the embedded cluster (one thread each, on 127.0.0.1); None for one per CPU;
        0 for no Dask at all: the tasks run one after the other in this process.
      timeout: s that ``address`` may take to answer.
    """

    address: str | None = None
    workers: int | None = None
    timeout: float = CONNECT_TIMEOUT

    def __post_init__(self) -> None:
        if self.address is not None:
            object.__setattr__(self, "address", check_address(self.address))
            if self.workers is not None:
                raise SweepError("--workers sizes the embedded cluster; a running cluster at --scheduler brings its "
                                 "own workers: give one or the other")
        if self.workers is not None and (isinstance(self.workers, bool) or not isinstance(self.workers, int)
                                         or self.workers < 0):
            raise SweepError(f"workers must be a whole number >= 0, got {self.workers!r}")

    @property
    def serial(self) -> bool:
        """Whether the tasks run in this process, without Dask."""
        return self.address is None and self.workers == 0


class Cluster:
    """The cluster of a ``ClusterOption``, opened on entry (an unreachable address is a ``SweepError`` within
    ``timeout``) and closed on exit (an embedded cluster with its workers)."""

    def __init__(self, option: ClusterOption) -> None:
        self.option = option
        self.client = None
        self._local = None

    def __enter__(self) -> "Cluster":
        if self.option.serial:
            return self
        from dask.distributed import Client, LocalCluster  # heavy: only when a cluster is wanted

        if self.option.address is not None:
            try:
                self.client = Client(self.option.address, timeout=f"{self.option.timeout}s")
            except (OSError, TimeoutError) as error:
                raise SweepError(f"cannot reach a Dask scheduler at {self.option.address} within "
                                 f"{self.option.timeout:g} s ({type(error).__name__})") from None
            return self
        workers = self.option.workers or os.cpu_count() or 1
        with warnings.catch_warnings():  # the scheduler's HTTP server finds 8787 taken by another cluster: no matter
            warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
            self._local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host=LOOPBACK,
                                       dashboard_address=None, silence_logs=logging.ERROR)
        self.client = Client(self._local)
        from hyq_mj.sweep._worker import IgnoreInterrupt

        register = getattr(self.client, "register_plugin", None) or self.client.register_worker_plugin
        register(IgnoreInterrupt())  # the workers leave Ctrl-C to the sweep
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Close the client and an embedded cluster (idempotent)."""
        if self.client is not None:
            self.client.close()
            self.client = None
        if self._local is not None:
            self._local.close()
            self._local = None

    @property
    def workers(self) -> int:
        """Tasks that run at once: the worker threads of the cluster (1 in this process)."""
        if self.client is None:
            return 1
        return max(1, sum(self.client.nthreads().values()))

    @property
    def nthread(self) -> int:
        """MuJoCo threads per task: 1, the workers are the parallelism (and in this process one thread was measured
        faster than a thread per CPU: ``scripts/bench_sweep.py``)."""
        return 1

    def describe(self) -> str:
        """One phrase: where the tasks run."""
        if self.client is None:
            return "this process"
        if self._local is not None:
            return f"{self.workers} Dask worker processes on {LOOPBACK}"
        return f"the Dask cluster at {self.option.address} ({self.workers} worker threads)"

    def run(self, function: Callable[[Item], Result], items: Sequence[Item], *, keys: Sequence[str],
            on_result: Callable[[int, Result], None]) -> None:
        """``function(item)`` for every item, ``on_result(index, result)`` here as each finishes.

        ``function`` and the items must pickle (a module-level function, frozen records); ``keys`` name the tasks
        on the cluster (unique, stable: the same item under the same key). A task that raises, or whose workers
        all died, is a ``TaskError`` naming its key; the other tasks are cancelled. Ctrl-C cancels them too and
        raises ``KeyboardInterrupt`` here, after every result already delivered.
        """
        if len(keys) != len(items) or len(set(keys)) != len(keys):
            raise ValueError("keys must name every item once")
        if self.client is None:
            for i, item in enumerate(items):
                try:
                    result = function(item)
                except Exception as error:
                    raise TaskError(f"{keys[i]} failed: {type(error).__name__}: {error}") from error
                on_result(i, result)
            return
        from dask.distributed import as_completed
        from distributed.scheduler import KilledWorker

        pending = {self.client.submit(function, item, key=key, pure=False, retries=0): i
                   for i, (item, key) in enumerate(zip(items, keys))}
        stop = threading.Event()
        previous = _catch_interrupt(stop)
        try:
            finished = as_completed(list(pending))
            while pending:
                if stop.is_set():  # Ctrl-C, taken here rather than inside a call into Dask's event loop
                    raise KeyboardInterrupt
                batch = finished.next_batch(block=False)
                if not batch:
                    time.sleep(POLL)
                    continue
                for future in batch:
                    i = pending.pop(future)
                    try:
                        result = future.result()
                    except KilledWorker:
                        raise TaskError(f"{keys[i]}: every worker that ran it died (Dask's KilledWorker); "
                                        "the task itself may crash its process") from None
                    except Exception as error:
                        raise TaskError(f"{keys[i]} failed: {type(error).__name__}: {error}") from error
                    future.release()
                    on_result(i, result)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            if pending:
                self.client.cancel(list(pending), force=True)


def _catch_interrupt(stop: threading.Event) -> object:
    """Make Ctrl-C set ``stop`` instead of raising wherever the main thread is; the handler it replaced, or None
    where that cannot be done (not the main thread) or should not (SIGINT ignored, as in a background job)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None):
        return None
    signal.signal(signal.SIGINT, lambda number, frame: stop.set())
    return previous
