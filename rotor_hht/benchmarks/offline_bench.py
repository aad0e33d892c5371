"""``rotor-hht bench-offline``: offline analysis of a recording, timed against real time.
"""
from __future__ import annotations

import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from hht_monitor_node.analyze_mcap import analyze_mcap
from hht_monitor_node.offline import _check_workers, iter_vibration, run_mcap
from msgs_util.cdr import chunk_from_cdr, chunk_to_cdr
from msgs_util.chunk import Chunk
from msgs_util.mcap_read import read_raw
from msgs_util.mcap_write import McapError, McapRecorder
from msgs_util.topics import MSG_TYPE, VIBRATION_TOPIC, topic_matches

# --------------------------------------------------------------------------- benchmark

def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {platform.machine()}, {cpu}, Python {platform.python_version()}"


def _default_bench_recording(tmpdir: Path) -> Path:
    """The crack_rub reference bag (bags/ of the source tree or the working directory), else the same
    recording simulated now (as scripts/make_bags.py writes it, without its zstd compression)."""
    for base in (Path(__file__).resolve().parents[2], Path.cwd()):
        ref = base / "bags" / "paper_crack_rub.mcap"
        if ref.is_file():
            return ref
    from msgs_util.chunk import vibration_chunk
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import Stream
    cfg = preset("paper", "crack_rub").replace(**{"integration.model": "reduced"})
    s = Stream(cfg, model="reduced")
    p = tmpdir / "simulated_crack_rub.mcap"
    with McapRecorder(p, flush_every_s=None) as rec:
        for _ in range(12 * 16):
            c = s.next(90)
            ch = vibration_chunk(s.sample_rate_hz, int(c["sample_index"][0]), float(c["time_s"][0]),
                                 shaft_angle=c["shaft_angle_deg"], lateral_y=c["lateral_y_m"],
                                 lateral_z=c["lateral_z_m"], torsional=c["torsional_rad"])
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, chunk_to_cdr(ch), int(round((ch.t0 + ch.n / ch.fs) * 1e9)))
    return p


def _tiled_recording(src: Path, dst: Path, seconds: float) -> Path:
    """``src``'s chunk topics repeated back to back (indices, times and the shaft angle carried on)
    until ``seconds`` of data, uncompressed as ``rotor-hht record`` writes: a long live-like recording."""
    from msgs_util.topics import GROUND_TRUTH_TOPIC
    msgs = [(r.topic, r.log_time_ns, chunk_from_cdr(r.data)) for r in read_raw(src, [VIBRATION_TOPIC,
                                                                                      GROUND_TRUTH_TOPIC])]
    vib = [c for t, _, c in msgs if topic_matches(VIBRATION_TOPIC, t)]      # recorded as /rotor/vibration
    if not vib:
        raise McapError(f"{src}: no {VIBRATION_TOPIC} messages to benchmark")
    n = vib[-1].end_index - vib[0].first_index
    fs = vib[0].fs
    ang = np.concatenate([c.column("shaft_angle") for c in vib])
    step = float(np.median(np.diff(ang))) if ang.size > 1 else 1.0
    reps = max(1, int(math.ceil(seconds * fs / n)))
    dt_ns = int(round(n / fs * 1e9))
    with McapRecorder(dst, flush_every_s=None) as rec:
        for k in range(reps):
            for topic, log_ns, c in msgs:
                data = c.data
                if topic_matches(VIBRATION_TOPIC, topic):
                    data = data.copy()
                    data[:, c.channels.index("shaft_angle")] += k * n * step
                cc = Chunk(c.channels, c.units, c.fs, c.first_index + k * n, c.t0 + k * n / c.fs, data, c.meta)
                rec.add_raw(topic, MSG_TYPE, chunk_to_cdr(cc), log_ns + k * dt_ns)
    return dst


#: targets (on one core: run it under ``taskset -c K ... --workers 1``): the serial pipeline with its
#: results MCAP and report at >= 40x real time, the HHT, features and detector <= 4 ms per window
TARGET_X_REALTIME = 40.0
TARGET_WINDOW_MS = 4.0


def bench_offline(path=None, repeats: int = 3, summary: bool = True, seconds: float = 60.0,
                  workers: int = 2) -> dict:
    """Offline analysis speed of a recording as a multiple of real time (median of ``repeats``).

    ``path`` None: the crack_rub reference bag tiled to ``seconds`` of data (the windows are the
    bag's, so the work per window is real) and written uncompressed, as a live recording is.

    * ``decode``: read the MCAP and decode every vibration chunk (``chunk_from_cdr``);
    * ``pipeline``: decode + :class:`MonitorPipeline` (HHT, features, detector) + write the results
      MCAP: the offline decisions (``rotor-hht analyze --no-figures --no-summary``), with
      ``workers`` processes (the ``analyze`` default, 2); ``pipeline_serial``: the same with
      ``workers=1`` (one core, as the live node);
    * ``analyze``: as ``pipeline`` plus the per-channel HHT summary (``rotor-hht analyze --no-figures``).
    """
    import statistics
    import tempfile
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} is invalid: allowed an integer >= 1")
    workers = _check_workers(workers)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if path is not None:
            rec = Path(path)
            label = str(rec)
        else:
            src = _default_bench_recording(tmp)
            rec = _tiled_recording(src, tmp / "bench_crack_rub.mcap", seconds)
            label = f"{src.parent.name}/{src.name} tiled to {seconds:g} s (uncompressed, as recorded live)"
        run_mcap(rec, workers=1)                       # warm caches (numba, imports, file)
        dec, pipe_t, ser_t, full, per_win = [], [], [], [], []
        n_samples = fs = n_win = None
        for _ in range(repeats):
            t = time.perf_counter()
            n = 0
            for _, item, _ in iter_vibration(rec):
                if isinstance(item, Chunk):
                    n += item.n
                    fs = item.fs
            dec.append(time.perf_counter() - t)
            n_samples = n
            t = time.perf_counter()
            rep = analyze_mcap(rec, tmp / "out", figures=False, summary=False, workers=1)
            ser_t.append(time.perf_counter() - t)
            n_win = rep["n_windows"]
            per_win.append(statistics.median([w["processing_s"] for w in rep["windows"]]) if rep["windows"] else 0.0)
            t = time.perf_counter()
            analyze_mcap(rec, tmp / "out", figures=False, summary=False, workers=workers)
            pipe_t.append(time.perf_counter() - t)
            if summary:
                t = time.perf_counter()
                analyze_mcap(rec, tmp / "out", figures=False, summary=True, workers=workers)
                full.append(time.perf_counter() - t)
        data_s = n_samples / fs if fs else 0.0
        med = statistics.median
        out = {"recording": label, "data_s": data_s, "samples": n_samples, "windows": n_win,
               "repeats": repeats, "workers": workers,
               "decode_s": med(dec), "decode_x_realtime": data_s / med(dec),
               "pipeline_s": med(pipe_t), "pipeline_x_realtime": data_s / med(pipe_t),
               "pipeline_serial_s": med(ser_t), "pipeline_serial_x_realtime": data_s / med(ser_t),
               "window_processing_ms": 1e3 * med(per_win),
               "target_x_realtime": TARGET_X_REALTIME, "target_window_ms": TARGET_WINDOW_MS, "machine": _machine(),
               "load_average": [round(v, 2) for v in os.getloadavg()]}
        if summary:
            out["analyze_s"] = med(full)
            out["analyze_x_realtime"] = data_s / med(full)
        out["met"] = {"serial_x_realtime": out["pipeline_serial_x_realtime"] >= TARGET_X_REALTIME,
                      "window_ms": out["window_processing_ms"] <= TARGET_WINDOW_MS,
                      "workers_faster_than_serial": workers == 1 or out["pipeline_s"] < out["pipeline_serial_s"]}
        out["ok"] = all(out["met"].values())
        return out


