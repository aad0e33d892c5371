"""Mean, variance, standard deviation and median of one window's 1-D signal: numpy's own values, bit for
bit, without the Python layers of ``numpy.mean`` / ``var`` / ``std`` / ``median`` around them.

    m, v, s = mean(x), var(x), std(x)          # float, as float(np.mean(x)), float(np.var(x)), float(np.std(x))
    md = median(x)                             # float(np.median(x))

numpy computes them (``numpy/_core/_methods.py``) as the pairwise sum ``np.add.reduce`` over the
samples divided by their count; the variance as that mean of the squared deviations from the mean, and
the standard deviation as its square root; the median as the mean of the middle one or two values that
``np.partition`` puts in place (NaN if the largest value, also put in place, is NaN). For a 1-D float64 array these functions make the same calls
in the same order, so the results are identical (tests/test_moments.py checks it against numpy), in
about a third of the time: a window takes some forty of them, and numpy 2.4 spends
5-10 us of interpreter time on each. Any other input (another dtype, several dimensions, no samples)
goes to numpy itself.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["mean", "var", "std", "median"]

_sum = np.add.reduce


def _plain(x) -> bool:
    return type(x) is np.ndarray and x.ndim == 1 and x.dtype == np.float64 and x.size > 0


def mean(x) -> float:
    """``float(np.mean(x))``."""
    if _plain(x):
        return float(_sum(x) / x.size)
    return float(np.mean(x))


def var(x) -> float:
    """``float(np.var(x))`` (population variance, ``ddof`` 0)."""
    if _plain(x):
        d = x - _sum(x) / x.size
        return float(_sum(d * d) / x.size)
    return float(np.var(x))


def std(x) -> float:
    """``float(np.std(x))``."""
    if _plain(x):
        return math.sqrt(var(x))
    return float(np.std(x))


def median(x) -> float:
    """``float(np.median(x))``."""
    if not _plain(x):
        return float(np.median(x))
    n = x.size
    h = n // 2
    if n % 2:
        p = np.partition(x, [h, n - 1])
        mid = p[h:h + 1]
    else:
        p = np.partition(x, [h - 1, h, n - 1])
        mid = p[h - 1:h + 1]
    if math.isnan(p[-1]):
        return math.nan
    return float(_sum(mid) / mid.size)
