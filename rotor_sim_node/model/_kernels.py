"""Numba kernels of the time integration (hot loops; allocation-free).

Conventions: float64 arrays, int64 index arrays, no Python objects. Every kernel
writes into preallocated arrays. ``cache=True`` so a second start does not
recompile; fastmath off so results match the Python twins bit for bit where the
operation order is the same.

Local forces (:func:`local_forces`) are the plug-in point for everything that is
not the linear rotor: the unbalance, the rub (``rub.rub_force``) and the
breathing crack (``_crack_force``, ``_crack_kernels``). They act on a small set of *local DOFs*
``[disc v, disc w, disc thx, crack element DOF 0..11]`` and both integrators
(full-order Newmark, reduced modal) call the same function, so a fault acts on
the reduced model exactly where it acts on the full one.
"""
from __future__ import annotations

import math

from numba import njit

from ._band_kernels import BAND, band_lu, band_solve  # noqa: F401  (the full-order step uses them)
from ._crack_force import (  # noqa: F401 - the crack state's layout, re-exported for newmark and tests
    B_J1,
    B_M1,
    B_M2,
    B_MY,
    B_MZ,
    B_N,
    BLOCK_WIDTH,
    CELLS_PER_BLOCK,
    OFF_DH,
    OFF_GI,
    OFF_TAB,
    P_CHANGES,
    P_COS,
    P_JSTAR,
    P_L,
    P_MARGIN,
    P_MY0,
    P_MZ0,
    P_N0,
    P_NC,
    P_OFFBLK,
    P_OPEN,
    P_SIN,
    P_TESTS,
    P_X,
    RESUM_EVERY,
    S_NOPEN,
    S_VALID,
    crack_force,
    resultant_rows,
)
from ._lanes import lane_sum, lane_sum1
from .rub import rub_force

# diag output slots written by local_forces
D_CONTACT, D_PEN, D_FN, D_OPEN = 0, 1, 2, 3










@njit(cache=True, inline="always", error_model="numpy")
def unbalance_force(c, s, ubp, fl):
    """Zero fl, then add the unbalance m e w^2 (cos(wt + phase), sin(wt + phase)) on disc v, w."""
    for i in range(fl.shape[0]):
        fl[i] = 0.0
    fl[0] = ubp[0] * (c * ubp[2] - s * ubp[3])
    fl[1] = ubp[0] * (s * ubp[2] + c * ubp[3])


@njit(cache=True, inline="always", error_model="numpy")
def rub_into(ql, vl, rubp, work, fl, diag):
    """Add the rub force (rub.rub_force: elastic, or with contact damping c_s = rubp[8]) on disc v, w, thx
    into fl; True in contact (F_N > 0, or touching with the elastic law)."""
    contact = rub_force(ql[0], ql[1], vl[0], vl[1], rubp, work)
    fl[0] += work[0]
    fl[1] += work[1]
    fl[fl.shape[0] - 1] += work[2]     # torque on disc thx, the last local coordinate
    diag[D_PEN] = work[3]
    diag[D_FN] = work[4]
    return contact


@njit(cache=True, error_model="numpy")
def local_forces(c, s, ql, vl, ubp, rubp, ck_on, ck, mask, work, fl, diag):
    """Generalised forces on the local coordinates at shaft angle wt (c = cos wt, s = sin wt).

    Local coordinates ql: [disc v, disc w], with a crack the six deformations
    delta = T^T q_e of the cracked element (model-formulas §1.5), and last disc thx; vl: their
    velocities (the first two are read). ubp = [m e w^2, w, cos(phase), sin(phase)];
    rubp: see rub.rub_params (rubp[7] = 0: no rub); ck, mask: the packed crack state
    (see crack_force). Writes fl, the forces conjugate to ql (physical nodal forces
    are Lambda^T fl), and diag[D_*]. Returns True when the rotor touches the stator.

    The time-stepping kernels run exactly these three steps inline (a call that
    passes many arrays costs more than the work itself at 3.8 us steps).
    """
    unbalance_force(c, s, ubp, fl)
    contact = False
    if rubp[7] != 0.0:
        contact = rub_into(ql, vl, rubp, work, fl, diag)
    if ck_on:
        diag[D_OPEN] = crack_force(c, s, ql, fl, work, ck, mask)
    return contact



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
def newmark_update(sol, coef, dt, q, v, a):
    """q, v, a at t_{n+1} from the solved displacement sol (standard form, coef = [a0..a5, gamma])."""
    a0, a2, a3, gam = coef[0], coef[2], coef[3], coef[6]
    g1 = 1.0 - gam
    for i in range(q.shape[0]):
        anew = a0 * (sol[i] - q[i]) - a2 * v[i] - a3 * a[i]
        v[i] += dt * (g1 * a[i] + gam * anew)
        a[i] = anew
        q[i] = sol[i]


@njit(cache=True, inline="always", error_model="numpy")
def record_sample(k, q, lrp, lci, anycontact, diag, out, limit):
    """out[k, :] (see full_run) from the state; True when some |q[i]| is not below limit[i] (or NaN)."""
    nl = lrp.shape[0] - 1
    out[k, 0] = q[lci[0]]
    out[k, 1] = q[lci[1]]
    out[k, 2] = q[lci[lrp[nl - 1]]]
    out[k, 3] = 1.0 if anycontact else 0.0
    out[k, 4] = diag[D_PEN]
    out[k, 5] = diag[D_FN]
    out[k, 6] = diag[D_OPEN]
    bad = False
    for i in range(q.shape[0]):
        if not (abs(q[i]) < limit[i]):     # also catches NaN
            bad = True
    return bad


@njit(cache=True, nogil=True, error_model="numpy")
def full_run(n_samples, steps_per_sample, t0, dt, coef, q, v, a, Lc, Uc, dinv, Md, Dd, Fg, lrp, lci, lval,
             ubp, rubp, ck_on, ck, mask, work,
             ql, vl, fl, diag, y1, y2, rhs, out, limit):
    """Full-order Newmark-beta over n_samples x steps_per_sample steps (standard form).

    S q_{n+1} = F_{n+1} + M (a0 q + a2 v + a3 a) + D (a1 q + a4 v + a5 a),
    S = a0 M + a1 D + K factored once (band_lu); D = C + w Gt. M and D are stored
    by diagonals (Md[k, i] = M[i, i + k - BAND]) and y1, y2 are padded by BAND
    zeros at both ends, so the product is a set of unit-stride multiply-adds.
    Local coordinates are ql = Lambda q (Lambda in CSR: lrp, lci, lval), their
    forces enter as Lambda^T fl; they are evaluated at the second-order Taylor
    predictor q + dt v + dt^2/2 a (explicit pseudo-force). coef = [a0..a5, gamma].
    out[k, :] = [disc y, disc z, disc thx, contact, penetration, F_N, open fraction].
    ``limit[i]`` bounds |q[i]| (metres for displacements, radians for rotations).
    Returns -1 when done, else the sample index where the state left ``limit`` or
    stopped being finite.
    """
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    n = q.shape[0]
    nl = ql.shape[0]
    nd = Md.shape[0]
    w = ubp[1]
    cdt = math.cos(w * dt)
    sdt = math.sin(w * dt)
    for k in range(n_samples):
        anycontact = False
        tk = t0 + k * steps_per_sample * dt
        c = math.cos(w * tk)
        s = math.sin(w * tk)
        for st in range(steps_per_sample):
            c, s = c * cdt - s * sdt, s * cdt + c * sdt     # shaft angle at t_{n+1}
            predict_local(q, v, a, dt, lrp, lci, lval, ql, vl)
            unbalance_force(c, s, ubp, fl)
            if rubp[7] != 0.0:
                if rub_into(ql, vl, rubp, work, fl, diag):
                    anycontact = True
            if ck_on:
                diag[D_OPEN] = crack_force(c, s, ql, fl, work, ck, mask)
            for i in range(n):
                y1[BAND + i] = a0 * q[i] + a2 * v[i] + a3 * a[i]
                y2[BAND + i] = a1 * q[i] + a4 * v[i] + a5 * a[i]
                rhs[i] = Fg[i]
            for d in range(nd):
                for i in range(n):
                    rhs[i] += Md[d, i] * y1[i + d] + Dd[d, i] * y2[i + d]
            for i in range(nl):
                for p in range(lrp[i], lrp[i + 1]):
                    rhs[lci[p]] += lval[p] * fl[i]
            band_solve(Lc, Uc, dinv, rhs)
            newmark_update(rhs, coef, dt, q, v, a)
        if record_sample(k, q, lrp, lci, anycontact, diag, out, limit):
            return k
    return -1


@njit(cache=True, nogil=True, error_model="numpy")
def reduced_run(n_samples, steps_per_sample, t0, dt, zr, zi, Ar, Ai, Br, Bi, PjT, XrT, XiT, qs, Rres,
                gmeta, gc, gq, grr, gx, gy, vsched, vx, vy, zero4, ubp, rubp, ck_on, ck, mask, work, ql, vl, fl,
                fprev, diag, gr, gi, mw, out, limit):
    """Reduced model: kept complex modes, trapezoidal rule, static correction at the local coordinates.

    z_{n+1} = A z_n + B (g_n + g_{n+1}),  g = P f_loc  (A = (1 + l dt/2)/(1 - l dt/2),
    B = (dt/2)/(1 - l dt/2); identical to Newmark gamma = 1/2, beta = 1/4 on the kept modes).
    Local coordinates q_loc = qs + Re(sum_j X_j z_j) + Rres f_loc (X already carries the weight
    2 of a conjugate pair; Rres f_loc is the static correction for the truncated modes, with
    f_loc linearly extrapolated from the last two steps in the predictor); disc velocities
    from V = lambda X. The forces at t_{n+1} are evaluated at the predictor
    z* = A z_n + 2 B g_n (explicit pseudo-force).

    Only what the active forces read is predicted, in groups of up to four local coordinates
    of one block of modal_blocks (``gmeta`` rows [size, mode lo, mode hi, 0], ``gc`` the
    coordinates; uint64): each group's four sums run as one vector (_lanes) over the block's
    modes (X[c, m] = 0 for the others) with the coefficients stored lane by lane (``gq`` = qs,
    ``grr`` = Rres by force, ``gx``/``gy`` = Re/Im X by mode, flattened [group, term, lane]);
    every coordinate's sum keeps the order of the scalar loop. The disc velocities Re(V p)
    (``vsched`` = [nv, mode lo, mode hi], ``vx``/``vy`` lane by lane) only when the disc may
    touch the stator: the rub law reads them only in contact. PjT = [Re P^T | Im P^T]
    (nl x 2 nm); XrT, XiT [local, mode] for the sample output; mw: 6 x nm scratch.
    """
    nm = zr.shape[0]
    nl = ql.shape[0]
    ng = gmeta.shape[0]
    nv = vsched[0]
    fp1 = fprev[1]
    w = ubp[1]
    cdt = math.cos(w * dt)
    sdt = math.sin(w * dt)
    pr = mw[0]
    pi = mw[1]
    hh = mw[2:4].ravel()          # hr, hi: rows 2, 3 of mw (contiguous)
    hr = mw[2]
    hi = mw[3]
    for k in range(n_samples):
        anycontact = False
        tk = t0 + k * steps_per_sample * dt
        c = math.cos(w * tk)
        s = math.sin(w * tk)
        for st in range(steps_per_sample):
            c, s = c * cdt - s * sdt, s * cdt + c * sdt
            if ng > 0 or nv > 0:
                for m in range(nm):
                    pr[m] = Ar[m] * zr[m] - Ai[m] * zi[m] + 2.0 * (Br[m] * gr[m] - Bi[m] * gi[m])
                    pi[m] = Ar[m] * zi[m] + Ai[m] * zr[m] + 2.0 * (Br[m] * gi[m] + Bi[m] * gr[m])
                # predicted local coordinates, four of one block at a time as one vector (_lanes):
                # ql[c] = (qs[c] + sum_j Rres[c, j] f*_j) + sum_m Re(X[c, m] p_m), m over the block's
                # modes (X is zero for the others), each sum in the order of the scalar loop
                for g in range(ng):
                    a0, a1, a2, a3 = lane_sum1(gq, g, grr, fp1, g * nl * 4, 0, nl)
                    b0, b1, b2, b3 = lane_sum(zero4, 0, gx, gy, pr, pi, g * nm * 4, gmeta[g, 1], gmeta[g, 2])
                    n = gmeta[g, 0]
                    ql[gc[g, 0]] = a0 + b0
                    if n > 1:
                        ql[gc[g, 1]] = a1 + b1
                    if n > 2:
                        ql[gc[g, 2]] = a2 + b2
                    if n > 3:
                        ql[gc[g, 3]] = a3 + b3
            unbalance_force(c, s, ubp, fl)
            if rubp[7] != 0.0:
                # the predicted disc velocities vl = Re(V p) (two sums side by side), only when the
                # disc may touch: rub.rub_force reads them in contact only (e >= clearance); the
                # test keeps a 1e-9 relative margin, so it never skips a contact
                ey = ql[0] - rubp[4]
                ez = ql[1] - rubp[5]
                if nv > 0 and ey * ey + ez * ez >= rubp[0] * rubp[0] * (1.0 - 1e-9):
                    b0, b1, b2, b3 = lane_sum(zero4, 0, vx, vy, pr, pi, 0, vsched[1], vsched[2])
                    vl[0] = b0
                    if nv > 1:
                        vl[1] = b1
                if rub_into(ql, vl, rubp, work, fl, diag):
                    anycontact = True
            if ck_on:
                diag[D_OPEN] = crack_force(c, s, ql, fl, work, ck, mask)
            # h = P f over the real and imaginary parts as one row of 2 nm (hr, hi adjacent in mw)
            for m in range(2 * nm):
                hh[m] = 0.0
            for i in range(nl):
                f = fl[i]
                if f != 0.0:
                    for m in range(2 * nm):
                        hh[m] += PjT[i, m] * f
            for m in range(nm):
                sr = gr[m] + hr[m]
                si = gi[m] + hi[m]
                nzr = Ar[m] * zr[m] - Ai[m] * zi[m] + Br[m] * sr - Bi[m] * si
                nzi = Ar[m] * zi[m] + Ai[m] * zr[m] + Br[m] * si + Bi[m] * sr
                zr[m] = nzr
                zi[m] = nzi
            for m in range(nm):          # a loop of its own: with fewer arrays each loop vectorises
                gr[m] = hr[m]
                gi[m] = hi[m]
            for i in range(nl):
                fprev[1, i] = 2.0 * fl[i] - fprev[0, i]      # linear extrapolation to t_{n+2}
                fprev[0, i] = fl[i]
        # local coordinates at the sample instant
        for col in range(3):
            i = col if col < 2 else nl - 1          # disc v, w, thx
            acc = qs[i]
            for j in range(nl):
                acc += Rres[i, j] * fprev[0, j]
            for m in range(nm):
                acc += XrT[i, m] * zr[m] - XiT[i, m] * zi[m]
            out[k, col] = acc
        out[k, 3] = 1.0 if anycontact else 0.0
        out[k, 4] = diag[D_PEN]
        out[k, 5] = diag[D_FN]
        out[k, 6] = diag[D_OPEN]
        bad = False
        for m in range(nm):
            if not (abs(zr[m]) < 1e300 and abs(zi[m]) < 1e300):
                bad = True
        for i in range(3):
            if not (abs(out[k, i]) < limit[i]):     # disc y, z (m), twist (rad)
                bad = True
        if bad:
            return k
    return -1
