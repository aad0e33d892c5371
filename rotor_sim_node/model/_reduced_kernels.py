"""The reduced modal model: the ``Reduced`` record, its step phases and its entry point (loop in ``_kernels``).

Kept complex modes, trapezoidal rule, static correction at the local coordinates:

    z_{n+1} = A z_n + B (g_n + g_{n+1}),  g = P f_loc  (A = (1 + l dt/2)/(1 - l dt/2),
    B = (dt/2)/(1 - l dt/2); identical to Newmark gamma = 1/2, beta = 1/4 on the kept modes).

Local coordinates q_loc = qs + Re(sum_j X_j z_j) + Rres f_loc (X already carries the weight 2 of a
conjugate pair; Rres f_loc is the static correction for the truncated modes, with f_loc linearly
extrapolated from the last two steps in the predictor); disc velocities from V = lambda X. The
forces at t_{n+1} are evaluated at the predictor z* = A z_n + 2 B g_n (explicit pseudo-force).
"""
from __future__ import annotations

from collections import namedtuple

from numba import njit

from ._kernels import constant_speed
from ._lanes import BLOCK_LANES, lane_block_into, lane_sum, lane_sum1

__all__ = ["Reduced", "run_reduced"]

#: The reduced model (newmark.ReducedIntegrator). ``dt``; the modal state ``zr``, ``zi``; the step
#: constants ``Ar``, ``Ai``, ``Br``, ``Bi``; ``Pg``: [Re P | Im P] (2 nm x nl) in blocks of 4 BLOCK_LANES rows
#: (flattened [block, local, row], the last block padded with zero rows: _lanes.lane_block_into); ``XrT``, ``XiT``
#: [local, mode] and ``qs``, ``Rres`` for the sample output; the prediction schedule of
#: newmark._prediction_groups: ``gmeta`` rows [size, mode lo, mode hi, 0] and ``gc`` the coordinates
#: of each group of up to four local coordinates of one block of modal_blocks (uint64), their
#: coefficients lane by lane ``gq`` = qs, ``grr`` = Rres by force, ``gx``/``gy`` = Re/Im X by mode
#: (flattened [group, term, lane]), the disc velocities ``vsched`` = [nv, mode lo, mode hi] with
#: ``vx``/``vy`` lane by lane, ``zero4``; the last two local forces ``fprev`` (2 x nl); g = P f of the
#: last step ``gr``, ``gi``; scratch ``pr``, ``pi`` (the predicted z*), ``hh`` (2 nm, padded like ``Pg``) with
#: its halves ``hr``, ``hi`` (views of it).
Reduced = namedtuple("Reduced", "dt zr zi Ar Ai Br Bi Pg XrT XiT qs Rres gmeta gc gq grr gx gy vsched vx vy zero4 "
                                "fprev gr gi pr pi hh hr hi")


@njit(cache=True, inline="always", error_model="numpy")
def predict_reduced(m, lf):
    """Only what the active forces read: each group's four sums run as one vector (_lanes) over its
    block's modes (X[c, m] = 0 for the others), every coordinate's sum in the order of the scalar
    loop; the disc velocities Re(V p) only when the disc may touch the stator (the rub law reads
    them only in contact)."""
    zr, zi, Ar, Ai, Br, Bi, gr, gi, pr, pi = m.zr, m.zi, m.Ar, m.Ai, m.Br, m.Bi, m.gr, m.gi, m.pr, m.pi
    ql = lf.ql
    nm = zr.shape[0]
    nl = ql.shape[0]
    gmeta, gc = m.gmeta, m.gc
    ng = gmeta.shape[0]
    nv = m.vsched[0]
    if ng > 0 or nv > 0:
        for mo in range(nm):
            pr[mo] = Ar[mo] * zr[mo] - Ai[mo] * zi[mo] + 2.0 * (Br[mo] * gr[mo] - Bi[mo] * gi[mo])
            pi[mo] = Ar[mo] * zi[mo] + Ai[mo] * zr[mo] + 2.0 * (Br[mo] * gi[mo] + Bi[mo] * gr[mo])
        # predicted local coordinates, four of one block at a time as one vector (_lanes):
        # ql[c] = (qs[c] + sum_j Rres[c, j] f*_j) + sum_m Re(X[c, m] p_m), m over the block's
        # modes (X is zero for the others), each sum in the order of the scalar loop
        fp1 = m.fprev[1]
        for g in range(ng):
            a0, a1, a2, a3 = lane_sum1(m.gq, g, m.grr, fp1, g * nl * 4, 0, nl)
            b0, b1, b2, b3 = lane_sum(m.zero4, 0, m.gx, m.gy, pr, pi, g * nm * 4, gmeta[g, 1], gmeta[g, 2])
            n = gmeta[g, 0]
            ql[gc[g, 0]] = a0 + b0
            if n > 1:
                ql[gc[g, 1]] = a1 + b1
            if n > 2:
                ql[gc[g, 2]] = a2 + b2
            if n > 3:
                ql[gc[g, 3]] = a3 + b3
    rub = lf.rub[0]
    if rub.enabled:
        # the predicted disc velocities vl = Re(V p) (two sums side by side), only when the disc may
        # touch: rub.rub_force reads them in contact only (e >= clearance); the test keeps a 1e-9
        # relative margin, so it never skips a contact
        ey = ql[0] - rub.offset_y
        ez = ql[1] - rub.offset_z
        if nv > 0 and ey * ey + ez * ez >= rub.clearance * rub.clearance * (1.0 - 1e-9):
            b0, b1, b2, b3 = lane_sum(m.zero4, 0, m.vx, m.vy, pr, pi, 0, m.vsched[1], m.vsched[2])
            lf.vl[0] = b0
            if nv > 1:
                lf.vl[1] = b1


@njit(cache=True, inline="always", error_model="numpy")
def correct_reduced(m, lf):
    """h = P f (real and imaginary parts as one row of 2 nm), z_{n+1} = A z + B (g + h), g = h, and
    the linear extrapolation of the local forces to t_{n+2}.

    h by blocks of rows as vectors in registers (_lanes.lane_block_into), each sum from +0 over the
    nonzero local forces in order, as the scalar loop ``hh[mo] += P[mo, i] f_i`` over i (bitwise)."""
    zr, zi, Ar, Ai, Br, Bi, gr, gi, hh, hr, hi = m.zr, m.zi, m.Ar, m.Ai, m.Br, m.Bi, m.gr, m.gi, m.hh, m.hr, m.hi
    fl, fprev = lf.fl, m.fprev
    nm = zr.shape[0]
    nl = fl.shape[0]
    for k in range(hh.shape[0] // (4 * BLOCK_LANES)):
        lane_block_into(hh, k, m.Pg, fl, nl)
    for mo in range(nm):
        sr = gr[mo] + hr[mo]
        si = gi[mo] + hi[mo]
        nzr = Ar[mo] * zr[mo] - Ai[mo] * zi[mo] + Br[mo] * sr - Bi[mo] * si
        nzi = Ar[mo] * zi[mo] + Ai[mo] * zr[mo] + Br[mo] * si + Bi[mo] * sr
        zr[mo] = nzr
        zi[mo] = nzi
    for mo in range(nm):          # a loop of its own: with fewer arrays each loop vectorises
        gr[mo] = hr[mo]
        gi[mo] = hi[mo]
    for i in range(nl):
        fprev[1, i] = 2.0 * fl[i] - fprev[0, i]      # linear extrapolation to t_{n+2}
        fprev[0, i] = fl[i]


@njit(cache=True, inline="always", error_model="numpy")
def record_reduced(m, k, contact, lf, out, limit):
    """The disc's local coordinates at the sample instant; ``limit`` = [y, z (m), twist (rad)]."""
    zr, zi, qs, Rres, XrT, XiT, fprev = m.zr, m.zi, m.qs, m.Rres, m.XrT, m.XiT, m.fprev
    nm = zr.shape[0]
    nl = qs.shape[0]
    for col in range(3):
        i = col if col < 2 else nl - 1          # disc v, w, thx
        acc = qs[i]
        for j in range(nl):
            acc += Rres[i, j] * fprev[0, j]
        for mo in range(nm):
            acc += XrT[i, mo] * zr[mo] - XiT[i, mo] * zi[mo]
        out[k, col] = acc
    diag = lf.diag[0]
    out[k, 3] = 1.0 if contact else 0.0
    out[k, 4] = diag.penetration
    out[k, 5] = diag.normal_force
    out[k, 6] = diag.open_fraction
    bad = False
    for mo in range(nm):
        if not (abs(zr[mo]) < 1e300 and abs(zi[mo]) < 1e300):
            bad = True
    for i in range(3):
        if not (abs(out[k, i]) < limit[i]):     # disc y, z (m), twist (rad)
            bad = True
    return bad


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def run_reduced(n_samples, steps_per_sample, t0, m, lf, out, limit):
    """The Reduced record m at constant speed (_kernels.constant_speed); ``limit`` = [y, z (m), twist (rad)]."""
    return constant_speed(predict_reduced, correct_reduced, record_reduced, n_samples, steps_per_sample, t0, m, lf,
                          out, limit)
