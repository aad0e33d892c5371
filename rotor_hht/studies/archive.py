"""An archive of recordings through the monitor, on the study engine: ``rotor-hht analyze DIR|GLOB``.

    files = archive_files("plant/2026-*/*.mcap")            # or a folder of .mcap / .npz
    summary = analyze_archive(files, "out/archive", workers=2, scheduler=None)

Each file is one engine task (:func:`rotor_hht.engine.run_batches`: a local Dask cluster on
127.0.0.1, ``workers=0`` serially, ``scheduler=ADDRESS`` an existing cluster) and goes through the
live monitor's pipeline with its defaults (or the given settings): an ``.mcap`` its vibration topic
(:func:`hht_monitor_node.analyze_mcap.analyze_mcap`, without figures or results MCAP), an ``.npz``
(``rotor-hht simulate`` / ``rotor-hht import``) its arrays (:func:`hht_monitor_node.pipeline.run_arrays`).

``DIR/table.parquet`` has one row per file and window: the file, the window's index and sample
range, the held decision and the window's own, the level, the two fault scores, the ISO zone and
S_pp of the window, and the 1/2X, 1X, 2X, 3X amplitudes of each channel (m or rad, 0-peak).
``DIR/summary.json`` has per file its windows, the decisions counted, the majority, and the error
of a file that could not be analysed (a row-less file, never a crash of the run).

Resumable: a file's rows are stored as one Parquet part as soon as its task completes
(:class:`rotor_hht.studies.sweep_store.SweepStore`), keyed by the file's resolved path, size and
modification time and the monitor settings; the same command again analyses only the files not
stored yet (or changed since), and a folder made with other settings is refused.

Probe geometry: each file's own (:func:`hht_monitor_node.recordings.resolve_probes`: its metadata,
else the simulator's default), or ``probe_angles`` / ``rotation`` for every file (then part of the
store's key).
"""
from __future__ import annotations

import functools
import glob
import json
import os
from pathlib import Path

__all__ = ["SUFFIXES", "ORDERS", "archive_files", "is_archive", "file_key", "analyze_files", "analyze_archive",
           "schema"]

SUFFIXES = (".mcap", ".npz")
ORDERS = ("0.5X", "1X", "2X", "3X")
_CHANNELS = ("lateral_y", "lateral_z", "torsional")
_MONITOR = ("time_s", "shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad")


def _wanted(p: Path) -> bool:
    return p.is_file() and p.suffix.lower() in SUFFIXES and not p.name.endswith(".results.mcap")


def is_archive(spec: str) -> bool:
    """True for a glob pattern, or a folder of recordings that is not itself one rosbag2 bag (no
    metadata.yaml): what ``rotor-hht analyze`` runs as an archive."""
    if any(c in spec for c in "*?["):
        return True
    p = Path(spec)
    return p.is_dir() and not (p / "metadata.yaml").exists()


def archive_files(spec: str) -> list[Path]:
    """The recordings a folder (recursively) or a glob pattern names, sorted; ``*.results.mcap`` (what
    ``analyze`` writes) left out. ValueError naming the input when there is none."""
    p = Path(spec)
    if p.is_dir():
        found = sorted(x for x in p.rglob("*") if _wanted(x))
    else:
        found = sorted(Path(x) for x in glob.glob(spec, recursive=True) if _wanted(Path(x)))
    if not found:
        raise ValueError(f"FILE = {spec!r} is invalid: allowed a folder or glob pattern that names at least one "
                         f"recording ({', '.join(SUFFIXES)})")
    return found


def file_key(path: Path) -> dict:
    st = path.stat()
    return {"file": str(path.resolve()), "bytes": int(st.st_size), "mtime_ns": int(st.st_mtime_ns)}


@functools.lru_cache(maxsize=1)
def schema():
    """The table's columns (pyarrow; built once, on first use)."""
    import pyarrow as pa
    fields = [("file", pa.string()), ("file_key", pa.string()), ("window", pa.int64()),
              ("first_index", pa.int64()), ("last_index", pa.int64()), ("decision", pa.string()),
              ("window_decision", pa.string()), ("level", pa.string()), ("score_crack", pa.float64()),
              ("score_rub", pa.float64()), ("zone", pa.string()), ("s_pp_um", pa.float64()),
              ("error", pa.string())]
    for c in _CHANNELS:
        for o in ORDERS:
            fields.append((f"{c}_{o.replace('.', '_')}", pa.float64()))
    return pa.schema(fields)


def _row(name: str, key: str, w: dict) -> dict:
    scores = w.get("scores") or {}
    zones = w.get("zones") or {}
    row = {"file": name, "file_key": key, "window": int(w.get("index", 0)),
           "first_index": int(w.get("first_index", -1)), "last_index": int(w.get("last_index", -1)),
           "decision": w.get("decision"), "window_decision": w.get("window_decision"), "level": w.get("level"),
           "score_crack": scores.get("crack"), "score_rub": scores.get("rub"),
           "zone": zones.get("zone"), "s_pp_um": zones.get("s_pp_max_um"), "error": w.get("error")}
    orders = w.get("orders") or {}
    for c in _CHANNELS:
        for o in ORDERS:
            v = (orders.get(c) or {}).get(o)
            row[f"{c}_{o.replace('.', '_')}"] = None if v is None else float(v["amplitude"])
    return row


def _analyze_one(item: dict) -> list[dict]:
    """One file (engine item: path, key, settings) -> its rows; a failure is one row with the error."""
    path, key, st = Path(item["path"]), item["key"], item["settings"]
    try:
        if path.suffix.lower() == ".mcap":
            from hht_monitor_node.analyze_mcap import analyze_mcap
            rep = analyze_mcap(path, None, figures=False, summary=False, hhs=False, revolutions=st["revolutions"],
                               torsional_hz=st["torsional_hz"], detector_config=item["detector"], workers=1,
                               topic=st["topic"], results=False, write_json=False, require_window=True,
                               probe_angles=st.get("probe_angles"), rotation=st.get("rotation"))
            windows = rep["windows"] + [                 # a discarded window is a row with its reason
                {"index": d["window"], "first_index": d["first_index"],
                 "last_index": d["first_index"] + d["samples"] - 1, "error": f"discarded: {d['reason']}"}
                for d in rep.get("discarded", [])]
            windows.sort(key=lambda w: w.get("index", 0))
        else:
            from hht_monitor_node.pipeline import MonitorPipeline, run_arrays
            from hht_monitor_node.recordings import load_recording, resolve_probes
            arrays, fs, _f_rot = load_recording(path)
            probes, _ = resolve_probes(path, st.get("probe_angles"), st.get("rotation"))
            results, pipe = run_arrays({k: arrays[k] for k in _MONITOR if k in arrays}, fs,
                                       pipeline=MonitorPipeline(item["detector"], revolutions=st["revolutions"],
                                                                torsional_hz=st["torsional_hz"], probes=probes))
            windows = [r.as_dict() for r in results] + [     # a discarded window is a row with its reason
                {"index": e.window, "first_index": e.first_index, "last_index": e.first_index + e.count - 1,
                 "error": "discarded: " + e.detail.split("discarded: ", 1)[-1]}
                for e in pipe.events if e.kind == "window_discarded" and e.window is not None
                and e.first_index is not None]
            windows.sort(key=lambda w: w.get("index", 0))
            if not windows:
                raise ValueError(f"{path.name}: no complete window of {st['revolutions']} revolutions")
    except Exception as exc:           # noqa: BLE001 - a file that cannot be analysed is a result of the run
        row = _row(path.name, key, {})
        row.update(window=-1, error=f"{type(exc).__name__}: {exc}")
        return [row]
    return [_row(path.name, key, w) for w in windows]


def analyze_files(items: list) -> list:
    """Engine task: the rows of each file of the batch (module level: pickled to the workers)."""
    return [_analyze_one(it) for it in items]


def _summary(table_rows: list[dict], files: list[Path]) -> dict:
    per = {}
    for r in table_rows:
        e = per.setdefault(r["file_key"], {"file": r["file"], "windows": 0, "discarded": 0, "decisions": {},
                                           "error": None})
        if r["window"] == -1:                      # the file could not be analysed
            e["error"] = r["error"]
            continue
        if r["error"]:                             # a window the monitor discarded (the reason in the row)
            e["discarded"] += 1
            continue
        e["windows"] += 1
        d = r["decision"] or "none"
        e["decisions"][d] = e["decisions"].get(d, 0) + 1
    for e in per.values():
        e["majority"] = max(e["decisions"], key=e["decisions"].get) if e["decisions"] else None
    total = {}
    for e in per.values():
        for d, n in e["decisions"].items():
            total[d] = total.get(d, 0) + n
    return {"files": len(files), "files_failed": sum(1 for e in per.values() if e["error"]),
            "windows": sum(e["windows"] for e in per.values()),
            "discarded": sum(e["discarded"] for e in per.values()), "decisions": total,
            "per_file": sorted(per.values(), key=lambda e: e["file"])}


def analyze_archive(files: list[Path], out_dir, *, revolutions: int = 4, torsional_hz: float | None = None,
                    detector_config=None, probe_angles=None, rotation: str | None = None,
                    topic: str = "rotor/vibration", workers: int | None = None, scheduler: str | None = None,
                    batch_size: int | None = 1, progress: bool = True, log=print) -> dict:
    """Run the monitor over ``files`` on the engine into ``out_dir`` (resumable); the summary dict."""
    from rotor_hht.engine import run_batches
    from rotor_hht.studies.sweep_store import SweepStore, canonical_json
    table_schema = schema()
    settings = {"kind": "rotor_hht.archive/1", "revolutions": int(revolutions), "torsional_hz": torsional_hz,
                "topic": topic, "detector": None if detector_config is None else repr(detector_config)}
    if probe_angles is not None or rotation is not None:     # only then: earlier stores keep their key
        settings.update(probe_angles=None if probe_angles is None else [float(a) for a in probe_angles],
                        rotation=rotation)
    store = SweepStore(out_dir, {"archive": True}, settings)
    done = {}
    old = store.load(table_schema)
    if old is not None:
        for r in old.to_pylist():
            done.setdefault(r["file_key"], []).append(r)
    items, keys = [], []
    for f in files:
        key = canonical_json(file_key(f))
        keys.append(key)
        if key not in done:
            items.append({"path": str(f), "key": key, "settings": settings, "detector": detector_config})
    if log:
        log(f"archive of {len(files)} file(s): {len(files) - len(items)} from the store, {len(items)} to analyse")

    def store_batch(_first, results):
        rows = [r for res in results for r in res]
        store.write_part(rows, table_schema)
        for r in rows:
            done.setdefault(r["file_key"], []).append(r)

    run_batches(analyze_files, items, workers=workers, scheduler=scheduler, batch_size=batch_size,
                progress=progress, desc="files", on_batch=store_batch)
    rows = []
    for key in keys:                              # the files named now, in order; a part stored twice once
        seen = set()
        for r in done.get(key, []):
            if r["window"] not in seen:
                seen.add(r["window"])
                rows.append(r)
    import pyarrow as pa
    table = pa.Table.from_pylist(rows, schema=table_schema)
    path = store.write_table(table)
    summary = _summary(rows, files)
    summary["table"] = str(path)
    spath = Path(out_dir) / "summary.json"
    tmp = spath.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(summary, indent=1), encoding="utf-8")
    os.replace(tmp, spath)
    summary["summary"] = str(spath)
    return summary
