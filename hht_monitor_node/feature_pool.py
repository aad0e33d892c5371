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


def _pool_context():
    import multiprocessing as mp
    methods = mp.get_all_start_methods()
    return mp.get_context("fork" if "fork" in methods else "spawn")


class FeaturePool:
    """``compute_features`` of the windows ahead of the pipeline in ``workers`` processes (module notes).

    ``worker_s`` (a dict the caller reads) gets, per precomputed result (keyed by ``id`` of its
    features), the worker's compute time less the time waited for it here.
    """

    def __init__(self, pipeline, workers: int, worker_s: dict):
        self.ahead = _AHEAD_PER_WORKER * int(workers)
        self.worker_s = worker_s
        self.precomputed = 0                   # windows whose features came from the pool
        self.broken = False
        self._cut: list = []                   # (args, kwargs) of the windows the cutter finished
        self._inflight: deque = deque()        # (inputs key, future) in window order
        self._cutter = copy.deepcopy(pipeline)
        self._cutter.features_fn = self._record
        from concurrent.futures import ProcessPoolExecutor
        self._pool = ProcessPoolExecutor(max_workers=int(workers), mp_context=_pool_context())

    def _record(self, *args, **kwargs):
        self._cut.append((args, kwargs))
        raise _Cut("window cut for the worker pool")

    def cut_ahead(self, chunk) -> None:
        """The cutter takes ``chunk``; each window it finishes goes to the pool (unless it broke)."""
        self._cutter.feed(chunk)
        self._cutter._pending_events.clear()            # it never returns a result: keep it small
        for args, kwargs in self._cut:
            if self.broken:
                break
            try:
                fut = self._pool.submit(_window_features, *_pack_inputs(args, kwargs))
            except Exception:  # noqa: BLE001 - a broken pool: the pipeline computes
                self.broken = True
                break
            self._inflight.append((_inputs_key(args, kwargs), fut))
        self._cut.clear()

    @property
    def full(self) -> bool:
        """More windows in the pool than the pipeline may fall behind by."""
        return len(self._inflight) > self.ahead

    def drop_unasked(self) -> None:
        """Cancel the oldest windows beyond ``ahead`` (cut, never asked for)."""
        while len(self._inflight) > self.ahead:
            self._inflight.popleft()[1].cancel()

    def features(self, *args, **kwargs):
        """The pipeline's ``features_fn``: the worker's result for these exact inputs, else computed here."""
        key = _inputs_key(args, kwargs)
        for i, (d, fut) in enumerate(self._inflight):
            if d == key:
                break
        else:
            return compute_features(*args, **kwargs)        # not cut ahead: compute here
        for _ in range(i):
            self._inflight.popleft()[1].cancel()            # windows the pipeline did not finish
        self._inflight.popleft()
        t_wait = time.perf_counter()
        try:
            ok, res, secs = fut.result()
        except Exception:  # noqa: BLE001 - a broken pool: compute here
            return compute_features(*args, **kwargs)
        if not ok:
            raise res                                       # compute_features' ValueError, as here
        # processing_s: the worker's compute time instead of the wait for it
        self.worker_s[id(res[0])] = secs - (time.perf_counter() - t_wait)
        self.precomputed += 1
        return res

    def close(self) -> None:
        for _, fut in self._inflight:
            fut.cancel()
        self._pool.shutdown(wait=True, cancel_futures=True)
