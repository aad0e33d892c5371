"""Compiled kernels of the pipeline's keyphasor-angle tracking for a chunk whose angles are all finite.

    step = step_median(a)                 # median of the per-sample steps > -180 deg (nan: none)
    drops = unwrap_in_place(a, offset)    # a <- a + offset + 360 x (revolutions wrapped so far); their sum

The same operations, in the same order, as the numpy form of
:meth:`~hht_monitor_node.pipeline.MonitorPipeline._unwrap` (``np.median`` of the steps, the
cumulative sum of the 360-degree drops), so the angles are bitwise those; only the per-call
overhead of a dozen small numpy calls per chunk is gone.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import types as nt

__all__ = ["step_median", "unwrap_in_place"]


@nb.njit(nt.float64(nt.float64[::1]), cache=True, fastmath=False)
def step_median(a):
    """``np.median`` of the steps ``a[i + 1] - a[i]`` greater than -180 (nan without any)."""
    n = a.size
    if n < 2:
        return np.nan
    d = np.empty(n - 1)
    m = 0
    for i in range(n - 1):
        x = a[i + 1] - a[i]
        if x > -180.0:
            d[m] = x
            m += 1
    if m == 0:
        return np.nan
    s = np.sort(d[:m])
    h = m // 2
    if m % 2:
        return s[h]
    return (s[h - 1] + s[h]) / 2.0


@nb.njit(nt.float64(nt.float64[::1], nt.float64), cache=True, fastmath=False)
def unwrap_in_place(a, offset):
    """``a[i] = (a[i] + offset) + drops[i]``, ``drops`` the cumulative 360 per step below -180; returns
    ``drops[-1]``."""
    total = 0.0
    prev = a[0]
    a[0] = (prev + offset) + total
    for i in range(1, a.size):
        cur = a[i]
        if cur - prev < -180.0:
            total += 360.0
        prev = cur
        a[i] = (cur + offset) + total
    return total
