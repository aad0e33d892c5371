"""Numba kernels of the time integration (hot loops; allocation-free).

Conventions: float64 arrays, int64 index arrays, no Python objects. Every kernel
writes into preallocated arrays. ``cache=True`` so a second start does not
recompile; fastmath off so results match the Python twins bit for bit where the
operation order is the same.

Local forces (:func:`local_forces`) are the plug-in point for everything that is
not the linear rotor: the unbalance, the rub (``rub.rub_force``) and the
breathing crack (``_crack_kernels``). They act on a small set of *local DOFs*
``[disc v, disc w, disc thx, crack element DOF 0..11]`` and both integrators
(full-order Newmark, reduced modal) call the same function, so a fault acts on
the reduced model exactly where it acts on the full one.
"""
from __future__ import annotations

import math

from numba import njit

from ._crack_kernels import crack_delta_stiffness, open_fraction
from .rub import rub_force

# diag output slots written by local_forces
D_CONTACT, D_PEN, D_FN, D_OPEN = 0, 1, 2, 3


BAND = 7   # half-bandwidth of the permuted effective matrix (4 lateral DOFs per node)


@njit(cache=True, error_model="numpy")
def band_lu(A):
    """In-place LU without pivoting of a dense n x n matrix of half-bandwidth BAND.

    S = a0 M + a1 D + K is dominated by a0 M (symmetric positive definite), so no
    pivoting is needed; the factors keep the band.
    """
    n = A.shape[0]
    for k in range(n):
        piv = A[k, k]
        for i in range(k + 1, min(n, k + BAND + 1)):
            lik = A[i, k] / piv
            A[i, k] = lik
            for j in range(k + 1, min(n, k + BAND + 1)):
                A[i, j] -= lik * A[k, j]


@njit(cache=True, inline="always", error_model="numpy")
def band_solve(Lc, Uc, dinv, b):
    """Solve L U x = b in place; Lc[i, k] = L[i+1+k, i], Uc[i, k] = U[i-1-k, i], dinv = 1/diag(U).

    Column-oriented substitution with the BAND pending right-hand sides kept in
    registers (w0..w6), so each row costs BAND independent multiply-adds.
    """
    n = b.shape[0]
    w0 = b[0]
    w1 = b[1]
    w2 = b[2]
    w3 = b[3]
    w4 = b[4]
    w5 = b[5]
    w6 = b[6]
    for i in range(n):
        y = w0
        b[i] = y
        nxt = b[i + 7] if i + 7 < n else 0.0
        w0 = w1 - Lc[i, 0] * y
        w1 = w2 - Lc[i, 1] * y
        w2 = w3 - Lc[i, 2] * y
        w3 = w4 - Lc[i, 3] * y
        w4 = w5 - Lc[i, 4] * y
        w5 = w6 - Lc[i, 5] * y
        w6 = nxt - Lc[i, 6] * y
    w0 = b[n - 1]
    w1 = b[n - 2]
    w2 = b[n - 3]
    w3 = b[n - 4]
    w4 = b[n - 5]
    w5 = b[n - 6]
    w6 = b[n - 7]
    for i in range(n - 1, -1, -1):
        x = w0 * dinv[i]
        b[i] = x
        nxt = b[i - 7] if i - 7 >= 0 else 0.0
        w0 = w1 - Uc[i, 0] * x
        w1 = w2 - Uc[i, 1] * x
        w2 = w3 - Uc[i, 2] * x
        w3 = w4 - Uc[i, 3] * x
        w4 = w5 - Uc[i, 4] * x
        w5 = w6 - Uc[i, 5] * x
        w6 = nxt - Uc[i, 6] * x


# layout of the packed crack state ``ck`` (one float64 array, see newmark.LocalForces)
P_COS, P_SIN, P_X, P_OPEN, P_L, P_MARGIN, P_N0, P_MY0, P_MZ0, P_TESTS, P_CHANGES, P_NC, P_OFFBLK = range(13)
CELLS_PER_BLOCK = 16
OFF_GI, OFF_DH, OFF_TAB = 24, 60, 96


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
    delta = T^T q_e of the cracked element (spec §1.5), and last disc thx; vl: their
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
def crack_force(c0, s0, ql, fl, work, ck, mask):
    """Breathing-crack pseudo-force -(K_c(t) - K_e) q_e in deformation coordinates (spec §1.5, §2.3).

    K_c - K_e = R^T T (G^-1 - G0^-1) T^T R and R commutes with T, so with the
    element deformations delta = T^T q_e (ql[2:8]) the force is
    T R6^T (-dH) R6 delta, dH = G^-1 - G0^-1 (6 x 6), R6 the rotation of (v, w)
    and (thy, thz) into the crack frame at angle wt + orientation. The node-1 end
    forces are P = G^-1 R6 delta and the internal resultants S = -B(x) P decide the
    open cells (_crack_kernels.crack_mask). The mask is re-tested only when
    (N, My, Mz) moved by at least the margin of the cell nearest its flip since
    the last test (an exact bound: no cell can flip inside it); G^-1 and dH are
    rebuilt (_crack_kernels.crack_delta_stiffness) only when the mask changes.

    ck (float64): [P_* scalars | G^-1 (36) | dH (36) | tab (4 x nc: coef_my, coef_mz,
    area_weight, 1/(1 + |coef_my| + |coef_mz|)) | ccell (nc x 11) | w3 (6 x 36: 4 scratch,
    G0, G0^-1) | 144 scratch]. Returns the open-area fraction.
    """
    c = c0 * ck[P_COS] - s0 * ck[P_SIN]
    s = s0 * ck[P_COS] + c0 * ck[P_SIN]
    d0 = ql[2]
    d1 = c * ql[3] + s * ql[4]
    d2 = -s * ql[3] + c * ql[4]
    d3 = ql[5]
    d4 = c * ql[6] + s * ql[7]
    d5 = -s * ql[6] + c * ql[7]
    x = ck[P_X]
    g = OFF_GI
    P0 = ck[g] * d0 + ck[g + 1] * d1 + ck[g + 2] * d2 + ck[g + 3] * d3 + ck[g + 4] * d4 + ck[g + 5] * d5
    P1 = ck[g + 6] * d0 + ck[g + 7] * d1 + ck[g + 8] * d2 + ck[g + 9] * d3 + ck[g + 10] * d4 + ck[g + 11] * d5
    P2 = ck[g + 12] * d0 + ck[g + 13] * d1 + ck[g + 14] * d2 + ck[g + 15] * d3 + ck[g + 16] * d4 + ck[g + 17] * d5
    P4 = ck[g + 24] * d0 + ck[g + 25] * d1 + ck[g + 26] * d2 + ck[g + 27] * d3 + ck[g + 28] * d4 + ck[g + 29] * d5
    P5 = ck[g + 30] * d0 + ck[g + 31] * d1 + ck[g + 32] * d2 + ck[g + 33] * d3 + ck[g + 34] * d4 + ck[g + 35] * d5
    N = -P0
    My = -(P4 + x * P2)
    Mz = -(P5 - x * P1)
    moved = max(abs(N - ck[P_N0]), max(abs(My - ck[P_MY0]), abs(Mz - ck[P_MZ0])))
    if not (moved < ck[P_MARGIN]):
        _crack_retest(N, My, Mz, ck, mask)
    h = OFF_DH
    f0 = -(ck[h] * d0 + ck[h + 1] * d1 + ck[h + 2] * d2 + ck[h + 3] * d3 + ck[h + 4] * d4 + ck[h + 5] * d5)
    f1 = -(ck[h + 6] * d0 + ck[h + 7] * d1 + ck[h + 8] * d2 + ck[h + 9] * d3 + ck[h + 10] * d4 + ck[h + 11] * d5)
    f2 = -(ck[h + 12] * d0 + ck[h + 13] * d1 + ck[h + 14] * d2 + ck[h + 15] * d3 + ck[h + 16] * d4 + ck[h + 17] * d5)
    f3 = -(ck[h + 18] * d0 + ck[h + 19] * d1 + ck[h + 20] * d2 + ck[h + 21] * d3 + ck[h + 22] * d4 + ck[h + 23] * d5)
    f4 = -(ck[h + 24] * d0 + ck[h + 25] * d1 + ck[h + 26] * d2 + ck[h + 27] * d3 + ck[h + 28] * d4 + ck[h + 29] * d5)
    f5 = -(ck[h + 30] * d0 + ck[h + 31] * d1 + ck[h + 32] * d2 + ck[h + 33] * d3 + ck[h + 34] * d4 + ck[h + 35] * d5)
    fl[2] += f0
    fl[3] += c * f1 - s * f2
    fl[4] += s * f1 + c * f2
    fl[5] += f3
    fl[6] += c * f4 - s * f5
    fl[7] += s * f4 + c * f5
    return ck[P_OPEN]


@njit(cache=True, error_model="numpy")
def _crack_retest(N, My, Mz, ck, mask):
    """Re-test the open cells at resultants (N, My, Mz); rebuild G^-1 and dH if any cell flipped.

    The cells are grouped in blocks of CELLS_PER_BLOCK, each with its own reference
    resultants S_b and margin m_b = min over its cells of |val_j| / (1 + |coef_my_j| + |coef_mz_j|),
    val_j = N + coef_my_j My + coef_mz_j Mz: while |S - S_b|_inf < m_b no cell of block b can
    change sign (|d val_j| <= |dS|_inf (1 + |coef_my_j| + |coef_mz_j|)). Only blocks past their
    margin are rescanned. The global margin (ck[P_MARGIN], about ck[P_N0..P_MZ0]) is
    min_b (m_b - |S - S_b|_inf), so the per-step test in crack_force implies every block's.
    """
    nc = mask.shape[0]
    ck[P_TESTS] += 1.0
    o_my = OFF_TAB
    o_mz = OFF_TAB + nc
    o_wt = OFF_TAB + 3 * nc
    ob = int(ck[P_OFFBLK])
    nb = (nc + CELLS_PER_BLOCK - 1) // CELLS_PER_BLOCK
    changed = 0
    gmargin = 1e300
    for b in range(nb):
        o = ob + 4 * b
        moved = max(abs(N - ck[o]), max(abs(My - ck[o + 1]), abs(Mz - ck[o + 2])))
        if not (moved < ck[o + 3]):
            margin = 1e300
            for j in range(b * CELLS_PER_BLOCK, min(nc, (b + 1) * CELLS_PER_BLOCK)):
                val = N + ck[o_my + j] * My + ck[o_mz + j] * Mz     # as _crack_kernels.crack_mask
                op = val > 0.0
                if op != mask[j]:
                    mask[j] = op
                    changed += 1
                m = abs(val) * ck[o_wt + j]
                if m < margin:
                    margin = m
            ck[o] = N
            ck[o + 1] = My
            ck[o + 2] = Mz
            ck[o + 3] = margin
            moved = 0.0
        rest = ck[o + 3] - moved
        if rest < gmargin:
            gmargin = rest
    ck[P_MARGIN] = gmargin
    ck[P_N0] = N
    ck[P_MY0] = My
    ck[P_MZ0] = Mz
    if changed > 0:
        ck[P_CHANGES] += 1.0
        o = OFF_TAB + 4 * nc
        ccell = ck[o:o + 11 * nc].reshape((nc, 11))
        o += 11 * nc
        w3 = ck[o:o + 216].reshape((6, 6, 6))
        k12 = ck[o + 216:o + 360].reshape((12, 12))
        crack_delta_stiffness(mask, ccell, ck[P_X], ck[P_L], w3[4], w3[5], w3[:4], k12)
        for i in range(6):
            for j in range(6):
                ck[OFF_DH + 6 * i + j] = w3[0, i, j]
                ck[OFF_GI + 6 * i + j] = w3[3, i, j]
        ck[P_OPEN] = open_fraction(mask, ck[OFF_TAB + 2 * nc:OFF_TAB + 3 * nc])


@njit(cache=True, error_model="numpy")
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
    Returns -1 when done, else the sample index where the state left ``limit`` or
    stopped being finite.
    """
    a0, a1, a2, a3, a4, a5, gam = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5], coef[6]
    g1 = 1.0 - gam
    n = q.shape[0]
    nl = ql.shape[0]
    nd = Md.shape[0]
    half = 0.5 * dt * dt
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
            for i in range(nl):
                qa = 0.0
                va = 0.0
                for p in range(lrp[i], lrp[i + 1]):
                    j = lci[p]
                    qa += lval[p] * (q[j] + dt * v[j] + half * a[j])
                    va += lval[p] * (v[j] + dt * a[j])
                ql[i] = qa
                vl[i] = va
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
            for i in range(n):
                anew = a0 * (rhs[i] - q[i]) - a2 * v[i] - a3 * a[i]
                v[i] += dt * (g1 * a[i] + gam * anew)
                a[i] = anew
                q[i] = rhs[i]
        out[k, 0] = q[lci[0]]
        out[k, 1] = q[lci[1]]
        out[k, 2] = q[lci[lrp[nl - 1]]]
        out[k, 3] = 1.0 if anycontact else 0.0
        out[k, 4] = diag[D_PEN]
        out[k, 5] = diag[D_FN]
        out[k, 6] = diag[D_OPEN]
        bad = False
        for i in range(n):
            if not (abs(q[i]) < limit):     # also catches NaN
                bad = True
        if bad:
            return k
    return -1


@njit(cache=True, error_model="numpy")
def reduced_run(n_samples, steps_per_sample, t0, dt, zr, zi, Ar, Ai, Br, Bi, PrT, PiT, XrT, XiT, VrT, ViT,
                qs, Rres, q_lo, nq, nv, ubp, rubp, ck_on, ck, mask, work, ql, vl, fl, fprev, diag, gr, gi, mw,
                out, limit):
    """Reduced model: kept complex modes, trapezoidal rule, static correction at the local coordinates.

    z_{n+1} = A z_n + B (g_n + g_{n+1}),  g = P f_loc  (A = (1 + l dt/2)/(1 - l dt/2),
    B = (dt/2)/(1 - l dt/2); identical to Newmark gamma = 1/2, beta = 1/4 on the kept modes).
    Local coordinates q_loc = qs + Re(sum_j X_j z_j) + Rres f_loc (X already carries the weight
    2 of a conjugate pair; Rres f_loc is the static correction for the truncated modes, with
    f_loc linearly extrapolated from the last two steps in the predictor); disc velocities
    from V = lambda X. The forces at t_{n+1} are evaluated at the predictor
    z* = A z_n + 2 B g_n (explicit pseudo-force); only the first nq local coordinates and nv
    disc velocities are predicted (coordinates q_lo..nq-1: what the active forces read). Arrays indexed [local, mode]
    (PrT, XrT, ...) so the inner loops run over modes with unit stride; mw: 6 x nm scratch.
    """
    nm = zr.shape[0]
    nl = ql.shape[0]
    w = ubp[1]
    cdt = math.cos(w * dt)
    sdt = math.sin(w * dt)
    pr = mw[0]
    pi = mw[1]
    hr = mw[2]
    hi = mw[3]
    for k in range(n_samples):
        anycontact = False
        tk = t0 + k * steps_per_sample * dt
        c = math.cos(w * tk)
        s = math.sin(w * tk)
        for st in range(steps_per_sample):
            c, s = c * cdt - s * sdt, s * cdt + c * sdt
            if nq > 0:
                for m in range(nm):
                    pr[m] = Ar[m] * zr[m] - Ai[m] * zi[m] + 2.0 * (Br[m] * gr[m] - Bi[m] * gi[m])
                    pi[m] = Ar[m] * zi[m] + Ai[m] * zr[m] + 2.0 * (Br[m] * gi[m] + Bi[m] * gr[m])
                for i in range(q_lo, nq):
                    a0 = qs[i]
                    a1 = 0.0
                    for j in range(nl):
                        a0 += Rres[i, j] * fprev[1, j]
                    for m in range(nm):
                        a1 += XrT[i, m] * pr[m] - XiT[i, m] * pi[m]
                    ql[i] = a0 + a1
                for i in range(nv):
                    a1 = 0.0
                    for m in range(nm):
                        a1 += VrT[i, m] * pr[m] - ViT[i, m] * pi[m]
                    vl[i] = a1
            unbalance_force(c, s, ubp, fl)
            if rubp[7] != 0.0:
                if rub_into(ql, vl, rubp, work, fl, diag):
                    anycontact = True
            if ck_on:
                diag[D_OPEN] = crack_force(c, s, ql, fl, work, ck, mask)
            for m in range(nm):
                hr[m] = 0.0
                hi[m] = 0.0
            for i in range(nl):
                f = fl[i]
                if f != 0.0:
                    for m in range(nm):
                        hr[m] += PrT[i, m] * f
                        hi[m] += PiT[i, m] * f
            for m in range(nm):
                sr = gr[m] + hr[m]
                si = gi[m] + hi[m]
                nzr = Ar[m] * zr[m] - Ai[m] * zi[m] + Br[m] * sr - Bi[m] * si
                nzi = Ar[m] * zi[m] + Ai[m] * zr[m] + Br[m] * si + Bi[m] * sr
                zr[m] = nzr
                zi[m] = nzi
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
            if not (abs(out[k, i]) < limit):
                bad = True
        if bad:
            return k
    return -1
