"""``rotor-hht bench-sweep``: points per second of a sweep, serially and on a 2-worker LocalCluster.

The same grid (the ``rub`` case against the stator offset, reduced model) runs

1. through the engine serially (``workers=0``, in this process);
2. through the engine on a LocalCluster of ``workers`` processes (127.0.0.1), started and
   warmed up (compiled code loaded, one task per worker) before the clock starts; its
   start-up time is reported separately.

Both batch the points into tasks as ``rotor-hht sweep`` does. Printed: points per second
of 1 and 2 and their ratio (target >= 1.7 with 2 workers on two free cores), the engine's
overhead per point = (wall x workers - sum of the points' own times) / points, as a
fraction of the serial time per point (target <= 5 %), the engine's CPU time per point
(client, scheduler and workers besides the points' own CPU time: psutil), and whether the
rows are bitwise equal (every column but ``seconds``, ``cpu_seconds``). On a machine that
other jobs load, the speed-up and the wall-time overhead show the load, not the engine (the
load average is printed with them); the CPU-time overhead does not depend on it.
"""
from __future__ import annotations

import functools
import os
import platform
import time

import numpy as np
import psutil

from rotor_sim_node.model.config import preset, to_dict

from ..studies.sweep import _run_batch, point_config
from ..studies.sweep_point import PointSettings, run_point
from ..studies.sweep_spec import grid, parse_vary
from ..studies.sweep_store import point_key

__all__ = ["bench_sweep", "format_report"]


def _cpu(t) -> float:
    return t.user + t.system


def _rows_equal(a, b) -> bool:
    for ra, rb in zip(a, b):
        for k in ra:
            if k in ("seconds", "cpu_seconds"):
                continue
            x, y = ra[k], rb[k]
            if isinstance(x, float) and isinstance(y, float) and np.isnan(x) and np.isnan(y):
                continue
            if x != y:
                return False
    return len(a) == len(b)


def bench_sweep(points: int = 32, revolutions: int = 64, workers: int = 2, batch_size: int | None = None) -> dict:
    """Measure (see the module docstring); returns a JSON-ready dict."""

    from distributed import Client

    from rotor_hht.engine import default_batch_size, local_cluster, run_batches

    from ..studies.sweep import DEFAULT_TASK_POINTS
    base = preset("paper", "rub")
    axis = parse_vary(f"rub.offset_y_m=0.2e-6:1.5e-6:{points}", base)
    st = PointSettings(revolutions=revolutions)
    base_d, st_d = to_dict(base), st.as_dict()
    items = [(i, p, point_key(point_config(base_d, p))) for i, p in enumerate(grid([axis]))]
    fn = functools.partial(_run_batch, base_d, st_d)
    bs = batch_size or default_batch_size(points, workers, cap=DEFAULT_TASK_POINTS)   # as run_sweep
    run_point(point_config(base_d, items[0][1]), st)             # compile / load the kernels here
    me = psutil.Process()
    t, c = time.perf_counter(), me.cpu_times()
    serial = run_batches(fn, items, workers=0, batch_size=bs)
    t_serial = time.perf_counter() - t
    cpu_serial = _cpu(me.cpu_times()) - _cpu(c)
    own = sum(r["seconds"] for r in serial)
    own_cpu = sum(r["cpu_seconds"] for r in serial)
    t = time.perf_counter()
    cluster = local_cluster(workers)
    client = Client(cluster)
    t_start = time.perf_counter() - t
    try:
        client.wait_for_workers(workers)
        warm = [client.submit(fn, items[:1], pure=False, workers=[w]) for w in client.scheduler_info()["workers"]]
        client.gather(warm)
        procs = [me] + me.children(recursive=True)
        c0 = [_cpu(p.cpu_times()) for p in procs]
        t = time.perf_counter()
        par = run_batches(fn, items, scheduler=cluster.scheduler_address, batch_size=bs)
        t_par = time.perf_counter() - t
        cpu_par = sum(_cpu(p.cpu_times()) - a for p, a in zip(procs, c0))
    finally:
        client.close()
        cluster.close()
    own_par = sum(r["seconds"] for r in par)
    own_cpu_par = sum(r["cpu_seconds"] for r in par)
    per_point = t_serial / points
    cpu_per_point = own_cpu / points
    return {
        "machine": {"cpu_count": os.cpu_count(), "python": platform.python_version(),
                    "load_average_1min": os.getloadavg()[0]},
        "grid": f"rub case, {axis.name} = 0.2..1.5 um, {points} points, {revolutions} steady revolutions, "
                f"reduced model, {bs} point(s) per task",
        "serial_s": t_serial, "parallel_s": t_par, "cluster_start_s": t_start, "workers": workers,
        "points_per_s_serial": points / t_serial, "points_per_s_parallel": points / t_par,
        "speedup": t_serial / t_par,
        "serial_overhead_per_point_s": (t_serial - own) / points,
        "parallel_overhead_per_point_s": (t_par * workers - own_par) / points,
        "parallel_overhead_fraction": (t_par * workers - own_par) / points / per_point,
        "seconds_per_point": per_point,
        # CPU seconds the engine spends besides the points (client, scheduler, workers, pickling):
        # what the load of other jobs does not change
        "serial_engine_cpu_per_point_s": (cpu_serial - own_cpu) / points,
        "parallel_engine_cpu_per_point_s": (cpu_par - own_cpu_par) / points,
        "parallel_engine_cpu_fraction": (cpu_par - own_cpu_par) / points / cpu_per_point,
        "bitwise_equal": _rows_equal(serial, par),
    }


def format_report(r: dict) -> str:
    return "\n".join([
        f"rotor-hht bench-sweep: {r['grid']}",
        f"machine: {r['machine']['cpu_count']} cores, load average {r['machine']['load_average_1min']:.2f}",
        f"serial (engine, workers=0): {r['points_per_s_serial']:.3f} points/s ({r['seconds_per_point']:.3f} s/point)",
        f"{r['workers']} workers (LocalCluster, warm): {r['points_per_s_parallel']:.3f} points/s, "
        f"speedup {r['speedup']:.2f}x (target >= 1.7 on two free cores)",
        f"engine overhead per point: serial {r['serial_overhead_per_point_s'] * 1e3:.1f} ms, "
        f"{r['workers']} workers {r['parallel_overhead_per_point_s'] * 1e3:.1f} ms = "
        f"{100 * r['parallel_overhead_fraction']:.1f} % of the serial time per point (target <= 5 %)",
        f"engine CPU per point (client, scheduler, workers besides the points): serial "
        f"{r['serial_engine_cpu_per_point_s'] * 1e3:.1f} ms, {r['workers']} workers "
        f"{r['parallel_engine_cpu_per_point_s'] * 1e3:.1f} ms = {100 * r['parallel_engine_cpu_fraction']:.1f} % "
        "of a point's CPU time",
        f"cluster start-up (not in the figures above): {r['cluster_start_s']:.2f} s",
        f"results bitwise equal serially and on the cluster: {r['bitwise_equal']}",
    ])
