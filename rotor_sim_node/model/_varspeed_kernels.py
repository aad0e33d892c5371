"""Numba kernels of the variable-speed integration (full order; hot loops, allocation-free).

A separate code path from ``_kernels.full_run`` (which stays as it is for constant speed).
Conventions as in ``_kernels``: float64 arrays, int64 index arrays, ``cache=True``,
fastmath off. The local forces (unbalance, rub, crack) come from the shared plug-in
point :func:`rotor_sim_node.model._kernels.local_forces`, so a change there acts on both paths.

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

from numba import njit

from ._kernels import BAND, band_lu, band_solve, local_forces, predict_local, record_sample

# slots of the profile state ``ps``
PS_SEG, PS_WREF, PS_TH, PS_W, PS_A = 0, 1, 2, 3, 4
PS_LEN = 5


CORNER_S = 1e-9          # a step ending this close to a profile corner sees the mean of both accelerations


@njit(cache=True, inline="always", error_model="numpy")
def _segment_state(tab, j, tau, ps):
    """Closed forms of row j at tau = t - t_j (row 0 before its start: the first speed held)."""
    th0 = tab[j, 1]
    w0 = tab[j, 2]
    p = tab[j, 3]
    if j == 0 and tau < 0.0:
        ps[PS_TH] = th0 + w0 * tau
        ps[PS_W] = w0
        ps[PS_A] = 0.0
    elif tab[j, 4] == 0.0:
        ps[PS_TH] = th0 + w0 * tau + 0.5 * p * tau * tau
        ps[PS_W] = w0 + p * tau
        ps[PS_A] = p
    else:
        e = math.exp(-tau / p)
        ps[PS_TH] = th0 - w0 * p * math.expm1(-tau / p)
        ps[PS_W] = w0 * e
        ps[PS_A] = -w0 * e / p


@njit(cache=True, inline="always", error_model="numpy")
def profile_eval(tab, t, ps):
    """Shaft angle, speed and angular acceleration at time t; writes ps[PS_TH], ps[PS_W], ps[PS_A].

    tab rows [t_j, theta_j, w_j, p_j, kind_j] (speed_profile.SpeedProfile.table): kind 0 linear
    (p = acceleration, rad/s^2), kind 1 exponential coast-down (p = time constant, s); before row 0 the
    first speed holds, the last row holds its speed. ps[PS_SEG] keeps the current row (times increase).
    At a corner (|t - t_j| < CORNER_S) the acceleration is the mean of its two sides: the trapezoidal
    rule of Newmark then integrates the jump of w' (a step in the torsional load) to second order.
    """
    m = tab.shape[0]
    j = int(ps[PS_SEG])
    while j + 1 < m and t >= tab[j + 1, 0] - CORNER_S:
        j += 1
    while j > 0 and t < tab[j, 0] - CORNER_S:
        j -= 1
    ps[PS_SEG] = j
    tau = t - tab[j, 0]
    if abs(tau) < CORNER_S:
        if j == 0:
            _segment_state(tab, 0, -1.0, ps)            # left side: the held first speed
        else:
            _segment_state(tab, j - 1, tab[j, 0] - tab[j - 1, 0], ps)
        left = ps[PS_A]
        _segment_state(tab, j, 0.0, ps)
        right = ps[PS_A]
        _segment_state(tab, j, tau, ps)                 # angle and speed: continuous, exact at t
        ps[PS_A] = 0.5 * (left + right)
    else:
        _segment_state(tab, j, tau, ps)


@njit(cache=True, inline="always", error_model="numpy")
def tangential_unbalance(c, s, acc, ube, fl):
    """Add the tangential unbalance m e w' (sin phi, -cos phi) on disc v, w (phi = theta + phase).

    ube = [m e, cos(phase), sin(phase)]; c, s = cos theta, sin theta. local_forces has already
    added the radial part m e w^2 (cos phi, sin phi).
    """
    cph = c * ube[1] - s * ube[2]
    sph = s * ube[1] + c * ube[2]
    fl[0] += ube[0] * acc * sph
    fl[1] -= ube[0] * acc * cph


@njit(cache=True, error_model="numpy")
def unbalance_varspeed(theta, w, acc, ube, fl):
    """The whole unbalance force at (theta, w, w') into fl[0:2] (radial + tangential); for tests."""
    c = math.cos(theta)
    s = math.sin(theta)
    cph = c * ube[1] - s * ube[2]
    sph = s * ube[1] + c * ube[2]
    fl[0] = ube[0] * w * w * cph
    fl[1] = ube[0] * w * w * sph
    tangential_unbalance(c, s, acc, ube, fl)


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


@njit(cache=True, error_model="numpy")
def varspeed_full_run(n_samples, sps, n0, t_origin, dt, tab, ps, coef, q, v, a,
                      S0, Gfull, LU, Lc, Uc, dinv, Md, Cd, Gd, Dd, Fg, mr, lrp, lci, lval,
                      ube, ubp, rubp, ck_on, ck, mask, work, ql, vl, fl, diag,
                      y1, y2, y3, rhs, out, limit, gyro_accel):
    """Full-order Newmark-beta at variable speed over n_samples x sps steps of dt.

    The state (q, v, a) is at time t_origin + n0 dt; step n ends at t_origin + n dt (no time
    accumulated by addition). Per step, with theta, w, w' from profile_eval at the step's end:

      rhs = F_g - w' M r + Lambda^T f_loc + M (a0 q + a2 v + a3 a) + D_ref (a1 q + a4 v + a5 a)
            - Gt [(w - w_ref) v* + g w' q*],   S q_{n+1} = rhs,   D_ref = C + w_ref Gt

    (v* = v + dt a, q* = q + dt v + dt^2/2 a the predictors, g = 1 with gyro_accel; the Gt term only
    while it is not zero, i.e. while the speed changes). M, C, Gt by diagonals (Md[k, i] = M[i, i + k -
    BAND]); Dd is D_ref so stored, rebuilt with the factors; y1, y2, y3 padded by BAND at both ends.
    out[k, :] = [disc y, disc z, disc thx, contact, penetration, F_N, open fraction]. Returns -1,
    else the sample index where the state left ``limit`` (per DOF, as ``_kernels.full_run``) or stopped being finite.
    """
    a0, a1, a2, a3, a4, a5, gam = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6]
    g1 = 1.0 - gam
    n = q.shape[0]
    nl = ql.shape[0]
    nd = Md.shape[0]
    half = 0.5 * dt * dt
    for k in range(n_samples):
        anycontact = False
        base = n0 + k * sps
        profile_eval(tab, t_origin + (base + 0.5 * sps) * dt, ps)
        wref = ps[PS_W]
        if wref != ps[PS_WREF]:
            refactor(S0, Gfull, a1 * wref, LU, Lc, Uc, dinv)
            for d in range(nd):
                for i in range(n):
                    Dd[d, i] = Cd[d, i] + wref * Gd[d, i]
            ps[PS_WREF] = wref
        for st in range(sps):
            profile_eval(tab, t_origin + (base + st + 1) * dt, ps)
            th = ps[PS_TH]
            w = ps[PS_W]
            acc = ps[PS_A]
            c = math.cos(th)
            s = math.sin(th)
            ubp[0] = ube[0] * w * w
            ubp[1] = w
            rubp[6] = w
            predict_local(q, v, a, dt, lrp, lci, lval, ql, vl)
            if local_forces(c, s, ql, vl, ubp, rubp, ck_on, ck, mask, work, fl, diag):
                anycontact = True
            tangential_unbalance(c, s, acc, ube, fl)
            dw = w - wref
            ga = acc if gyro_accel else 0.0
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
            for i in range(nl):
                for p in range(lrp[i], lrp[i + 1]):
                    rhs[lci[p]] += lval[p] * fl[i]
            band_solve(Lc, Uc, dinv, rhs)
            for i in range(n):
                anew = a0 * (rhs[i] - q[i]) - a2 * v[i] - a3 * a[i]
                v[i] += dt * (g1 * a[i] + gam * anew)
                a[i] = anew
                q[i] = rhs[i]
        if record_sample(k, q, lrp, lci, anycontact, diag, out, limit):
            return k
    return -1
