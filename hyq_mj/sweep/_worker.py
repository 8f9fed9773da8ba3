"""A Dask worker plugin for the embedded cluster's worker processes: they ignore Ctrl-C and keep quiet.

The terminal sends SIGINT to the whole foreground process group, the worker processes included; the sweep in the
foreground handles it (keeps what arrived, cancels the rest) and closes the workers, which would otherwise each
print a traceback as they die. A worker can also outlive the scheduler by a heartbeat as the cluster closes, and
``distributed`` logs that at ERROR with a traceback; what goes wrong in a worker (a failed task, a dead worker)
reaches the caller, which reports it in one line. A plugin (unlike a preload) also reaches the workers started again
after a death.
"""

from __future__ import annotations

import logging
import signal

from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreInterrupt(WorkerPlugin):
    """Sets SIGINT to be ignored in the worker's process (where the worker runs in its main thread) and raises that
    process's ``distributed`` log level to CRITICAL."""

    name = "hyq-mj-ignore-sigint"

    def setup(self, worker: object) -> None:
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the main thread (a worker inside another program): leave its signals and logs alone
            return
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
