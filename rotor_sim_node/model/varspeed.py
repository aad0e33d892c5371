"""Variable-speed integration (run-up, coast-down) and its batch run at a fixed output rate.

    prof = parse_profile("ramp:5:50:20")
    res = run_profile(cfg, prof, output_rate_hz=5270.4)    # simulate.Result: arrays incl. speed_hz

The speed w(t) follows a :class:`~rotor_sim_node.model.speed_profile.SpeedProfile`; the shaft
angle theta(t) is its exact integral (closed forms per segment). Terms that follow the speed
(``_varspeed_kernels`` has the equation):

* the gyroscopic matrix w(t) Gt;
* the unbalance m e w^2 (radial) and m e w' (tangential, from the angular acceleration);
* the rub's sliding speed w R (friction direction) and the crack's rotating frame theta(t);
* the torsional equation: the drive imposes theta(t), the torsional coordinates are twists
  relative to it, so the rigid rotation's inertia -w' (M r) loads them (r = 1 on every theta_x);
* optionally (``gyro_accel=True``) w' Gt q, the gyroscopic term of the angular acceleration for a
  drive torque about the fixed bearing axis; off by default because the torque that accelerates
  each section acts along the section's own axis, and then that term cancels (docs/runup.md).

Time step: fixed, dt = 1 / (output_rate_hz x steps_per_sample), so the output is every
``steps_per_sample`` steps at the plant's fixed acquisition rate. With the defaults
(5270.4 Hz, ``integration.steps_per_degree`` = 50 steps a sample) it is the paper's step
(3.795 us) at any speed; at 14.64 Hz a sample is one degree, as on the constant-speed path.
Start: the linear steady state at the initial speed (phase-correct at the start angle),
``integration.warmup_revolutions`` at that speed, then the profile from t = 0.
"""
from __future__ import annotations

import math

import numpy as np

from . import _kernels as kr
from . import _varspeed_kernels as vk
from ._records import new_record, record_array
from .assembly import TX, assemble
from .config import ConfigError, RotorConfig
from .divergence import displacement_limit, dof_limits, worst_dof
from .harmonic_loads import steady_response
from .newmark import OUT_CHANNELS, LocalForces, SimulationDiverged, newmark_constants
from .simulate import Result, advance_blocks
from .speed_profile import parse_profile, profile_eval_py

__all__ = ["VariableSpeedIntegrator", "run_profile", "check_output_rate",
           "DEFAULT_OUTPUT_RATE_HZ", "MIN_SAMPLES_PER_REV"]

DEFAULT_OUTPUT_RATE_HZ = 5270.4      # the paper's 360 x 14.64 Hz
MIN_SAMPLES_PER_REV = 8              # the monitor needs f_rot < fs / 8


def check_output_rate(output_rate_hz, max_speed_hz: float) -> float:
    """The output rate as a float; a ConfigError unless finite, > 0 and >= 8 samples per revolution."""
    if isinstance(output_rate_hz, bool) or not isinstance(output_rate_hz, (int, float)) \
            or not math.isfinite(output_rate_hz) or output_rate_hz <= 0:
        raise ConfigError(f"output_rate_hz = {output_rate_hz!r} is invalid: allowed a finite rate > 0 Hz")
    need = MIN_SAMPLES_PER_REV * max_speed_hz
    if output_rate_hz < need:
        raise ConfigError(f"output_rate_hz = {output_rate_hz!r} is invalid: allowed >= {need:g} Hz "
                          f"({MIN_SAMPLES_PER_REV} samples a revolution at the highest speed, {max_speed_hz:g} Hz)")
    return float(output_rate_hz)


def _dia(A: np.ndarray, p: int) -> np.ndarray:
    n = A.shape[0]
    out = np.zeros((2 * p + 1, n))
    for d in range(2 * p + 1):
        i = np.arange(n)
        j = i + d - p
        ok = (j >= 0) & (j < n)
        out[d, i[ok]] = A[i[ok], j[ok]]
    return out


def _rigid_rotation_load(cfg: RotorConfig, free: np.ndarray) -> np.ndarray:
    """M r on the free DOFs: the mass matrix (before the torsional restraints) times the rigid rotation r."""
    loose = assemble(cfg.replace(**{"bearings.torsional": "none"}))
    r = (loose.free % 6 == TX).astype(float)
    mr = loose.M @ r
    pos = np.searchsorted(loose.free, free)
    return mr[pos]


class VariableSpeedIntegrator:
    """Full-order Newmark-beta at a prescribed speed profile, fixed step ``dt``, one output every ``sps`` steps.

    Parameters
    ----------
    cfg : RotorConfig
    table : ndarray
        Profile rows (:meth:`SpeedProfile.table`) on this integrator's time axis.
    dt : float
        Step (s). ``sps``: steps per output sample.
    t_start : float
        Time of the initial state.
    initial : "steady" or "static"
        Linear steady unbalance response at the speed and angle of ``t_start``, or rest.
    gyro_accel : bool
        Include w' Gt q (see the module notes).
    """

    def __init__(self, cfg: RotorConfig, table: np.ndarray, dt: float, sps: int, t_start: float = 0.0, *,
                 initial: str = "steady", gyro_accel: bool = False):
        if initial not in ("steady", "static"):
            raise ValueError(f"initial = {initial!r} is invalid: allowed 'steady' or 'static'")
        if cfg.bearings.torsional == "none":
            raise ConfigError("bearings.torsional = 'none' is invalid with a speed profile: allowed 'drive' or "
                              "'both' (the drive imposes the shaft angle)")
        if not (isinstance(sps, (int, np.integer)) and sps >= 1):
            raise ValueError(f"sps = {sps!r} is invalid: allowed an integer >= 1")
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} is invalid: allowed a finite step > 0 s")
        self.cfg = cfg
        self.sys = s = assemble(cfg)
        self.lf = LocalForces(s)
        self.dt = float(dt)
        self.spd = int(sps)
        self.t_origin = float(t_start)
        self.n_steps = 0
        self.gyro_accel = bool(gyro_accel)
        self.tab = np.ascontiguousarray(table, dtype=np.float64)
        self.ps = new_record(vk.PROFILE, wref=np.nan)
        self._ps = record_array(self.ps)
        n = s.n
        comp, node = s.free % 6, s.free // 6
        block = np.where(comp == TX, 1, np.where(comp == 0, 2, 0))
        self.perm = np.lexsort((comp, node, block))       # lateral | torsion | axial (as FullIntegrator)
        inv = np.empty(n, dtype=np.int64)
        inv[self.perm] = np.arange(n)
        self.lci = inv[self.lf.lci]
        self.Lp = self.lf.Lambda[:, self.perm]
        ix = np.ix_(self.perm, self.perm)
        self.Mp, self.Kp, self.Cp, self.Gp = s.M[ix], s.K[ix], s.C[ix], s.Gt[ix]
        self.Fp = s.F_gravity[self.perm]
        self.mr = _rigid_rotation_load(cfg, s.free)[self.perm]
        ig = cfg.integration
        g, b = ig.gamma, ig.beta
        self.coef = newmark_constants(g, b, dt)
        self._coef = record_array(self.coef)
        self._run = kr.Compiled(vk.varspeed_run)
        self.S0 = self.coef.a0 * self.Mp + self.coef.a1 * self.Cp + self.Kp
        S = self.S0 + self.coef.a1 * 100.0 * self.Gp
        if cfg.damping.form != "rayleigh":     # modal damping makes C dense: no banded factors
            raise ConfigError(f"damping.form = {cfg.damping.form!r} is invalid at variable speed: allowed "
                              "'rayleigh' (modal damping runs at constant speed only)")
        bw = max(abs(i - j) for i, j in zip(*np.nonzero(S)))
        if bw > kr.BAND or n <= kr.BAND:
            raise ValueError(f"effective matrix half-bandwidth {bw} (n = {n}): the kernel needs <= {kr.BAND}")
        p = kr.BAND
        self.Md, self.Cd, self.Gd = _dia(self.Mp, p), _dia(self.Cp, p), _dia(self.Gp, p)
        self.Dd = np.zeros_like(self.Cd)                  # C + w_ref Gt, rebuilt with the factors
        self.LU = np.zeros((n, n))
        self.Lc = np.zeros((n, p))
        self.Uc = np.zeros((n, p))
        self.dinv = np.zeros(n)
        self.y1, self.y2, self.y3 = (np.zeros(n + 2 * p) for _ in range(3))
        self.rhs = np.zeros(n)
        th, w, _ = self.profile_at(self.t_origin)
        self.q_static = np.linalg.solve(s.K, s.F_gravity)
        # the divergence bounds as the constant-speed integrator's (divergence)
        self.limit = displacement_limit(cfg, float(np.max(np.abs(self.q_static[(s.free % 6) < TX]), initial=0.0)))
        self.dof_limit = dof_limits(s.free, self.limit)[self.perm]
        q0, v0 = self.q_static.copy(), np.zeros(n)
        if initial == "steady":
            X = self._steady(w)
            e = np.exp(1j * th)
            q0 = q0 + (X * e).real
            v0 = (1j * w * X * e).real
            if self.lf.loads:                 # bow, misalignment (harmonic_loads)
                dq, dv = steady_response(s, self.lf.loads, w, th)
                q0 += dq
                v0 += dv
        self.q = q0[self.perm].copy()
        self.v = v0[self.perm].copy()
        self.a = np.zeros(n)
        self._consistent_acceleration()

    # ------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Time of the current state."""
        return self.t_origin + self.n_steps * self.dt

    def profile_at(self, t) -> tuple:
        """(theta rad, w rad/s, w' rad/s^2) of the profile at time(s) t."""
        th, w, a = profile_eval_py(self.tab, np.asarray(t, dtype=float))
        return (float(th), float(w), float(a)) if np.ndim(t) == 0 else (th, w, a)

    def _steady(self, w: float) -> np.ndarray:
        """Complex amplitude X of the linear steady unbalance response at speed w, q = Re(X e^{i theta})."""
        s, ub = self.sys, self.lf.unbalance
        lf = self.lf
        me = ub.me * w * w * complex(ub.cos_phase, ub.sin_phase)
        F = lf.Lambda[0] * me + lf.Lambda[1] * me * (-1j)
        return np.linalg.solve(s.K - w * w * s.M + 1j * w * (s.C + w * s.Gt), F)

    def _local(self, t: float) -> np.ndarray:
        th, w, acc = self.profile_at(t)
        lf = self.lf
        ub = lf.unbalance
        ub.force, ub.omega, ub.accel = ub.me * w * w, w, acc
        lf.ql[:] = self.Lp @ self.q
        lf.vl[:] = self.Lp @ self.v
        kr.local_forces(math.cos(th), math.sin(th), lf.kernel_args)
        return self.Lp.T @ lf.fl - acc * self.mr - (acc * self.Gp @ self.q if self.gyro_accel else 0.0)

    def _consistent_acceleration(self) -> None:
        """M a = F - D v - K q at the current state (a fresh start or a state set from outside)."""
        th, w, _ = self.profile_at(self.t)
        f = self._local(self.t)
        D = self.Cp + w * self.Gp
        self.a[:] = np.linalg.solve(self.Mp, self.Fp + f - D @ self.v - self.Kp @ self.q)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Physical state (q, v) on the free DOFs (assembly order)."""
        q = np.empty_like(self.q)
        v = np.empty_like(self.v)
        q[self.perm] = self.q
        v[self.perm] = self.v
        return q, v

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Take a physical state (assembly order, static offset included); acceleration made consistent."""
        self.q[:] = np.asarray(q)[self.perm]
        self.v[:] = np.asarray(v)[self.perm]
        self._consistent_acceleration()

    def set_profile(self, table: np.ndarray) -> None:
        """Follow a new profile table from now on (it must continue the angle and speed of the old one)."""
        self.tab = np.ascontiguousarray(table, dtype=np.float64)
        self.ps.seg = 0
        self.ps.wref = np.nan

    # ------------------------------------------------------------------ stepping
    def advance(self, n_samples: int) -> np.ndarray:
        """Integrate n_samples x sps steps; returns (n_samples, 7) per newmark.OUT_CHANNELS."""
        out = np.zeros((n_samples, len(OUT_CHANNELS)))
        lf = self.lf
        t_start = self.t
        m = vk.VarSpeed(self.dt, self._coef, self.q, self.v, self.a, lf.lrp, self.lci, lf.lval, self.Lc, self.Uc,
                        self.dinv, self.Md, self.Cd, self.Gd, self.Dd, self.Fp, self.mr, self.y1, self.y2, self.y3,
                        self.rhs, self.tab, self._ps, self.S0, self.Gp, self.LU, self.gyro_accel)
        bad = self._run(n_samples, self.spd, self.n_steps, self.t_origin, m, lf.kernel_args, out, self.dof_limit)
        self.n_steps += n_samples * self.spd
        if bad >= 0:
            t_bad = t_start + (bad + 1) * self.spd * self.dt
            _, w, _ = self.profile_at(t_bad)
            raise SimulationDiverged(
                f"integration diverged at t = {t_bad:.6f} s (sample {bad}, speed {w / (2 * math.pi):.4g} Hz): "
                f"{worst_dof(self.cfg, self.sys.free[self.perm], self.q, self.dof_limit)}; try a smaller step "
                f"(integration.steps_per_degree = steps per output sample)")
        return out


def run_profile(cfg: RotorConfig, profile, output_rate_hz: float = DEFAULT_OUTPUT_RATE_HZ, *,
                steps_per_sample: int | None = None, progress: bool = False, initial: str = "steady",
                gyro_accel: bool = False) -> Result:
    """Simulate the speed profile (a SpeedProfile or a spec string) after a warm-up at its initial speed.

    Samples at t_k = k / output_rate_hz for t_k in [0, duration]. ``steps_per_sample`` defaults to
    ``integration.steps_per_degree`` (dt = 1 / (output_rate_hz x steps_per_sample)).
    """
    prof = parse_profile(profile)
    fs = check_output_rate(output_rate_hz, prof.max_hz)
    sps = cfg.integration.steps_per_degree if steps_per_sample is None else steps_per_sample
    if isinstance(sps, bool) or not isinstance(sps, (int, np.integer)) or not 1 <= sps <= 10000:
        raise ConfigError(f"steps_per_sample = {sps!r} is invalid: allowed an integer in [1, 10000]")
    cfg = cfg.replace(speed_hz=prof.initial_hz)
    n_warm = int(round(cfg.integration.warmup_revolutions / prof.initial_hz * fs))
    n_out = int(math.floor(prof.duration_s * fs + 1e-9)) + 1
    dt = 1.0 / (fs * sps)
    integ = VariableSpeedIntegrator(cfg, prof.table(), dt, int(sps), -(n_warm + 1) / fs, initial=initial,
                                    gyro_accel=gyro_accel)
    block = max(1, int(round(fs / 4)))
    bar = None
    if progress and (n_warm + n_out) * sps > 2_000_000:
        from tqdm import tqdm
        bar = tqdm(total=n_warm + n_out, unit="sample", unit_scale=True, desc="simulate", mininterval=0.5)
    advance_blocks(integ, n_warm, block, bar, keep=False)
    out = advance_blocks(integ, n_out, block, bar)
    if bar:
        bar.close()
    t = np.arange(n_out) / fs
    th, w, _ = profile_eval_py(integ.tab, t)
    return Result.from_samples(out, t, np.degrees(th), speed_hz=w / (2 * math.pi), sample_rate_hz=fs, config=cfg,
                               start_time_s=(n_warm + 1) / fs, profile=prof)
