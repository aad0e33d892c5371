"""Offline analysis of an MCAP recording with the live monitor's pipeline, without ROS.

    rep = analyze_mcap("bags/paper_crack.mcap", "out/crack")      # dict, JSON-ready
    run = run_mcap("bags/paper_crack.mcap")                       # OfflineRun: results, log times, pipeline

What ``hht_monitor_node`` does with each message it receives, done to each recorded
``/rotor/vibration`` message in file order: decode it (:func:`msgs_util.cdr.chunk_from_cdr`;
a message that is not a valid chunk is reported ``malformed`` and skipped) and feed it to a
:class:`~hht_monitor_node.pipeline.MonitorPipeline` built with the node's default
parameters (:data:`NODE_DEFAULTS`: four revolutions a window, the torsional natural
frequency estimated per window). So the decisions are those the live node takes on the
same messages (``tests/test_replay_identity.py`` checks it against the node itself).

:func:`analyze_mcap` adds, per analysed window, the per-channel HHT summary of
:func:`hht_monitor_node.analysis.window_summary` (mean IF and energy share of each IMF,
FFT orders), the four-panel figures, and a results MCAP ``<name>.results.mcap`` holding
what the node publishes, built by the node's own :mod:`hht_monitor_node.messages`:
``/hht_monitor/fault`` (``std_msgs/msg/String``, the window's JSON with scores, evidence
and features), ``/diagnostics`` (``diagnostic_msgs/msg/DiagnosticArray``: statuses
``hht_monitor: rotor fault`` and ``hht_monitor: input stream``) and ``/hht_monitor/hhs``
(``sensor_msgs/msg/Image``, rgb8 HHS). Each is logged at the ``log_time`` of the vibration
message that caused it. Not reproduced offline: the node's wall-clock outputs (the periodic
diagnostics every ``diagnostics_period_s``, STALE, latency).

A recording cut by a crash (``kill -9``) is read up to its last complete MCAP chunk
(:func:`msgs_util.mcap_read.read_raw`); the report says so (``truncated``,
``stop_reason``) and how many samples of an unfinished last window were not analysed.
"""
from __future__ import annotations

import hashlib
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from msgs_util.cdr import chunk_from_cdr
from msgs_util.chunk import Chunk
from msgs_util.mcap_read import ScanInfo, read_raw, single_topic
from msgs_util.mcap_write import McapError
from msgs_util.topics import MSG_TYPE, VIBRATION_TOPIC

from .pipeline import MonitorPipeline, WindowResult
from .recordings import ANALYSIS_NAMES

__all__ = ["NODE_DEFAULTS", "OfflineRun", "Output", "iter_vibration", "run_mcap"]

# --------------------------------------------------------------------------- reading + pipeline

def iter_vibration(path, topic: str = VIBRATION_TOPIC, info: ScanInfo | None = None):
    """Yield ``(log_time_ns, chunk, raw)`` for every message on ``topic`` in file order; ``chunk``
    is the :class:`Chunk` (``chunk_from_cdr``), or the exception when the message is not a valid
    chunk (the live node reports such a message and skips it). A relative ``topic`` (the default)
    is found in any namespace; it must match one recorded topic only."""
    found = None
    for raw in read_raw(path, topic, info):
        found = single_topic(path, topic, found, raw.topic)
        if raw.type_name != MSG_TYPE:
            raise McapError(f"{path}: topic {topic!r} has type {raw.type_name}, expected {MSG_TYPE}")
        try:
            item = chunk_from_cdr(raw.data)
        except Exception as exc:  # noqa: BLE001 - as the node: any undecodable message is reported
            item = exc
        yield raw.log_time_ns, item, raw


class _SampleBuffer:
    """The recent chunks, to cut the samples of a finished window out again."""

    def __init__(self, keep_samples: int):
        self.keep = int(keep_samples)
        self.chunks: list[Chunk] = []
        self.n = 0

    def add(self, c: Chunk) -> None:
        self.chunks.append(c)
        self.n += c.n
        while self.chunks and self.n - self.chunks[0].n >= self.keep:
            self.n -= self.chunks.pop(0).n

    def window(self, a: int, b: int, channels: dict) -> dict | None:
        """Arrays (analysis names) of samples a..b (first copy of each index), None if incomplete."""
        n = b - a + 1
        roles = None
        for c in self.chunks:
            if max(a, c.first_index) < min(b + 1, c.end_index):
                roles = [r for r in ANALYSIS_NAMES if channels.get(r) is not None and channels[r] in c.channels]
                break
        if roles is None:
            return None
        out = np.full((n, len(roles)), np.nan)
        have = np.zeros(n, dtype=bool)
        for c in self.chunks:
            lo, hi = max(a, c.first_index), min(b + 1, c.end_index)
            if lo >= hi:
                continue
            try:
                cols = [c.channels.index(channels[r]) for r in roles]
            except ValueError:
                continue
            rows = np.arange(lo - a, hi - a)
            new = ~have[rows]
            src = c.data[lo - c.first_index:hi - c.first_index][:, cols]
            out[rows[new]] = src[new]
            have[rows[new]] = True
        while self.chunks and self.chunks[0].end_index <= b + 1:      # done with these
            self.n -= self.chunks.pop(0).n
        if not have.all():
            return None
        return {ANALYSIS_NAMES[r]: np.ascontiguousarray(out[:, j]) for j, r in enumerate(roles)}


@dataclass
class Output:
    """One publication of the monitor: after a window (``result`` set) or a state update after an
    input anomaly without a window (``result`` None; ``last`` the previous window)."""

    log_time_ns: int
    result: WindowResult | None
    counts: dict
    recent_events: list
    last: WindowResult | None = None


@dataclass
class OfflineRun:
    """What :func:`run_mcap` found: the results in order, the ``log_time`` of the message that
    completed each, what the node would have published (``outputs``), the window samples (if
    kept), the pipeline (events, counts), the malformed messages and the scan."""

    path: str
    results: list = field(default_factory=list)
    log_times: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    samples: list = field(default_factory=list)           # per result: dict of arrays, or None
    pipeline: MonitorPipeline | None = None
    info: ScanInfo | None = None
    messages: int = 0
    malformed: list = field(default_factory=list)         # event dicts, as the node reports them
    first_log_ns: int | None = None
    last_log_ns: int | None = None
    decode_s: float = 0.0
    pipeline_s: float = 0.0
    workers: int = 1                                      # processes computing the windows (1: this one)
    precomputed: int = 0                                  # windows whose features came from the pool

    @property
    def truncated(self) -> bool:
        return bool(self.info and self.info.truncated)

    def counts(self) -> dict:
        """The node's counters (:func:`hht_monitor_node.messages.pipeline_counts`); no latency offline."""
        from .messages import pipeline_counts
        return pipeline_counts(self.pipeline, malformed_messages=len(self.malformed), latency_median_ms="n/a")


#: the monitor node's defaults (hht_monitor_node/node.py param_specs)
NODE_DEFAULTS = {"revolutions": 4, "torsional_hz": None, "hhs_max_order": 20.0, "hhs_n_freq": 100, "hhs_time_bin": 8,
                 "hardware_id": "rotor", "event_hold_s": 5.0, "image_colormap": "viridis",
                 "image_dynamic_range_db": 60.0}


def _check_workers(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= 64:
        raise ValueError(f"workers = {workers!r} is invalid: allowed an integer in [1, 64] "
                         "(1: serial, in this process; N > 1: compute_features in N worker processes)")
    return int(workers)


#: windows cut ahead of the sequential pass, per worker (bounds the memory of a long recording)
_AHEAD_PER_WORKER = 4
#: bytes of read messages held before the sequential pass catches up, whatever the windows
_MAX_PENDING_BYTES = 32 << 20


class _Cut(ValueError):
    """Raised by the window cutter's features_fn: the window is recorded, not computed."""


def _inputs_digest(args: tuple, kwargs: dict) -> bytes:
    """Digest of every input of one compute_features call: the arrays' dtype, shape and bytes and
    the other arguments' repr (exact for floats, the frozen configs and the HHT options)."""
    h = hashlib.blake2b(digest_size=20)
    arrays = (*args[:3], kwargs.get("shaft_angle_deg"))
    for a in arrays:
        if a is None:
            h.update(b"None;")
            continue
        a = np.asarray(a)
        h.update(f"{a.dtype.str}{a.shape};".encode())
        h.update(np.ascontiguousarray(a).data)
    rest = sorted((k, v) for k, v in kwargs.items() if k != "shaft_angle_deg")
    h.update(repr((args[3:], rest)).encode())
    return h.digest()


def _pack_inputs(args: tuple, kwargs: dict) -> tuple:
    """The window's inputs for a worker: the three channels as one (n, 3) C-contiguous array, as
    the pipeline holds them (so the worker sees the same memory layout: strided column views)."""
    present = tuple(a is not None for a in args[:3])
    sig = np.stack([np.asarray(a) for a in args[:3] if a is not None], axis=1)
    return sig, present, args[3:], kwargs


def _window_features(sig, present: tuple, args: tuple, kwargs: dict):
    """Worker: compute_features of one window; ``(ok, result or the ValueError, seconds)``; of the
    HHTs only ``lateral_y`` is returned (the pipeline uses its spectrum)."""
    from .features import compute_features
    t = time.perf_counter()
    try:
        cols = iter(range(sig.shape[1]))
        chans = [sig[:, next(cols)] if p else None for p in present]
        feats, hhts = compute_features(*chans, *args, **kwargs)
    except ValueError as exc:
        return False, exc, time.perf_counter() - t
    return True, (feats, {"lateral_y": hhts["lateral_y"]}), time.perf_counter() - t


def _pool_context():
    import multiprocessing as mp
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


def run_mcap(path, *, topic: str = VIBRATION_TOPIC, pipeline: MonitorPipeline | None = None,
             keep_samples: bool = False, revolutions: int = 4, torsional_hz: float | None = None,
             detector_config=None, max_windows: int | None = None, event_hold_s: float = 5.0,
             workers: int = 2, **pipeline_options) -> OfflineRun:
    """Feed every chunk on ``topic`` of the recording, in file order, into the monitor pipeline, as
    ``hht_monitor_node`` does with each message it receives.

    ``pipeline``: a configured :class:`MonitorPipeline` (default: a new one with the monitor
    node's defaults: ``revolutions`` 4, ``torsional_hz`` None = estimated per window, the node's
    parameter 0). A message that is not a valid chunk is reported (``malformed``) and not fed.
    ``keep_samples``: also return the samples of every analysed window (for the HHT summary and
    the figures). ``max_windows``: stop reading after that many results. ``event_hold_s``: how long
    (recording time) an anomaly stays in the input-stream status, like the node's parameter.

    ``workers`` (default 2): ``1`` runs everything in this process, one message after the
    other. ``N > 1``: a first pass (a copy of the pipeline whose ``features_fn`` only records
    the window's inputs) cuts the windows as the file is read and hands ``compute_features`` of
    each to a pool of N processes, a bounded number ahead; the real pipeline then takes every
    message exactly as with ``workers=1`` and its ``features_fn`` returns the precomputed
    result whose inputs (bytes of every array, every other argument) are identical to the ones
    it is called with, or computes it itself. So every result, event, counter and output is the
    serial path's (tests/test_offline_parallel.py); ``processing_s`` is then the worker's
    ``compute_features`` time plus the rest of the window's work here. Serial anyway with
    ``max_windows`` (reading stops at the same message) or a pipeline with its own ``features_fn``.
    """
    workers = _check_workers(workers)
    pipe = pipeline if pipeline is not None else MonitorPipeline(
        detector_config, revolutions=revolutions, torsional_hz=torsional_hz, **pipeline_options)
    run = OfflineRun(path=str(path), pipeline=pipe, info=ScanInfo(str(path)))
    buf = _SampleBuffer(keep_samples=int(3 * 360 * pipe.revolutions * 1.5)) if keep_samples else None
    from .features import compute_features
    from .messages import is_quiet_event
    recent: list = []              # (log_ns, event dict), as the node's _recent (in recording time)
    seen = int(sum(pipe.event_counts.values()))
    last = None
    hold_ns = int(event_hold_s * 1e9)

    def recent_events(now_ns):
        while recent and recent[0][0] < now_ns - hold_ns:
            recent.pop(0)
        return [e for _, e in recent]

    def handle(log_ns, item, n_bytes) -> bool:
        """One message through the pipeline, as the node; True when ``max_windows`` is reached."""
        nonlocal seen, last
        run.messages += 1
        run.first_log_ns = log_ns if run.first_log_ns is None else run.first_log_ns
        run.last_log_ns = log_ns
        if not isinstance(item, Chunk):
            e = {"kind": "malformed", "first_index": None, "count": 0,
                 "detail": f"not a valid chunk ({n_bytes} bytes): {str(item)[:300]}", "window": None}
            run.malformed.append(e)
            recent.append((log_ns, e))
            run.outputs.append(Output(log_ns, None, run.counts(), recent_events(log_ns), last))
            return False
        if buf is not None:
            buf.add(item)
        results = pipe.feed(item)
        if worker_s:
            for r in results:
                r.processing_s += worker_s.pop(id(r.features), 0.0)
            worker_s.clear()
        total = int(sum(pipe.event_counts.values()))
        new, seen = total - seen, total
        loud = False
        if new > 0:
            evs = list(pipe.events)[-new:] if new <= len(pipe.events) else list(pipe.events)
            for e in evs:
                d = e.as_dict()
                recent.append((log_ns, d))
                loud = loud or not is_quiet_event(d)
        for r in results:
            run.results.append(r)
            run.log_times.append(int(log_ns))
            run.outputs.append(Output(int(log_ns), r, run.counts(), recent_events(log_ns)))
            last = r
            if buf is not None:
                run.samples.append(buf.window(r.first_index, r.last_index, pipe.channels))
        if loud and not results:
            run.outputs.append(Output(int(log_ns), None, run.counts(), recent_events(log_ns), last))
        return max_windows is not None and len(run.results) >= max_windows

    worker_s: dict = {}            # id(features) -> the worker's compute time, for processing_s
    parallel = workers > 1 and max_windows is None and pipe.features_fn is compute_features
    t_dec = t_pipe = 0.0
    t = time.perf_counter()
    if not parallel:
        for log_ns, item, raw in iter_vibration(path, topic, run.info):
            t1 = time.perf_counter()
            t_dec += t1 - t
            stop = handle(log_ns, item, len(raw.data))
            t = time.perf_counter()
            t_pipe += t - t1
            if stop:
                break
    else:
        import copy
        from concurrent.futures import ProcessPoolExecutor
        cut: list = []
        inflight: deque = deque()          # (digest, future) in window order

        def record(*args, **kwargs):
            cut.append((args, kwargs))
            raise _Cut("window cut for the worker pool")

        def precomputed(*args, **kwargs):
            key = _inputs_digest(args, kwargs)
            for i, (d, fut) in enumerate(inflight):
                if d == key:
                    break
            else:
                return compute_features(*args, **kwargs)        # not cut ahead: compute here
            for _ in range(i):
                inflight.popleft()[1].cancel()                  # windows the pipeline did not finish
            inflight.popleft()
            t_wait = time.perf_counter()
            try:
                ok, res, secs = fut.result()
            except Exception:  # noqa: BLE001 - a broken pool: compute here
                return compute_features(*args, **kwargs)
            if not ok:
                raise res                                       # compute_features' ValueError, as here
            # processing_s: the worker's compute time instead of the wait for it
            worker_s[id(res[0])] = secs - (time.perf_counter() - t_wait)
            run.precomputed += 1
            return res

        cutter = copy.deepcopy(pipe)
        cutter.features_fn = record
        pending: deque = deque()           # (log_ns, item, bytes) read, not yet fed to the pipeline
        pending_bytes = 0
        ahead = _AHEAD_PER_WORKER * workers
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context())
        run.workers = workers
        broken = False
        pipe.features_fn = precomputed
        try:
            for log_ns, item, raw in iter_vibration(path, topic, run.info):
                t1 = time.perf_counter()
                t_dec += t1 - t
                n_bytes = len(raw.data)
                if isinstance(item, Chunk):
                    cutter.feed(item)
                    cutter._pending_events.clear()            # it never returns a result: keep it small
                    for args, kwargs in cut:
                        if broken:
                            break
                        try:
                            fut = pool.submit(_window_features, *_pack_inputs(args, kwargs))
                        except Exception:  # noqa: BLE001 - a broken pool: the pipeline computes
                            broken = True
                            break
                        inflight.append((_inputs_digest(args, kwargs), fut))
                    cut.clear()
                pending.append((log_ns, item, n_bytes))
                pending_bytes += n_bytes
                while pending and (len(inflight) > ahead or pending_bytes > _MAX_PENDING_BYTES):
                    m = pending.popleft()
                    pending_bytes -= m[2]
                    handle(*m)
                while len(inflight) > ahead:                    # cut but never asked for
                    inflight.popleft()[1].cancel()
                t = time.perf_counter()
                t_pipe += t - t1
            t1 = time.perf_counter()
            t_dec += t1 - t
            while pending:
                handle(*pending.popleft())
            t = time.perf_counter()
            t_pipe += t - t1
        finally:
            pipe.features_fn = compute_features
            for _, fut in inflight:
                fut.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
    run.decode_s, run.pipeline_s = t_dec + (time.perf_counter() - t), t_pipe
    if run.messages == 0:
        have = ", ".join(sorted(run.info.channels)) or "no topics"
        raise McapError(f"{run.info.path}: no messages on topic {topic!r}; the file has: {have}")
    return run


def results_path(recording, out_dir) -> Path:
    """``out_dir/<name>.results.mcap`` for ``recording`` ``<name>.mcap``."""
    return Path(out_dir) / f"{Path(recording).stem}.results.mcap"
