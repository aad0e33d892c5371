"""A plant's own recordings in: CSV and WAV files to the project's MCAP (``/rotor/vibration``).

    rec = read_csv("run.csv", ImportSpec(lateral_y="x_probe", lateral_z="y_probe", keyphasor="kp",
                                          lateral_unit="um", sample_rate_hz=10240.0))
    rec = read_wav("run.wav", ImportSpec(lateral_y="0", lateral_z="1", keyphasor="2", lateral_unit="mil",
                                          lateral_scale=10.0))
    write_mcap(rec, "run.mcap")          # what rotor-hht analyze and the monitor node read

Columns (CSV: header names; WAV: channel numbers from 0): ``lateral_y`` (required, one
probe), ``lateral_z`` (a second probe), ``torsional``, and the shaft angle either as an
angle column (``shaft_angle``, wrapped or not, in ``angle_unit``) or as a once-per-revolution
keyphasor pulse (``keyphasor``) from which the angle is derived.

Units: lateral displacement ``m``, ``mm``, ``um``, ``mil`` (25.4 um); torsional vibration
and angle ``rad``, ``deg``. Everything is converted to the wire units (m, rad, deg).
WAV samples are read as fractions of full scale (integer PCM divided by 2^(bits-1); float
as stored) and multiplied by ``lateral_scale`` / ``torsional_scale`` (the full scale in the
given unit).

Sample rate: ``sample_rate_hz``, or (CSV) a ``time`` column in seconds, which must then be
uniform (every step within 1 % of the median) and agree with a given rate within 0.1 %;
for WAV the header's rate, which a given rate must equal. A revolution must span at
least 8 samples (the monitor's lower limit): the shaft speed may be at most ``fs / 8``.

Keyphasor: a pulse is a rising crossing of the level midway between the signal's 5th and
95th percentiles (with 10 % hysteresis); its time is interpolated linearly between the
two samples around the crossing. The angle is 360 deg per pulse interval, linear in time
between pulses (a speed change within a revolution is not resolved); samples before the
first and after the last pulse are dropped. At least three pulses are needed.

Every problem is one :class:`ImportError_` (a ``ValueError``) naming the field, the value
and what is allowed: a missing column, an unknown unit, a rate that does not fit,
non-numeric or non-finite data, a keyphasor without pulses.

Probe geometry (:mod:`msgs_util.probes`): ``probes`` = ``ProbeGeometry((a1, a2), "cw"|"ccw")``, the
probes' mounting angles (deg from vertical up, clockwise seen from the drive end; one angle for
one probe) and the rotation seen from the drive end, is written into the MCAP as the metadata
record ``rotor_hht.probes`` (before the first message), which ``rotor-hht analyze`` reads; None
(default) writes nothing, and the analysis then assumes the simulator's frame and says so.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from .cdr import chunk_to_cdr
from .chunk import Chunk
from .errors import fail
from .probes import METADATA_NAME, ProbeGeometry
from .topics import MSG_TYPE, VIBRATION_TOPIC, resolve

__all__ = ["LATERAL_UNITS", "TORSIONAL_UNITS", "ANGLE_UNITS", "ImportSpec", "Recording", "ImportError_", "read_csv",
           "read_wav", "read_recording", "keyphasor_angle", "write_mcap"]

#: unit -> metres
LATERAL_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "mil": 25.4e-6}
#: unit -> radians
TORSIONAL_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
#: unit -> degrees
ANGLE_UNITS = {"deg": 1.0, "rad": 180.0 / math.pi}
_WIRE = {"shaft_angle": "deg", "lateral_y": "m", "lateral_z": "m", "torsional": "rad"}


class ImportError_(ValueError):
    """A recording that cannot be imported (the message names the field, the value, what is allowed)."""


#: the shared check error (msgs_util.errors.fail) as this module's ImportError_
_fail = partial(fail, error=ImportError_)


@dataclass(frozen=True)
class ImportSpec:
    """Which columns hold what, in which units, at which rate."""

    lateral_y: str
    lateral_z: str | None = None
    torsional: str | None = None
    shaft_angle: str | None = None
    keyphasor: str | None = None
    time: str | None = None                  # CSV only: a time column in seconds
    lateral_unit: str = "m"
    torsional_unit: str = "rad"
    angle_unit: str = "deg"
    sample_rate_hz: float | None = None
    lateral_scale: float = 1.0               # WAV only: full scale in lateral_unit
    torsional_scale: float = 1.0             # WAV only: full scale in torsional_unit
    probes: ProbeGeometry | None = None      # the probes' angles and the rotation (None: not given)

    def __post_init__(self):
        if not isinstance(self.lateral_y, str) or not self.lateral_y:
            _fail("lateral_y", self.lateral_y, "the name (CSV) or number (WAV) of a lateral displacement column")
        if (self.shaft_angle is None) == (self.keyphasor is None):
            _fail("shaft_angle / keyphasor", (self.shaft_angle, self.keyphasor),
                  "exactly one of a shaft-angle column and a keyphasor pulse column")
        if self.lateral_unit not in LATERAL_UNITS:
            _fail("lateral_unit", self.lateral_unit, ", ".join(LATERAL_UNITS))
        if self.torsional_unit not in TORSIONAL_UNITS:
            _fail("torsional_unit", self.torsional_unit, ", ".join(TORSIONAL_UNITS))
        if self.angle_unit not in ANGLE_UNITS:
            _fail("angle_unit", self.angle_unit, ", ".join(ANGLE_UNITS))
        if self.sample_rate_hz is not None and (isinstance(self.sample_rate_hz, bool) or not isinstance(
                self.sample_rate_hz, (int, float)) or not (math.isfinite(self.sample_rate_hz) and self.sample_rate_hz > 0)):
            _fail("sample_rate_hz", self.sample_rate_hz, "a finite rate > 0 in Hz")
        for name in ("lateral_scale", "torsional_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                _fail(name, v, "a finite full scale > 0")
        used = [c for c in (self.lateral_y, self.lateral_z, self.torsional, self.shaft_angle, self.keyphasor,
                            self.time) if c is not None]
        if len(set(used)) != len(used):
            _fail("columns", used, "a different column for each role")
        if self.probes is not None:
            if not isinstance(self.probes, ProbeGeometry):
                _fail("probes", self.probes, "a msgs_util.probes.ProbeGeometry or None")
            n = 1 if self.lateral_z is None else 2
            if self.probes.n_probes != n:
                _fail("probe_angles_deg", list(self.probes.angles_deg), f"{n} angle(s), one per lateral probe "
                      f"({'lateral_y only' if n == 1 else 'lateral_y and lateral_z'})")

    def roles(self) -> dict:
        """role -> column of the roles given."""
        return {r: c for r, c in (("lateral_y", self.lateral_y), ("lateral_z", self.lateral_z),
                                  ("torsional", self.torsional), ("shaft_angle", self.shaft_angle),
                                  ("keyphasor", self.keyphasor), ("time", self.time)) if c is not None}


@dataclass
class Recording:
    """Samples in wire units: ``channels`` maps wire names (shaft_angle deg, lateral_y/z m, torsional rad)
    to arrays of one length, sampled at ``fs``; ``t0`` the time of the first sample (s)."""

    fs: float
    channels: dict
    t0: float = 0.0
    source: str = ""
    dropped: int = 0                          # samples outside the first..last keyphasor pulse
    notes: list = field(default_factory=list)
    probes: ProbeGeometry | None = None       # the probe geometry given on import (None: not given)

    @property
    def n(self) -> int:
        return int(next(iter(self.channels.values())).size)

    @property
    def speed_hz(self) -> float:
        a = self.channels["shaft_angle"]
        return float((a[-1] - a[0]) / 360.0 / ((a.size - 1) / self.fs)) if a.size > 1 else math.nan


def keyphasor_angle(pulse, fs: float, name: str = "keyphasor") -> tuple[np.ndarray, int, int]:
    """``(angle_deg, first, last)``: the shaft angle of samples ``first..last`` (inclusive) from a
    once-per-revolution pulse signal (see the module notes); angle 0 at the first pulse."""
    x = np.asarray(pulse, dtype=np.float64)
    lo, hi = np.percentile(x, [5.0, 95.0])
    if not hi > lo:
        _fail(name, "a constant signal", "a once-per-revolution pulse (two distinct levels)")
    mid = 0.5 * (lo + hi)
    h = 0.1 * (hi - lo)
    above = np.empty(x.size, dtype=bool)
    state = x[0] > mid
    edges = []
    for i, v in enumerate(x):                     # Schmitt trigger: rising edges with hysteresis
        if state and v < mid - h:
            state = False
        elif not state and v > mid + h:
            state = True
            edges.append(i)
        above[i] = state
    e = np.array([i for i in edges if i > 0], dtype=np.int64)
    if e.size < 3:
        _fail(name, f"{e.size} pulse(s)", "a once-per-revolution pulse with at least 3 pulses in the recording")
    # crossing time of the mid level between samples i-1 and i
    a, b = x[e - 1], x[e]
    frac = np.clip((mid - a) / np.where(b != a, b - a, 1.0), 0.0, 1.0)
    tp = (e - 1) + frac                            # in samples
    first, last = int(math.ceil(tp[0])), int(math.floor(tp[-1]))
    k = np.arange(first, last + 1, dtype=np.float64)
    rev = np.interp(k, tp, np.arange(tp.size, dtype=np.float64))
    per = np.diff(tp)
    if per.min() < 8:
        _fail("sample_rate_hz", fs, f"a rate with at least 8 samples per revolution: the keyphasor gives "
                                    f"{per.min():.3g} samples per revolution (speed {fs / per.min():.4g} Hz)")
    return 360.0 * rev, first, last


def _column(data: dict, col: str, role: str, source: str) -> np.ndarray:
    if col not in data:
        _fail(role, col, f"a column of {source}: it has {', '.join(map(str, data))}")
    x = data[col]
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.argmax(bad))
        _fail(f"{role} ({col})", f"{x[i]!r} at row {i}", "finite numbers in every row")
    return x


def _assemble(data: dict, spec: ImportSpec, fs: float, source: str, t0: float, notes: list) -> Recording:
    cols = {}
    cols["lateral_y"] = _column(data, spec.lateral_y, "lateral_y", source) * LATERAL_UNITS[spec.lateral_unit]
    if spec.lateral_z is not None:
        cols["lateral_z"] = _column(data, spec.lateral_z, "lateral_z", source) * LATERAL_UNITS[spec.lateral_unit]
    if spec.torsional is not None:
        cols["torsional"] = _column(data, spec.torsional, "torsional", source) * TORSIONAL_UNITS[spec.torsional_unit]
    dropped = 0
    if spec.shaft_angle is not None:
        a = _column(data, spec.shaft_angle, "shaft_angle", source) * ANGLE_UNITS[spec.angle_unit]
        angle = np.rad2deg(np.unwrap(np.deg2rad(a)))
        first, last = 0, a.size - 1
    else:
        angle, first, last = keyphasor_angle(_column(data, spec.keyphasor, "keyphasor", source), fs)
        dropped = next(iter(cols.values())).size - (last - first + 1)
    out = {"shaft_angle": angle}
    for k, v in cols.items():
        out[k] = np.ascontiguousarray(v[first:last + 1])
    rec = Recording(fs=fs, channels=out, t0=t0 + first / fs, source=source, dropped=dropped, notes=notes,
                    probes=spec.probes)
    if rec.n < 2:
        _fail(source, f"{rec.n} sample(s)", "a recording of at least one revolution")
    f_rot = rec.speed_hz
    if not (math.isfinite(f_rot) and f_rot > 0):
        _fail("shaft_angle", f"speed {f_rot!r} Hz", "an angle that increases (the shaft turns forward)")
    if f_rot > fs / 8:
        _fail("sample_rate_hz", fs, f"a rate of at least 8 samples per revolution: the shaft turns at {f_rot:.4g} Hz, "
                                    f"so at least {8 * f_rot:.4g} Hz")
    return rec


def _rate_from_time(t: np.ndarray, given: float | None) -> tuple[float, float]:
    if t.size < 2:
        _fail("time", f"{t.size} row(s)", "at least two rows")
    d = np.diff(t)
    step = float(np.median(d))
    if not step > 0:
        _fail("time", f"median step {step!r} s", "times that increase")
    dev = np.abs(d / step - 1.0)
    if dev.max() > 0.01:
        i = int(np.argmax(dev))
        _fail("time", f"step {d[i]!r} s at row {i + 1} (median {step!r} s)",
              "uniform sampling (every step within 1 % of the median; resample the recording first)")
    fs = 1.0 / step
    if given is not None and abs(fs / given - 1.0) > 1e-3:
        _fail("sample_rate_hz", given, f"the rate of the time column, {fs:.6g} Hz (within 0.1 %)")
    return (float(given) if given is not None else fs), float(t[0])


def read_csv(path, spec: ImportSpec) -> Recording:
    """A CSV file with a header row of column names and one sample per row (comma-separated)."""
    p = Path(path)
    if not p.is_file():
        _fail("file", str(p), "an existing CSV file")
    with p.open(newline="", encoding="utf-8-sig") as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            _fail("file", str(p), "a CSV file with a header row and data rows")
        rows = [r for r in reader if r and any(c.strip() for c in r)]
    if len(set(header)) != len(header):
        _fail("header", header, "unique column names")
    wanted = list(spec.roles().values())
    for role, col in spec.roles().items():
        if col not in header:
            _fail(role, col, f"a column of {p.name}: it has {', '.join(header)}")
    idx = {c: header.index(c) for c in wanted}
    data = {c: np.empty(len(rows)) for c in wanted}
    for i, r in enumerate(rows):
        if len(r) != len(header):
            _fail(f"row {i + 2}", f"{len(r)} fields", f"{len(header)} fields, as in the header")
        for c, j in idx.items():
            try:
                data[c][i] = float(r[j])
            except ValueError:
                _fail(f"{c} (row {i + 2})", r[j], "a number")
    notes = []
    if spec.time is not None:
        t = _column(data, spec.time, "time", p.name)
        fs, t0 = _rate_from_time(t, spec.sample_rate_hz)
    elif spec.sample_rate_hz is not None:
        fs, t0 = float(spec.sample_rate_hz), 0.0
    else:
        _fail("sample_rate_hz", None, "a sample rate in Hz or a time column (CSV)")
    return _assemble(data, spec, fs, p.name, t0, notes)


def read_wav(path, spec: ImportSpec) -> Recording:
    """A WAV file, one channel per signal (numbers from 0); the rate from its header."""
    from scipy.io import wavfile
    p = Path(path)
    if not p.is_file():
        _fail("file", str(p), "an existing WAV file")
    if spec.time is not None:
        _fail("time", spec.time, "no time column for a WAV file (its header holds the sample rate)")
    try:
        rate, x = wavfile.read(p)
    except (ValueError, OSError) as exc:
        raise ImportError_(f"file = {str(p)!r} is invalid: allowed a readable WAV file ({exc})") from None
    x = np.asarray(x)
    if x.ndim == 1:
        x = x[:, None]
    if np.issubdtype(x.dtype, np.integer):
        if x.dtype == np.uint8:
            y = (x.astype(np.float64) - 128.0) / 128.0
        else:
            y = x.astype(np.float64) / float(2 ** (8 * x.dtype.itemsize - 1))
    else:
        y = x.astype(np.float64)
    if spec.sample_rate_hz is not None and abs(float(spec.sample_rate_hz) - float(rate)) > 1e-9 * rate:
        _fail("sample_rate_hz", spec.sample_rate_hz, f"the WAV header's rate, {rate} Hz (or none)")
    data = {}
    for role, col in spec.roles().items():
        try:
            k = int(col)
        except ValueError:
            _fail(role, col, f"a channel number of {p.name}: 0..{y.shape[1] - 1}")
        if not 0 <= k < y.shape[1]:
            _fail(role, col, f"a channel number of {p.name}: 0..{y.shape[1] - 1}")
        scale = spec.lateral_scale if role.startswith("lateral") else spec.torsional_scale if role == "torsional" \
            else 1.0
        data[col] = y[:, k] * scale
    return _assemble(data, spec, float(rate), p.name, 0.0, [])


def read_recording(path, spec: ImportSpec) -> Recording:
    """:func:`read_csv` or :func:`read_wav` by the file's suffix."""
    suf = Path(path).suffix.lower()
    if suf == ".csv":
        return read_csv(path, spec)
    if suf == ".wav":
        return read_wav(path, spec)
    _fail("file", str(path), "a .csv or .wav file")


def write_mcap(rec: Recording, path, *, chunk_samples: int = 90, base_ns: int = 0, compression: str = "zstd") -> dict:
    """Write ``rec`` as ``/rotor/vibration`` chunks (the wire format of :mod:`msgs_util.chunk`, the
    simulator node's QoS metadata) to ``path``; ``log_time`` = ``base_ns`` + the time at which each
    chunk is complete; ``rec.probes`` (if given) as the metadata record ``rotor_hht.probes`` before
    the first message. Returns a summary."""
    from .mcap_write import McapRecorder, qos_profile_yaml
    topic = resolve(VIBRATION_TOPIC)               # as the simulator in the root namespace records it
    if isinstance(chunk_samples, bool) or not isinstance(chunk_samples, int) or chunk_samples < 1:
        _fail("chunk_samples", chunk_samples, "an integer >= 1")
    names = tuple(c for c in _WIRE if c in rec.channels)
    units = tuple(_WIRE[c] for c in names)
    data = np.column_stack([rec.channels[c] for c in names])
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    n_msgs = 0
    with McapRecorder(p, compression=compression, flush_every_s=None) as out:
        if rec.probes is not None:
            out.add_metadata(METADATA_NAME, rec.probes.to_metadata())
        out.register_topic(topic, MSG_TYPE, qos_profiles=qos_profile_yaml(depth=1000))
        for s in range(0, rec.n, chunk_samples):
            e = min(rec.n, s + chunk_samples)
            ch = Chunk(names, units, rec.fs, s, rec.t0 + s / rec.fs, data[s:e], {"stream": "vibration"})
            out.add_raw(topic, MSG_TYPE, chunk_to_cdr(ch), int(base_ns + round((rec.t0 + e / rec.fs) * 1e9)))
            n_msgs += 1
    return {"path": str(p), "messages": n_msgs, "samples": rec.n, "fs": rec.fs, "channels": list(names),
            "speed_hz": rec.speed_hz, "duration_s": rec.n / rec.fs, "dropped_samples": rec.dropped,
            "probes": None if rec.probes is None else rec.probes.as_dict()}
