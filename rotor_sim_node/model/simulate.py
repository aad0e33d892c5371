"""Batch and streaming simulation of the configured rotor.

Both start from the static equilibrium under gravity plus the linear steady
unbalance response (``initial="steady"``; ``"static"`` starts from rest at the
static equilibrium), discard ``integration.warmup_revolutions`` and then emit one
sample per shaft degree (fs = 360 x speed).

    res = run(cfg, revolutions=4)               # Result of numpy arrays
    s = Stream(cfg); chunk = s.next(90)         # dict of arrays, state kept between calls

Model order: both ``run(cfg)`` and ``Stream(cfg)`` integrate with ``cfg.integration.model``
("full" in the presets) unless their ``model`` argument says otherwise; the ROS simulator
node passes its ``model`` parameter (default "reduced").

Time and angle: sample k (k = 0, 1, ...) of the output has ``time_s = k / fs`` and
``shaft_angle_deg = k``, in batch and streaming alike: both count from the first output
sample, which is the state one degree (one sample interval) after the end of the warm-up.
The integration time of sample k, from the start of the warm-up (the phase of the unbalance
force is omega times it), is ``Result.start_time_s + time_s``.

Channels: ``time_s``, ``shaft_angle_deg`` (unwrapped, continuing across chunks),
``lateral_y_m``, ``lateral_z_m`` (disc centre from the bearing centre line, y up),
``torsional_rad`` (twist at the disc relative to rigid rotation), ``contact``
(bool: the disc touched the stator during the sample interval),
``crack_open_fraction``, and in the batch result also ``penetration_m``
(e_r - clearance, negative when clear) and ``normal_force_n``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .config import MAX_SPEED_HZ, ConfigError, RotorConfig
from .newmark import OUT_CHANNELS, SimulationDiverged, make_integrator

if TYPE_CHECKING:
    from .speed_profile import SpeedProfile

__all__ = ["Result", "run", "Stream", "RunTimeChanges", "SimulationDiverged", "CHANNELS", "MAX_REVOLUTIONS",
           "MAX_SPEED_HZ", "check_speed", "check_revolutions", "advance_blocks"]

#: longest batch run (revolutions after the warm-up): 10^5 revolutions are 3.6e7 samples, ~2 GB of output
MAX_REVOLUTIONS = 100_000.0

CHANNELS = ("time_s", "shaft_angle_deg", "lateral_y_m", "lateral_z_m", "torsional_rad", "contact",
            "crack_open_fraction")


@dataclass
class Result:
    """Simulated samples: of :func:`run`, one per degree after the warm-up; of ``varspeed.run_profile``,
    at a fixed rate from the start of the speed profile, with the speed of each sample (``speed_hz``)
    and the profile."""

    time_s: np.ndarray
    shaft_angle_deg: np.ndarray       # at variable speed the keyphasor: exact integral of the speed, 0 at t = 0
    lateral_y_m: np.ndarray
    lateral_z_m: np.ndarray
    torsional_rad: np.ndarray
    contact: np.ndarray
    crack_open_fraction: np.ndarray
    penetration_m: np.ndarray
    normal_force_n: np.ndarray
    sample_rate_hz: float
    config: RotorConfig = field(repr=False)
    #: integration time of the first sample, from the start of the warm-up (s)
    start_time_s: float = 0.0
    #: variable speed only: the shaft speed at each sample (Hz) and the profile
    speed_hz: np.ndarray | None = None
    profile: SpeedProfile | None = None

    @classmethod
    def from_samples(cls, out: np.ndarray, time_s: np.ndarray, shaft_angle_deg: np.ndarray, **fields) -> "Result":
        """A Result of the integrators' output rows ``out`` (newmark.OUT_CHANNELS) and the other ``fields``."""
        o = {c: out[:, i] for i, c in enumerate(OUT_CHANNELS)}
        return cls(time_s=time_s, shaft_angle_deg=shaft_angle_deg, lateral_y_m=o["lateral_y_m"],
                   lateral_z_m=o["lateral_z_m"], torsional_rad=o["torsional_rad"], contact=o["contact"] > 0.5,
                   crack_open_fraction=o["crack_open_fraction"], penetration_m=o["penetration_m"],
                   normal_force_n=o["normal_force_n"], **fields)

    def arrays(self) -> dict[str, np.ndarray]:
        """The channels as a dict (what ``rotor-hht simulate`` writes to .npz); speed_hz at variable speed."""
        names = CHANNELS[:2] + (("speed_hz",) if self.speed_hz is not None else ()) + CHANNELS[2:] \
            + ("penetration_m", "normal_force_n")
        return {k: getattr(self, k) for k in names}


def advance_blocks(integ, n: int, block: int, bar=None, per: float = 1.0, keep: bool = True) -> np.ndarray | None:
    """Advance the integrator ``integ`` by n samples, ``block`` at a time (a progress ``bar`` moves by
    k / per); the output rows concatenated (None if not ``keep`` or n = 0)."""
    outs = []
    done = 0
    while done < n:
        k = min(block, n - done)
        o = integ.advance(k)
        if keep:
            outs.append(o)
        done += k
        if bar:
            bar.update(k / per)
    return np.concatenate(outs) if outs else None


def _progress(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit="rev", desc=desc, mininterval=0.5)


def check_revolutions(revolutions) -> float:
    if isinstance(revolutions, bool) or not isinstance(revolutions, (int, float)) or not math.isfinite(revolutions) \
            or not 0 < revolutions <= MAX_REVOLUTIONS:
        raise ConfigError(f"revolutions = {revolutions!r} is invalid: allowed a finite number > 0 and "
                          f"<= {MAX_REVOLUTIONS:g}, a whole number of degrees (k / 360)")
    deg = revolutions * 360
    if abs(deg - round(deg)) > 1e-9 * max(1.0, deg):
        near = sorted({max(1, math.floor(deg)), max(1, math.ceil(deg))})
        eg = " or ".join(f"{k / 360:.10g} ({k} degree{'s' if k > 1 else ''})" for k in near)
        raise ConfigError(f"revolutions = {revolutions!r} is invalid ({deg:g} degrees): allowed a whole number "
                          f"of degrees (k / 360 with k >= 1, one sample per degree), e.g. {eg}")
    return float(revolutions)


def check_speed(speed_hz, name: str = "speed_hz") -> float:
    """The spin speed the simulator accepts: finite, > 0 and <= MAX_SPEED_HZ."""
    if isinstance(speed_hz, bool) or not isinstance(speed_hz, (int, float)) or not math.isfinite(speed_hz) \
            or not 0 < speed_hz <= MAX_SPEED_HZ:
        raise ConfigError(f"{name} = {speed_hz!r} is invalid: allowed a finite number > 0 and <= {MAX_SPEED_HZ:g} "
                          "(Hz, the simulator's speed range)")
    return float(speed_hz)


def run(cfg: RotorConfig, revolutions: float = 4, model: str | None = None, progress: bool = False,
        initial: str = "steady") -> Result:
    """Simulate ``revolutions`` after the warm-up; ``model`` "full" or "reduced" (default from cfg).

    ``time_s`` and ``shaft_angle_deg`` start at 0 at the first output sample (module docstring)."""
    revolutions = check_revolutions(revolutions)
    check_speed(cfg.speed_hz)
    integ = make_integrator(cfg, model, initial)
    warm = int(round(cfg.integration.warmup_revolutions * 360))
    n = int(round(revolutions * 360))
    bar = _progress(int(math.ceil((warm + n) / 360)), progress and (warm + n) > 360 * 40, "simulate")
    advance_blocks(integ, warm, 360, bar, 360, keep=False)
    out = advance_blocks(integ, n, 360, bar, 360)
    if bar:
        bar.close()
    k = np.arange(n)
    t = k / cfg.sample_rate_hz               # as Stream: 0 at the first output sample
    ang = k * 1.0                            # degrees turned since the first output sample
    return Result.from_samples(out, t, ang, sample_rate_hz=cfg.sample_rate_hz, config=cfg,
                               start_time_s=(warm + 1) * integ.spd * integ.dt)


class RunTimeChanges:
    """The run-time changes every stream takes (simulate.Stream, speed_stream.VariableSpeedStream): a
    configuration change that keeps the model's structure, applied by the stream's ``_rebuild(**changes)``
    with the physical state carried over."""

    def _rebuild(self, **changes) -> None:
        raise NotImplementedError

    def set_clearance(self, clearance_m: float) -> None:
        self._rebuild(**{"rub.clearance_m": clearance_m})

    def set_unbalance(self, eccentricity_m: float, phase_deg: float | None = None) -> None:
        ch = {"unbalance.eccentricity_m": eccentricity_m}
        if phase_deg is not None:
            ch["unbalance.phase_deg"] = phase_deg
        self._rebuild(**ch)


class Stream(RunTimeChanges):
    """Streaming simulator: ``next(n)`` returns the next n samples and keeps the state.

    ``model``: "full" or "reduced" (default: ``cfg.integration.model``, as :func:`run`). The warm-up runs on
    construction (or on the first ``next`` if ``lazy``). Sample indices count
    from 0 at the end of the warm-up and never repeat.
    """

    def __init__(self, cfg: RotorConfig, model: str | None = None, initial: str = "steady", lazy: bool = False):
        check_speed(cfg.speed_hz)
        self.cfg = cfg
        self.model = cfg.integration.model if model is None else model
        self._integ = make_integrator(cfg, model, initial)
        self.sample_index = 0
        self._angle_deg = 0.0           # shaft angle of the next sample (unwrapped)
        self._t_out = 0.0               # time of the next sample, from the end of the warm-up
        self._warm = int(round(cfg.integration.warmup_revolutions * 360))
        if not lazy:
            self._warmup()

    def _warmup(self):
        while self._warm > 0:
            k = min(360, self._warm)
            self._integ.advance(k)
            self._warm -= k
        self._t0 = self._integ.t

    @property
    def sample_rate_hz(self) -> float:
        return 360.0 * self.cfg.speed_hz

    @property
    def time_s(self) -> float:
        """Simulated time of the next sample (s since the end of the warm-up)."""
        return self._t_out

    def next(self, n: int) -> dict[str, np.ndarray]:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n = {n!r} is invalid: allowed an integer >= 1")
        self._warmup()
        out = self._integ.advance(int(n))
        per = 1.0 / self.sample_rate_hz
        k = np.arange(n)
        chunk = {
            "sample_index": self.sample_index + k.astype(np.int64),
            "time_s": self._t_out + k * per,
            "shaft_angle_deg": self._angle_deg + k * 1.0,
            "lateral_y_m": out[:, 0].copy(),
            "lateral_z_m": out[:, 1].copy(),
            "torsional_rad": out[:, 2].copy(),
            "contact": out[:, 3] > 0.5,
            "crack_open_fraction": out[:, 6].copy(),
            "penetration_m": out[:, 4].copy(),
            "normal_force_n": out[:, 5].copy(),
        }
        self.sample_index += n
        self._t_out += n * per
        self._angle_deg += n
        return chunk

    def _rebuild(self, **changes):
        """Apply config changes that keep the model's structure, carrying the physical state over."""
        from .newmark import FullIntegrator
        old = self._integ
        cfg = self.cfg.replace(**changes)
        new = make_integrator(cfg, self.model, "static")
        new.t = old.t * old.w / new.w
        if isinstance(old, FullIntegrator):
            q, v = old.state()
            new.q[:] = q[new.perm]
            new.v[:] = v[new.perm]
            new.a[:] = np.linalg.solve(new.Mp, new.Fp - new.Dp @ new.v - new.Kp @ new.q
                                       + new.Lp.T @ new.lf.evaluate(0.0, new.Lp @ new.q, new.Lp @ new.v))
        else:
            new._set_state(old.physical_state())
        new.lf.copy_crack_state(old.lf)
        new.t = old.t * old.w / new.w        # the shaft angle w t carries on
        self.cfg = cfg
        self._integ = new

    def set_speed(self, speed_hz: float) -> None:
        """Change the spin speed; the sample rate follows (one sample per degree)."""
        check_speed(speed_hz)
        self._rebuild(speed_hz=speed_hz)

    def set_crack(self, depth_ratio: float) -> None:
        """A crack that appears (from none) or deepens at run time: depth a/d, 0 removes it. The
        displacements carry over; the new static sag of the cracked shaft starts a transient."""
        if depth_ratio == 0:
            self._rebuild(**{"crack.enabled": False})
        else:
            self._rebuild(**{"crack.enabled": True, "crack.depth_ratio": depth_ratio})
