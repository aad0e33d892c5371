"""Operating-space sweeps: every point of a grid of configurations, on the study engine.

    res = run_sweep(base_cfg, axes, PointSettings(revolutions=64), "out/sweep", workers=None)
    res.rows            # one dict per grid point: point_index, the varied fields, RESULT_COLUMNS

The grid (sweep_spec) is the product of the ``--vary`` axes. Points not yet in the
store (sweep_store) are grouped into tasks and run with :func:`rotor_hht.engine.run_batches`
(serial, a LocalCluster on 127.0.0.1, or an existing Dask cluster); each finished task
is written to the store as it completes, so an interrupted sweep continues where it
stopped. A point's result depends only on its configuration and the point settings
(sweep_point), so it is the same, bit for bit, whichever engine, worker or batch ran it
(on one kind of machine: BLAS picks its kernels by CPU). ``seconds`` and ``cpu_seconds``
are the only columns that are not reproducible.
"""
from __future__ import annotations

import copy
import functools
import json
import os
import time
from collections import Counter
from dataclasses import dataclass, field

from rotor_sim_node.model.config import RotorConfig, to_dict

from .sweep_point import RESULT_COLUMNS, PointSettings, run_point
from .sweep_spec import Axis, grid
from .sweep_store import SweepStore, canonical_json, point_key

__all__ = ["run_sweep", "SweepResult", "point_config", "part_schema", "DEFAULT_TASK_POINTS"]

#: points per engine task unless --batch-size: small enough that a lost task costs little, large
#: enough that the engine's per-task cost (milliseconds) is negligible against the points' seconds
DEFAULT_TASK_POINTS = 8


def _pa_type(kind):
    import pyarrow as pa
    return {"str": pa.string(), "bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
            "list": pa.list_(pa.float64()), str: pa.string(), bool: pa.bool_(), int: pa.int64(),
            float: pa.float64()}[kind]


def part_schema():
    import pyarrow as pa
    return pa.schema([("point_key", pa.string()), ("overrides", pa.string())]
                     + [(n, _pa_type(k)) for n, k in RESULT_COLUMNS])


def point_config(base: dict, overrides: dict) -> dict:
    """The nested config dict of a point: ``base`` with dotted ``overrides`` set."""
    d = copy.deepcopy(base)
    for path, value in overrides.items():
        node = d
        *head, last = path.split(".")
        for h in head:
            node = node[h]
        node[last] = value
    return d


def _run_batch(base: dict, settings: dict, items: list) -> list:
    """Engine task: run the points ``items`` = [(index, overrides, key)] (module level: pickled)."""
    st = PointSettings(**settings)
    rows = []
    for _index, overrides, key in items:
        row = run_point(point_config(base, overrides), st)
        row["point_key"] = key
        row["overrides"] = canonical_json(overrides)
        rows.append(row)
    return rows


@dataclass
class SweepResult:
    """The table of a sweep (pyarrow, one row per grid point in grid order) and how it was made."""

    table: object
    axes: list
    computed: int
    reused: int
    seconds: float
    table_path: object = None
    _rows: list | None = field(default=None, repr=False)

    @property
    def rows(self) -> list:
        """The table as a list of dicts (built on first use)."""
        if self._rows is None:
            self._rows = self.table.to_pylist()
        return self._rows

    def scalar_rows(self) -> list:
        """The rows without the Poincare lists (cheap for large grids)."""
        if self._rows is not None:
            return self._rows
        lists = [n for n, k in RESULT_COLUMNS if k == "list"]
        return self.table.drop_columns(lists).to_pylist()

    def summary(self) -> dict:
        """What ``--json`` prints: points, computed / reused, statuses, periods, regimes, time."""
        cols = self.table.select(["status", "period", "regime", "settled", "seconds"]).to_pydict()
        ok = [i for i, s in enumerate(cols["status"]) if s == "ok"]
        periods = Counter(int(cols["period"][i]) for i in ok)
        n = self.table.num_rows
        return {"points": n, "computed": self.computed, "reused": self.reused,
                "status": dict(Counter(cols["status"])),
                "periods": {str(k): periods[k] for k in sorted(periods)},
                "regimes": dict(Counter(cols["regime"][i] for i in ok)),
                "not_settled": sum(1 for i in ok if not cols["settled"][i]),
                "axes": {a.name: len(a) for a in self.axes},
                "seconds": round(self.seconds, 3),
                "point_seconds_mean": round(sum(cols["seconds"]) / max(1, n), 4),
                "table": str(self.table_path) if self.table_path else None}


def _grid_table(stored, keys, points, axes):
    """The stored rows of the grid's points in grid order, with point_index and the varied fields first."""
    import pyarrow as pa
    first: dict = {}
    for i, k in enumerate(stored.column("point_key").to_pylist()):
        first.setdefault(k, i)
    t = stored.take(pa.array([first[k] for k in keys], type=pa.int64())).drop_columns(["overrides"])
    cols = [pa.array(range(len(points)), type=pa.int64())]
    names = ["point_index"]
    for a in axes:
        cols.append(pa.array([p[a.name] for p in points], type=_pa_type(a.kind)))
        names.append(a.name)
    return pa.Table.from_arrays(cols + t.columns, names=names + t.column_names)


def run_sweep(base: RotorConfig, axes: list[Axis], settings: PointSettings, out_dir, *, workers=None,
              scheduler=None, batch_size=None, force: bool = False, progress: bool = True) -> SweepResult:
    """Run (or finish) the sweep into ``out_dir``; returns the table of every grid point."""
    import pyarrow as pa

    from rotor_hht.engine import default_batch_size, run_batches
    t0 = time.perf_counter()
    base_d = to_dict(base)
    st_d = settings.as_dict()
    store = SweepStore(out_dir, base_d, st_d, force=force)
    points = grid(axes)
    keys = [point_key(point_config(base_d, p)) for p in points]
    schema = part_schema()
    stored = store.load(schema)
    have = set(stored.column("point_key").to_pylist()) if stored is not None else set()
    todo = [(i, p, k) for i, (p, k) in enumerate(zip(points, keys)) if k not in have]
    fresh: list = []

    def on_batch(_first, rows):
        fresh.append(store.write_part(rows, schema))

    if todo:
        nw = 1 if workers == 0 else (workers or os.cpu_count() or 1)
        bs = batch_size or default_batch_size(len(todo), nw, cap=DEFAULT_TASK_POINTS)
        run_batches(functools.partial(_run_batch, base_d, st_d), todo, workers=workers, scheduler=scheduler,
                    batch_size=bs, progress=progress, desc="sweep", on_batch=on_batch)
    all_rows = pa.concat_tables(([stored] if stored is not None else []) + fresh)
    table = _grid_table(all_rows, keys, points, axes)
    res = SweepResult(table=table, axes=list(axes), computed=len(todo), reused=len(points) - len(todo),
                      seconds=time.perf_counter() - t0)
    res.table_path = store.write_table(table)
    (store.dir / "axes.json").write_text(json.dumps([{"name": a.name, "values": list(a.values), "form": a.form}
                                                      for a in axes], indent=1), encoding="utf-8")
    return res
