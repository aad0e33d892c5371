"""Full-order Newmark-beta with dense matrices (numba; allocation-free).

The banded kernel (``_kernels.full_run``) needs the effective matrix
S = a0 M + a1 (C + w Gt) + K to have half-bandwidth 7. Modal damping
(config ``damping.form: modal``, C = M Phi diag(2 zeta w) Phi^T M per motion family) makes C,
and so S, dense; this kernel then runs the same scheme with S^-1 and the dense M, D = C + w Gt.
Same Newmark constants, predictor, local forces and sample record (``_kernels``), so for a
banded system the two kernels agree to round-off (test).
"""
from __future__ import annotations

import math

from numba import njit

from ._kernels import D_OPEN, crack_force, newmark_update, predict_local, record_sample, rub_into, unbalance_force

__all__ = ["dense_full_run"]


@njit(cache=True, nogil=True, error_model="numpy")
def dense_full_run(n_samples, steps_per_sample, t0, dt, coef, q, v, a, Sinv, M, D, Fg, lrp, lci, lval,
                   ubp, rubp, ck_on, ck, mask, work, ql, vl, fl, diag, y1, y2, rhs, sol, out, limit):
    """Newmark-beta, standard form (Bathe 9.2.4), dense: q_{n+1} = S^-1 (F + M y1 + D y2).

    y1 = a0 q + a2 v + a3 a, y2 = a1 q + a4 v + a5 a; local forces at the Taylor
    predictor q + dt v + dt^2/2 a, entering as Lambda^T fl (Lambda in CSR: lrp, lci,
    lval). out, ``limit`` (per DOF) and the return value as ``_kernels.full_run``.
    """
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    n = q.shape[0]
    nl = ql.shape[0]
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
                y1[i] = a0 * q[i] + a2 * v[i] + a3 * a[i]
                y2[i] = a1 * q[i] + a4 * v[i] + a5 * a[i]
            for i in range(n):
                acc = Fg[i]
                for j in range(n):
                    acc += M[i, j] * y1[j] + D[i, j] * y2[j]
                rhs[i] = acc
            for i in range(nl):
                for p in range(lrp[i], lrp[i + 1]):
                    rhs[lci[p]] += lval[p] * fl[i]
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += Sinv[i, j] * rhs[j]
                sol[i] = acc
            newmark_update(sol, coef, dt, q, v, a)
        if record_sample(k, q, lrp, lci, anycontact, diag, out, limit):
            return k
    return -1
