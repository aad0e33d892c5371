"""The monitor pipeline: chunks in, one HHT + detector result per window of four revolutions out.

    pipe = MonitorPipeline()                  # torsional natural frequency estimated from the data
    for chunk in chunks:                      # msgs_util.chunk.Chunk (or a Float64MultiArray message)
        for r in pipe.feed(chunk):            # WindowResult per completed window
            print(r.index, r.decision, r.level, r.scores)
    pipe.events, pipe.event_counts            # everything that went wrong, and how often

The ROS node and the offline analysis of recordings both feed this class, so they
give the same decisions for the same samples. Pure Python; no ROS.

Channels. The shaft angle and one lateral probe (``lateral_y``) are required; the second
probe (``lateral_z``) and the torsional channel are used when the stream carries them
(or not at all when ``channels`` maps the role to None). Without a torsional channel
every result says so (``mode`` "lateral", ``note`` "torsional channel absent: lateral
rules only"); see :data:`~hht_monitor_node.detector.MODES`.

Windows by shaft angle. Window k holds the samples whose (unwrapped) keyphasor
angle lies in ``[k W, (k + 1) W)`` with ``W = 360 x revolutions`` degrees. With one
sample per degree that is 1440 samples at any speed; a speed change changes fs,
not the window. An angle wrapped to [0, 360) is unwrapped (a drop of more than
180 degrees is a new revolution; across a gap the revolutions lost are estimated
from the gap's length and the last speed). A window is finished as soon as its
last sample is in (the next sample would fall in window k + 1); it is analysed
only if it is *complete and clean*:

* it starts at its boundary (within 1.5 angle steps) - otherwise the stream started
  or resumed inside it (reason ``incomplete``);
* no samples missing inside it (``gap``), none of its samples duplicated (``duplicate``)
  or out of order (``out_of_order``);
* no NaN or inf in the channels used (``nan``);
* one sample rate throughout (``fs_changed``);
* the angle never runs backwards (``angle``) and the channels stay the same;
* its features give a decision: a window without a rotor response or with a feature
  the score model needs that is not finite is discarded with the reason
  (``invalid (...)``), never decided on zeros.

The speed may change inside a window (a run-up at a fixed sample rate): the window is still
four revolutions of shaft angle, its ``f_rot`` the mean speed over it, and each result carries
the tracked orders 1/2X, 1X, 2X, 3X (amplitude, phase on the keyphasor) of the lateral and
torsional channels and the shaft-vibration zone (:mod:`hht_monitor_node.zones`).

Anything else is reported, never raised: every anomaly is a :class:`PipelineEvent`
in ``pipeline.events`` (and counted in ``pipeline.event_counts``); a discarded window
adds a ``window_discarded`` event naming its index and reason, and the events since
the previous result travel with the next :class:`WindowResult`. A chunk that is not
a valid chunk (or lacks the channels) is a ``malformed`` event. Stream order is
checked with :class:`msgs_util.stream_check.StreamChecker`.

The detector's hysteresis (:class:`~hht_monitor_node.detector.Detector`) runs over
the analysed windows in order; a discarded window does not reset it.
"""
from __future__ import annotations

import math
import time
from collections import Counter, deque

import numpy as np

from msgs_util.chunk import Chunk, unpack_chunk
from msgs_util.probes import ProbeGeometry
from msgs_util.stream_check import StreamChecker

from .angle_unwrap import step_median, unwrap_in_place
from .arrays import arrays_to_chunks
from .detector import Detector, DetectorConfig, InvalidWindow
from .features import compute_features
from .hht import moments
from .window_result import PipelineEvent, WindowResult

__all__ = ["MonitorPipeline", "WindowResult", "PipelineEvent", "arrays_to_chunks", "run_arrays",
           "DEFAULT_CHANNELS"]

#: role -> channel name on the wire (msgs_util.chunk.VIBRATION_CHANNELS)
DEFAULT_CHANNELS = {"angle": "shaft_angle", "lateral_y": "lateral_y", "lateral_z": "lateral_z",
                    "torsional": "torsional"}
_ROLES = ("angle", "lateral_y", "lateral_z", "torsional")
#: roles a stream must carry; the others are used when present
REQUIRED_ROLES = ("angle", "lateral_y")
_EPS = 1e-9


class _Window:
    __slots__ = ("k", "first", "t0", "fs", "bad", "parts", "n", "last_angle", "last_index", "start_ok", "roles")

    def __init__(self, k, first, t0, fs, roles):
        self.k, self.first, self.t0, self.fs, self.roles = k, first, t0, fs, roles
        self.bad: str | None = None
        self.parts: list = []
        self.n = 0
        self.last_angle = math.nan
        self.last_index = first - 1
        self.start_ok = False

    def taint(self, reason: str):
        if self.bad is None:
            self.bad = reason


class MonitorPipeline:
    """Buffer chunks into windows of ``revolutions`` revolutions by shaft angle; HHT + detector per window.

    Parameters
    ----------
    detector_config : DetectorConfig, optional
    revolutions : int
        Revolutions per window (4: the paper's 1440 samples).
    torsional_hz : float, optional
        Torsional natural frequency from the user's modal analysis; None (default) estimates
        it from each window's torsional response.
    channels : dict, optional
        Wire channel names for the roles ``angle``, ``lateral_y``, ``lateral_z``,
        ``torsional`` (default :data:`DEFAULT_CHANNELS`); None for ``lateral_z`` or
        ``torsional`` leaves that channel out even when the stream has it.
    hhs_max_order, hhs_n_freq, hhs_time_bin
        The HHS image: frequency axis 0 .. ``hhs_max_order`` x f_rot in ``hhs_n_freq``
        bins, ``hhs_time_bin`` samples per time bin.
    hht_options : dict, optional
        Passed to the HHT.
    max_events : int
        Length of the ``events`` history kept (counts are kept for all).
    features_fn : callable, optional
        Called in place of :func:`~hht_monitor_node.features.compute_features` (same arguments,
        same ``(features, hhts)`` return; only ``hhts["lateral_y"]`` is used); default
        ``compute_features``. The offline analysis uses it to compute windows in worker processes.
    probes : msgs_util.probes.ProbeGeometry, optional
        The lateral probes' angles and the rotation; each window's two probes are turned into the
        rotor frame (y up, z 90 deg in the direction of rotation) before the features (default: the
        simulator's frame, unchanged); the zones take S_pp in each probe's own direction.

    Bad arguments raise ``ValueError``; bad data never raises (see the module notes).
    """

    def __init__(self, detector_config: DetectorConfig | None = None, revolutions: int = 4,
                 torsional_hz: float | None = None, *, channels: dict | None = None, hhs_max_order: float = 20.0,
                 hhs_n_freq: int = 100, hhs_time_bin: int = 8, hht_options: dict | None = None,
                 max_events: int = 10000, features_fn=None, zone_limits=None, probes: ProbeGeometry | None = None):
        if probes is not None and not isinstance(probes, ProbeGeometry):
            raise ValueError(f"probes = {probes!r} is invalid: allowed a msgs_util.probes.ProbeGeometry or None")
        self.probes = probes or ProbeGeometry()
        if features_fn is not None and not callable(features_fn):
            raise ValueError(f"features_fn = {features_fn!r} is invalid: allowed a callable or None")
        if detector_config is not None and not isinstance(detector_config, DetectorConfig):
            raise ValueError(f"detector_config = {detector_config!r} is invalid: allowed a DetectorConfig or None")
        if (isinstance(revolutions, bool) or not isinstance(revolutions, (int, np.integer))
                or not 1 <= revolutions <= 1000):
            raise ValueError(f"revolutions = {revolutions!r} is invalid: allowed an integer in [1, 1000]")
        if torsional_hz is not None and (isinstance(torsional_hz, bool) or not isinstance(torsional_hz, (int, float))
                                         or not math.isfinite(torsional_hz) or torsional_hz <= 0):
            raise ValueError(f"torsional_hz = {torsional_hz!r} is invalid: allowed None (estimate) or a "
                             "finite frequency > 0 in Hz")
        ch = dict(DEFAULT_CHANNELS)
        if channels is not None:
            if not isinstance(channels, dict) or set(channels) - set(_ROLES) or not all(
                    (isinstance(v, str) and v) or (v is None and r not in REQUIRED_ROLES)
                    for r, v in channels.items()):
                raise ValueError(f"channels = {channels!r} is invalid: allowed a dict of channel names for the "
                                 f"roles {', '.join(_ROLES)} (None for lateral_z, torsional: not used)")
            ch.update(channels)
        if isinstance(hhs_max_order, bool) or not isinstance(hhs_max_order, (int, float)) or not (
                math.isfinite(hhs_max_order) and hhs_max_order > 0):
            raise ValueError(f"hhs_max_order = {hhs_max_order!r} is invalid: allowed a finite order > 0")
        for name, v in (("hhs_n_freq", hhs_n_freq), ("hhs_time_bin", hhs_time_bin), ("max_events", max_events)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} = {v!r} is invalid: allowed an integer >= 1")
        self.config = detector_config or DetectorConfig()
        self.revolutions = int(revolutions)
        self.window_deg = 360.0 * self.revolutions
        self.torsional_hz = None if torsional_hz is None else float(torsional_hz)
        self.channels = ch
        self.hhs_max_order = float(hhs_max_order)
        self.hhs_n_freq = int(hhs_n_freq)
        self.hhs_time_bin = int(hhs_time_bin)
        self.hht_options = dict(hht_options or {})
        self.features_fn = compute_features if features_fn is None else features_fn
        from .zones import ZoneLimits
        if zone_limits is not None and not isinstance(zone_limits, ZoneLimits):
            raise ValueError(f"zone_limits = {zone_limits!r} is invalid: allowed a zones.ZoneLimits or None")
        self.zone_limits = zone_limits or ZoneLimits()
        self.detector = Detector(self.config)
        self.checker = StreamChecker()
        self.events: deque = deque(maxlen=int(max_events))
        self.event_counts: Counter = Counter()
        self.n_results = 0
        self.n_discarded = 0
        self._pending_events: list = []
        self._win: _Window | None = None
        self._closed_k: int | None = None      # last window index finished
        self._offset = 0.0                      # added to the raw angle (unwrapping)
        self._last_angle: float | None = None   # last unwrapped angle
        self._last_index: int | None = None     # sample index of that angle
        self._step: float | None = None         # degrees per sample

    # ------------------------------------------------------------------ bookkeeping
    def _event(self, kind: str, first_index, count: int = 0, detail: str = "", window=None) -> None:
        e = PipelineEvent(kind, None if first_index is None else int(first_index), int(count), detail, window)
        self.events.append(e)
        self.event_counts[kind] += 1
        self._pending_events.append(e)

    def reset(self) -> None:
        """Forget the stream (checker, partial window, angle tracking) and the hysteresis."""
        self.detector.reset()
        self.checker = StreamChecker()
        self._win = None
        self._closed_k = None
        self._offset = 0.0
        self._last_angle = self._last_index = self._step = None

    @property
    def pending_samples(self) -> int:
        """Samples in the window being filled."""
        return 0 if self._win is None else self._win.n

    # ------------------------------------------------------------------ input
    def feed(self, chunk) -> list[WindowResult]:
        """Take one chunk (a :class:`~msgs_util.chunk.Chunk` or a Float64MultiArray message);
        return the windows it completed."""
        try:
            return self._feed(chunk)
        except Exception as exc:  # noqa: BLE001 - the pipeline reports, it never raises on data
            self._event("error", None, 0, f"{type(exc).__name__}: {exc}")
            if self._win is not None:
                self._win.taint("error")
            return []

    def _feed(self, chunk) -> list[WindowResult]:
        if not isinstance(chunk, Chunk):
            try:
                chunk = unpack_chunk(chunk)
            except ValueError as exc:
                self._event("malformed", None, 0, str(exc))
                return []
        missing = [self.channels[r] for r in REQUIRED_ROLES if self.channels[r] not in chunk.channels]
        if missing:
            self._event("malformed", chunk.first_index, chunk.n,
                        f"chunk lacks channel(s) {', '.join(missing)}: has {', '.join(chunk.channels)}")
            return []
        roles = tuple(r for r in _ROLES if self.channels[r] is not None and self.channels[r] in chunk.channels)
        names = [self.channels[r] for r in roles]
        prev_next = self.checker.next_index
        out: list[WindowResult] = []
        for ev in self.checker.feed(chunk):
            self._event(ev.kind, ev.first_index, ev.count, ev.detail)
            if ev.kind in ("duplicate", "out_of_order"):
                w = self._win
                if w is not None and ev.first_index + ev.count > w.first and ev.first_index <= w.last_index:
                    w.taint(ev.kind)
            elif ev.kind == "gap" and self._win is not None:
                self._win.taint("gap")
            elif ev.kind == "channels_changed" and self._win is not None:
                self._win.taint("channels_changed")
        a = chunk.first_index
        start = 0 if prev_next is None else max(0, prev_next - a)
        if start >= chunk.n:
            return out                                   # nothing new (duplicate or late samples)
        cols = [chunk.channels.index(n) for n in names]
        data = chunk.data[start:, cols]
        idx0 = a + start
        t0 = chunk.t0 + start / chunk.fs
        angle = self._unwrap(data[:, 0], idx0, chunk.fs)
        self._process(angle, data[:, 1:], idx0, t0, chunk.fs, out, roles[1:])
        return out

    def _unwrap(self, raw: np.ndarray, idx0: int, fs: float) -> np.ndarray:
        """Unwrapped angle of each sample (NaN stays NaN); tracks the offset across chunks and gaps."""
        a = raw.astype(np.float64, copy=True)
        if a.size and np.isfinite(a).all():
            return self._unwrap_finite(a, idx0)
        ok = np.isfinite(a)
        if not ok.any():
            return a
        v = a[ok]
        if v.size >= 2:
            d = np.diff(v)
            pos = d[d > -180.0]
            if pos.size:
                med = float(np.median(pos))
                if med > 0:
                    self._step = med
        # continue from the last known angle
        first_i = idx0 + int(np.argmax(ok))
        if self._last_angle is not None:
            n_adv = first_i - self._last_index
            step = self._step if self._step else 0.0
            expected = self._last_angle + n_adv * step
            guess = v[0] + self._offset
            self._offset += 360.0 * round((expected - guess) / 360.0) if abs(expected - guess) > 180.0 else 0.0
        drops = np.concatenate(([0.0], np.cumsum(np.where(np.diff(v) < -180.0, 360.0, 0.0))))
        v = v + self._offset + drops
        self._offset += drops[-1]
        a[ok] = v
        last = int(np.flatnonzero(ok)[-1])
        self._last_angle = float(v[-1])
        self._last_index = idx0 + last
        return a

    def _unwrap_finite(self, a: np.ndarray, idx0: int) -> np.ndarray:
        """:meth:`_unwrap` of a chunk whose angles are all finite (compiled: :mod:`.angle_unwrap`), in place."""
        med = step_median(a)
        if med > 0:
            self._step = float(med)
        if self._last_angle is not None:
            n_adv = idx0 - self._last_index
            step = self._step if self._step else 0.0
            expected = self._last_angle + n_adv * step
            guess = float(a[0]) + self._offset
            self._offset += 360.0 * round((expected - guess) / 360.0) if abs(expected - guess) > 180.0 else 0.0
        self._offset += unwrap_in_place(a, self._offset)
        self._last_angle = float(a[-1])
        self._last_index = idx0 + a.size - 1
        return a

    def _process(self, angle: np.ndarray, sig: np.ndarray, idx0: int, t0: float, fs: float, out: list,
                 roles: tuple) -> None:
        n = angle.size
        with np.errstate(invalid="ignore"):
            k_all = np.floor(angle / self.window_deg + _EPS)
        # samples with an unknown angle belong to the window of the previous sample
        known = np.isfinite(k_all)
        known_all = bool(known.all())
        if not known_all:
            self._event("nan", idx0 + int(np.argmax(~known)), int((~known).sum()), "shaft angle not finite")
            fill = self._win.k if self._win is not None else (k_all[known][0] if known.any() else None)
            if fill is None:
                return
            idx = np.where(known, np.arange(n), 0)
            np.maximum.accumulate(idx, out=idx)
            k_all = np.where(known[idx], k_all[idx], fill)
        if np.isfinite(sig).all():                         # the common case: no sample to taint a window
            bad_sig = None if known_all else ~known
        else:
            nan_sig = ~np.all(np.isfinite(sig), axis=1)
            bad_sig = nan_sig | ~known
            self._event("nan", idx0 + int(np.argmax(nan_sig)), int(nan_sig.sum()), "signal not finite")
        k_all = k_all.astype(np.int64)
        # runs of equal window index
        cuts = np.flatnonzero(np.diff(k_all)) + 1
        bounds = np.concatenate(([0], cuts, [n])).tolist()
        for s, e in zip(bounds[:-1], bounds[1:]):
            k = int(k_all[s])
            w = self._win
            if w is not None and k != w.k:
                if k < w.k:
                    self._event("angle", idx0 + s, e - s, f"shaft angle ran backwards into window {k} "
                                                           f"while filling window {w.k}")
                    w.taint("angle")
                    continue
                self._finish(out)
                w = None
            if w is None:
                if self._closed_k is not None and k <= self._closed_k:
                    self._event("angle", idx0 + s, e - s, f"samples for window {k}, already finished")
                    continue
                w = self._win = _Window(k, int(idx0 + s), float(t0 + s / fs), fs, roles)
                step = self._step if self._step else 1.0
                a0 = angle[s] if np.isfinite(angle[s]) else math.nan
                w.start_ok = bool(np.isfinite(a0) and a0 - k * self.window_deg < 1.5 * step)
            if w.fs != fs:
                w.taint("fs_changed")
            if w.roles != roles:
                w.taint("channels_changed")
            if bad_sig is not None and bad_sig[s:e].any():
                w.taint("nan")
            w.parts.append((angle[s:e], sig[s:e]))
            w.n += e - s
            w.last_index = int(idx0 + e - 1)
            if known_all:                                    # every angle finite
                w.last_angle = float(angle[e - 1])
            else:
                fin = angle[s:e][np.isfinite(angle[s:e])]
                if fin.size:
                    w.last_angle = float(fin[-1])
            step = self._step if self._step else 1.0
            # finished when the next sample (one step on) falls in the next window
            if np.isfinite(w.last_angle) and w.last_angle + step >= (w.k + 1) * self.window_deg - 0.25 * step:
                self._finish(out)

    # ------------------------------------------------------------------ one window
    def _finish(self, out: list) -> None:
        w = self._win
        self._win = None
        if w is None:
            return
        self._closed_k = w.k
        reason = w.bad or (None if w.start_ok else "incomplete")
        if reason is None and w.n < 64:
            reason = "too_short"
        if reason is not None:
            self.n_discarded += 1
            self._event("window_discarded", w.first, w.n, f"window {w.k} discarded: {reason}", window=w.k)
            return
        t_start = time.perf_counter()
        angle = np.concatenate([p[0] for p in w.parts])
        sig = np.concatenate([p[1] for p in w.parts])
        fs = w.fs
        f_rot = float((angle[-1] - angle[0]) / (w.n - 1) * fs / 360.0) if w.n > 1 else 0.0
        if not (math.isfinite(f_rot) and 0 < f_rot < fs / 8):
            self.n_discarded += 1
            self._event("window_discarded", w.first, w.n, f"window {w.k} discarded: speed {f_rot!r} Hz "
                                                          f"from the keyphasor is not usable", window=w.k)
            return
        col = {r: sig[:, i] for i, r in enumerate(w.roles)}
        probes = self.probes
        try:
            col = probes.to_rotor_frame_dict(col, "lateral_y", "lateral_z")        # the rotor frame
            feats, hhts = self.features_fn(col["lateral_y"], col.get("lateral_z"), col.get("torsional"), fs, f_rot,
                                           torsional_hz=self.torsional_hz, config=self.config.features,
                                           shaft_angle_deg=angle, hht_options=self.hht_options)
            d = self.detector.update(feats)
            hs = hhts["lateral_y"].spectrum(f_max=min(self.hhs_max_order * f_rot, fs / 2), n_freq=self.hhs_n_freq,
                                            time_bin=self.hhs_time_bin)
        except InvalidWindow as exc:
            self.n_discarded += 1
            self._event("window_discarded", w.first, w.n, f"window {w.k} discarded: invalid ({exc.reason})",
                        window=w.k)
            return
        except ValueError as exc:
            self.n_discarded += 1
            self._event("error", w.first, w.n, f"window {w.k}: {exc}", window=w.k)
            self._event("window_discarded", w.first, w.n, f"window {w.k} discarded: error", window=w.k)
            return
        var_y = moments.var(col["lateral_y"])     # the HHT ran on the normalised channel
        orders, zones = self._orders_and_zones(angle, col, f_rot, probes)
        events, self._pending_events = self._pending_events, []
        self.n_results += 1
        out.append(WindowResult(index=w.k, first_index=w.first, last_index=w.last_index, t0=w.t0, fs=fs, f_rot=f_rot,
                                decision=d.decision, level=d.level, window_decision=d.window_decision,
                                scores=d.scores, evidence=d.evidence, features=feats, hhs=hs.energy * var_y,
                                hhs_freq_edges_hz=hs.freq_edges_hz, hhs_time_s=hs.time_s,
                                processing_s=time.perf_counter() - t_start, events=events, orders=orders,
                                zones=zones, mode=d.mode, note=d.note, probes=probes.as_dict(), reason=d.reason,
                                contact=d.contact, novelty=d.novelty, baseline=d.baseline))

    def _orders_and_zones(self, angle: np.ndarray, col: dict, f_rot: float, probes) -> tuple[dict, dict]:
        """Tracked orders of the window (orders.window_orders: 1/2X .. 3X on the keyphasor angle, the features'
        projection) of the channels it has, and its shaft-vibration zone (zones.assess on lateral y, z: needs both
        probes; S_pp along each probe); {} where they cannot be formed."""
        from .orders import window_orders
        from .zones import assess
        try:
            orders = window_orders(angle, dict(col), revolutions=self.revolutions)
        except ValueError:
            orders = {}
        try:
            kw = {} if probes.is_default else {"probes": probes.zone_probes()}
            zones = assess(col["lateral_y"], col["lateral_z"], f_rot, self.zone_limits, **kw) \
                if "lateral_z" in col else {}
        except ValueError:
            zones = {}
        return orders, zones


def run_arrays(arrays: dict, fs: float, *, chunk_size: int = 90, pipeline=None,
               **pipeline_options) -> tuple[list, MonitorPipeline]:
    """Feed a recording held as arrays (:func:`~hht_monitor_node.arrays.arrays_to_chunks`) through a
    (new) :class:`MonitorPipeline` in chunks; return the results and the pipeline."""
    pipe = pipeline if pipeline is not None else MonitorPipeline(**pipeline_options)
    results: list = []
    for c in arrays_to_chunks(arrays, fs, chunk_size=chunk_size):
        results.extend(pipe.feed(c))
    return results, pipe
