"""Fits run side by side, their rollouts gathered into one engine batch (``Lockstep``).

Each evaluation of a fit is one batched rollout of a few rows ((P + 1) K: 20 for one parameter on ten windows).
Small batches use the machine poorly: MuJoCo's batch step cost 7.0 µs a row-step at 10 rows and 4.3 µs at 100-400
on 2 threads (measured here), and every step of a rollout pays the Python loop and the compiled hydraulic kernel's
call once, whatever its rows. ``Lockstep.run`` runs each task (a fit, say) in a thread of its own; a task's
rollouts go through ``Lockstep.judged``, which waits until every running task waits on one, then runs them all as
one batch (``fit.rollout_many``) and hands each its own rows. Measured on four 20 s recordings
(``scripts/bench_diagnose.py --serial``), the diagnosis with every stage gathered took 0.61-0.96 of the time of
the same diagnosis run fit by fit.

The rows of a batch are independent, so each task gets what it would have got alone, and the tasks' results equal
running them one after another (``tests/test_diagnose.py`` checks it). A batch that fails as a whole (one model
fails its validation) is run request by request, so that only the task whose model it was sees the error. Between
batches the tasks' own Python (a least-squares step) runs in their threads, interleaved by the GIL; they share no
mutable state. An interrupt (Ctrl-C) stops ``run`` but not the tasks' threads, which end with their fits.
"""

from __future__ import annotations

import dataclasses
import threading
from typing import Callable, Sequence, TypeVar

import numpy as np

from hyq_mj.diagnose.fit import Windowset, rollout_many
from hyq_mj.engine.effects.base import Effect

T = TypeVar("T")


@dataclasses.dataclass
class _Request:
    windows: Windowset
    rows: tuple[tuple[Effect, ...], ...]
    common: bool
    result: np.ndarray | None = None
    error: BaseException | None = None
    done: bool = False


class Lockstep:
    """Gathers the rollouts of tasks run side by side (see the module's docstring). Outside ``run`` a ``judged``
    call is run at once, as ``Windowset.judged`` would.

    Args:
      gather: False runs the tasks one after another in the caller's thread, each rollout alone: the plain
        reference the gathered runs are checked and timed against.
    """

    def __init__(self, *, gather: bool = True) -> None:
        self.gather = bool(gather)
        self._cond = threading.Condition()
        self._live = 0
        self._pending: list[_Request] = []
        self.batches = 0  # gathered batches run (one that fell back to its requests one by one counts once)
        self.requests = 0  # rollouts asked for

    def run(self, tasks: Sequence[Callable[["Lockstep"], T]]) -> list[T]:
        """Each task called with this ``Lockstep`` in a thread of its own; their results in order. The first
        task's exception (in order) is raised once all have ended."""
        tasks = list(tasks)
        if not tasks:
            return []
        if not self.gather:
            return [task(self) for task in tasks]
        results: list = [None] * len(tasks)
        errors: list[BaseException | None] = [None] * len(tasks)
        with self._cond:
            if self._live:
                raise RuntimeError("Lockstep.run is already running tasks: one run at a time")
            self._live = len(tasks)

        def work(i: int) -> None:
            try:
                results[i] = tasks[i](self)
            except BaseException as e:  # noqa: BLE001 - handed to the caller below
                errors[i] = e
            finally:
                with self._cond:
                    self._live -= 1
                    self._flush()

        threads = [threading.Thread(target=work, args=(i,), name=f"lockstep-{i}", daemon=True)
                   for i in range(len(tasks))]
        started = 0
        try:
            for t in threads:
                t.start()
                started += 1
        finally:
            if started < len(threads):  # the tasks that never started are not waited for
                with self._cond:
                    self._live -= len(threads) - started
                    self._flush()
        for t in threads[:started]:
            t.join()
        for e in errors:
            if e is not None:
                raise e
        return results

    def judged(self, windows: Windowset, rows: Sequence[tuple[Effect, ...]], *, common: bool = False) -> np.ndarray:
        """``windows.judged(rows, common=common)``, run in one batch with every other running task's."""
        if not self.gather:
            self.batches += 1
            self.requests += 1
            return windows.judged(rows, common=common)
        request = _Request(windows, tuple(tuple(r) for r in rows), common)
        with self._cond:
            self._pending.append(request)
            self._flush()
            while not request.done:
                self._cond.wait()
        if request.error is not None:
            raise request.error
        if request.result is None:
            raise RuntimeError("the batch this rollout was gathered into was interrupted")
        return request.result

    def _flush(self) -> None:
        """With the lock held: when every running task waits (or none runs), run the pending requests together."""
        if not self._pending or len(self._pending) < self._live:
            return
        batch, self._pending = self._pending, []
        self.batches += 1
        self.requests += len(batch)
        try:
            channels = rollout_many([(r.windows, r.rows) for r in batch])
            for r, c in zip(batch, channels):
                r.result = r.windows.judge(c, common=r.common)
        except Exception as e:  # noqa: BLE001 - handed to the task at fault
            if len(batch) == 1:
                batch[0].result, batch[0].error = None, e
            else:
                for r in batch:  # each request alone, so that only the task at fault sees its error
                    try:
                        r.result, r.error = r.windows.judged(r.rows, common=r.common), None
                    except Exception as own:  # noqa: BLE001 - raised in the task that asked
                        r.result, r.error = None, own
        except BaseException as e:  # an interrupt: a task waits for its request, so never leave one undone
            for r in batch:
                r.result, r.error = None, e
        finally:
            for r in batch:
                r.done = True
            self._cond.notify_all()
