"""Time integrators: full-order Newmark-beta and the reduced modal model.

Both advance the same equation (see assembly.py) in steps of ``dt`` and emit
one sample every ``steps_per_degree`` steps. Everything nonlinear enters as a
*local force* on a handful of DOFs (``_kernels.local_forces``: unbalance, rub,
crack), evaluated explicitly at a predictor (``_kernels.step``), so the effective matrix is
constant: the full model factors S = a0 M + a1 (C + w Gt) + K once (profile LU,
no pivoting; S is dominated by a0 M), and the reduced model diagonalises the
first-order system once.

Newmark constants (standard form, e.g. Bathe, *Finite Element Procedures*, 9.2.4):
a0 = 1/(beta dt^2), a1 = gamma/(beta dt), a2 = 1/(beta dt), a3 = 1/(2 beta) - 1,
a4 = gamma/beta - 1, a5 = dt/2 (gamma/beta - 2).
"""
from __future__ import annotations

import math

import numpy as np

from . import _kernels as kr
from ._crack_force import copy_crack, crack_state, no_crack
from ._dense_kernels import Dense, run_dense
from ._lanes import BLOCK_LANES
from ._records import new_record, record_array
from ._reduced_kernels import Reduced, run_reduced
from .assembly import TX, RotorSystem, V, W, assemble
from .config import RotorConfig
from .divergence import ROTATION_LIMIT_RAD, displacement_limit, dof_limits, limit_text, worst_dof
from .harmonic_loads import harmonic_loads, steady_response
from .modal_blocks import coordinate_blocks, dof_blocks, state_modes
from .rub import rub_params

__all__ = ["SimulationDiverged", "LocalForces", "FullIntegrator", "ReducedIntegrator", "make_integrator",
           "band_factors", "newmark_constants", "OUT_CHANNELS"]

OUT_CHANNELS = ("lateral_y_m", "lateral_z_m", "torsional_rad", "contact", "penetration_m",
                "normal_force_n", "crack_open_fraction")


class SimulationDiverged(RuntimeError):
    """The integration produced non-finite values or left the physical range."""


class LocalForces:
    """The local coordinates and the state of the forces acting on them (unbalance, rub, crack).

    Local coordinates y = Lambda q: [disc v, disc w], with a crack the six
    deformations delta = T^T q_e of the cracked element (node 1 minus node 2 with
    the l theta arms, model-formulas §1.5), one per harmonic load (bow, misalignment;
    ``harmonic_loads``: its pattern p as the row, from index ``h0``), and last the disc thx. The forces conjugate to y act on the
    free DOFs as Lambda^T f. ``lrp, lci, lval`` hold Lambda in CSR form.
    """

    def __init__(self, sys_: RotorSystem):
        cfg = sys_.cfg
        d = cfg.disc.node
        rows = [[(sys_.index(d, V), 1.0)], [(sys_.index(d, W), 1.0)]]
        self.crack_on = bool(cfg.crack.enabled)
        if self.crack_on:
            L = sys_.element_length
            e = sys_.element_dofs(cfg.crack_element)
            for i in range(6):
                terms = [(e[i], 1.0), (e[6 + i], -1.0)]
                if i == 1:
                    terms.append((e[11], L))       # delta_v = v1 - v2 + l thz2
                if i == 2:
                    terms.append((e[10], -L))      # delta_w = w1 - w2 - l thy2
                rows.append([(int(j), c) for j, c in terms if j >= 0])
        self.h0 = len(rows)                         # the harmonic loads' coordinates (bow, misalignment)
        self.loads = harmonic_loads(sys_)
        rows += [ld.terms for ld in self.loads]
        rows.append([(sys_.index(d, TX), 1.0)])     # disc thx last: read by no force, only output
        self.n = len(rows)
        self.lrp = np.cumsum([0] + [len(r) for r in rows]).astype(np.int64)
        self.lci = np.array([j for r in rows for j, _ in r], dtype=np.int64)
        self.lval = np.array([c for r in rows for _, c in r], dtype=np.float64)
        self.Lambda = np.zeros((self.n, sys_.n))
        for i, r in enumerate(rows):
            for j, c in r:
                self.Lambda[i, j] += c
        w = 2 * math.pi * cfg.speed_hz
        ph = math.radians(cfg.unbalance.phase_deg)
        me = cfg.disc.mass_kg * cfg.unbalance.eccentricity_m
        self.unbalance = new_record(kr.UNBALANCE, me=me, force=me * w * w, omega=w, cos_phase=math.cos(ph),
                                    sin_phase=math.sin(ph))
        self.rub = rub_params(cfg)
        self.tables = None
        self.crack = no_crack()
        if self.crack_on:
            from .crack import CrackTables
            self.tables = CrackTables.from_config(cfg)
            self.crack = crack_state(self.tables, math.radians(cfg.crack.orientation_deg))
        self.mask = self.crack.mask
        self.ql = np.zeros(self.n)
        self.vl = np.zeros(self.n)
        self.fl = np.zeros(self.n)
        self.diag = new_record(kr.DIAG)
        # the harmonic loads' rows [coordinate, order, a, b]; none: 1-D, a no-op (_kernels.harmonic_into)
        self.harm = np.array([[self.h0 + i, ld.order, ld.a, ld.b] for i, ld in enumerate(self.loads)],
                             dtype=np.float64) if self.loads else np.zeros(0)
        self.kernel_args = kr.Forces(record_array(self.unbalance), record_array(self.rub), self.crack_on, self.crack,
                                     self.ql, self.vl, self.fl, record_array(self.diag), np.zeros(5), self.harm)

    def copy_crack_state(self, other: "LocalForces") -> None:
        """Carry the crack's open cells and stiffness over from another instance (run-time rebuilds)."""
        if self.crack_on and other.crack_on and other.mask.shape == self.mask.shape:
            copy_crack(self.crack, other.crack)

    def set_speed(self, w: float, m_e: float, phase_rad: float) -> None:
        ub = self.unbalance
        ub.me, ub.force, ub.omega = m_e, m_e * w * w, w
        ub.cos_phase, ub.sin_phase = math.cos(phase_rad), math.sin(phase_rad)

    @property
    def n_state(self) -> tuple[int, int, int]:
        """(first, end) of the local coordinates and the number of disc velocities the active forces read."""
        rub = bool(self.rub.enabled)
        if self.crack_on:
            return (0 if rub else 2), self.h0, (2 if rub else 0)
        return (0, 2, 2) if rub else (0, 0, 0)

    def evaluate(self, t: float, ql: np.ndarray, vl: np.ndarray) -> np.ndarray:
        """Local forces for given local coordinates and velocities at time t of the constant speed (start-up, tests)."""
        self.ql[:] = ql
        self.vl[:] = vl
        w = self.unbalance.omega
        kr.local_forces(math.cos(w * t), math.sin(w * t), self.kernel_args)
        return self.fl.copy()


def newmark_constants(gamma: float, beta: float, dt: float) -> np.record:
    """The kernels' NEWMARK record: a0 = 1/(beta dt^2), a1 = gamma/(beta dt), a2 = 1/(beta dt),
    a3 = 1/(2 beta) - 1, a4 = gamma/beta - 1, a5 = dt/2 (gamma/beta - 2), gamma."""
    g, b = gamma, beta
    return new_record(kr.NEWMARK, a0=1 / (b * dt * dt), a1=g / (b * dt), a2=1 / (b * dt), a3=1 / (2 * b) - 1,
                      a4=g / b - 1, a5=dt / 2 * (g / b - 2), gamma=g)


def band_factors(S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LU factors of a banded matrix (half-bandwidth <= kr.BAND, no pivoting) in the layout of
    ``kr.band_solve``: Lc[i, k] = L[i+1+k, i], Uc[i, k] = U[i-1-k, i], dinv = 1/diag(U)."""
    n = S.shape[0]
    p = kr.BAND
    LU = np.array(S, dtype=float, copy=True)
    kr.band_lu(LU)
    Lc = np.zeros((n, p))
    Uc = np.zeros((n, p))
    for k in range(p):
        i = np.arange(n - 1 - k)
        Lc[i, k] = LU[i + 1 + k, i]
        i = np.arange(1 + k, n)
        Uc[i, k] = LU[i - 1 - k, i]
    return Lc, Uc, 1.0 / np.diag(LU).copy()


def _steady_unbalance(sys_: RotorSystem, lf: LocalForces, w: float) -> np.ndarray:
    """Complex amplitude X of the linear steady response to the unbalance, q = Re(X e^{i w t})."""
    n = sys_.n
    F = np.zeros(n, dtype=complex)
    ub = lf.unbalance
    ph = math.atan2(ub.sin_phase, ub.cos_phase)
    F += lf.Lambda[0] * ub.force * np.exp(1j * ph)
    F += lf.Lambda[1] * ub.force * np.exp(1j * ph) * (-1j)     # sin(wt + ph) = Re(-i e^{i(wt + ph)})
    Z = sys_.K - w * w * sys_.M + 1j * w * sys_.damping_matrix(w)
    return np.linalg.solve(Z, F)


class _Base:
    def __init__(self, cfg: RotorConfig, initial: str = "steady"):
        if initial not in ("steady", "static"):
            raise ValueError(f"initial = {initial!r} is invalid: allowed 'steady' or 'static'")
        self.cfg = cfg
        self.sys = assemble(cfg)
        self.lf = LocalForces(self.sys)
        self.w = 2 * math.pi * cfg.speed_hz
        self.dt = cfg.dt_s
        self.spd = cfg.integration.steps_per_degree
        self.t = 0.0
        self.q_static = np.linalg.solve(self.sys.K, self.sys.F_gravity)
        trans = (self.sys.free % 6) < TX
        self.limit = displacement_limit(cfg, float(np.max(np.abs(self.q_static[trans]), initial=0.0)))
        X = _steady_unbalance(self.sys, self.lf, self.w) if initial == "steady" else np.zeros(self.sys.n, complex)
        self.q0 = self.q_static + X.real
        self.v0 = (1j * self.w * X).real
        if initial == "steady" and self.lf.loads:
            dq, dv = steady_response(self.sys, self.lf.loads, self.w)
            self.q0 += dq
            self.v0 += dv

    def _check(self, bad: int, out: np.ndarray, t_start: float, what: str | None = None):
        if bad >= 0:
            t_bad = t_start + (bad + 1) * self.spd * self.dt
            if what is None:
                y, z, tx = out[bad, 0], out[bad, 1], out[bad, 2]
                what = (f"disc y = {y:.4g} m, z = {z:.4g} m (limit {self.limit:g} m = {limit_text(self.cfg)}), "
                        f"disc twist = {tx:.4g} rad (limit {ROTATION_LIMIT_RAD:g} rad)")
            raise SimulationDiverged(f"integration diverged at t = {t_bad:.6f} s (sample {bad}): {what}; "
                                     f"{self.likely_cause()}")

    def static_disc_offset(self) -> tuple[float, float]:
        """Static sag of the disc under gravity (y, z in m, from the bearing centre line)."""
        return float(self.lf.Lambda[0] @ self.q_static), float(self.lf.Lambda[1] @ self.q_static)

    def likely_cause(self) -> str:
        """The likely cause of a divergence, in words (static sag beyond the clearance, else the step)."""
        cfg = self.cfg
        if cfg.rub.enabled:
            ys, zs = self.static_disc_offset()
            r = math.hypot(ys - cfg.rub.offset_y_m, zs - cfg.rub.offset_z_m)
            if r > cfg.rub.clearance_m:
                return (f"likely cause: the static sag of the disc under gravity puts it {r:.4g} m from the stator "
                        f"centre, beyond the clearance rub.clearance_m = {cfg.rub.clearance_m:g} m, so the disc "
                        f"rests pressed into the stator (stiffness rub.stator_stiffness_n_m = "
                        f"{cfg.rub.stator_stiffness_n_m:g} N/m); raise rub.clearance_m or move the stator "
                        f"(rub.offset_y_m = {cfg.rub.offset_y_m:g} m; the static sag is y = {ys:.4g} m)")
            return (f"the static sag ({r:.4g} m from the stator centre) is within the clearance "
                    f"({cfg.rub.clearance_m:g} m); likely cause: the explicit contact force with "
                    f"rub.stator_stiffness_n_m = {cfg.rub.stator_stiffness_n_m:g} N/m is too stiff for the step "
                    f"dt = {self.dt:.4g} s: raise integration.steps_per_degree "
                    f"(now {cfg.integration.steps_per_degree})")
        return (f"likely cause: the step dt = {self.dt:.4g} s is too large for the explicit local forces: raise "
                f"integration.steps_per_degree (now {cfg.integration.steps_per_degree})")


class FullIntegrator(_Base):
    """All FE DOFs, Newmark-beta with constant effective matrix (docs/model-formulas.md §2.3, option 2):
    the ``_kernels.Banded`` record, or ``_dense_kernels.Dense`` if S is dense (modal damping) or ``dense=True``."""

    def __init__(self, cfg: RotorConfig, initial: str = "steady", dense: bool = False):
        self._force_dense = bool(dense)
        super().__init__(cfg, initial)
        s = self.sys
        n = s.n
        # Work in a permuted order: lateral DOFs (v, w, thy, thz) node by node, then torsion,
        # then axial. The blocks only couple through the local forces, so the profile of the
        # effective matrix is 7 wide instead of 11.
        comp = s.free % 6
        node = s.free // 6
        block = np.where(comp == TX, 1, np.where(comp == 0, 2, 0))
        self.perm = np.lexsort((comp, node, block))
        inv = np.empty(n, dtype=np.int64)
        inv[self.perm] = np.arange(n)
        self.lci = inv[self.lf.lci]
        self.Lp = self.lf.Lambda[:, self.perm]
        ix = np.ix_(self.perm, self.perm)
        self.Mp, self.Kp, self.Fp = s.M[ix], s.K[ix], s.F_gravity[self.perm]
        self.Dp = s.damping_matrix(self.w)[ix]
        self.q = self.q0[self.perm].copy()
        self.v = self.v0[self.perm].copy()
        self.dof_limit = dof_limits(s.free, self.limit)[self.perm]
        self._build()
        # consistent initial acceleration: M a = F - D v - K q
        f = self.Lp.T @ self.lf.evaluate(0.0, self.Lp @ self.q, self.Lp @ self.v)
        self.a = np.linalg.solve(self.Mp, self.Fp + f - self.Dp @ self.v - self.Kp @ self.q)

    def _build(self):
        ig = self.cfg.integration
        g, b, dt = ig.gamma, ig.beta, self.dt
        self.coef = newmark_constants(g, b, dt)
        S = self.coef.a0 * self.Mp + self.coef.a1 * self.Dp + self.Kp
        n = S.shape[0]
        bw = max(abs(i - j) for i, j in zip(*np.nonzero(S)))
        self.dense = self._force_dense or bw > kr.BAND or n <= kr.BAND   # modal damping: dense C
        self._coef = record_array(self.coef)
        self._run = kr.Compiled(run_dense if self.dense else kr.run_banded)
        if self.dense:
            self.Sinv = np.ascontiguousarray(np.linalg.inv(S))
            self.y1, self.y2, self.rhs, self.sol = (np.zeros(n) for _ in range(4))
            return
        self.Lc, self.Uc, self.dinv = band_factors(S)
        p = kr.BAND

        def dia(A):
            out = np.zeros((2 * p + 1, n))
            for d in range(2 * p + 1):
                for i in range(n):
                    j = i + d - p
                    if 0 <= j < n:
                        out[d, i] = A[i, j]
            return out
        self.Md, self.Dd = dia(self.Mp), dia(self.Dp)
        self.y1 = np.zeros(n + 2 * p)
        self.y2 = np.zeros(n + 2 * p)
        self.rhs = np.zeros(n)

    def advance(self, n_samples: int) -> np.ndarray:
        """Integrate n_samples x steps_per_degree steps; returns (n_samples, 7) per OUT_CHANNELS."""
        out = np.zeros((n_samples, len(OUT_CHANNELS)))
        lf = self.lf
        t_start = self.t
        if self.dense:
            m = Dense(self.dt, self._coef, self.q, self.v, self.a, lf.lrp, self.lci, lf.lval, self.Sinv, self.Mp,
                      self.Dp, self.Fp, self.y1, self.y2, self.rhs, self.sol)
        else:
            m = kr.Banded(self.dt, self._coef, self.q, self.v, self.a, lf.lrp, self.lci, lf.lval, self.Lc, self.Uc,
                          self.dinv, self.Md, self.Dd, self.Fp, self.y1, self.y2, self.rhs)
        bad = self._run(n_samples, self.spd, self.t, m, lf.kernel_args, out, self.dof_limit)
        self.t = t_start + n_samples * self.spd * self.dt
        self._check(bad, out, t_start, self._worst_dof() if bad >= 0 else None)
        return out

    def _worst_dof(self) -> str:
        return worst_dof(self.cfg, self.sys.free[self.perm], self.q, self.dof_limit)

    def state(self):
        """Physical state (q, v) on the free DOFs (assembly order)."""
        q = np.empty_like(self.q)
        v = np.empty_like(self.v)
        q[self.perm] = self.q
        v[self.perm] = self.v
        return q, v


class ReducedIntegrator(_Base):
    """Kept complex modes plus static correction at the local DOFs (trapezoidal = Newmark 1/2, 1/4)."""

    def __init__(self, cfg: RotorConfig, initial: str = "steady", n_modes: int | None = None):
        ig = cfg.integration
        if abs(ig.gamma - 0.5) > 1e-15 or abs(ig.beta - 0.25) > 1e-15:
            raise ValueError(f"integration.gamma, beta = {ig.gamma}, {ig.beta}: the reduced model needs "
                             "the average-acceleration rule gamma = 0.5, beta = 0.25; use model 'full'")
        super().__init__(cfg, initial)
        self.n_modes = ig.n_modes if n_modes is None else n_modes
        self.out_limit = np.array([self.limit, self.limit, ROTATION_LIMIT_RAD])   # disc y, z (m), twist (rad)
        self._run = kr.Compiled(run_reduced)
        self._build()
        x = np.concatenate([self.q0 - self.q_static, self.v0])
        self._set_state(x)

    def _build(self):
        s, n, lf = self.sys, self.sys.n, self.lf
        D = s.damping_matrix(self.w)
        Minv = np.linalg.inv(s.M)
        # modes per decoupled block (lateral, torsional, axial): see modal_blocks
        lam, X, Xinv, mode_block, dof_blk = state_modes(s.M, s.K, D, dof_blocks(s.free))
        # one of each conjugate pair (Im > 0) plus real modes, lowest |lambda| first
        keep = [k for k in np.argsort(np.abs(lam), kind="stable") if lam[k].imag > 0 or lam[k].imag == 0]
        self.all_modes = len(keep)
        keep = keep[: min(self.n_modes, len(keep))]
        keep.sort(key=lambda k: (mode_block[k], abs(lam[k])))      # the kernel's mode ranges per block
        self.keep = np.array(keep)
        self.lam = lam[self.keep]
        wgt = np.where(self.lam.imag > 0, 2.0, 1.0)
        Lam = lf.Lambda
        B = np.zeros((2 * n, lf.n))
        B[n:, :] = Minv @ Lam.T
        P = (Xinv @ B)[self.keep]                       # (nm, nl)
        Xq = (Lam @ X[:n][:, self.keep]).T              # (nm, nl) local coordinates
        Xv = (Lam[:2] @ X[n:][:, self.keep]).T          # (nm, 2) disc v, w velocities
        cblk = coordinate_blocks(Lam, dof_blk)
        mblk = mode_block[self.keep]
        self.mode_blocks = mblk                         # 0 lateral, 1 torsional, 2 axial (modal_blocks)
        other = (cblk[None, :] >= 0) & (mblk[:, None] != cblk[None, :])    # exactly zero by the blocks
        P[other] = 0.0
        Xq[other] = 0.0
        Xv[other[:, :2]] = 0.0
        dt = self.dt
        A = (1 + self.lam * dt / 2) / (1 - self.lam * dt / 2)
        Bm = (dt / 2) / (1 - self.lam * dt / 2)
        Kinv_loc = Lam @ np.linalg.solve(s.K, Lam.T)
        kept_static = np.einsum("m,mi,mj->ij", wgt, Xq, -P / self.lam[:, None]).real
        Rres = Kinv_loc - kept_static
        Rres[(cblk[:, None] >= 0) & (cblk[None, :] >= 0) & (cblk[:, None] != cblk[None, :])] = 0.0
        self.Rres = np.ascontiguousarray(Rres)
        self.X, self.Xinv, self.wgt = X, Xinv, wgt
        self.Ar, self.Ai = A.real.copy(), A.imag.copy()
        self.Br, self.Bi = Bm.real.copy(), Bm.imag.copy()
        c = np.ascontiguousarray
        self.PrT, self.PiT = c(P.real.T), c(P.imag.T)                     # (nl, nm)
        self.PjT = c(np.hstack([self.PrT, self.PiT]))                      # (nl, 2 nm): the kernel's form
        self.XrT, self.XiT = c((wgt[:, None] * Xq).real.T), c((wgt[:, None] * Xq).imag.T)
        self.VrT, self.ViT = c((wgt[:, None] * Xv).real.T), c((wgt[:, None] * Xv).imag.T)
        nm = len(self.keep)
        w = 4 * BLOCK_LANES                                                 # rows of P per block (the kernel's)
        nb = -(-2 * nm // w)
        pg = np.zeros((nb, lf.n, w))
        for k in range(nb):
            cols = self.PjT[:, w * k:w * (k + 1)]
            pg[k, :, :cols.shape[1]] = cols
        self.Pg = pg.ravel()
        self.mw = np.zeros((2, nm))                                         # pr, pi
        self.hh = np.zeros(w * nb)                                          # h = P f: [hr | hi | padding]
        self.qs = Lam @ self.q_static
        self.groups = _prediction_groups(cblk, mblk, *lf.n_state, self.qs, self.Rres, wgt[:, None] * Xq,
                                         wgt[:, None] * Xv)
        self.fprev = np.zeros((2, lf.n))

    def _set_state(self, x: np.ndarray):
        """Project a physical state (dynamic part, static offset removed) onto the kept modes."""
        z = (self.Xinv @ x)[self.keep]
        self.zr, self.zi = z.real.copy(), z.imag.copy()
        lf = self.lf
        n = self.sys.n
        ql = lf.Lambda @ (self.q_static + x[:n])
        f = lf.evaluate(self.t, ql, lf.Lambda @ x[n:])
        self.fprev = np.vstack([f, f])
        g = f @ self.PrT + 1j * (f @ self.PiT)
        self.gr, self.gi = g.real.copy(), g.imag.copy()

    def physical_state(self) -> np.ndarray:
        """[q; v] dynamic part (static offset removed) rebuilt from the kept modes."""
        return (self.X[:, self.keep] @ (self.wgt * (self.zr + 1j * self.zi))).real

    def advance(self, n_samples: int) -> np.ndarray:
        out = np.zeros((n_samples, len(OUT_CHANNELS)))
        lf = self.lf
        t_start = self.t
        mw, hh, nm = self.mw, self.hh, len(self.keep)
        m = Reduced(self.dt, self.zr, self.zi, self.Ar, self.Ai, self.Br, self.Bi, self.Pg, self.XrT, self.XiT,
                    self.qs, self.Rres, *self.groups, self.fprev, self.gr, self.gi, mw[0], mw[1], hh, hh[:nm],
                    hh[nm:2 * nm])
        bad = self._run(n_samples, self.spd, self.t, m, lf.kernel_args, out, self.out_limit)
        self.t = t_start + n_samples * self.spd * self.dt
        self._check(bad, out, t_start)
        return out


def _prediction_groups(cblk, mblk, q_lo, nq, nv, qs, Rres, Xq, Xv):
    """What the reduced kernel predicts each step, grouped by block (see _reduced_kernels).

    ``cblk``: block of each local coordinate (-1: several), ``mblk``: block of each kept mode
    (sorted by block); ``Xq`` (nm, nl), ``Xv`` (nm, 2): the weighted local and velocity rows of
    the modes. Groups of up to four of the coordinates q_lo..nq-1 of one block with that block's
    mode range, their coefficients lane by lane (unused lanes zero); then the nv disc velocities.
    Returns the kernel's arguments gmeta, gc, gq, grr, gx, gy, vsched, vx, vy, zero4.
    """
    nm, nl = len(mblk), len(cblk)

    def modes_of(b):
        if b < 0:
            return 0, nm
        idx = np.nonzero(mblk == b)[0]
        return (int(idx[0]), int(idx[-1]) + 1) if len(idx) else (0, 0)

    groups = []
    coords = list(range(q_lo, nq))
    for b in dict.fromkeys(int(cblk[i]) for i in coords):
        mine = [i for i in coords if cblk[i] == b]
        groups += [(mine[k:k + 4], modes_of(b)) for k in range(0, len(mine), 4)]
    # partial groups of different blocks share one vector: the union of their mode ranges
    # (X is exactly zero outside a coordinate's block, so the extra terms add exact zeros)
    full = [g for g in groups if len(g[0]) == 4]
    part: list = []
    for cs, (lo, hi) in (g for g in groups if len(g[0]) < 4):
        if part and len(part[-1][0]) + len(cs) <= 4:
            pcs, (plo, phi) = part[-1]
            part[-1] = (pcs + cs, (min(plo, lo), max(phi, hi)))
        else:
            part.append((cs, (lo, hi)))
    groups = full + part
    ng = len(groups)
    meta = np.zeros((ng, 4), dtype=np.uint64)
    gc = np.zeros((ng, 4), dtype=np.uint64)
    gq = np.zeros((ng, 4))
    grr = np.zeros((ng, nl, 4))
    gx = np.zeros((ng, nm, 4))
    gy = np.zeros((ng, nm, 4))
    for g, (cs, (lo, hi)) in enumerate(groups):
        n = len(cs)
        meta[g, :3] = (n, lo, hi)
        gc[g, :n] = cs
        gq[g, :n] = qs[cs]
        grr[g, :, :n] = Rres[cs].T
        gx[g, :, :n] = Xq[:, cs].real
        gy[g, :, :n] = Xq[:, cs].imag
    vb = {int(cblk[i]) for i in range(nv)}
    lo, hi = modes_of(vb.pop() if len(vb) == 1 else -1) if nv else (0, 0)
    vx = np.zeros((nm, 4))
    vy = np.zeros((nm, 4))
    vx[:, :nv] = Xv[:, :nv].real
    vy[:, :nv] = Xv[:, :nv].imag
    return (meta, gc, gq.ravel(), grr.ravel(), gx.ravel(), gy.ravel(), np.array([nv, lo, hi], dtype=np.uint64),
            vx.ravel(), vy.ravel(), np.zeros(4))


def make_integrator(cfg: RotorConfig, model: str | None = None, initial: str = "steady"):
    """The integrator for ``model`` ("full" or "reduced"; default: cfg.integration.model)."""
    model = cfg.integration.model if model is None else model
    if model == "full":
        return FullIntegrator(cfg, initial)
    if model == "reduced":
        return ReducedIntegrator(cfg, initial)
    raise ValueError(f"model = {model!r} is invalid: allowed 'full' or 'reduced'")
