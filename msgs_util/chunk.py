"""Wire format of rotor_hht sample chunks, carried in ``std_msgs/msg/Float64MultiArray``.

A chunk is N consecutive samples of C wire columns, row-major (samples x
channels).  The message alone describes itself::

    layout.dim[0] = {label: "sample;v=1;fs=<fs>[;key=value...]", size: N, stride: N*C}
    layout.dim[1] = {label: "channel;sample_index[1],time[s],<name>[<unit>],...",
                     size: C, stride: C}
    layout.data_offset = 0
    data = N*C float64, data[i*C + j] = sample i, column j

Column 0 is the absolute sample index (an integer, exact in float64 below
2**53), column 1 the time of the sample in seconds (``t0 + k/fs``); the
following columns are the signal channels.  The grammar and the validation
rules are documented in ``msgs_util/README.md``.

This module does not import rclpy: ``unpack_chunk`` duck-types any message
object (rclpy, mcap_ros2, rosbags) or a plain dict; ``to_ros`` fills a message
class the caller passes in.  The CDR bytes are in :mod:`msgs_util.cdr`.
"""
from __future__ import annotations

import array
import functools
import importlib
import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .wire_labels import (  # noqa: F401  (the grammar's names, re-exported for the wire format's users)
    _KEY_RE,
    _NAME_RE,
    _UNIT_RE,
    _VALUE_RE,
    CHANNEL_DIM,
    INDEX_COLUMN,
    SAMPLE_DIM,
    TIME_COLUMN,
    WIRE_VERSION,
    MessageError,
    format_channel_label,
    format_sample_label,
    format_stamp,
    parse_channel_label,
    parse_sample_label,
    parse_stamp,
)

#: Signal channels of the vibration stream (after sample_index, time).
VIBRATION_CHANNELS = ("shaft_angle", "lateral_y", "lateral_z", "torsional")
VIBRATION_UNITS = ("deg", "m", "m", "rad")
#: Signal channels of the ground-truth stream (after sample_index, time).
GROUND_TRUTH_CHANNELS = ("contact", "crack_open_fraction", "penetration", "normal_force")
GROUND_TRUTH_UNITS = ("1", "1", "m", "N")

RESERVED_NAMES = frozenset({INDEX_COLUMN[0], TIME_COLUMN[0]})
MAX_EXACT_INDEX = 2 ** 53            # float64 holds every integer below this exactly


# --------------------------------------------------------------------------- Chunk

def _check_names(channels: tuple, units: tuple) -> None:
    """The channel names and units of a Chunk, or the MessageError of the first one at fault."""
    if not channels:
        raise MessageError("Chunk.channels", channels, "at least one channel name")
    for n in channels:
        if not isinstance(n, str) or not _NAME_RE.match(n):
            raise MessageError("Chunk.channels", n, "names matching [A-Za-z_][A-Za-z0-9_]*")
        if n in RESERVED_NAMES:
            raise MessageError("Chunk.channels", n, "names other than 'sample_index' and 'time' "
                               "(those wire columns are added by pack_chunk)")
    if len(set(channels)) != len(channels):
        raise MessageError("Chunk.channels", channels, "unique names")
    if len(units) != len(channels):
        raise MessageError("Chunk.units", units, f"{len(channels)} units, one per channel")
    for u in units:
        if not isinstance(u, str) or not _UNIT_RE.match(u):
            raise MessageError("Chunk.units", u, "units matching [A-Za-z0-9_/*^.%+-]+ ('1' if dimensionless)")


#: only names that passed are cached (a raise is not): a stream's chunks are checked once
_check_names_cached = functools.lru_cache(maxsize=64)(_check_names)


@dataclass(eq=False)
class Chunk:
    """N consecutive samples of the signal channels of one stream.

    ``data`` holds only the signal channels (shape N x len(channels), float64);
    the wire adds the ``sample_index`` and ``time`` columns, which are
    ``first_index + k`` and ``t0 + k / fs`` for row k.
    """

    channels: tuple[str, ...]
    units: tuple[str, ...]
    fs: float
    first_index: int
    t0: float
    data: np.ndarray
    meta: dict[str, str] = field(default_factory=dict)

    def __post_init__(self):
        self.channels = tuple(self.channels)
        self.units = tuple(self.units)
        try:
            _check_names_cached(self.channels, self.units)     # a stream repeats its names
        except TypeError:                                      # not hashable: no name is valid then
            _check_names(self.channels, self.units)
        fs = float(self.fs)
        if not (math.isfinite(fs) and fs > 0):
            raise MessageError("Chunk.fs", self.fs, "a positive finite sample rate in Hz")
        self.fs = fs
        fi = self.first_index
        if isinstance(fi, (float, np.floating)) and float(fi).is_integer():
            fi = int(fi)
        if not isinstance(fi, (int, np.integer)) or isinstance(fi, bool):
            raise MessageError("Chunk.first_index", self.first_index, "an integer >= 0")
        self.first_index = int(fi)
        t0 = float(self.t0)
        if not math.isfinite(t0):
            raise MessageError("Chunk.t0", self.t0, "a finite time in seconds")
        self.t0 = t0
        data = np.asarray(self.data, dtype=np.float64)
        if data.ndim == 1 and len(self.channels) == 1:
            data = data[:, None]
        if data.ndim != 2 or data.shape[1] != len(self.channels) or data.shape[0] < 1:
            raise MessageError("Chunk.data", f"array of shape {data.shape}",
                               f"a 2-D array of shape (N >= 1, {len(self.channels)})")
        self.data = np.ascontiguousarray(data)
        if not (0 <= self.first_index and self.first_index + self.n - 1 < MAX_EXACT_INDEX):
            raise MessageError("Chunk.first_index", self.first_index,
                               "0 <= first_index and first_index + N - 1 < 2**53")
        self.meta = dict(self.meta)
        for k, v in self.meta.items():
            if not (isinstance(k, str) and _KEY_RE.match(k)) or k in ("v", "fs"):
                raise MessageError("Chunk.meta", k, "keys matching [a-z][a-z0-9_]* other than 'v', 'fs'")
            if not (isinstance(v, str) and _VALUE_RE.match(v)):
                raise MessageError("Chunk.meta", v, "string values without ';', '=' or blanks")

    @property
    def stamp_ns(self) -> int | None:
        """``meta["stamp"]`` (the publisher's clock at the first sample) in ns; None without one."""
        return parse_stamp(self.meta["stamp"]) if "stamp" in self.meta else None

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.data.shape[0])

    @property
    def end_index(self) -> int:
        """Index one past the last sample."""
        return self.first_index + self.n

    @property
    def sample_index(self) -> np.ndarray:
        return np.arange(self.first_index, self.end_index, dtype=np.int64)

    @property
    def time(self) -> np.ndarray:
        return self.t0 + np.arange(self.n, dtype=np.float64) / self.fs

    def column(self, name: str) -> np.ndarray:
        """A signal channel (or 'sample_index' / 'time') by name."""
        if name == INDEX_COLUMN[0]:
            return self.sample_index
        if name == TIME_COLUMN[0]:
            return self.time
        try:
            return self.data[:, self.channels.index(name)]
        except ValueError:
            raise KeyError(f"no channel {name!r}; channels: {', '.join(self.channels)}") from None

    def wire_array(self) -> np.ndarray:
        """The N x (C+2) float64 array carried in ``data`` (index, time, channels)."""
        out = np.empty((self.n, len(self.channels) + 2), dtype=np.float64)
        out[:, 0] = self.sample_index
        out[:, 1] = self.time
        out[:, 2:] = self.data
        return out

    def equals(self, other: "Chunk") -> bool:
        """Bitwise equality (NaN payloads included)."""
        return (
            isinstance(other, Chunk)
            and self.channels == other.channels and self.units == other.units
            and struct.pack("<d", self.fs) == struct.pack("<d", other.fs)
            and self.first_index == other.first_index
            and struct.pack("<d", self.t0) == struct.pack("<d", other.t0)
            and self.data.shape == other.data.shape
            and self.data.tobytes() == other.data.tobytes()
            and self.meta == other.meta
        )

    def __repr__(self) -> str:
        return (f"Chunk(channels={self.channels}, units={self.units}, fs={self.fs!r}, "
                f"first_index={self.first_index}, t0={self.t0!r}, n={self.n}, meta={self.meta})")


def vibration_chunk(fs: float, first_index: int, t0: float, *, shaft_angle, lateral_y, lateral_z,
                    torsional, meta: Mapping[str, str] | None = None) -> Chunk:
    """A vibration chunk from the simulator's arrays (deg, m, m, rad)."""
    data = np.column_stack([np.asarray(a, dtype=np.float64)
                            for a in (shaft_angle, lateral_y, lateral_z, torsional)])
    return Chunk(VIBRATION_CHANNELS, VIBRATION_UNITS, fs, first_index, t0, data,
                 dict({"stream": "vibration"} if meta is None else meta))


def ground_truth_chunk(fs: float, first_index: int, t0: float, *, contact, crack_open_fraction,
                       penetration, normal_force, meta: Mapping[str, str] | None = None) -> Chunk:
    """A ground-truth chunk (contact 0/1, crack open fraction 0..1, penetration m, normal force N)."""
    data = np.column_stack([np.asarray(a, dtype=np.float64)
                            for a in (contact, crack_open_fraction, penetration, normal_force)])
    return Chunk(GROUND_TRUTH_CHANNELS, GROUND_TRUTH_UNITS, fs, first_index, t0, data,
                 dict({"stream": "ground_truth"} if meta is None else meta))


# --------------------------------------------------------------------------- pack / unpack

def _labels_and_sizes(chunk: Chunk) -> tuple[str, str, int, int]:
    c = len(chunk.channels) + 2
    return (format_sample_label(chunk.fs, chunk.meta),
            format_channel_label(chunk.channels, chunk.units), chunk.n, c)


def pack_chunk(chunk: Chunk) -> dict:
    """Message fields of a Float64MultiArray (plain python: dicts and an ``array('d')``).

    The dict is accepted by ``mcap_ros2`` encoders, ``McapRecorder.add`` and ``unpack_chunk``.
    """
    l0, l1, n, c = _labels_and_sizes(chunk)
    data = array.array("d")
    data.frombytes(chunk.wire_array().tobytes())
    return {
        "layout": {
            "dim": [
                {"label": l0, "size": n, "stride": n * c},
                {"label": l1, "size": c, "stride": c},
            ],
            "data_offset": 0,
        },
        "data": data,
    }


def to_ros(chunk: Chunk, msg_cls, dim_cls=None):
    """Fill an rclpy ``std_msgs.msg.Float64MultiArray`` (class or instance) with *chunk*.

    ``dim_cls`` (``std_msgs.msg.MultiArrayDimension``) is found next to ``msg_cls``
    if not given; msgs_util itself never imports rclpy or std_msgs.
    """
    msg = msg_cls() if isinstance(msg_cls, type) else msg_cls
    if dim_cls is None:
        pkg = type(msg).__module__.rsplit(".", 1)[0]        # std_msgs.msg._float64_multi_array -> std_msgs.msg
        dim_cls = getattr(importlib.import_module(pkg), "MultiArrayDimension")
    l0, l1, n, c = _labels_and_sizes(chunk)
    d0 = dim_cls()
    d0.label, d0.size, d0.stride = l0, n, n * c
    d1 = dim_cls()
    d1.label, d1.size, d1.stride = l1, c, c
    msg.layout.dim = [d0, d1]
    msg.layout.data_offset = 0
    data = array.array("d")
    data.frombytes(chunk.wire_array().tobytes())
    msg.data = data
    return msg


_MISSING = object()


def _get(obj: Any, name: str, path: str):
    if isinstance(obj, Mapping):
        v = obj.get(name, _MISSING)
    else:
        v = getattr(obj, name, _MISSING)
    if v is _MISSING:
        raise MessageError(path, "<missing>", "a Float64MultiArray with this field")
    return v


def _as_uint(v: Any, path: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (0 <= int(v) < 2 ** 32):
        raise MessageError(path, v, "an unsigned 32-bit integer")
    return int(v)


def _as_float_array(data: Any, path: str) -> np.ndarray:
    if isinstance(data, np.ndarray):
        arr = data
    elif isinstance(data, array.array):
        if data.typecode != "d":
            raise MessageError(path, f"array('{data.typecode}')", "float64 values")
        arr = np.frombuffer(data, dtype=np.float64) if len(data) else np.empty(0)
    elif isinstance(data, (bytes, str, Mapping)) or data is None:
        raise MessageError(path, type(data).__name__, "a sequence of float64")
    else:
        try:
            arr = np.asarray(data, dtype=np.float64)
        except (TypeError, ValueError):
            raise MessageError(path, type(data).__name__, "a sequence of float64") from None
    if arr.dtype != np.float64:
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError):
            raise MessageError(path, str(arr.dtype), "float64 values") from None
    if arr.ndim != 1:
        raise MessageError(path, f"array of shape {arr.shape}", "a flat sequence")
    return arr


@functools.lru_cache(maxsize=64)
def _parse_labels_cached(l0: str, l1: str):
    fs, meta = parse_sample_label(l0)
    channels, units = parse_channel_label(l1)
    return fs, tuple(meta.items()), channels, units


def _parse_labels(l0, l1):
    """Both labels parsed; a stream repeats the same labels (but for a last ``;stamp=``): parses are cached."""
    if not (isinstance(l0, str) and isinstance(l1, str)):
        fs, meta = parse_sample_label(l0)          # raises the MessageError naming the field
        channels, units = parse_channel_label(l1)
        return fs, meta, channels, units
    head, sep, stamp = l0.rpartition(";stamp=")
    if not sep or ";" in stamp or ";stamp=" in head:
        head, stamp = l0, None
    fs, meta, channels, units = _parse_labels_cached(head, l1)
    meta = dict(meta) if stamp is None else {**dict(meta), "stamp": stamp}
    if "stamp" in meta:
        parse_stamp(meta["stamp"])
    return fs, meta, channels, units


def unpack_chunk(msg: Any) -> Chunk:
    """Decode a Float64MultiArray (dict, rclpy/mcap_ros2/rosbags message object) into a Chunk.

    Every deviation from the wire format raises MessageError naming the field.
    """
    layout = _get(msg, "layout", "layout")
    dims = _get(layout, "dim", "layout.dim")
    try:
        dims = list(dims)
    except TypeError:
        raise MessageError("layout.dim", type(dims).__name__, "a list of 2 MultiArrayDimension") from None
    check_dim_count(len(dims))
    check_data_offset(_as_uint(_get(layout, "data_offset", "layout.data_offset"), "layout.data_offset"))
    l0 = _get(dims[0], "label", "layout.dim[0].label")
    l1 = _get(dims[1], "label", "layout.dim[1].label")
    fs, meta, channels, units = _parse_labels(l0, l1)
    n = _as_uint(_get(dims[0], "size", "layout.dim[0].size"), "layout.dim[0].size")
    c = _as_uint(_get(dims[1], "size", "layout.dim[1].size"), "layout.dim[1].size")
    s0 = _as_uint(_get(dims[0], "stride", "layout.dim[0].stride"), "layout.dim[0].stride")
    s1 = _as_uint(_get(dims[1], "stride", "layout.dim[1].stride"), "layout.dim[1].stride")
    return _chunk_of(fs, meta, channels, units, n, c, s0, s1, _get(msg, "data", "data"))


def check_dim_count(ndim: int) -> None:
    """The wire format has exactly two dimensions (sample, channel)."""
    if ndim != 2:
        raise MessageError("layout.dim", f"{ndim} dimensions", "exactly 2: dim[0] 'sample', dim[1] 'channel'")


def check_data_offset(offset: int) -> None:
    """The wire format's data start at offset 0."""
    if offset != 0:
        raise MessageError("layout.data_offset", offset, "0")


def chunk_from_fields(l0: str, l1: str, n: int, c: int, s0: int, s1: int, data) -> Chunk:
    """:func:`unpack_chunk` of a message whose two dimensions and ``data_offset`` 0 were checked and whose
    sizes and strides are unsigned 32-bit integers already (the CDR decoder's): the same checks from
    the labels on, without the message object's field look-ups."""
    fs, meta, channels, units = _parse_labels(l0, l1)
    return _chunk_of(fs, meta, channels, units, n, c, s0, s1, data)


def _chunk_of(fs, meta, channels, units, n, c, s0, s1, data) -> Chunk:
    if c != len(channels) + 2:
        raise MessageError("layout.dim[1].size", c,
                           f"{len(channels) + 2} (the number of columns named in layout.dim[1].label)",
                           "channel count mismatch")
    if n < 1:
        raise MessageError("layout.dim[0].size", n, "at least 1 sample")
    if s1 != c:
        raise MessageError("layout.dim[1].stride", s1, f"{c} (= dim[1].size, row-major)")
    if s0 != n * c:
        raise MessageError("layout.dim[0].stride", s0, f"{n * c} (= dim[0].size * dim[1].size)")
    data = _as_float_array(data, "data")
    if data.size != n * c:
        raise MessageError("data", f"{data.size} values", f"{n * c} (= dim[0].size * dim[1].size = {n} x {c})")
    table = data.reshape(n, c)
    idx = table[:, 0]
    tt = table[:, 1]
    if not _rows_in_order(idx, tt, n, fs):
        _check_rows(idx, tt, n, c, fs)                  # the exact test, row by row
    return Chunk(channels, units, fs, int(idx[0]), float(tt[0]), table[:, 2:].copy(), meta)


@functools.lru_cache(maxsize=16)
def _ramp(n: int, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """0, 1, .., n - 1 and those over fs (read-only): a stream's chunks have one or two lengths."""
    k = np.arange(n, dtype=np.float64)
    kf = k / fs
    k.setflags(write=False)
    kf.setflags(write=False)
    return k, kf


_EPS8 = 8 * np.finfo(np.float64).eps


def _rows_in_order(idx: np.ndarray, tt: np.ndarray, n: int, fs: float) -> bool:
    """True if the rows are consecutive integer indices from [0, 2**53) at times time[0] + k/fs: a
    sufficient test in a few array operations (NaN and inf fail it); where it fails,
    :func:`_check_rows` makes the exact one and names the row at fault."""
    first = float(idx[0])
    if not (math.isfinite(first) and first.is_integer() and 0 <= first and first + n - 1 < MAX_EXACT_INDEX):
        return False
    k, kf = _ramp(n, fs)
    if not bool((idx == first + k).all()):
        return False
    t0 = float(tt[0])
    if not math.isfinite(t0):
        return False
    # the smallest tolerance of any row (|ideal| >= 1 only widens it): within it, every row is within its own
    return bool(np.abs(tt - (t0 + kf)).max() <= 1e-6 / fs + _EPS8)


def _check_rows(idx: np.ndarray, tt: np.ndarray, n: int, c: int, fs: float) -> None:
    """Raise the MessageError of the first row whose index or time is wrong (in the order the fields are
    checked); return if none is."""
    if not np.all(np.isfinite(idx)):
        k = int(np.flatnonzero(~np.isfinite(idx))[0])
        raise MessageError(f"data[{k * c}] (sample_index of row {k})", float(idx[k]), "a finite integer")
    first = float(idx[0])
    if not (first.is_integer() and 0 <= first and first + n - 1 < MAX_EXACT_INDEX):
        raise MessageError("data[0] (sample_index of row 0)", first, "an integer in [0, 2**53)")
    expect = first + np.arange(n, dtype=np.float64)
    bad = np.flatnonzero(idx != expect)
    if bad.size:
        k = int(bad[0])
        raise MessageError(f"data[{k * c}] (sample_index of row {k})", float(idx[k]),
                           f"{expect[k]:.0f} (consecutive indices within a chunk)")
    if not np.all(np.isfinite(tt)):
        k = int(np.flatnonzero(~np.isfinite(tt))[0])
        raise MessageError(f"data[{k * c + 1}] (time of row {k})", float(tt[k]), "a finite time in seconds")
    t0 = float(tt[0])
    if n > 1:
        ideal = t0 + np.arange(n, dtype=np.float64) / fs
        tol = 1e-6 / fs + 8 * np.finfo(np.float64).eps * np.maximum(np.abs(ideal), 1.0)
        bad = np.flatnonzero(np.abs(tt - ideal) > tol)
        if bad.size:
            k = int(bad[0])
            raise MessageError(f"data[{k * c + 1}] (time of row {k})", float(tt[k]),
                               f"time[0] + {k}/fs = {ideal[k]!r} (within 1e-6 sample periods)")


