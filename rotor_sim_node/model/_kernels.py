"""Numba kernels of the time integration: the one time step, the constant-speed loop, the local forces.

Conventions: float64 arrays, int64 index arrays, parameters and scalar state in named records
(``_records``), no Python objects. Every kernel writes into preallocated arrays (allocation-free).
``cache=True`` so a second start does not recompile; fastmath off so results match the Python
twins bit for bit where the operation order is the same.

Every integrator advances by the same :func:`step`: **predict** the local coordinates at t_{n+1},
evaluate the **local forces** there (explicit pseudo-force), **correct** the state to t_{n+1}; at
constant speed every integrator runs the same loop :func:`constant_speed`. An integrator is a
namedtuple record of its arrays and constants plus its phase functions (predict, correct, the
output sample record): ``Banded`` (full order, band LU: this module), ``Dense`` (full order, dense
S^-1: ``_dense_kernels``), ``Reduced`` (kept complex modes: ``_reduced_kernels``) and ``VarSpeed``
(full order at variable speed: ``_varspeed_kernels``, whose loop :func:`~._varspeed_kernels.varspeed_run`
adds the speed profile). Each has one compiled entry point (``run_banded``, ``run_dense``,
``run_reduced``, ``varspeed_run``) that names its phases; numba inlines the loop, the step and the
phases into it before typing (``inline="always"``; a function passed on to an inlined function
is inlined too), so the step costs what the hand-written loop cost. (Choosing the phases by the
record's type instead, with numba overloads inlined after typing, compiled 7 times slower and, next
to functions inlined before typing, lost the write of the crack's dH: numba's tracker,
https://github.com/numba/numba/issues/7225 and /7802.)

The entry points are compiled without numba's reference counting (``_nrt=False``): they allocate
nothing (the compiler refuses an allocation there), and the counting would touch every array of
a record at each inlined call (an atomic increment and decrement each, several times the step's
work in the reduced model).

numba's cache (``cache=True``) of a compiled function follows only that function's own file: an
entry point keeps its old code when only a module it inlines from is edited (``rub``,
``_crack_force``, ``_lanes``, and this module for the entry points of the others). Clear
``rotor_sim_node/model/__pycache__/*.nbi``, ``*.nbc`` (or run with a fresh ``NUMBA_CACHE_DIR``)
after such an edit.

Local forces (:func:`local_forces`) are the plug-in point for everything that is not the linear
rotor: the unbalance, the harmonic loads of the bow and the misalignment (``harmonic_loads``), the rub
(``rub.rub_force``) and the breathing crack (``_crack_force``). They
act on a small set of *local coordinates* ``[disc v, disc w, crack element deformations 0..5, disc
thx]`` (``newmark.LocalForces``), so a fault acts on the reduced model exactly where it acts on the
full one, at constant and at variable speed. Their state travels as one :data:`Forces` tuple: a new
force adds a field there and a line in local_forces, not an argument to every kernel.
"""
from __future__ import annotations

import math
from collections import namedtuple

from numba import njit
from numba.extending import overload

from ._band_kernels import BAND, band_lu, band_solve  # noqa: F401  (the full-order steps use them)
from ._crack_force import crack_force
from ._records import record_dtype
from .rub import rub_force

__all__ = ["UNBALANCE", "DIAG", "NEWMARK", "Forces", "Banded", "Compiled", "step", "constant_speed", "run_banded",
           "local_forces", "predict_local", "predict_full", "correct_banded", "add_local_forces", "newmark_update",
           "record_sample", "record_full"]

#: the unbalance and the drive: m e (kg m), m e w^2 (N), the speed w (rad/s), the angular
#: acceleration w' (rad/s^2; 0 at constant speed), cos and sin of the unbalance phase
UNBALANCE = record_dtype(me="f8", force="f8", omega="f8", accel="f8", cos_phase="f8", sin_phase="f8")
#: what the local forces report: the rub's penetration (m) and normal force (N), the crack's open fraction
DIAG = record_dtype(penetration="f8", normal_force="f8", open_fraction="f8")
#: Newmark-beta constants of the step dt (standard form, Bathe 9.2.4: a0 .. a5, gamma)
NEWMARK = record_dtype(a0="f8", a1="f8", a2="f8", a3="f8", a4="f8", a5="f8", gamma="f8")

#: The local forces' state: ``ub`` (UNBALANCE), ``rub`` (rub.RUB), ``crack_on`` and ``crack``
#: (_crack_force.CrackState), the local coordinates ``ql``, velocities ``vl`` and forces ``fl``,
#: ``diag`` (DIAG), ``rub_out`` (5, scratch of rub_force). The records as 1-element arrays
#: (_records.record_array): ``lf.ub[0].omega``; the harmonic loads (bow, misalignment: harmonic_loads)
#: ``harm``, one row [coordinate, order k, a, b] each: fl[coordinate] = a cos(k theta) + b sin(k theta)
#: (2-D; none: a 1-D empty array, see harmonic_into).
Forces = namedtuple("Forces", "ub rub crack_on crack ql vl fl diag rub_out harm")


class Compiled:
    """An entry point called for one integrator: the first call goes through numba's dispatcher
    (compiling, or loading the cache), later calls straight to the compiled function of those
    argument types. The dispatcher resolves namedtuple arguments in Python at every call (about
    9 us for an integrator's, 7 % of a 72-sample call of the reduced model); an integrator's
    argument types never change (the same arrays, records and scalars each call)."""

    def __init__(self, kernel):
        self.kernel = kernel
        self.entry = None

    def __call__(self, *args):
        if self.entry is None:
            result = self.kernel(*args)
            try:
                self.entry = self.kernel.get_overload(tuple(self.kernel.typeof_pyval(a) for a in args))
            except KeyError:            # types the dispatcher converted: keep dispatching
                self.entry = self.kernel
            return result
        return self.entry(*args)


# ----------------------------------------------------------------------------- local forces
@njit(cache=True, inline="always", error_model="numpy")
def unbalance_force(c, s, ub, fl):
    """Zero fl, then add the unbalance m e w^2 (cos(wt + phase), sin(wt + phase)) on disc v, w."""
    for i in range(fl.shape[0]):
        fl[i] = 0.0
    fl[0] = ub.force * (c * ub.cos_phase - s * ub.sin_phase)
    fl[1] = ub.force * (s * ub.cos_phase + c * ub.sin_phase)


@njit(cache=True, inline="always", error_model="numpy")
def tangential_unbalance(c, s, ub, fl):
    """Add the tangential unbalance m e w' (sin phi, -cos phi) on disc v, w (phi = theta + phase;
    c, s = cos theta, sin theta): the eccentric mass's acceleration along its path at variable speed."""
    cph = c * ub.cos_phase - s * ub.sin_phase
    sph = s * ub.cos_phase + c * ub.sin_phase
    fl[0] += ub.me * ub.accel * sph
    fl[1] -= ub.me * ub.accel * cph


def harmonic_into(c, s, harm, fl):
    """Set the harmonic loads' forces: per row [j, k, a, b] of harm, fl[j] = a cos(k theta) + b sin(k theta)
    (cos, sin of k theta by the exact rotation recurrence from c, s = cos theta, sin theta).

    Chosen by harm's type when compiled: a 2-D array holds the loads; without any (the default) harm is
    a 1-D empty array and this is a no-op that the compiler removes, so the kernels without bow or
    misalignment are the code they were before the option existed (speed and bits)."""


@overload(harmonic_into, jit_options={"cache": True, "error_model": "numpy"})
def _harmonic_into(c, s, harm, fl):
    if harm.ndim == 1:
        def none(c, s, harm, fl):
            return None
        return none

    def impl(c, s, harm, fl):
        for i in range(harm.shape[0]):
            ck = c
            sk = s
            for _ in range(int(harm[i, 1]) - 1):
                ck, sk = ck * c - sk * s, sk * c + ck * s
            fl[int(harm[i, 0])] = harm[i, 2] * ck + harm[i, 3] * sk
    return impl


@njit(cache=True, inline="always", error_model="numpy")
def rub_into(ql, vl, omega, rub, out, fl, diag):
    """Add the rub force (rub.rub_force) on disc v, w, thx into fl; True in contact."""
    contact = rub_force(ql[0], ql[1], vl[0], vl[1], omega, rub, out)
    fl[0] += out[0]
    fl[1] += out[1]
    fl[fl.shape[0] - 1] += out[2]     # torque on disc thx, the last local coordinate
    diag.penetration = out[3]
    diag.normal_force = out[4]
    return contact


@njit(cache=True, inline="always", error_model="numpy")
def local_forces(c, s, lf):
    """Generalised forces lf.fl on the local coordinates at shaft angle theta (c = cos theta, s = sin theta).

    Local coordinates lf.ql: [disc v, disc w], with a crack the six deformations delta = T^T q_e of
    the cracked element (model-formulas §1.5), the harmonic loads' coordinates (bow, misalignment;
    their rows of Lambda are the load patterns) and last disc thx; lf.vl: their velocities (the
    first two are read). The unbalance (radial, then the tangential part while its accel != 0),
    the rub if enabled, the crack if lf.crack_on, the harmonic loads if any; physical nodal forces
    are Lambda^T fl.
    Writes lf.diag. Returns True when the rotor touches the stator.
    """
    fl = lf.fl
    ub = lf.ub[0]
    rub = lf.rub[0]
    diag = lf.diag[0]
    unbalance_force(c, s, ub, fl)
    contact = False
    if rub.enabled:
        contact = rub_into(lf.ql, lf.vl, ub.omega, rub, lf.rub_out, fl, diag)
    if lf.crack_on:
        diag.open_fraction = crack_force(c, s, lf.ql, fl, lf.crack)
    if ub.accel != 0.0:
        tangential_unbalance(c, s, ub, fl)
    harmonic_into(c, s, lf.harm, fl)
    return contact


# ----------------------------------------------------------------------------- the step and the loop
@njit(cache=True, inline="always", error_model="numpy")
def step(predict, correct, m, c, s, lf):
    """One time step of the integrator record m at shaft angle theta_{n+1} (c, s = cos, sin):
    ``predict(m, lf)`` writes lf.ql (and the velocities lf.vl the forces read) at t_{n+1} from m's
    state at t_n, :func:`local_forces` evaluates lf.fl there, ``correct(m, lf)`` advances m's state to
    t_{n+1} with them. Returns True when the rotor touched the stator.

    ``predict`` and ``correct`` are the integrator's njit(inline="always") functions, named at the
    kernel that calls the loop (module docstring): numba inlines them here before typing.
    """
    predict(m, lf)
    contact = local_forces(c, s, lf)
    correct(m, lf)
    return contact


@njit(cache=True, inline="always", error_model="numpy")
def constant_speed(predict, correct, record, n_samples, steps_per_sample, t0, m, lf, out, limit):
    """The constant-speed loop (w = lf.ub[0].omega): n_samples x steps_per_sample steps of m.dt from time t0.

    The shaft angle advances by an exact rotation per step from cos, sin of w t at each sample.
    ``record(m, k, contact, lf, out, limit)`` writes out[k, :] = [disc y, disc z, disc thx, contact,
    penetration, F_N, open fraction] and returns True when the state left ``limit`` or stopped being
    finite. Returns -1 when done, else the index of that sample.
    """
    dt = m.dt
    w = lf.ub[0].omega
    cdt = math.cos(w * dt)
    sdt = math.sin(w * dt)
    for k in range(n_samples):
        anycontact = False
        tk = t0 + k * steps_per_sample * dt
        c = math.cos(w * tk)
        s = math.sin(w * tk)
        for st in range(steps_per_sample):
            c, s = c * cdt - s * sdt, s * cdt + c * sdt     # shaft angle at t_{n+1}
            if step(predict, correct, m, c, s, lf):
                anycontact = True
        if record(m, k, anycontact, lf, out, limit):
            return k
    return -1


# ----------------------------------------------------------------------------- full-order Newmark
#: The full-order Newmark-beta integrator with the banded effective matrix (newmark.FullIntegrator).
#: ``dt``, ``coef`` (NEWMARK, a 1-element array); state ``q``, ``v``, ``a``; Lambda in CSR ``lrp``, ``lci``, ``lval``; the
#: band LU of S in ``Lc``, ``Uc``, ``dinv`` (band_solve); M and D = C + w Gt by diagonals ``Md``, ``Dd``
#: (Md[k, i] = M[i, i + k - BAND]); gravity ``Fg``; scratch ``y1``, ``y2`` (padded by BAND zeros at
#: both ends) and ``rhs``.
Banded = namedtuple("Banded", "dt coef q v a lrp lci lval Lc Uc dinv Md Dd Fg y1 y2 rhs")


@njit(cache=True, inline="always", error_model="numpy")
def predict_local(q, v, a, dt, lrp, lci, lval, ql, vl):
    """Local coordinates ql = Lambda q* and vl = Lambda v* at the second-order Taylor predictor
    q* = q + dt v + dt^2/2 a, v* = v + dt a (Lambda in CSR: lrp, lci, lval)."""
    half = 0.5 * dt * dt
    for i in range(ql.shape[0]):
        qa = 0.0
        va = 0.0
        for p in range(lrp[i], lrp[i + 1]):
            j = lci[p]
            qa += lval[p] * (q[j] + dt * v[j] + half * a[j])
            va += lval[p] * (v[j] + dt * a[j])
        ql[i] = qa
        vl[i] = va


@njit(cache=True, inline="always", error_model="numpy")
def add_local_forces(rhs, fl, lrp, lci, lval):
    """rhs += Lambda^T fl (Lambda in CSR: lrp, lci, lval)."""
    for i in range(fl.shape[0]):
        for p in range(lrp[i], lrp[i + 1]):
            rhs[lci[p]] += lval[p] * fl[i]


@njit(cache=True, inline="always", error_model="numpy")
def newmark_update(sol, coef, dt, q, v, a):
    """q, v, a at t_{n+1} from the solved displacement sol (standard form, coef: NEWMARK)."""
    a0, a2, a3, gam = coef.a0, coef.a2, coef.a3, coef.gamma
    g1 = 1.0 - gam
    for i in range(q.shape[0]):
        anew = a0 * (sol[i] - q[i]) - a2 * v[i] - a3 * a[i]
        v[i] += dt * (g1 * a[i] + gam * anew)
        a[i] = anew
        q[i] = sol[i]


@njit(cache=True, inline="always", error_model="numpy")
def record_sample(k, q, lrp, lci, anycontact, diag, out, limit):
    """out[k, :] (see run) from the full state; True when some |q[i]| is not below limit[i] (or NaN)."""
    nl = lrp.shape[0] - 1
    out[k, 0] = q[lci[0]]
    out[k, 1] = q[lci[1]]
    out[k, 2] = q[lci[lrp[nl - 1]]]
    out[k, 3] = 1.0 if anycontact else 0.0
    out[k, 4] = diag.penetration
    out[k, 5] = diag.normal_force
    out[k, 6] = diag.open_fraction
    bad = False
    for i in range(q.shape[0]):
        if not (abs(q[i]) < limit[i]):     # also catches NaN
            bad = True
    return bad


@njit(cache=True, inline="always", error_model="numpy")
def predict_full(m, lf):
    """The full-order predictor (predict_local) of a record with the fields of Banded."""
    predict_local(m.q, m.v, m.a, m.dt, m.lrp, m.lci, m.lval, lf.ql, lf.vl)


@njit(cache=True, inline="always", error_model="numpy")
def record_full(m, k, contact, lf, out, limit):
    """The full-order sample record (record_sample) of a record with the fields of Banded."""
    return record_sample(k, m.q, m.lrp, m.lci, contact, lf.diag[0], out, limit)


@njit(cache=True, inline="always", error_model="numpy")
def correct_banded(m, lf):
    """S q_{n+1} = F_{n+1} + M (a0 q + a2 v + a3 a) + D (a1 q + a4 v + a5 a), S = a0 M + a1 D + K
    factored once (band LU); the products by diagonals, a set of unit-stride multiply-adds."""
    co = m.coef[0]
    a0, a1, a2, a3, a4, a5 = co.a0, co.a1, co.a2, co.a3, co.a4, co.a5
    q, v, a, y1, y2, rhs, Md, Dd = m.q, m.v, m.a, m.y1, m.y2, m.rhs, m.Md, m.Dd
    n = q.shape[0]
    for i in range(n):
        y1[BAND + i] = a0 * q[i] + a2 * v[i] + a3 * a[i]
        y2[BAND + i] = a1 * q[i] + a4 * v[i] + a5 * a[i]
        rhs[i] = m.Fg[i]
    for d in range(Md.shape[0]):
        for i in range(n):
            rhs[i] += Md[d, i] * y1[i + d] + Dd[d, i] * y2[i + d]
    add_local_forces(rhs, lf.fl, m.lrp, m.lci, m.lval)
    band_solve(m.Lc, m.Uc, m.dinv, rhs)
    newmark_update(rhs, co, m.dt, q, v, a)


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def run_banded(n_samples, steps_per_sample, t0, m, lf, out, limit):
    """The Banded record m at constant speed (constant_speed); ``limit`` per DOF (see record_sample)."""
    return constant_speed(predict_full, correct_banded, record_full, n_samples, steps_per_sample, t0, m, lf, out,
                          limit)
