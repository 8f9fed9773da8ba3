"""A campaign's diagnosis: one task per recording on the sweep's Dask plumbing (``hyq_mj.sweep.cluster``), one
report folder per recording and a summary table, ``campaign.json`` and ``campaign.csv``, with one row per recording.

The recordings are read here (a recording that cannot be read is its row's error, and is not sent); each task
diagnoses one recording and writes its report into a temporary folder on the worker, whose files come back with the
result and are written here, so a cluster without a shared file system serves too. A task that fails is its row's
error; the other recordings go on.
"""

from __future__ import annotations

import csv
import dataclasses
import glob
import json
import math
import pathlib
import tempfile
import time
from collections.abc import Callable, Sequence

from hyq_mj.sweep.cluster import Cluster, ClusterOption
from hyq_mj.sweep.errors import SweepError

COLUMNS = ("recording", "folder", "verdict", "effect", "joints", "score", "nrmse_before", "nrmse_after",
           "elapsed_s", "error")
_WILD = set("*?[")


def expand(patterns: Sequence[str]) -> list[pathlib.Path]:
    """The recordings that ``patterns`` name (globs the shell left unexpanded are expanded here), each once, in
    order; a glob that matches nothing, or a path that does not exist, is a ``SweepError``."""
    paths: list[pathlib.Path] = []
    for pattern in patterns:
        if _WILD & set(pattern):
            found = sorted(glob.glob(pattern))
            if not found:
                raise SweepError(f"{pattern} matches no recording")
            paths.extend(pathlib.Path(f) for f in found)
        else:
            path = pathlib.Path(pattern)
            if not path.exists():
                raise SweepError(f"{pattern}: no such recording")
            paths.append(path)
    seen: set[pathlib.Path] = set()
    unique = []
    for p in paths:
        if p.resolve() not in seen:
            seen.add(p.resolve())
            unique.append(p)
    return unique


def folders(paths: Sequence[pathlib.Path]) -> list[str]:
    """One report folder name per recording: its file's stem, numbered where two stems are the same."""
    stems = [p.stem if p.suffix else p.name for p in paths]
    names = []
    for i, stem in enumerate(stems):
        names.append(stem if stems.count(stem) == 1 else f"{stem}-{stems[:i + 1].count(stem)}")
    return names


@dataclasses.dataclass(frozen=True)
class Task:
    """One recording's diagnosis: what a worker needs (it pickles)."""

    source: str
    recording: object
    names: tuple[str, ...] | None = None


def _mean(values: dict[str, float]) -> float | None:
    finite = [v for v in values.values() if math.isfinite(v)]
    return round(sum(finite) / len(finite), 6) if finite else None


def diagnose_one(task: Task) -> tuple[dict, dict[str, bytes]]:
    """The campaign row of ``task`` and its report's files by name; an exception is the row's error."""
    from hyq_mj.diagnose.report import write
    from hyq_mj.diagnose.run import Options, diagnose

    t0 = time.perf_counter()
    row: dict = {"recording": task.source}
    try:
        d = diagnose(task.recording, options=Options(names=task.names))
        with tempfile.TemporaryDirectory(prefix="hyq-diagnose-") as tmp:
            data = write(d, pathlib.Path(tmp), source=task.source)
            files = {p.name: p.read_bytes() for p in sorted(pathlib.Path(tmp).iterdir()) if p.is_file()}
        first = data["effects"][0] if data["effects"] else None
        row.update(verdict=data["verdict"], effect=first["label"] if first else "",
                   joints=" ".join(first["joints"]) if first else "",
                   score=first["score"] if first else None,
                   nrmse_before=_mean(d.nrmse(0)), nrmse_after=_mean(d.nrmse(1)),
                   elapsed_s=round(time.perf_counter() - t0, 3), error="")
        return row, files
    except Exception as error:  # noqa: BLE001 - the row says it; the campaign goes on
        row.update(verdict="error", elapsed_s=round(time.perf_counter() - t0, 3),
                   error=f"{type(error).__name__}: {' '.join(str(error).split())}")
        return row, {}


@dataclasses.dataclass(frozen=True)
class Campaign:
    """What ``run`` did: the rows (in the recordings' order), the folder, where the tasks ran, the wall time."""

    rows: list[dict]
    folder: pathlib.Path
    where: str
    wall: float

    @property
    def failed(self) -> int:
        return sum(1 for r in self.rows if r["error"])


def check_out(out: pathlib.Path) -> None:
    """``out`` must be new or an empty folder (a ``SweepError`` otherwise)."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SweepError(f"{out} exists and is not an empty folder; nothing is written over it")


def run(patterns: Sequence[str], out: pathlib.Path, *, option: ClusterOption, names: tuple[str, ...] | None = None,
        progress: Callable[[str], None] | None = None) -> Campaign:
    """Diagnose every recording ``patterns`` name on the cluster of ``option``; the reports in ``out/<stem>/``
    and the summary in ``out/campaign.json`` and ``out/campaign.csv``. Bad patterns, ``out`` or an unreachable
    scheduler are a ``SweepError`` before any work."""
    from hyq_mj.recordings import load

    paths = expand(patterns)
    check_out(out)
    names_ = folders(paths)
    t0 = time.perf_counter()
    with Cluster(option) as cluster:  # an unreachable address fails here, before anything is read or written
        rows: list[dict | None] = [None] * len(paths)
        tasks, index = [], []
        for i, path in enumerate(paths):
            try:
                recording = load(path)
            except (ValueError, OSError) as error:
                rows[i] = {"recording": str(path), "verdict": "error",
                           "error": f"{type(error).__name__}: {' '.join(str(error).split())}"}
                continue
            tasks.append(Task(source=str(path), recording=recording, names=names))
            index.append(i)
        out.mkdir(parents=True, exist_ok=True)
        where = cluster.describe()
        if progress:
            progress(f"{len(tasks)} recordings on {where}")

        def done(k: int, result: tuple[dict, dict[str, bytes]]) -> None:
            i = index[k]
            row, files = result
            folder = out / names_[i]
            if files:
                folder.mkdir()
                for name, content in files.items():
                    (folder / name).write_bytes(content)
            rows[i] = row
            if progress:
                progress(f"{row['recording']}: {row['verdict']} {row.get('effect') or row.get('error') or ''}"
                         f" ({row.get('elapsed_s') or 0:.1f} s)")

        cluster.run(diagnose_one, tasks, keys=[f"diagnose-{index[k]}-{names_[index[k]]}" for k in range(len(tasks))],
                    on_result=done)
    table = []
    for i, row in enumerate(rows):
        full = {c: None for c in COLUMNS}
        full.update(row or {})
        full["folder"] = names_[i] if (out / names_[i]).is_dir() else ""
        full["error"] = full["error"] or ""
        table.append(full)
    write_table(table, out)
    return Campaign(rows=table, folder=out, where=where, wall=time.perf_counter() - t0)


def write_table(rows: list[dict], out: pathlib.Path) -> None:
    """``campaign.json`` and ``campaign.csv`` in ``out``."""
    (out / "campaign.json").write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    with open(out / "campaign.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(COLUMNS))
        writer.writeheader()
        for row in rows:
            writer.writerow({c: "" if row[c] is None else row[c] for c in COLUMNS})
