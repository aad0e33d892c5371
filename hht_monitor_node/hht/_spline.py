"""Numba kernel: the not-a-knot cubic spline that PyEMD's ``"cubic"`` envelopes use.

PyEMD builds every upper and lower envelope with ``scipy.interpolate.CubicSpline``
(default ``bc_type="not-a-knot"``). On 1440-sample windows that call is about
two thirds of the EMD time, almost all of it argument checking. This kernel
computes the same spline (same linear system for the knot slopes, de Boor,
"A Practical Guide to Splines", ch. IV; the same special cases for 2 and 3
knots) in compiled code; ``tests/test_hht_emd.py`` checks it against
``CubicSpline`` to 1e-10.

Conventions: float64 1-D arrays, knots ``x`` strictly increasing, evaluation
points ``t`` sorted ascending within ``[x[0], x[-1]]``. ``cache=True``,
``fastmath`` off.
"""
from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["cubic_not_a_knot", "warmup"]


@nb.njit("float64[:](float64[:], float64[:], float64[:])", cache=True, fastmath=False)
def cubic_not_a_knot(x, y, t):
    """Values at ``t`` of the not-a-knot cubic spline through (x, y)."""
    n = x.size
    out = np.empty(t.size)
    dx = np.empty(n - 1)
    sl = np.empty(n - 1)
    for i in range(n - 1):
        dx[i] = x[i + 1] - x[i]
        sl[i] = (y[i + 1] - y[i]) / dx[i]
    s = np.empty(n)                                    # first derivative at the knots
    if n == 2:                                         # straight line
        s[0] = sl[0]
        s[1] = sl[0]
    elif n == 3:                                       # the parabola through three points
        a = (sl[1] - sl[0]) / (x[2] - x[0])
        s[0] = sl[0] - a * dx[0]
        s[1] = sl[0] + a * dx[0]
        s[2] = sl[1] + a * dx[1]
    else:                                              # tridiagonal system, Thomas algorithm
        lo = np.zeros(n)
        di = np.empty(n)
        up = np.zeros(n)
        b = np.empty(n)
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
    j = 0
    for k in range(t.size):                            # cubic Hermite piece on [x_j, x_j+1]
        tk = t[k]
        while j < n - 2 and tk > x[j + 1]:
            j += 1
        h = dx[j]
        u = tk - x[j]
        c2 = (3.0 * sl[j] - 2.0 * s[j] - s[j + 1]) / h
        c3 = (s[j] + s[j + 1] - 2.0 * sl[j]) / (h * h)
        out[k] = ((c3 * u + c2) * u + s[j]) * u + y[j]
    return out


def warmup() -> None:
    """Load (or compile) the kernel now, so the first window is not slow."""
    x = np.array([0.0, 1.0, 2.5, 4.0])
    cubic_not_a_knot(x, np.sin(x), np.linspace(0.0, 4.0, 9))
