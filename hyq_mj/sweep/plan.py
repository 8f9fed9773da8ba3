"""From a spec to the work: every row's records (all checked, engines included, before any task runs), the chunks
of rows that become tasks, and the digest that tells one sweep from another when it is resumed."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from typing import Mapping, Sequence

from hyq_mj.engine import Engine
from hyq_mj.sweep.errors import SweepError
from hyq_mj.sweep.parameters import Settings, Target, settings
from hyq_mj.sweep.spec import Spec
from hyq_mj.sweep.tasks import ChunkTask, Replay, RowSpec

MAX_CHUNK = 32  # rows per task at most (see default_chunk)
MIN_CHUNK = 8  # rows per task at least, while every worker still gets a task
TASKS_PER_WORKER = 8  # tasks per worker thread wanted, for the balance at the end of a sweep
CHECK_BLOCK = 64  # rows per engine built to check the rows


def _describe(values: Mapping[Target, object]) -> str:
    return ", ".join(f"{t.name} = {v:g}" if isinstance(v, float) else f"{t.name} = {v}" for t, v in values.items())


def build_rows(spec: Spec) -> tuple[RowSpec, ...]:
    """Every row of the design with its records; a row the records refuse is a ``SweepError`` naming it."""
    out = []
    names = [t.name for t in spec.columns]
    for i, values in enumerate(spec.rows()):
        try:
            s = settings(values, controller=spec.controller, scene=spec.scene)
        except SweepError as error:
            raise SweepError(f"row {i} ({_describe(values)}): {error}") from None
        table = [(t.name, v) for t, v in values.items() if t.kind not in ("controller", "scene")]
        table.sort(key=lambda item: names.index(item[0]))
        table += [("controller", s.controller), ("scene", s.scene)]
        out.append(RowSpec(i, tuple(table), s))
    check_engines(out)
    return tuple(out)


def check_engines(rows: Sequence[RowSpec]) -> None:
    """Build every distinct row's engine (in blocks) so that what only an engine checks (strokes against the MJCF,
    an oil column too stiff for the step) is refused now, naming the first row that has it."""
    first: dict[tuple, RowSpec] = {}
    for row in rows:
        s = row.settings
        first.setdefault((s.scene, s.params, s.effects), row)
    by_scene: dict[str, list[RowSpec]] = {}
    for (scene, _, _), row in first.items():
        by_scene.setdefault(scene, []).append(row)
    for scene, distinct in by_scene.items():
        for lo in range(0, len(distinct), CHECK_BLOCK):
            block = distinct[lo : lo + CHECK_BLOCK]
            try:
                _engine(scene, [r.settings for r in block])
            except ValueError:
                for row in block:  # only on the way to an error: find the row
                    try:
                        _engine(scene, [row.settings])
                    except ValueError as error:
                        values = ", ".join(f"{n} = {v:g}" if isinstance(v, float) else f"{n} = {v}"
                                           for n, v in row.values)
                        raise SweepError(f"row {row.row} ({values}): {str(error).splitlines()[0]}") from None
                raise


def _engine(scene: str, rows: list[Settings]) -> Engine:
    return Engine(scene, len(rows), params=[s.params for s in rows], effects=[s.effects for s in rows], nthread=1)


def default_chunk(rows: int, workers: int) -> int:
    """Rows per task: ``TASKS_PER_WORKER`` tasks per worker thread, within ``MIN_CHUNK``...``MAX_CHUNK`` rows, and
    never so many that a worker gets no task.

    Measured (``scripts/bench_sweep.py``, README "Sweeps on Dask"): Dask costs a few milliseconds per task, but
    every task builds its engine (the scene's MJCF, each row's spool transition and model), a fixed cost of 0.2-0.3 s
    under load that a chunk of 4 rows of the 2 s walking cycle pays against 0.05-0.1 s per row; with 2 workers
    sharing 2 busy cores, 8-16 rows per task ran fastest (eight tasks per worker or more), larger chunks lost more to
    the imbalance at the end. A Ctrl-C loses at most one chunk per worker.
    """
    workers = max(1, workers)
    size = max(MIN_CHUNK, min(MAX_CHUNK, math.ceil(rows / (TASKS_PER_WORKER * workers))))
    return max(1, min(size, math.ceil(rows / workers)))


def chunks_of(rows: Sequence[RowSpec], size: int) -> tuple[tuple[int, ...], ...]:
    """The row numbers of every chunk: rows of one scene together (in their order), ``size`` at most."""
    by_scene: dict[str, list[int]] = {}
    for row in rows:
        by_scene.setdefault(row.settings.scene, []).append(row.row)
    return tuple(tuple(ids[lo : lo + size]) for ids in by_scene.values() for lo in range(0, len(ids), size))


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """The work of a sweep.

    Attributes:
      spec: the spec.
      rows: every row, by number.
      chunk: rows per task.
      chunks: the row numbers of every chunk, by chunk number.
      replay: the recording's samples (the recording experiment), else None.
    """

    spec: Spec
    rows: tuple[RowSpec, ...]
    chunk: int
    chunks: tuple[tuple[int, ...], ...]
    replay: Replay | None = None

    @classmethod
    def of(cls, spec: Spec, rows: tuple[RowSpec, ...], chunk: int, replay: Replay | None = None) -> "Plan":
        return cls(spec, rows, chunk, chunks_of(rows, chunk), replay)

    def identity(self) -> dict:
        """What makes this sweep this sweep: experiment, rows' values, chunking, time series (JSON-ready)."""
        return {"experiment": {k: v for k, v in self.spec.experiment.as_dict().items() if k != "recording"},
                "rows": [[list(item) for item in r.values] for r in self.rows],
                "chunks": [list(c) for c in self.chunks], "time_series": self.spec.time_series}

    @functools.cached_property
    def digest(self) -> str:
        """sha256 of ``identity`` (the tasks' keys start with it)."""
        text = json.dumps(self.identity(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def task(self, chunk: int, *, nthread: int | None) -> ChunkTask:
        """The task of chunk number ``chunk``."""
        rows = tuple(self.rows[i] for i in self.chunks[chunk])
        return ChunkTask(chunk, rows[0].settings.scene, self.spec.experiment, rows, self.replay,
                         self.spec.time_series, nthread)

    def key(self, chunk: int) -> str:
        """The task's key on the cluster: the sweep's digest and the chunk number."""
        return f"hyq-sweep-{self.digest[:12]}-chunk-{chunk:05d}"
