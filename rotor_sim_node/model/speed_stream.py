"""Streaming simulator whose speed changes follow ramps, with output at a fixed time rate.

    s = make_stream(cfg, "reduced", output_rate_hz=5270.4, max_accel_hz_s=2.0)
    s.next(90)                 # dict of arrays: the channels of simulate.Stream plus speed_hz
    s.set_speed(20.0)          # a ramp from the current speed at max_accel_hz_s (Hz/s)

This is what ``rotor_sim_node`` streams. :class:`VariableSpeedStream` keeps the contract of
:class:`~rotor_sim_node.model.simulate.Stream` (``next``, ``sample_index``, ``time_s``,
``sample_rate_hz``, ``set_speed``, ``set_clearance``, ``set_unbalance``) and adds a ``speed_hz``
channel and property:

* while the speed is the one at which a sample is one degree (output_rate_hz = 360 x speed,
  the paper's 14.64 Hz at 5270.4 Hz) it *is* ``simulate.Stream`` (same model, same samples, bit
  for bit);
* any other speed, and every ramp, runs the full-order variable-speed integrator
  (:class:`~rotor_sim_node.model.varspeed.VariableSpeedIntegrator`) at the same output rate and
  the same step, the physical state carried over (crack state included); it stays on that path
  afterwards. A run-time speed change becomes a linear ramp at ``max_accel_hz_s`` (0: a jump of
  the speed, the shaft angle continuous).

The sample rate never changes, so a monitor windowing by shaft angle loses no window to a
speed change. ``make_stream`` with ``output_rate_hz`` 0 or None returns a plain
``simulate.Stream`` (one sample per degree at every speed; a speed change jumps and the
sample rate follows).
"""
from __future__ import annotations

import math

import numpy as np

from .config import ConfigError, RotorConfig
from .simulate import RunTimeChanges, Stream
from .speed_profile import SpeedProfile
from .varspeed import MIN_SAMPLES_PER_REV, VariableSpeedIntegrator, check_output_rate

__all__ = ["VariableSpeedStream", "make_stream"]

TWO_PI = 2.0 * math.pi


def make_stream(cfg: RotorConfig, model: str = "reduced", *, output_rate_hz: float | None = 5270.4,
                max_accel_hz_s: float = 2.0, initial: str = "steady", lazy: bool = False):
    """The node's stepper: :class:`VariableSpeedStream`, or ``simulate.Stream`` when ``output_rate_hz`` is 0/None."""
    if not output_rate_hz:
        return Stream(cfg, model=model, initial=initial, lazy=lazy)
    return VariableSpeedStream(cfg, model=model, output_rate_hz=output_rate_hz, max_accel_hz_s=max_accel_hz_s,
                               initial=initial, lazy=lazy)


def _check_accel(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ConfigError(f"max_accel_hz_s = {value!r} is invalid: allowed a finite rate >= 0 Hz/s (0 = jump)")
    return float(value)


class VariableSpeedStream(RunTimeChanges):
    """``next(n)`` at a fixed rate; ``set_speed`` ramps (see the module notes); ``set_clearance`` and
    ``set_unbalance`` as every stream (simulate.RunTimeChanges)."""

    def __init__(self, cfg: RotorConfig, model: str = "reduced", *, output_rate_hz: float = 5270.4,
                 max_accel_hz_s: float = 2.0, initial: str = "steady", lazy: bool = False):
        self.cfg = cfg
        self.model = model
        self.max_accel_hz_s = _check_accel(max_accel_hz_s)
        rate = check_output_rate(output_rate_hz, cfg.speed_hz)
        self._degree = abs(360.0 * cfg.speed_hz - rate) <= 1e-9 * rate
        self._vs: VariableSpeedIntegrator | None = None
        self._offset = 0.0                     # physical shaft angle - reported angle (rad)
        if self._degree:
            self._inner = Stream(cfg, model=model, initial=initial, lazy=lazy)
            self.fs = self._inner.sample_rate_hz       # 360 x speed, the value the chunks always carried
            self._warm = 0
        else:
            self._inner = None
            self.fs = rate
            fs = self.fs
            n_warm = int(round(cfg.integration.warmup_revolutions / cfg.speed_hz * fs))
            prof = SpeedProfile.constant(cfg.speed_hz, 1.0)
            self._vs = VariableSpeedIntegrator(cfg, prof.table(), 1.0 / (fs * cfg.integration.steps_per_degree),
                                               cfg.integration.steps_per_degree, -(n_warm + 1) / fs, initial=initial)
            self._warm = n_warm
            if not lazy:
                self._warmup()
        self.sample_index = 0
        self._t_out = 0.0
        self._angle_deg = 0.0
        self._speed = float(cfg.speed_hz)

    # ------------------------------------------------------------------ contract
    @property
    def sample_rate_hz(self) -> float:
        return self.fs

    @property
    def time_s(self) -> float:
        """Simulated time of the next sample (s since the end of the warm-up)."""
        return self._t_out

    @property
    def speed_hz(self) -> float:
        """Shaft speed at the last sample (Hz)."""
        return self._speed

    @property
    def ramping(self) -> bool:
        """True while the speed is still changing."""
        if self._vs is None:
            return False
        _, w, a = self._vs.profile_at(self._vs.t)
        return a != 0.0 or abs(w / TWO_PI - self.cfg.speed_hz) > 1e-9 * self.cfg.speed_hz

    def warmup(self) -> None:
        """Compile the kernels and run the warm-up (the node calls it before its timer starts)."""
        if self._inner is not None:
            self._inner._warmup()
            # compile (or load from numba's cache) the variable-speed kernel now, not at the first ramp
            probe = VariableSpeedIntegrator(self.cfg, SpeedProfile.constant(self.cfg.speed_hz, 1.0).table(),
                                            1.0 / (self.fs * self.cfg.integration.steps_per_degree),
                                            self.cfg.integration.steps_per_degree, 0.0, initial="static")
            probe.advance(1)
        self._warmup()

    def _warmup(self) -> None:
        while self._warm > 0:
            k = min(360, self._warm)
            self._vs.advance(k)
            self._warm -= k

    def next(self, n: int) -> dict:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n = {n!r} is invalid: allowed an integer >= 1")
        if self._vs is None:
            c = self._inner.next(int(n))
            c["speed_hz"] = np.full(int(n), float(self.cfg.speed_hz))
            self.sample_index = self._inner.sample_index
            self._t_out = self._inner.time_s
            self._angle_deg += int(n)
            return c
        self._warmup()
        vs = self._vs
        t_before = vs.t
        out = vs.advance(int(n))
        k = np.arange(1, int(n) + 1)
        t_phys = t_before + k * vs.spd * vs.dt
        th, w, _ = vs.profile_at(t_phys)
        per = 1.0 / self.fs
        kk = np.arange(int(n))
        chunk = {
            "sample_index": self.sample_index + kk.astype(np.int64),
            "time_s": self._t_out + kk * per,
            "shaft_angle_deg": np.degrees(th - self._offset),
            "speed_hz": w / TWO_PI,
            "lateral_y_m": out[:, 0].copy(),
            "lateral_z_m": out[:, 1].copy(),
            "torsional_rad": out[:, 2].copy(),
            "contact": out[:, 3] > 0.5,
            "crack_open_fraction": out[:, 6].copy(),
            "penetration_m": out[:, 4].copy(),
            "normal_force_n": out[:, 5].copy(),
        }
        self.sample_index += int(n)
        self._t_out += int(n) * per
        self._angle_deg = float(chunk["shaft_angle_deg"][-1]) + float(w[-1]) / TWO_PI * 360.0 * per
        self._speed = float(w[-1] / TWO_PI)
        return chunk

    # ------------------------------------------------------------------ changes
    def check_speed(self, speed_hz) -> float:
        """The speed as a float, or a ConfigError (finite, > 0, at least 8 samples a revolution)."""
        if isinstance(speed_hz, bool) or not isinstance(speed_hz, (int, float)) or not math.isfinite(speed_hz) \
                or speed_hz <= 0:
            raise ConfigError(f"speed_hz = {speed_hz!r} is invalid: allowed a finite number > 0")
        top = self.fs / MIN_SAMPLES_PER_REV
        if speed_hz > top:
            raise ConfigError(f"speed_hz = {speed_hz!r} is invalid: allowed <= {top:g} Hz ({MIN_SAMPLES_PER_REV} "
                              f"samples a revolution at the output rate {self.fs:g} Hz)")
        return float(speed_hz)

    def _leave_degree_path(self) -> None:
        """Continue the inner Stream's motion on the variable-speed integrator (state, angle, crack)."""
        from .newmark import FullIntegrator
        self._inner._warmup()
        old = self._inner._integ
        vs = VariableSpeedIntegrator(self.cfg, SpeedProfile.constant(self.cfg.speed_hz, 1.0).table(),
                                     1.0 / (self.fs * self.cfg.integration.steps_per_degree),
                                     self.cfg.integration.steps_per_degree, self._t_out - 1.0 / self.fs,
                                     initial="static")
        th_state = old.w * old.t                   # the old integrator's shaft angle at its state
        vs.set_profile(_hold(vs.t, th_state, old.w))
        if isinstance(old, FullIntegrator):
            q, v = old.state()
        else:
            x = old.physical_state()
            n = vs.sys.n
            q, v = old.q_static + x[:n], x[n:]
        vs.lf.copy_crack_state(old.lf)
        vs.set_state(q, v)
        # the next sample's physical angle is th_state + w / fs; its reported angle continues the old stream's
        self._offset = th_state + old.w / self.fs - math.radians(self._angle_deg)
        self._vs = vs
        self._inner = None

    def set_speed(self, speed_hz: float) -> None:
        """Go to ``speed_hz``: a linear ramp at ``max_accel_hz_s`` from the present speed (0: a jump)."""
        target = self.check_speed(speed_hz)
        if self._vs is None:
            self._leave_degree_path()
        vs = self._vs
        th, w, _ = vs.profile_at(vs.t)
        f_now = w / TWO_PI
        acc = _check_accel(self.max_accel_hz_s)
        if acc == 0.0 or target == f_now:
            tab = _hold(vs.t, th, TWO_PI * target)
        else:
            tab = SpeedProfile.ramp(f_now, target, abs(target - f_now) / acc).table(vs.t, th)
        vs.set_profile(tab)
        self.cfg = self.cfg.replace(speed_hz=target)

    def _rebuild(self, **changes) -> None:
        if self._vs is None:
            self._inner._rebuild(**changes)
            self.cfg = self._inner.cfg
            return
        old = self._vs
        cfg = self.cfg.replace(**changes)
        new = VariableSpeedIntegrator(cfg, old.tab, old.dt, old.spd, old.t, initial="static",
                                      gyro_accel=old.gyro_accel)
        q, v = old.state()
        new.lf.copy_crack_state(old.lf)
        new.set_state(q, v)
        self.cfg = cfg
        self._vs = new


def _hold(t0: float, theta0: float, w: float) -> np.ndarray:
    """A profile table holding speed w (rad/s) with angle theta0 at t0."""
    return np.array([[t0, theta0, w, 0.0, 0.0]], dtype=np.float64)

