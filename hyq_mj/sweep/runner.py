"""``sweep``: a spec's rows on a cluster, each finished chunk written as it arrives, the table at the end."""

from __future__ import annotations

import dataclasses
import datetime
import json
import pathlib
import time
from typing import Callable

import pandas as pd
from tqdm import tqdm

from hyq_mj.sweep import figure, store
from hyq_mj.sweep.cluster import Cluster, ClusterOption
from hyq_mj.sweep.errors import SweepError, TaskError
from hyq_mj.sweep.plan import Plan, build_rows, default_chunk
from hyq_mj.sweep.spec import Spec
from hyq_mj.sweep.tasks import UNITS, ChunkResult, ChunkTask, Replay, metric_columns, run_chunk


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: ``folder`` keeps ``written`` of ``chunks`` chunks, which ``--resume`` reuses."""

    def __init__(self, folder: pathlib.Path, written: int, chunks: int) -> None:
        super().__init__(f"{written} of {chunks} chunks in {folder}")
        self.folder, self.written, self.chunks = folder, written, chunks


@dataclasses.dataclass(frozen=True, eq=False)
class Outcome:
    """What a sweep did.

    Attributes:
      folder: the output folder.
      table: the final table (every row once, in row order).
      chunks: chunks in the plan.
      computed: the chunks run by this call (the others were in the folder already).
      wall: s this call took, from the first task submitted to the table written.
      where: where the tasks ran.
    """

    folder: pathlib.Path
    table: pd.DataFrame
    chunks: int
    computed: tuple[int, ...]
    wall: float
    where: str


def load_replay(spec: Spec) -> Replay | None:
    """The recording's samples for a recording experiment (already checked when the spec was read)."""
    if spec.experiment.kind != "recording":
        return None
    from hyq_mj.recordings import load

    rec = load(spec.experiment.recording)
    return Replay(rec.time, rec.u, rec.q)


def sweep(
    spec: Spec,
    *,
    out: str | None = None,
    cluster: ClusterOption = ClusterOption(),
    chunk: int | None = None,
    resume: bool = False,
    progress: bool = False,
    figure_file: bool = True,
    task: Callable[[ChunkTask], ChunkResult] = run_chunk,
    root: pathlib.Path = pathlib.Path("sweeps"),
) -> Outcome:
    """Run ``spec``'s rows on ``cluster`` into ``out`` (see ``store``).

    Everything is checked before any task runs: every row's records and engines, the folder (new or empty, or
    for ``resume`` one that holds the same sweep), the cluster (an unreachable address is a ``SweepError``).

    Args:
      out: the output folder; default a new ``sweeps/<timestamp>/`` (``root``).
      cluster: where the tasks run.
      chunk: rows per task (default the spec's, else ``default_chunk``); a resumed sweep keeps its own.
      resume: go on with the sweep in ``out``: only the chunks without a part there run.
      progress: a progress bar over the chunks (stderr).
      figure_file: write summary.png.
      task: the function that runs a chunk (``run_chunk``; a test may wrap it).

    Raises:
      SweepError: a bad spec, option, folder or address (nothing was run).
      TaskError: a chunk failed (the chunks finished are kept in ``out``).
      Interrupted: Ctrl-C (the chunks finished are kept in ``out``).
    """
    rows = build_rows(spec)
    replay = load_replay(spec)
    chunk = spec.chunk if chunk is None else chunk
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise SweepError(f"chunk must be a whole number of rows >= 1, got {chunk!r}")
    folder = store.Store.reopen(out) if resume else store.Store.create(out, root=root)
    stored = folder.read_plan() if resume else None
    if stored is not None:
        if chunk is not None and chunk != stored["chunk"]:
            raise SweepError(f"--chunk {chunk}: the sweep in {folder.path} runs {stored['chunk']} rows per task; "
                             "a resumed sweep keeps its chunking (drop --chunk)")
        chunk = int(stored["chunk"])
    try:
        with Cluster(cluster) as where:
            size = chunk if chunk is not None else default_chunk(len(rows), where.workers)
            plan = Plan.of(spec, rows, size, replay)
            document = _plan_document(spec, plan)
            if stored is not None:
                _same_sweep(stored, document, folder.path)
            else:
                folder.write_plan(document)
            return _run(plan, folder, where, document, progress=progress, figure_file=figure_file, task=task)
    finally:
        folder.remove_if_empty()


def _run(plan: Plan, folder: store.Store, where: Cluster, document: dict, *, progress: bool, figure_file: bool,
         task: Callable[[ChunkTask], ChunkResult]) -> Outcome:
    done = folder.done(plan.chunks, series=plan.spec.time_series)
    todo = [i for i in range(len(plan.chunks)) if i not in done]
    tasks = [plan.task(i, nthread=where.nthread) for i in todo]
    computed: list[int] = []
    bar = tqdm(total=len(plan.chunks), initial=len(done), unit="chunk", disable=not progress, leave=False,
               desc=f"{len(plan.rows)} rows")

    def arrived(k: int, result: ChunkResult) -> None:
        expected = tasks[k]
        if result.chunk != expected.chunk or result.metrics["row"].tolist() != [r.row for r in expected.rows]:
            raise TaskError(f"{plan.key(expected.chunk)} returned rows {result.metrics['row'].tolist()}, not its own")
        folder.write_part(result)
        computed.append(result.chunk)
        bar.update(1)

    start = time.perf_counter()
    try:
        where.run(task, tasks, keys=[plan.key(i) for i in todo], on_result=arrived)
    except KeyboardInterrupt:
        raise Interrupted(folder.path, len(done) + len(computed), len(plan.chunks)) from None
    except TaskError as error:
        kept = len(done) + len(computed)
        raise TaskError(f"{error}; {kept} of {len(plan.chunks)} chunks are kept in {folder.path} (--resume goes on "
                        "from there)") from None
    finally:
        bar.close()
    results = _results_document(plan, document, where, computed, time.perf_counter() - start)
    table = folder.finish(len(plan.rows), len(plan.chunks), results, series=plan.spec.time_series)
    if figure_file:
        swept = figure.swept_columns(table, [p.target.name for p in plan.spec.parameters])
        figure.summary(table, swept, plan.spec.metric, folder.path / "summary.png",
                       title=f"{plan.spec.experiment.kind}: {len(plan.rows)} rows")
    return Outcome(folder.path, table, len(plan.chunks), tuple(sorted(computed)), time.perf_counter() - start,
                   where.describe())


def _plan_document(spec: Spec, plan: Plan) -> dict:
    return {"spec": json.loads(spec.document), "spec_file": spec.source, "digest": plan.digest,
            "rows": len(plan.rows), "chunk": plan.chunk, "chunks": len(plan.chunks), "versions": store.versions(),
            "created": datetime.datetime.now().isoformat(timespec="seconds")}


def _same_sweep(stored: dict, document: dict, path: pathlib.Path) -> None:
    if stored["digest"] != document["digest"]:
        raise SweepError(f"--out {path} holds another sweep (its spec, rows or chunking differ from this one's): "
                         "resume it with its own spec, or start a new folder")
    if stored.get("versions") != document["versions"]:
        changed = [k for k in document["versions"] if stored.get("versions", {}).get(k) != document["versions"][k]]
        raise SweepError(f"--out {path} was started with other versions of {', '.join(changed)}: its rows would "
                         "not match; start a new folder")


def _results_document(plan: Plan, document: dict, where: Cluster, computed: list[int], wall: float) -> dict:
    units = {}
    for target in plan.spec.columns:
        units[target.name] = target.unit or ("SI" if target.numeric else "")
    for name in metric_columns(plan.spec.experiment):
        units[name] = UNITS.get(name.rsplit("_", 1)[0], UNITS.get(name, ""))
    return {**document, "columns": {"row": "", "chunk": "", **units, "controller": "", "scene": ""},
            "last_run": {"where": where.describe(), "chunks_computed": len(computed), "wall_s": round(wall, 3)}}
