"""Batched task engine for studies (sweeps, evaluations): serial, or on Dask distributed.

    results = run_batches(fn, items, workers=None, scheduler=None)

``fn(batch) -> list`` maps a list of items to a list of results of the same
length; it must be a module-level function (pickled to the workers). Items are
grouped into batches (tasks) so that the engine's per-task overhead is shared by
many points. Results come back in the order of ``items`` whatever the engine.

Engines
-------
* ``workers=0``: serial, in this process (debugging, and the reference the
  parallel runs must equal bitwise).
* ``scheduler="tcp://host:8786"``: an existing Dask cluster (``dask scheduler``
  and ``dask worker`` started elsewhere, each worker with this package installed).
* default: a ``distributed.LocalCluster`` bound to 127.0.0.1 only, with no
  dashboard, one single-threaded worker process per core (``workers=None``) or
  ``workers`` of them, numba/BLAS threads 1 in every worker.

Every task runs with the BLAS thread pools limited to one thread (threadpoolctl), in
this process too, so a task's result does not depend on where it ran.

``on_batch(first_index, results)`` is called in this process as each task
completes (in completion order), so a caller can store finished points as they
arrive (resumable studies).
"""
from __future__ import annotations

import math
import os
from typing import Any, Callable, Sequence

__all__ = ["EngineError", "run_batches", "default_batch_size", "TASKS_PER_WORKER", "local_cluster", "WORKER_ENV", "QUIET_CONFIG", "PRE_SPAWN_ENVIRON"]

#: Dask settings of a local cluster: no statistical profiler, and the event-loop tick, memory and
#: system monitors at 1-2 s instead of 20-500 ms. An idle 2-worker cluster then costs about 2 %
#: of a core instead of 14 %, which on short points is the engine's main cost.
QUIET_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                "distributed.worker.memory.monitor-interval": "1s",
                "distributed.admin.system-monitor.interval": "2s"}

#: Environment of every worker process: one thread per process, QUIET_CONFIG.
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1",
              **{"DASK_" + k.upper().replace(".", "__").replace("-", "_"): str(v) for k, v in QUIET_CONFIG.items()}}


class EngineError(ValueError):
    """A bad engine setting (workers, scheduler address, batch size)."""


#: Tasks per worker when the batch size is not given. Points of one study differ in cost (a point
#: whose transient decays slowly gets a longer warm-up, up to several times the others), so a
#: worker that draws the last long task idles the other (seen in the Dask task stream of
#: ``rotor-hht bench-sweep``: one 4-point task of 2.3 s among 0.6 s ones); smaller tasks share it out.
TASKS_PER_WORKER = 8


def default_batch_size(n_items: int, n_workers: int, cap: int | None = None) -> int:
    """Points per task: about TASKS_PER_WORKER tasks per worker (load balance, little lost on a
    crash), at most ``cap`` points per task."""
    if n_items <= 0:
        return 1
    bs = max(1, math.ceil(n_items / max(1, TASKS_PER_WORKER * n_workers)))
    return bs if cap is None else min(bs, cap)


def _check(workers, scheduler, batch_size) -> None:
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise EngineError(f"workers = {workers!r} is invalid: allowed an integer >= 0 (0 = serial in-process)")
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler and ":" not in scheduler:
            raise EngineError(f"scheduler = {scheduler!r} is invalid: allowed an address such as tcp://10.0.0.5:8786")
        if workers == 0:
            raise EngineError("workers = 0 (serial) cannot be combined with a scheduler address")
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1):
        raise EngineError(f"batch_size = {batch_size!r} is invalid: allowed an integer >= 1")


#: Environment the nanny sets before it spawns a worker: dask's default without
#: ``MALLOC_TRIM_THRESHOLD_=65536``. Setting that threshold turns off glibc's dynamic mmap
#: threshold, so every large array a point allocates (the runs' sample arrays) is a fresh mmap
#: with its pages faulted in again; the sweep points then took about 15 % longer in a worker than
#: in one process (``rotor-hht bench-sweep``: speed-up 1.57-1.71x with it, 1.85-1.91x without).
#: The memory it would hand back is a few arrays per worker.
PRE_SPAWN_ENVIRON = {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}


def local_cluster(n_workers: int | None = None):
    """A LocalCluster on 127.0.0.1: ``n_workers`` single-threaded processes, no dashboard."""
    import dask
    from distributed import LocalCluster
    n = n_workers or (os.cpu_count() or 1)
    # the scheduler serves its HTTP routes even without a dashboard: on 127.0.0.1 and a free port
    with dask.config.set({**QUIET_CONFIG, "distributed.nanny.pre-spawn-environ": dict(PRE_SPAWN_ENVIRON)}):
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                            scheduler_port=0, dashboard_address=None, env=dict(WORKER_ENV),
                            scheduler_kwargs={"dashboard_address": "127.0.0.1:0", "dashboard": False},
                            silence_logs=40)


def _one_thread():
    """BLAS/OpenMP pools limited to one thread for the duration of a task (threadpoolctl).

    Multi-threaded BLAS may sum in another order, so the same task could differ in the
    last bits between the serial path (this process, default pools) and a worker (one
    thread by WORKER_ENV; a remote ``dask worker`` has whatever it was started with).
    """
    from threadpoolctl import threadpool_limits
    return threadpool_limits(limits=1)


def _apply(fn, batch):
    with _one_thread():
        return list(fn(batch))


def _progress(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="pt", desc=desc, mininterval=0.5)


def run_batches(fn: Callable[[list], Sequence], items: Sequence[Any], *, workers: int | None = None,
                scheduler: str | None = None, batch_size: int | None = None, progress: bool = False,
                desc: str = "tasks", on_batch: Callable[[int, list], None] | None = None) -> list:
    """Apply ``fn`` to ``items`` in batches on the chosen engine; results in item order."""
    _check(workers, scheduler, batch_size)
    items = list(items)
    n = len(items)
    if n == 0:
        return []
    n_workers = 1 if workers == 0 else (workers or (os.cpu_count() or 1))
    bs = batch_size or default_batch_size(n, n_workers)
    starts = list(range(0, n, bs))
    out: list = [None] * n
    bar = _progress(n, progress, desc)

    def take(first: int, res: list) -> None:
        batch_len = min(bs, n - first)
        if len(res) != batch_len:
            raise RuntimeError(f"task at item {first} returned {len(res)} results for {batch_len} items")
        out[first:first + batch_len] = res
        if on_batch is not None:
            on_batch(first, res)
        if bar is not None:
            bar.update(batch_len)

    try:
        if workers == 0:
            for s in starts:
                take(s, _apply(fn, items[s:s + bs]))
            return out
        from distributed import Client, as_completed
        cluster = None
        if scheduler is None:
            cluster = local_cluster(n_workers)
            client = Client(cluster)
        else:
            client = Client(scheduler)
        try:
            futs = {}
            for s in starts:
                f = client.submit(_apply, fn, items[s:s + bs], pure=False)
                futs[f] = s
            for f in as_completed(list(futs)):
                take(futs[f], f.result())
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return out
    finally:
        if bar is not None:
            bar.close()
