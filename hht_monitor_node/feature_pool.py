"""The features of a recording's windows computed ahead, in worker processes, for the offline replay.

    pool = FeaturePool(pipeline, workers=2, worker_s={})
    pool.cut_ahead(chunk)                  # every chunk, before the pipeline takes it
    pipeline.features_fn = pool.features   # the pipeline gets the worker's result for the same inputs

A copy of the pipeline (the *cutter*) takes every chunk first; its ``features_fn`` records
the window's inputs instead of computing them, and :func:`~hht_monitor_node.features.compute_features`
of that window goes to a pool of processes. The real pipeline then takes the same chunks and
its ``features_fn`` (:meth:`FeaturePool.features`) returns the precomputed result whose
inputs (bytes of every array, every other argument) are identical to the ones it is called
with, or computes it itself (a window not cut ahead, a broken pool). So every result is the
serial path's (tests/test_offline_parallel.py).
"""
from __future__ import annotations

import copy
import time
from collections import deque

import numpy as np

from .features import compute_features

__all__ = ["FeaturePool", "MAX_PENDING_BYTES"]

#: windows cut ahead of the sequential pass, per worker (bounds the memory of a long recording)
_AHEAD_PER_WORKER = 4
#: bytes of read messages held before the sequential pass catches up, whatever the windows
MAX_PENDING_BYTES = 32 << 20


class _Cut(ValueError):
    """Raised by the window cutter's features_fn: the window is recorded, not computed."""


def _inputs_key(args: tuple, kwargs: dict) -> tuple:
    """Every input of one compute_features call in comparable form: the arrays' dtype, shape and bytes
    (C order) and the other arguments' repr (exact for floats, the frozen configs and the HHT options)."""
    arrays = []
    for a in (*args[:3], kwargs.get("shaft_angle_deg")):
        if a is None:
            arrays.append(None)
            continue
        a = np.asarray(a)
        arrays.append((a.dtype.str, a.shape, a.tobytes()))
    rest = sorted((k, v) for k, v in kwargs.items() if k != "shaft_angle_deg")
    return tuple(arrays), repr((args[3:], rest))


def _pack_inputs(args: tuple, kwargs: dict) -> tuple:
    """The window's inputs for a worker: the three channels as one (n, 3) C-contiguous array, as
    the pipeline holds them (so the worker sees the same memory layout: strided column views)."""
    present = tuple(a is not None for a in args[:3])
    sig = np.stack([np.asarray(a) for a in args[:3] if a is not None], axis=1)
    return sig, present, args[3:], kwargs


def _window_features(sig, present: tuple, args: tuple, kwargs: dict):
    """Worker: compute_features of one window; ``(ok, result or the ValueError, seconds)``; of the
    HHTs only ``lateral_y`` is returned (the pipeline uses its spectrum)."""
    t = time.perf_counter()
    try:
        cols = iter(range(sig.shape[1]))
        chans = [sig[:, next(cols)] if p else None for p in present]
        feats, hhts = compute_features(*chans, *args, **kwargs)
    except ValueError as exc:
        return False, exc, time.perf_counter() - t
    return True, (feats, {"lateral_y": hhts["lateral_y"]}), time.perf_counter() - t


def _worker_loop(conn) -> None:
    """A worker process: one window's inputs in, :func:`_window_features` out, until ``None``."""
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            out = _window_features(*job)
        except Exception as exc:  # noqa: BLE001 - anything else: the pipeline computes the window itself
            out = (None, repr(exc), 0.0)
        conn.send(out)


def _pool_context():
    import multiprocessing as mp
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


class _Window:
    __slots__ = ("key", "job", "worker", "out")

    def __init__(self, key, job):
        self.key, self.job = key, job
        self.worker = None            # index of the process it was sent to
        self.out = None               # the worker's answer, once read


class FeaturePool:
    """``compute_features`` of the windows ahead of the pipeline in ``workers`` processes (module notes).

    Each worker process has its own pipe and at most one window at a time (so neither side can block
    the other); the windows cut ahead wait here, in order, for a free worker. No thread in this process:
    the caller's thread sends a window when a worker is free and reads each answer as soon as it is
    there (looked for at every chunk cut) or when the pipeline asks for it. ``worker_s`` (a dict the
    caller reads) gets, per precomputed result (keyed by ``id`` of its features), the worker's compute
    time less the time waited for it here.
    """

    def __init__(self, pipeline, workers: int, worker_s: dict):
        self.ahead = _AHEAD_PER_WORKER * int(workers)
        self.worker_s = worker_s
        self.precomputed = 0                   # windows whose features came from the pool
        self.broken = False
        self._cut: list = []                   # (args, kwargs) of the windows the cutter finished
        self._windows: deque = deque()         # _Window in window order: cut, not yet asked for
        self._cutter = copy.deepcopy(pipeline)
        self._cutter.features_fn = self._record
        ctx = _pool_context()
        self._conns, self._procs = [], []
        self._busy: list = []                  # per worker: the _Window it computes, or None
        try:
            for _ in range(int(workers)):
                here, there = ctx.Pipe(duplex=True)
                proc = ctx.Process(target=_worker_loop, args=(there,), daemon=True)
                proc.start()
                there.close()
                self._conns.append(here)
                self._procs.append(proc)
                self._busy.append(None)
        except Exception:  # noqa: BLE001 - no pool: the pipeline computes
            self.broken = True

    def _record(self, *args, **kwargs):
        self._cut.append((args, kwargs))
        raise _Cut("window cut for the worker pool")

    def _dispatch(self) -> None:
        """Read the answers the workers have ready (so they are free) and send them the oldest windows
        not yet sent."""
        if self.broken:
            return
        for i, busy in enumerate(self._busy):
            try:
                ready = busy is not None and self._conns[i].poll(0)
            except Exception:  # noqa: BLE001 - a broken pool: the pipeline computes
                ready, self.broken = False, True
            if ready:
                self._receive(busy)
        if self.broken:
            return
        todo = (w for w in self._windows if w.worker is None)
        for i, busy in enumerate(self._busy):
            if busy is not None:
                continue
            w = next(todo, None)
            if w is None:
                return
            try:
                self._conns[i].send(w.job)
            except Exception:  # noqa: BLE001 - a broken pool: the pipeline computes
                self.broken = True
                return
            w.worker, self._busy[i], w.job = i, w, None

    def _receive(self, w: _Window):
        """The answer for window ``w`` (sent), read from its worker (which is then free) unless read
        already; None if the worker died."""
        if w.out is not None:
            return w.out
        i = w.worker
        conn, proc = self._conns[i], self._procs[i]
        try:
            while not conn.poll(1.0):
                if not proc.is_alive():
                    raise EOFError("worker process ended")
            out = conn.recv()
        except Exception:  # noqa: BLE001 - a broken pool: the pipeline computes
            self.broken = True
            return None
        self._busy[i] = None
        w.out = out
        return out

    def _drop(self, w: _Window) -> None:
        """Forget window ``w``; a worker computing it is read (and freed)."""
        if w.worker is not None and w.out is None and not self.broken:
            self._receive(w)

    def cut_ahead(self, chunk) -> None:
        """The cutter takes ``chunk``; each window it finishes is queued for the workers (unless the pool broke)."""
        self._cutter.feed(chunk)
        self._cutter._pending_events.clear()            # it never returns a result: keep it small
        if not self.broken:
            for args, kwargs in self._cut:
                self._windows.append(_Window(_inputs_key(args, kwargs), _pack_inputs(args, kwargs)))
            self._dispatch()
        self._cut.clear()

    @property
    def full(self) -> bool:
        """More windows cut ahead than the pipeline may fall behind by."""
        return len(self._windows) > self.ahead

    def drop_unasked(self) -> None:
        """Forget the oldest windows beyond ``ahead`` (cut, never asked for)."""
        while len(self._windows) > self.ahead:
            self._drop(self._windows.popleft())
        self._dispatch()

    def features(self, *args, **kwargs):
        """The pipeline's ``features_fn``: the worker's result for these exact inputs, else computed here."""
        key = _inputs_key(args, kwargs)
        for i, w in enumerate(self._windows):
            if w.key == key:
                break
        else:
            return compute_features(*args, **kwargs)        # not cut ahead: compute here
        for _ in range(i):
            self._drop(self._windows.popleft())             # windows the pipeline did not finish
        w = self._windows.popleft()
        self._dispatch()                                    # the workers go on with the next windows
        if w.worker is None or (self.broken and w.out is None):
            out = compute_features(*args, **kwargs)         # no worker was free for it (or none is left)
            self._dispatch()
            return out
        t_wait = time.perf_counter()
        out = self._receive(w)
        self._dispatch()
        if out is None or out[0] is None:
            return compute_features(*args, **kwargs)        # the worker died or failed otherwise
        ok, res, secs = out
        if not ok:
            raise res                                       # compute_features' ValueError, as here
        # processing_s: the worker's compute time instead of the wait for it
        self.worker_s[id(res[0])] = secs - (time.perf_counter() - t_wait)
        self.precomputed += 1
        return res

    def close(self) -> None:
        for i, (conn, proc) in enumerate(zip(self._conns, self._procs)):
            try:
                if self._busy[i] is None and proc.is_alive():
                    conn.send(None)
                else:
                    proc.terminate()                        # still computing a window nobody asked for
            except Exception:  # noqa: BLE001 - a worker that is gone
                pass
        for conn, proc in zip(self._conns, self._procs):
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5.0)
            conn.close()
