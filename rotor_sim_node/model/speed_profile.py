"""Shaft speed against time: constant, linear ramp, exponential coast-down, piecewise table.

A :class:`SpeedProfile` is a chain of segments on the time axis t >= 0 (s); before
t = 0 it holds its first speed, after its end its last. On each segment the speed
and the shaft angle are closed forms, so the angle is the exact integral of the
speed (no quadrature):

* linear segment (kind 0), from (t_j, theta_j, w_j) with acceleration a_j:
  w = w_j + a_j tau,  theta = theta_j + w_j tau + a_j tau^2 / 2,  tau = t - t_j;
* exponential segment (kind 1), viscous coast-down w' = -w / T:
  w = w_j e^(-tau/T),  theta = theta_j + w_j T (1 - e^(-tau/T)),  w' = -w / T.

Specifications (``rotor-hht simulate --speed-profile SPEC``)::

    constant:F:T        F Hz for T s
    ramp:F0:F1:T        linear from F0 to F1 Hz in T s (run-up if F1 > F0, coast-down if F1 < F0)
    coast:F0:F1:TAU     exponential coast-down F0 e^(-t/TAU) until it reaches F1 < F0
                        (after TAU ln(F0/F1) s)
    FILE                a table "time_s speed_hz" per line (comma or blanks; '#' comments, an optional
                        header line), starting at time 0, times strictly increasing; linear in between

Speeds are in Hz (revolutions per second) and must be finite and > 0; a bad value is
one :class:`~rotor_sim_node.model.config.ConfigError` naming the field, the value and
what is allowed.

:meth:`SpeedProfile.table` packs the segments into the float64 array the numba kernel
reads (``_varspeed_kernels.profile_eval``); :meth:`angle_rad`, :meth:`speed_hz` and
:meth:`accel_hz_s` are its vectorised Python twins.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from msgs_util.errors import fail

from .config import MAX_SPEED_HZ, ConfigError  # one speed limit for constant and variable speed

__all__ = ["SpeedProfile", "parse_profile", "LINEAR", "EXPONENTIAL"]

LINEAR, EXPONENTIAL = 0, 1
TWO_PI = 2.0 * math.pi


def _speed(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        fail(name, value, "a speed in Hz (a number)", ConfigError)
    if not (math.isfinite(v) and 0.0 < v <= MAX_SPEED_HZ):
        fail(name, value, f"a finite speed > 0 and <= {MAX_SPEED_HZ:g} Hz", ConfigError)
    return v


def _duration(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        fail(name, value, "a duration in s (a number)", ConfigError)
    if not (math.isfinite(v) and v > 0.0):
        fail(name, value, "a finite duration > 0 s", ConfigError)
    return v


@dataclass(frozen=True)
class SpeedProfile:
    """Segments (start time s, start speed Hz, kind, parameter) and the end time.

    ``param`` is the acceleration in Hz/s of a linear segment, the time constant in s of
    an exponential one. Build with :meth:`constant`, :meth:`ramp`, :meth:`coast`,
    :meth:`piecewise` or :func:`parse_profile`.
    """

    t_start: tuple
    f_start: tuple
    kind: tuple
    param: tuple
    t_end: float
    spec: str = ""

    # ------------------------------------------------------------------ constructors
    @classmethod
    def constant(cls, speed_hz: float, duration_s: float) -> "SpeedProfile":
        f = _speed("speed_profile.speed_hz", speed_hz)
        T = _duration("speed_profile.duration_s", duration_s)
        return cls((0.0,), (f,), (LINEAR,), (0.0,), T, f"constant:{f:g}:{T:g}")

    @classmethod
    def ramp(cls, f0_hz: float, f1_hz: float, duration_s: float) -> "SpeedProfile":
        f0 = _speed("speed_profile.start_hz", f0_hz)
        f1 = _speed("speed_profile.end_hz", f1_hz)
        T = _duration("speed_profile.duration_s", duration_s)
        return cls((0.0,), (f0,), (LINEAR,), ((f1 - f0) / T,), T, f"ramp:{f0:g}:{f1:g}:{T:g}")

    @classmethod
    def coast(cls, f0_hz: float, f1_hz: float, tau_s: float) -> "SpeedProfile":
        f0 = _speed("speed_profile.start_hz", f0_hz)
        f1 = _speed("speed_profile.end_hz", f1_hz)
        tau = _duration("speed_profile.time_constant_s", tau_s)
        if not f1 < f0:
            fail("speed_profile.end_hz", f1_hz, f"a speed below the start speed {f0:g} Hz (a coast-down)", ConfigError)
        return cls((0.0,), (f0,), (EXPONENTIAL,), (tau,), tau * math.log(f0 / f1), f"coast:{f0:g}:{f1:g}:{tau:g}")

    @classmethod
    def piecewise(cls, times_s, speeds_hz, source: str = "table") -> "SpeedProfile":
        """Speed linear between the points (times from 0, strictly increasing; at least two points)."""
        t = [float(x) for x in times_s]
        f = [float(x) for x in speeds_hz]
        if len(t) != len(f) or len(t) < 2:
            fail(f"{source}: points", len(t), "at least two (time_s, speed_hz) rows", ConfigError)
        for i, (ti, fi) in enumerate(zip(t, f)):
            if not math.isfinite(ti):
                fail(f"{source}: row {i + 1} time_s", ti, "a finite time in s", ConfigError)
            _speed(f"{source}: row {i + 1} speed_hz", fi)
        if t[0] != 0.0:
            fail(f"{source}: row 1 time_s", t[0], "0 (the profile starts at time 0)", ConfigError)
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                fail(f"{source}: row {i + 1} time_s", t[i], f"a time after row {i} ({t[i - 1]:g} s)", ConfigError)
        acc = tuple((f[i + 1] - f[i]) / (t[i + 1] - t[i]) for i in range(len(t) - 1))
        return cls(tuple(t[:-1]), tuple(f[:-1]), (LINEAR,) * len(acc), acc, t[-1], source)

    # ------------------------------------------------------------------ properties
    @property
    def duration_s(self) -> float:
        return float(self.t_end)

    @property
    def initial_hz(self) -> float:
        return float(self.f_start[0])

    def _end_hz(self, j: int) -> float:
        """Speed at the end of segment j (closed form)."""
        t_next = self.t_start[j + 1] if j + 1 < len(self.t_start) else self.t_end
        tau = t_next - self.t_start[j]
        f, p = self.f_start[j], self.param[j]
        return float(f + p * tau if self.kind[j] == LINEAR else f * math.exp(-tau / p))

    @property
    def final_hz(self) -> float:
        return self._end_hz(len(self.t_start) - 1)

    @property
    def max_hz(self) -> float:
        """Highest speed (segments are monotone, so the largest end value)."""
        ends = [self._end_hz(j) for j in range(len(self.t_start))]
        return max([float(x) for x in self.f_start] + ends)

    # ------------------------------------------------------------------ kernel table
    def table(self, t0: float = 0.0, theta0_rad: float = 0.0) -> np.ndarray:
        """Rows ``[t_j, theta_j, w_j, param_j, kind_j]`` (s, rad, rad/s, rad/s^2 or s) shifted to start at
        time ``t0`` with angle ``theta0_rad``; the last row holds the final speed (linear, a = 0)."""
        rows = []
        th = float(theta0_rad)
        for j, (ts, fs, kd, p) in enumerate(zip(self.t_start, self.f_start, self.kind, self.param)):
            w = TWO_PI * fs
            rows.append([t0 + ts, th, w, TWO_PI * p if kd == LINEAR else p, float(kd)])
            t_next = self.t_start[j + 1] if j + 1 < len(self.t_start) else self.t_end
            th = th + _segment_angle(kd, w, TWO_PI * p if kd == LINEAR else p, t_next - ts)
        rows.append([t0 + self.t_end, th, TWO_PI * self.final_hz, 0.0, float(LINEAR)])
        return np.array(rows, dtype=np.float64)

    # ------------------------------------------------------------------ vectorised twins
    def _eval(self, t):
        return profile_eval_py(self.table(), np.asarray(t, dtype=np.float64))

    def angle_rad(self, t) -> np.ndarray:
        """Shaft angle (rad) at time(s) ``t``: the exact integral of the speed from t = 0."""
        return self._eval(t)[0]

    def speed_hz(self, t) -> np.ndarray:
        return self._eval(t)[1] / TWO_PI

    def accel_hz_s(self, t) -> np.ndarray:
        return self._eval(t)[2] / TWO_PI

    def describe(self) -> str:
        return (f"{self.spec or 'profile'}: {self.initial_hz:g} -> {self.final_hz:g} Hz in {self.duration_s:g} s "
                f"(highest {self.max_hz:g} Hz)")


def _segment_angle(kind: int, w: float, p: float, tau: float) -> float:
    if kind == LINEAR:
        return w * tau + 0.5 * p * tau * tau
    return -w * p * math.expm1(-tau / p)


def profile_eval_py(tab: np.ndarray, t: np.ndarray):
    """(theta rad, w rad/s, w' rad/s^2) at times ``t`` from a :meth:`SpeedProfile.table` (twin of the kernel)."""
    t = np.asarray(t, dtype=np.float64)
    j = np.clip(np.searchsorted(tab[:, 0], t, side="right") - 1, 0, tab.shape[0] - 1)
    t0, th0, w0, p, kd = (tab[j, c] for c in range(5))
    tau = t - t0
    before = tau < 0.0                       # only row 0: hold the first speed
    lin = (kd == LINEAR) | before
    a = np.where(lin & ~before, p, 0.0)
    th_lin = th0 + w0 * tau + 0.5 * a * tau * tau
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        T = np.where(lin, 1.0, p)
        e = np.exp(-tau / T)
        th_exp = th0 - w0 * T * np.expm1(-tau / T)
    th = np.where(lin, th_lin, th_exp)
    w = np.where(lin, w0 + a * tau, w0 * e)
    acc = np.where(lin, a, -w0 * e / T)
    return th, w, acc


def _read_table(path: Path) -> SpeedProfile:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        fail("speed_profile", str(path), f"a readable text file ({exc})", ConfigError)
    times, speeds = [], []
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        parts = [p for p in body.replace(",", " ").replace(";", " ").split() if p]
        if len(parts) != 2:
            fail(f"{path}: line {lineno}", line.strip(), "two columns: time_s speed_hz", ConfigError)
        try:
            t, f = float(parts[0]), float(parts[1])
        except ValueError:
            if not times and not speeds:              # a header line
                continue
            fail(f"{path}: line {lineno}", line.strip(), "two numbers: time_s speed_hz", ConfigError)
        times.append(t)
        speeds.append(f)
    return SpeedProfile.piecewise(times, speeds, source=str(path))


def parse_profile(spec) -> SpeedProfile:
    """A :class:`SpeedProfile` from ``constant:F:T``, ``ramp:F0:F1:T``, ``coast:F0:F1:TAU`` or a table file."""
    if isinstance(spec, SpeedProfile):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        fail("speed_profile", spec, "constant:F:T, ramp:F0:F1:T, coast:F0:F1:TAU or a table file", ConfigError)
    s = spec.strip()
    head, sep, rest = s.partition(":")
    forms = {"constant": (2, SpeedProfile.constant, "constant:F:T"),
             "ramp": (3, SpeedProfile.ramp, "ramp:F0:F1:T"),
             "coast": (3, SpeedProfile.coast, "coast:F0:F1:TAU")}
    if sep and head in forms:
        n, make, form = forms[head]
        args = rest.split(":")
        if len(args) != n:
            fail("speed_profile", spec, f"{form} ({n} numbers after '{head}:')", ConfigError)
        prof = make(*args)
        return prof
    path = Path(s)
    if path.is_file():
        return _read_table(path)
    fail("speed_profile", spec, "constant:F:T, ramp:F0:F1:T, coast:F0:F1:TAU or an existing table file", ConfigError)
