"""Numba kernel: the not-a-knot cubic spline that PyEMD's ``"cubic"`` envelopes use.

PyEMD builds every upper and lower envelope of four or more knots with
``scipy.interpolate.CubicSpline`` (default ``bc_type="not-a-knot"``). This kernel
computes the same spline (same linear system for the knot slopes, de Boor, "A
Practical Guide to Splines", ch. IV; the same special cases for 2 and 3 knots) in
compiled code; ``tests/test_hht_emd.py`` checks it against ``CubicSpline`` to
1e-10. An envelope of three knots PyEMD draws with its own ``cubic_spline_3pts``,
the natural cubic spline (zero curvature at both ends): :func:`three_point`, the
same formulas (its 3 x 3 system solved by elimination without row exchanges, which
partial pivoting would not make either: the matrix is diagonally dominant).

:func:`cubic_not_a_knot` allocates its result; the sifting kernel (:mod:`._sift`)
calls :func:`knot_slopes` and :func:`evaluate` on preallocated buffers instead.

Conventions: contiguous float64 1-D arrays, knots ``x`` strictly increasing, evaluation
points ``t`` sorted ascending within ``[x[0], x[-1]]``. ``cache=True``,
``fastmath`` off.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import types as nt

F1, i8 = nt.float64[::1], nt.int64

__all__ = ["cubic_not_a_knot", "knot_slopes", "evaluate", "three_point"]


@nb.njit(nt.void(F1, F1, i8, F1, F1, F1, F1, F1, F1, F1), cache=True, fastmath=False)
def knot_slopes(x, y, n, dx, sl, s, lo, di, up, b):
    """First derivative ``s[:n]`` at the ``n`` knots (x, y) of the not-a-knot spline; ``dx``, ``sl``
    get the intervals and secants; ``lo``, ``di``, ``up``, ``b`` are work space (length >= n)."""
    for i in range(n - 1):
        dx[i] = x[i + 1] - x[i]
        sl[i] = (y[i + 1] - y[i]) / dx[i]
    if n == 2:                                         # straight line
        s[0] = sl[0]
        s[1] = sl[0]
    elif n == 3:                                       # the parabola through three points
        a = (sl[1] - sl[0]) / (x[2] - x[0])
        s[0] = sl[0] - a * dx[0]
        s[1] = sl[0] + a * dx[0]
        s[2] = sl[1] + a * dx[1]
    else:                                              # tridiagonal system, Thomas algorithm
        d = x[2] - x[0]
        di[0] = dx[1]
        up[0] = d
        b[0] = ((dx[0] + 2.0 * d) * dx[1] * sl[0] + dx[0] ** 2 * sl[1]) / d
        for i in range(1, n - 1):
            lo[i] = dx[i]
            di[i] = 2.0 * (dx[i - 1] + dx[i])
            up[i] = dx[i - 1]
            b[i] = 3.0 * (dx[i] * sl[i - 1] + dx[i - 1] * sl[i])
        d = x[n - 1] - x[n - 3]
        di[n - 1] = dx[n - 3]
        lo[n - 1] = d
        b[n - 1] = (dx[n - 2] ** 2 * sl[n - 3] + (2.0 * d + dx[n - 2]) * dx[n - 3] * sl[n - 2]) / d
        for i in range(1, n):
            w = lo[i] / di[i - 1]
            di[i] -= w * up[i - 1]
            b[i] -= w * b[i - 1]
        s[n - 1] = b[n - 1] / di[n - 1]
        for i in range(n - 2, -1, -1):
            s[i] = (b[i] - up[i] * s[i + 1]) / di[i]


@nb.njit(nt.void(F1, F1, i8, F1, F1, F1, F1, i8, F1), cache=True, fastmath=False)
def evaluate(x, y, n, dx, sl, s, t, nt, out):
    """``out[:nt]``: the cubic Hermite pieces of the ``n`` knots with slopes ``s`` at ``t[:nt]``."""
    j = 0
    jc = -1
    c2 = c3 = 0.0
    for k in range(nt):                                # cubic Hermite piece on [x_j, x_j+1]
        tk = t[k]
        while j < n - 2 and tk > x[j + 1]:
            j += 1
        if j != jc:                                    # the piece's coefficients, once per piece
            h = dx[j]
            c2 = (3.0 * sl[j] - 2.0 * s[j] - s[j + 1]) / h
            c3 = (s[j] + s[j + 1] - 2.0 * sl[j]) / (h * h)
            jc = j
        u = tk - x[j]
        out[k] = ((c3 * u + c2) * u + s[j]) * u + y[j]


@nb.njit(F1(F1, F1, F1), cache=True, fastmath=False)
def cubic_not_a_knot(x, y, t):
    """Values at ``t`` of the not-a-knot cubic spline through (x, y)."""
    n = x.size
    out = np.empty(t.size)
    dx = np.empty(n - 1)
    sl = np.empty(n - 1)
    s = np.empty(n)
    lo = np.zeros(n)
    di = np.empty(n)
    up = np.zeros(n)
    b = np.empty(n)
    knot_slopes(x, y, n, dx, sl, s, lo, di, up, b)
    evaluate(x, y, n, dx, sl, s, t, t.size, out)
    return out



@nb.njit(nt.void(F1, F1, F1, i8, F1), cache=True, fastmath=False)
def three_point(x, y, t, nt, out):
    """``out[:nt]``: PyEMD's ``cubic_spline_3pts`` through the knots ``x[:3]``, ``y[:3]`` at ``t[:nt]``."""
    x1x0, x2x1 = x[1] - x[0], x[2] - x[1]
    y1y0, y2y1 = y[1] - y[0], y[2] - y[1]
    r10, r21 = 1.0 / x1x0, 1.0 / x2x1
    m11, m12 = 2 * r10, r10
    m21, m22, m23 = r10, 2.0 * (r10 + r21), r21
    m32, m33 = r21, 2.0 * r21
    v1 = 3 * y1y0 * r10 * r10
    v3 = 3 * y2y1 * r21 * r21
    v2 = v1 + v3
    l21 = m21 / m11
    u22 = m22 - l21 * m12
    l32 = m32 / u22
    u33 = m33 - l32 * m23
    z2 = v2 - l21 * v1
    z3 = v3 - l32 * z2
    k2 = z3 / u33
    k1 = (z2 - m23 * k2) / u22
    k0 = (v1 - m12 * k1) / m11
    a1, b1 = k0 * x1x0 - y1y0, -k1 * x1x0 + y1y0
    a2, b2 = k1 * x2x1 - y2y1, -k2 * x2x1 + y2y1
    for k in range(nt):
        tk = t[k]
        if tk < x[1]:
            u = (tk - x[0]) / x1x0
            w = 1.0 - u
            out[k] = w * y[0] + u * y[1] + u * w * (a1 * w + b1 * u)
        else:
            u = (tk - x[1]) / x2x1
            w = 1.0 - u
            out[k] = w * y[1] + u * y[2] + u * w * (a2 * w + b2 * u)
