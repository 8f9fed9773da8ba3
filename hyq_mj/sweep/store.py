"""The output folder of a sweep: its plan, one Parquet part per finished chunk, and the final table.

```
OUT/plan.json                   the spec, the plan's digest and chunking, the versions; written before any task
OUT/parts/chunk-00000.parquet   the metrics of each finished chunk, written as it arrives
OUT/series/chunk-00000.parquet  its time series (on request), written before its part
OUT/results.parquet, .csv       every row exactly once, in row order, when every chunk is in
OUT/results.json                the spec, the versions (hyq_mj, mujoco, numpy, dask ...), the columns' units
OUT/timeseries.parquet          every row's time series (on request)
OUT/summary.png                 a metric against the swept parameters
```

Every file is written under a temporary name and renamed into place, so a sweep stopped at any moment (Ctrl-C, a
crash) leaves only whole parts; resuming reads them and runs the chunks that have none.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import pathlib
import platform
from typing import Callable

import pandas as pd

from hyq_mj.experiments import outputs
from hyq_mj.sweep.errors import SweepError
from hyq_mj.sweep.tasks import ChunkResult

PLAN = "plan.json"
RESULTS = "results"
PACKAGES = ("hyq_mj", "mujoco", "numpy", "dask", "distributed", "pandas", "pyarrow")


def versions() -> dict[str, str]:
    """The versions of Python and the packages that make the numbers."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _atomic(path: pathlib.Path, write: Callable[[pathlib.Path], None]) -> None:
    """``write(tmp)`` then rename ``tmp`` to ``path``: readers see the whole file or none."""
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


class Store:
    """A sweep's output folder (see the module's docstring).

    Args:
      path: the folder.
      created: the folders that making it created (removed again if the sweep writes nothing).
    """

    def __init__(self, path: pathlib.Path, created: tuple[pathlib.Path, ...] = ()) -> None:
        self.path = path
        self._run_dir = outputs.RunDir(path, created)

    @classmethod
    def create(cls, out: str | None, *, root: pathlib.Path = pathlib.Path("sweeps")) -> "Store":
        """A new folder: ``out`` (new or empty) or ``sweeps/<timestamp>/``."""
        try:
            run_dir = outputs.make_run_dir(out, root=root)
        except ValueError as error:  # OutputError
            raise SweepError(str(error)) from None
        return cls(run_dir.path, run_dir.created)

    @classmethod
    def reopen(cls, out: str | None) -> "Store":
        """The folder of a sweep to resume: it must hold a plan."""
        if out is None:
            raise SweepError("--resume needs --out DIR: the folder of the sweep to go on with")
        path = pathlib.Path(out)
        if not (path / PLAN).is_file():
            raise SweepError(f"--out {path}: no {PLAN} there, so no sweep to resume (drop --resume to start one)")
        return cls(path)

    # ------------------------------------------------------------------------------------------------ the plan
    def write_plan(self, document: dict) -> None:
        (self.path / "parts").mkdir(exist_ok=True)
        _atomic(self.path / PLAN, lambda tmp: tmp.write_text(json.dumps(document, indent=1) + "\n"))

    def read_plan(self) -> dict:
        try:
            document = json.loads((self.path / PLAN).read_text())
        except (OSError, ValueError) as error:
            raise SweepError(f"{self.path / PLAN}: cannot read the plan ({error})") from None
        if not isinstance(document, dict) or "digest" not in document or "chunk" not in document:
            raise SweepError(f"{self.path / PLAN}: not a sweep's plan")
        return document

    # ------------------------------------------------------------------------------------------------ the parts
    def part(self, chunk: int) -> pathlib.Path:
        return self.path / "parts" / f"chunk-{chunk:05d}.parquet"

    def series_part(self, chunk: int) -> pathlib.Path:
        return self.path / "series" / f"chunk-{chunk:05d}.parquet"

    def done(self, chunks: tuple[tuple[int, ...], ...], *, series: bool) -> set[int]:
        """The chunks whose parts are whole and hold exactly their rows (and their time series, if wanted)."""
        out = set()
        for i, rows in enumerate(chunks):
            if not self.part(i).is_file() or (series and not self.series_part(i).is_file()):
                continue
            try:
                found = pd.read_parquet(self.part(i), columns=["row"])["row"].tolist()
            except Exception:  # a damaged part is run again
                continue
            if found == list(rows):
                out.add(i)
        return out

    def write_part(self, result: ChunkResult) -> None:
        """A finished chunk: its time series first, then its metrics (the part that marks it done)."""
        if result.series is not None:
            (self.path / "series").mkdir(exist_ok=True)
            _atomic(self.series_part(result.chunk), lambda tmp: result.series.to_parquet(tmp, index=False))
        _atomic(self.part(result.chunk), lambda tmp: result.metrics.to_parquet(tmp, index=False))

    # ------------------------------------------------------------------------------------------------ the end
    def finish(self, rows: int, chunks: int, document: dict, *, series: bool) -> pd.DataFrame:
        """The final table from every part, every row exactly once, in row order; with results.json beside it."""
        table = pd.concat([pd.read_parquet(self.part(i)) for i in range(chunks)], ignore_index=True)
        table = table.sort_values("row", kind="stable").reset_index(drop=True)
        if table["row"].tolist() != list(range(rows)):
            raise RuntimeError(f"the parts in {self.path / 'parts'} do not hold rows 0...{rows - 1} once each")
        _atomic(self.path / f"{RESULTS}.parquet", lambda tmp: table.to_parquet(tmp, index=False))
        _atomic(self.path / f"{RESULTS}.csv", lambda tmp: table.to_csv(tmp, index=False))
        if series:
            frames = [pd.read_parquet(self.series_part(i)) for i in range(chunks)]
            whole = pd.concat(frames, ignore_index=True).sort_values(["row", "time_s"], kind="stable")
            _atomic(self.path / "timeseries.parquet", lambda tmp: whole.reset_index(drop=True).to_parquet(
                tmp, index=False))
        _atomic(self.path / f"{RESULTS}.json",
                lambda tmp: tmp.write_text(json.dumps(document, indent=1, ensure_ascii=False) + "\n"))
        return table

    def finished_chunks(self) -> int:
        """How many parts are in the folder (for a message)."""
        folder = self.path / "parts"
        return len(list(folder.glob("chunk-*.parquet"))) if folder.is_dir() else 0

    def remove_if_empty(self) -> bool:
        """Remove the folders this sweep created while nothing is in them (a sweep refused before any work)."""
        parts = self.path / "parts"
        if parts.is_dir() and not any(parts.iterdir()) and not (self.path / PLAN).exists():
            parts.rmdir()
        return self._run_dir.remove_if_empty()
