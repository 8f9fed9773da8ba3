"""Parameter sweeps and Monte Carlo on Dask: a spec's rows run in chunks of the batched engine, on an embedded
``LocalCluster`` by default or on a running Dask cluster by address, written as they finish and resumable.

``python -m hyq_mj.sweep SPEC.json`` (``__main__``); in Python ``sweep(load(path), out=..., cluster=...)``. The
spec's format is in ``spec``, the parameter names in ``parameters``, the output folder in ``store``; ``Cluster.run``
runs any picklable per-item task with the same fault handling.
"""

from hyq_mj.sweep.cluster import Cluster, ClusterOption
from hyq_mj.sweep.errors import SweepError, TaskError
from hyq_mj.sweep.runner import Interrupted, Outcome, sweep
from hyq_mj.sweep.spec import Spec, from_dict, load
from hyq_mj.sweep.tasks import ChunkResult, ChunkTask, run_chunk

__all__ = ["ChunkResult", "ChunkTask", "Cluster", "ClusterOption", "Interrupted", "Outcome", "Spec", "SweepError",
           "TaskError", "from_dict", "load", "run_chunk", "sweep"]
