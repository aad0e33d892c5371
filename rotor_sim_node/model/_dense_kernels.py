"""Full-order Newmark-beta with dense matrices: the ``Dense`` integrator record and its step phases.

The banded record (``_kernels.Banded``) needs the effective matrix
S = a0 M + a1 (C + w Gt) + K to have half-bandwidth 7. Modal damping
(config ``damping.form: modal``, C = M Phi diag(2 zeta w) Phi^T M per motion family) makes C,
and so S, dense; this record then runs the same scheme with S^-1 and the dense M, D = C + w Gt,
through the same step and loop (``_kernels.step``, ``_kernels.constant_speed``): same Newmark constants,
predictor, local forces and sample record, so for a banded system the two agree to round-off (test).
"""
from __future__ import annotations

from collections import namedtuple

from numba import njit

from ._kernels import add_local_forces, constant_speed, newmark_update, predict_full, record_full

__all__ = ["Dense", "run_dense"]

#: Newmark-beta, standard form (Bathe 9.2.4), dense: q_{n+1} = S^-1 (F + M y1 + D y2). Fields as
#: ``_kernels.Banded`` with ``Sinv`` = S^-1 and the dense ``M``, ``D``; scratch ``y1``, ``y2`` (not
#: padded), ``rhs``, ``sol``.
Dense = namedtuple("Dense", "dt coef q v a lrp lci lval Sinv M D Fg y1 y2 rhs sol")


@njit(cache=True, inline="always", error_model="numpy")
def correct_dense(m, lf):
    """y1 = a0 q + a2 v + a3 a, y2 = a1 q + a4 v + a5 a; q_{n+1} = S^-1 (F_g + M y1 + D y2 + Lambda^T fl)."""
    co = m.coef[0]
    a0, a1, a2, a3, a4, a5 = co.a0, co.a1, co.a2, co.a3, co.a4, co.a5
    q, v, a, y1, y2, rhs, sol, M, D, Sinv = m.q, m.v, m.a, m.y1, m.y2, m.rhs, m.sol, m.M, m.D, m.Sinv
    n = q.shape[0]
    for i in range(n):
        y1[i] = a0 * q[i] + a2 * v[i] + a3 * a[i]
        y2[i] = a1 * q[i] + a4 * v[i] + a5 * a[i]
    for i in range(n):
        acc = m.Fg[i]
        for j in range(n):
            acc += M[i, j] * y1[j] + D[i, j] * y2[j]
        rhs[i] = acc
    add_local_forces(rhs, lf.fl, m.lrp, m.lci, m.lval)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Sinv[i, j] * rhs[j]
        sol[i] = acc
    newmark_update(sol, co, m.dt, q, v, a)


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def run_dense(n_samples, steps_per_sample, t0, m, lf, out, limit):
    """The Dense record m at constant speed (_kernels.constant_speed); ``limit`` per DOF."""
    return constant_speed(predict_full, correct_dense, record_full, n_samples, steps_per_sample, t0, m, lf, out,
                          limit)
