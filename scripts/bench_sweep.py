"""Benchmark of ``hyq_mj.sweep``: a 256-row sweep of the walking cycle (1 cycle, 2 s per row), serial in this
process (``--workers 0``) against a Dask LocalCluster of 2 worker processes, over several chunk sizes; and the overhead per task (empty tasks through ``Cluster.run``).

    python scripts/bench_sweep.py [--rows 256] [--chunks 4,8,16,32,64] [--serial-chunks 16,64] [--empty 200]

Rows: a grid of the relief valve's cracking pressure (16 values, 10-16 MPa) x a payload at the foot (rows / 32
values, 0-2 kg) x the two controllers. Times are wall-clock seconds of the sweep (tasks submitted to table
written; the cluster's start is given apart), on whatever else the machine runs at the time (load printed).
"""

from __future__ import annotations

import argparse
import logging
import os
import pathlib
import tempfile
import time

from hyq_mj.sweep import ClusterOption, from_dict, run_chunk, sweep
from hyq_mj.sweep.cluster import Cluster
from hyq_mj.sweep.plan import Plan, build_rows, default_chunk


def _spec(rows: int) -> object:
    payloads = rows // 32
    if payloads < 1 or rows % 32:
        raise SystemExit("--rows must be a multiple of 32")
    return from_dict({
        "experiment": "walking", "cycles": 1, "design": "grid",
        "parameters": {"supply.cracking_pressure": {"low": 1.0e7, "high": 1.6e7, "num": 16},
                       "payload_mass.mass": ({"low": 0.0, "high": 2.0, "num": payloads} if payloads > 1 else [0.0]),
                       "controller": ["pid", "gain_scheduled"]},
    })


def _empty(item: int) -> int:
    return item


def _timed(spec: object, cluster: ClusterOption, chunk: int, folder: pathlib.Path) -> float:
    outcome = sweep(spec, out=str(folder), cluster=cluster, chunk=chunk, figure_file=False)
    assert len(outcome.table) == len(spec.rows()) and (outcome.table["error"] == "").all()
    return outcome.wall


def _all_threads(spec: object, chunk: int) -> float:
    """The chunks one after the other in this process with a MuJoCo batch thread per CPU (the sweep's tasks use
    one), parts not written."""
    plan = Plan.of(spec, build_rows(spec), chunk)
    start = time.perf_counter()
    for i in range(len(plan.chunks)):
        run_chunk(plan.task(i, nthread=None))
    return time.perf_counter() - start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", type=int, default=256)
    p.add_argument("--chunks", default="4,8,16,32,64", help="chunk sizes on the cluster")
    p.add_argument("--serial-chunks", default="16,64", help="chunk sizes in this process")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--empty", type=int, default=200, help="empty tasks for the overhead")
    args = p.parse_args()
    spec = _spec(args.rows)
    chunks = [int(c) for c in args.chunks.split(",") if c]
    serial_chunks = [int(c) for c in args.serial_chunks.split(",") if c]
    print(f"{args.rows} rows of the walking cycle (1 cycle, 2 s each); load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} CPUs")
    from dask.distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        start = time.perf_counter()
        local = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                             dashboard_address=None, silence_logs=logging.ERROR)
        started = time.perf_counter() - start
        on_dask = ClusterOption(address=local.scheduler_address)
        try:
            with Cluster(on_dask) as cluster:  # the overhead per task: empty tasks, and a warm-up of the workers
                items = list(range(args.empty))
                cluster.run(_empty, items[:10], keys=[f"warm-{i}" for i in range(10)], on_result=lambda i, r: None)
                t0 = time.perf_counter()
                cluster.run(_empty, items, keys=[f"empty-{i}" for i in items], on_result=lambda i, r: None)
                overhead = (time.perf_counter() - t0) / len(items)
            print(f"LocalCluster of {args.workers} worker processes: started in {started:.1f} s; overhead per "
                  f"empty task {overhead * 1e3:.2f} ms (round trip of {args.empty}, {args.workers} workers)")
            _timed(_spec(32), on_dask, 8, root / "warm")  # the workers import hyq_mj and load the kernel once
            results = []
            for chunk in serial_chunks:
                wall = _timed(spec, ClusterOption(workers=0), chunk, root / f"serial-{chunk}")
                results.append(("serial (this process)", chunk, wall))
                print(f"  serial, chunk {chunk:3}: {wall:6.1f} s", flush=True)
            wall = _all_threads(spec, max(serial_chunks))
            results.append(("serial, MuJoCo threads", max(serial_chunks), wall))
            print(f"  serial, chunk {max(serial_chunks):3}, a MuJoCo thread per CPU: {wall:6.1f} s", flush=True)
            for chunk in chunks:
                wall = _timed(spec, on_dask, chunk, root / f"dask-{chunk}")
                results.append((f"Dask, {args.workers} workers", chunk, wall))
                print(f"  Dask,   chunk {chunk:3}: {wall:6.1f} s", flush=True)
        finally:
            local.close()
    best_serial = min(w for name, _, w in results if name.startswith("serial ("))
    print()
    print(f"{'where':24}{'rows/task':>10}{'tasks':>7}{'wall s':>9}{'ms/row':>9}{'vs serial':>11}")
    for name, chunk, wall in results:
        tasks = -(-args.rows // chunk)
        print(f"{name:24}{chunk:>10}{tasks:>7}{wall:>9.1f}{wall / args.rows * 1e3:>9.1f}{best_serial / wall:>10.2f}x")
    print(f"default chunk for {args.rows} rows on {args.workers} workers: {default_chunk(args.rows, args.workers)} "
          "rows per task")


if __name__ == "__main__":
    main()
