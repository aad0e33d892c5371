"""Numba kernels of the variable-speed integration (full order; hot loops, allocation-free).

The ``VarSpeed`` integrator record, its correct phase and its loop :func:`varspeed_run`; the step
(predictor, local forces, correction) is ``_kernels.step`` as at constant speed.
Conventions as in ``_kernels``: float64 arrays, int64 index arrays, named records, ``cache=True``,
fastmath off. The local forces (unbalance, rub, crack) come from the shared plug-in
point :func:`rotor_sim_node.model._kernels.local_forces`, so a change there acts on every path.

Equation on the free DOFs, with the shaft angle theta(t), speed w(t) = theta' and
angular acceleration w' prescribed by the speed profile (see ``varspeed.py``)::

    M q'' + (C + w Gt) q' + K q = F_g + F_u(theta, w, w') + F_loc(q, q', theta, w) - w' (M r) [- w' Gt q]

* ``F_u``: the unbalance m e (w^2 cos phi + w' sin phi, w^2 sin phi - w' cos phi), phi = theta + phase
  (the eccentric mass's acceleration, radial and tangential);
* ``- w' (M r)``: the inertia of the rigid-body rotation theta(t), r = 1 on every theta_x DOF (the
  torsional coordinates are twists relative to the drive, which imposes theta(t));
* ``- w' Gt q``: the gyroscopic term of the angular acceleration for a drive torque about the fixed
  x axis (option ``gyro_accel``; off by default, see docs/runup.md).

Newmark-beta (Bathe's a0..a5) with a fixed step dt. The effective matrix
S = a0 M + a1 (C + w_ref Gt) + K is re-factored (band LU) at the start of every output
sample with w_ref = w at the middle of that sample, and the small rest (w - w_ref) Gt q'
is carried explicitly at the Taylor predictor, like the local forces.
"""
from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from ._kernels import (
    BAND,
    add_local_forces,
    band_lu,
    band_solve,
    newmark_update,
    predict_full,
    record_full,
    step,
    tangential_unbalance,
    unbalance_force,
)
from ._records import record_dtype

__all__ = ["PROFILE", "VarSpeed", "varspeed_run", "profile_eval", "refactor", "unbalance_at", "CORNER_S"]

#: the speed profile's state: the current table row ``seg``, the speed ``wref`` (rad/s) of the
#: present factors (NaN: none yet), the shaft angle ``theta`` (rad), speed ``omega`` (rad/s) and
#: angular acceleration ``accel`` (rad/s^2) at the last profile_eval
PROFILE = record_dtype(seg="i8", wref="f8", theta="f8", omega="f8", accel="f8")

#: The variable-speed integrator (varspeed.VariableSpeedIntegrator). Fields as ``_kernels.Banded``
#: (``Dd`` = C + w_ref Gt, rebuilt with the factors) plus ``Cd``, ``Gd`` (C, Gt by diagonals), the
#: rigid rotation's inertia ``mr`` = M r, scratch ``y3``; the profile ``tab`` and its state ``ps``
#: (PROFILE; ``coef`` and ``ps`` 1-element arrays); for the re-factoring S0 = a0 M + a1 C + K, the dense ``G`` = Gt and the work array
#: ``LU``; ``gyro_accel`` (include w' Gt q).
VarSpeed = namedtuple("VarSpeed", "dt coef q v a lrp lci lval Lc Uc dinv Md Cd Gd Dd Fg mr y1 y2 y3 rhs tab ps "
                                  "S0 G LU gyro_accel")


CORNER_S = 1e-9          # a step ending this close to a profile corner sees the mean of both accelerations


@njit(cache=True, inline="always", error_model="numpy")
def _segment_state(tab, j, tau, ps):
    """Closed forms of row j at tau = t - t_j (row 0 before its start: the first speed held)."""
    th0 = tab[j, 1]
    w0 = tab[j, 2]
    p = tab[j, 3]
    if j == 0 and tau < 0.0:
        ps.theta = th0 + w0 * tau
        ps.omega = w0
        ps.accel = 0.0
    elif tab[j, 4] == 0.0:
        ps.theta = th0 + w0 * tau + 0.5 * p * tau * tau
        ps.omega = w0 + p * tau
        ps.accel = p
    else:
        e = math.exp(-tau / p)
        ps.theta = th0 - w0 * p * math.expm1(-tau / p)
        ps.omega = w0 * e
        ps.accel = -w0 * e / p


@njit(cache=True, inline="always", error_model="numpy")
def profile_eval(tab, t, ps):
    """Shaft angle, speed and angular acceleration at time t; writes ps.theta, ps.omega, ps.accel.

    tab rows [t_j, theta_j, w_j, p_j, kind_j] (speed_profile.SpeedProfile.table): kind 0 linear
    (p = acceleration, rad/s^2), kind 1 exponential coast-down (p = time constant, s); before row 0 the
    first speed holds, the last row holds its speed. ps.seg keeps the current row (times increase).
    At a corner (|t - t_j| < CORNER_S) the acceleration is the mean of its two sides: the trapezoidal
    rule of Newmark then integrates the jump of w' (a step in the torsional load) to second order.
    """
    m = tab.shape[0]
    j = ps.seg
    while j + 1 < m and t >= tab[j + 1, 0] - CORNER_S:
        j += 1
    while j > 0 and t < tab[j, 0] - CORNER_S:
        j -= 1
    ps.seg = j
    tau = t - tab[j, 0]
    if abs(tau) < CORNER_S:
        if j == 0:
            _segment_state(tab, 0, -1.0, ps)            # left side: the held first speed
        else:
            _segment_state(tab, j - 1, tab[j, 0] - tab[j - 1, 0], ps)
        left = ps.accel
        _segment_state(tab, j, 0.0, ps)
        right = ps.accel
        _segment_state(tab, j, tau, ps)                 # angle and speed: continuous, exact at t
        ps.accel = 0.5 * (left + right)
    else:
        _segment_state(tab, j, tau, ps)


@njit(cache=True, error_model="numpy")
def unbalance_at(theta, w, acc, ub, fl):
    """The whole unbalance force at (theta, w, w') into fl[0:2] (radial + tangential, as the step has it);
    for tests. Sets ub's speed, force and acceleration."""
    c = math.cos(theta)
    s = math.sin(theta)
    ub.force = ub.me * w * w
    ub.omega = w
    ub.accel = acc
    unbalance_force(c, s, ub, fl)
    tangential_unbalance(c, s, ub, fl)


@njit(cache=True, error_model="numpy")
def refactor(S0, G, a1w, LU, Lc, Uc, dinv):
    """Band LU of S0 + a1w G (half-bandwidth BAND) into Lc, Uc, dinv (the layout of band_solve).

    LU is an n x n work array, zero outside the band; only the band is rewritten.
    """
    n = S0.shape[0]
    for i in range(n):
        for j in range(max(0, i - BAND), min(n, i + BAND + 1)):
            LU[i, j] = S0[i, j] + a1w * G[i, j]
    band_lu(LU)
    for i in range(n):
        dinv[i] = 1.0 / LU[i, i]
        for k in range(BAND):
            if i + 1 + k < n:
                Lc[i, k] = LU[i + 1 + k, i]
            if i - 1 - k >= 0:
                Uc[i, k] = LU[i - 1 - k, i]


@njit(cache=True, inline="always", error_model="numpy")
def correct_varspeed(m, lf):
    """rhs = F_g - w' M r + Lambda^T f_loc + M (a0 q + a2 v + a3 a) + D_ref (a1 q + a4 v + a5 a)
    - Gt [(w - w_ref) v* + g w' q*],  S q_{n+1} = rhs (see varspeed_run)."""
    co = m.coef[0]
    a0, a1, a2, a3, a4, a5 = co.a0, co.a1, co.a2, co.a3, co.a4, co.a5
    q, v, a, y1, y2, y3, rhs, Md, Dd, Gd, Fg, mr = m.q, m.v, m.a, m.y1, m.y2, m.y3, m.rhs, m.Md, m.Dd, m.Gd, m.Fg, m.mr
    ps = m.ps[0]
    dt = m.dt
    n = q.shape[0]
    nd = Md.shape[0]
    half = 0.5 * dt * dt
    acc = ps.accel
    dw = ps.omega - ps.wref
    ga = acc if m.gyro_accel else 0.0
    for i in range(n):
        y1[BAND + i] = a0 * q[i] + a2 * v[i] + a3 * a[i]
        y2[BAND + i] = a1 * q[i] + a4 * v[i] + a5 * a[i]
        rhs[i] = Fg[i] - acc * mr[i]
    if dw != 0.0 or ga != 0.0:
        for i in range(n):
            y3[BAND + i] = -dw * (v[i] + dt * a[i]) - ga * (q[i] + dt * v[i] + half * a[i])
        for d in range(nd):
            for i in range(n):
                rhs[i] += Md[d, i] * y1[i + d] + Dd[d, i] * y2[i + d] + Gd[d, i] * y3[i + d]
    else:
        for d in range(nd):
            for i in range(n):
                rhs[i] += Md[d, i] * y1[i + d] + Dd[d, i] * y2[i + d]
    add_local_forces(rhs, lf.fl, m.lrp, m.lci, m.lval)
    band_solve(m.Lc, m.Uc, m.dinv, rhs)
    newmark_update(rhs, co, dt, q, v, a)


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def varspeed_run(n_samples, sps, n0, t_origin, m, lf, out, limit):
    """Full-order Newmark-beta at variable speed over n_samples x sps steps of m.dt.

    The state (q, v, a) is at time t_origin + n0 dt; step n ends at t_origin + n dt (no time
    accumulated by addition). Per step, with theta, w, w' from profile_eval at the step's end (the
    drive's state in lf.ub: m e w^2, w, w'), _kernels.step with the correct phase

      rhs = F_g - w' M r + Lambda^T f_loc + M (a0 q + a2 v + a3 a) + D_ref (a1 q + a4 v + a5 a)
            - Gt [(w - w_ref) v* + g w' q*],   S q_{n+1} = rhs,   D_ref = C + w_ref Gt

    (v* = v + dt a, q* = q + dt v + dt^2/2 a the predictors, g = 1 with gyro_accel; the Gt term only
    while it is not zero, i.e. while the speed changes). M, C, Gt by diagonals (Md[k, i] = M[i, i + k -
    BAND]); Dd is D_ref so stored, rebuilt with the factors at the start of every sample (w_ref = w at
    the sample's middle); y1, y2, y3 padded by BAND at both ends.
    out[k, :] = [disc y, disc z, disc thx, contact, penetration, F_N, open fraction]. Returns -1,
    else the sample index where the state left ``limit`` (per DOF, as ``_kernels.run``) or stopped being finite.
    """
    dt = m.dt
    ps = m.ps[0]
    ub = lf.ub[0]
    Cd, Gd, Dd = m.Cd, m.Gd, m.Dd
    a1 = m.coef[0].a1
    n = m.q.shape[0]
    nd = m.Md.shape[0]
    for k in range(n_samples):
        anycontact = False
        base = n0 + k * sps
        profile_eval(m.tab, t_origin + (base + 0.5 * sps) * dt, ps)
        wref = ps.omega
        if wref != ps.wref:
            refactor(m.S0, m.G, a1 * wref, m.LU, m.Lc, m.Uc, m.dinv)
            for d in range(nd):
                for i in range(n):
                    Dd[d, i] = Cd[d, i] + wref * Gd[d, i]
            ps.wref = wref
        for st in range(sps):
            profile_eval(m.tab, t_origin + (base + st + 1) * dt, ps)
            w = ps.omega
            ub.force = ub.me * w * w
            ub.omega = w
            ub.accel = ps.accel
            if step(predict_full, correct_varspeed, m, math.cos(ps.theta), math.sin(ps.theta), lf):
                anycontact = True
        if record_full(m, k, anycontact, lf, out, limit):
            return k
    return -1
