"""The replay of an MCAP recording through the live monitor's pipeline, without ROS.

    run = run_mcap("bags/paper_crack.mcap")       # OfflineRun: results, log times, outputs, pipeline

What ``hht_monitor_node`` does with each message it receives, done to each recorded
``/rotor/vibration`` message in file order: decode it (:func:`msgs_util.cdr.chunk_from_cdr`;
a message that is not a valid chunk is reported ``malformed`` and skipped), feed it to a
:class:`~hht_monitor_node.pipeline.MonitorPipeline` built with the node's default
parameters (:data:`NODE_DEFAULTS`: four revolutions a window, the torsional natural
frequency estimated per window), hold its anomalies for the input-stream status
(:class:`~hht_monitor_node.event_hold.EventHold`, in recording time) and note what the node
would publish (:class:`Output`). So the decisions are those the live node takes on the
same messages (``tests/test_replay_identity.py`` checks it against the node itself).
:func:`hht_monitor_node.analyze_mcap.analyze_mcap` builds the report, figures and results
MCAP from it. Not reproduced offline: the node's wall-clock outputs (the periodic
diagnostics every ``diagnostics_period_s``, STALE, latency).

A recording cut by a crash (``kill -9``) is read up to its last complete MCAP chunk
(:func:`msgs_util.mcap_read.read_raw`); the run says so (``truncated``).
"""
from __future__ import annotations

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

from .event_hold import EventHold, loud
from .feature_pool import MAX_PENDING_BYTES, FeaturePool
from .features import compute_features
from .params import SPECS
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


#: the monitor node's defaults of what the replay reproduces (hht_monitor_node.params; ``torsional_hz`` None:
#: estimated per window, the parameter's 0; ``hardware_id``: the root namespace's rotor)
NODE_DEFAULTS = {**{n: SPECS[n].default for n in ("revolutions", "hhs_max_order", "hhs_n_freq", "hhs_time_bin",
                                                  "event_hold_s", "image_colormap", "image_dynamic_range_db")},
                 "torsional_hz": SPECS["torsional_hz"].default or None, "hardware_id": "rotor"}


def _check_workers(workers) -> int:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= 64:
        raise ValueError(f"workers = {workers!r} is invalid: allowed an integer in [1, 64] "
                         "(1: serial, in this process; N > 1: compute_features in N worker processes)")
    return int(workers)


def run_mcap(path, *, topic: str = VIBRATION_TOPIC, pipeline: MonitorPipeline | None = None,
             keep_samples: bool = False, revolutions: int = NODE_DEFAULTS["revolutions"],
             torsional_hz: float | None = NODE_DEFAULTS["torsional_hz"], detector_config=None,
             max_windows: int | None = None, event_hold_s: float = NODE_DEFAULTS["event_hold_s"],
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
    it is called with, or computes it itself (:mod:`hht_monitor_node.feature_pool`). So every
    result, event, counter and output is the serial path's (tests/test_offline_parallel.py); ``processing_s`` is then the worker's
    ``compute_features`` time plus the rest of the window's work here. Serial anyway with
    ``max_windows`` (reading stops at the same message) or a pipeline with its own ``features_fn``.
    """
    workers = _check_workers(workers)
    pipe = pipeline if pipeline is not None else MonitorPipeline(
        detector_config, revolutions=revolutions, torsional_hz=torsional_hz, **pipeline_options)
    run = OfflineRun(path=str(path), pipeline=pipe, info=ScanInfo(str(path)))
    replay = _Replay(run, keep_samples=keep_samples, event_hold_s=event_hold_s, max_windows=max_windows)
    if workers > 1 and max_windows is None and pipe.features_fn is compute_features:
        _replay_parallel(path, topic, replay, workers)
    else:
        _replay_serial(path, topic, replay)
    if run.messages == 0:
        have = ", ".join(sorted(run.info.channels)) or "no topics"
        raise McapError(f"{run.info.path}: no messages on topic {topic!r}; the file has: {have}")
    return run


class _Split:
    """Wall time split lap by lap into reading (and decoding) the file and the pipeline's work."""

    def __init__(self):
        self.read_s = self.pipeline_s = 0.0
        self._t = time.perf_counter()

    def read(self) -> None:
        """A lap of reading ends."""
        t = time.perf_counter()
        self.read_s, self._t = self.read_s + (t - self._t), t

    def fed(self) -> None:
        """A lap of the pipeline's work ends."""
        t = time.perf_counter()
        self.pipeline_s, self._t = self.pipeline_s + (t - self._t), t


class _Replay:
    """What the node does with each message it receives, in recording time: the pipeline, the held
    events (:class:`~hht_monitor_node.event_hold.EventHold`, released ``event_hold_s`` of log time
    later) and the outputs it would publish, into ``run``."""

    def __init__(self, run: OfflineRun, *, keep_samples: bool, event_hold_s: float, max_windows: int | None):
        self.run, self.pipe = run, run.pipeline
        self.buf = _SampleBuffer(keep_samples=int(3 * 360 * self.pipe.revolutions * 1.5)) if keep_samples else None
        self.hold = EventHold(self.pipe, int(event_hold_s * 1e9))
        self.max_windows = max_windows
        self.last: WindowResult | None = None
        self.worker_s: dict = {}           # id(features) -> the worker's compute time, for processing_s

    def _output(self, log_ns: int, result: WindowResult | None) -> None:
        self.run.outputs.append(Output(log_ns, result, self.run.counts(), self.hold.held(log_ns),
                                       None if result is not None else self.last))

    def handle(self, log_ns: int, item, n_bytes: int) -> bool:
        """One message through the pipeline, as the node; True when ``max_windows`` is reached."""
        run = self.run
        run.messages += 1
        run.first_log_ns = log_ns if run.first_log_ns is None else run.first_log_ns
        run.last_log_ns = log_ns
        if not isinstance(item, Chunk):
            e = {"kind": "malformed", "first_index": None, "count": 0,
                 "detail": f"not a valid chunk ({n_bytes} bytes): {str(item)[:300]}", "window": None}
            run.malformed.append(e)
            self.hold.add(log_ns, e)
            self._output(log_ns, None)
            return False
        if self.buf is not None:
            self.buf.add(item)
        results = self.pipe.feed(item)
        if self.worker_s:
            for r in results:
                r.processing_s += self.worker_s.pop(id(r.features), 0.0)
            self.worker_s.clear()
        noisy = loud(self.hold.take_new(self.pipe, log_ns))
        for r in results:
            run.results.append(r)
            run.log_times.append(int(log_ns))
            self._output(int(log_ns), r)
            self.last = r
            if self.buf is not None:
                run.samples.append(self.buf.window(r.first_index, r.last_index, self.pipe.channels))
        if noisy and not results:
            self._output(int(log_ns), None)
        return self.max_windows is not None and len(run.results) >= self.max_windows


def _replay_serial(path, topic: str, replay: _Replay) -> None:
    """Every message through the pipeline in this process, one after the other."""
    split = _Split()
    for log_ns, item, raw in iter_vibration(path, topic, replay.run.info):
        split.read()
        stop = replay.handle(log_ns, item, len(raw.data))
        split.fed()
        if stop:
            break
    split.read()
    replay.run.decode_s, replay.run.pipeline_s = split.read_s, split.pipeline_s


def _replay_parallel(path, topic: str, replay: _Replay, workers: int) -> None:
    """The windows cut ahead as the file is read, their features computed by a :class:`FeaturePool`;
    the messages held back until the pipeline may take them (it falls at most ``ahead`` windows and
    :data:`~hht_monitor_node.feature_pool.MAX_PENDING_BYTES` of messages behind the cutter)."""
    run, pipe = replay.run, replay.pipe
    pool = FeaturePool(pipe, workers, replay.worker_s)
    run.workers = workers
    pending: deque = deque()           # (log_ns, item, bytes) read, not yet fed to the pipeline
    pending_bytes = 0
    split = _Split()
    pipe.features_fn = pool.features
    try:
        for log_ns, item, raw in iter_vibration(path, topic, run.info):
            split.read()
            if isinstance(item, Chunk):
                pool.cut_ahead(item)
            pending.append((log_ns, item, len(raw.data)))
            pending_bytes += len(raw.data)
            while pending and (pool.full or pending_bytes > MAX_PENDING_BYTES):
                m = pending.popleft()
                pending_bytes -= m[2]
                replay.handle(*m)
            pool.drop_unasked()
            split.fed()
        split.read()
        while pending:
            replay.handle(*pending.popleft())
        split.fed()
    finally:
        pipe.features_fn = compute_features
        pool.close()
        run.precomputed = pool.precomputed
    split.read()
    run.decode_s, run.pipeline_s = split.read_s, split.pipeline_s


def results_path(recording, out_dir) -> Path:
    """``out_dir/<name>.results.mcap`` for ``recording`` ``<name>.mcap``."""
    return Path(out_dir) / f"{Path(recording).stem}.results.mcap"
