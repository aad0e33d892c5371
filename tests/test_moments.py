"""hht_monitor_node.hht.moments: numpy's mean, variance and standard deviation, bit for bit, on the arrays a
window's features take them of; anything else handed to numpy."""
from __future__ import annotations

import numpy as np
import pytest

from hht_monitor_node.hht import moments

SIZES = [1, 2, 3, 7, 8, 9, 15, 16, 17, 127, 128, 129, 1439, 1440, 1441, 5000, 100_003]


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("scale, offset", [(1.0, 0.0), (1e-7, 3e-5), (1e6, -2e9), (1.0, 1e12)])
def test_the_moments_are_numpys_to_the_bit(n, scale, offset):
    """numpy's own functions are the reference: the same pairwise sums in the same order give the same bits,
    on contiguous arrays and on a strided column of a (n, 3) window (the pipeline's channels)."""
    rng = np.random.default_rng(n)
    x = offset + scale * rng.standard_normal(n) ** 3
    col = np.repeat(x[:, None], 3, axis=1)[:, 1]
    for a in (x, col):
        assert moments.mean(a) == float(np.mean(a))
        assert moments.var(a) == float(np.var(a))
        assert moments.std(a) == float(np.std(a))
        assert type(moments.mean(a)) is float


@pytest.mark.parametrize("a", [np.arange(10, dtype=np.float32), np.arange(12.0).reshape(3, 4), [1.0, 2.0, 4.0],
                               np.array([1, 2, 4])])
def test_other_inputs_are_numpys_own(a):
    assert moments.mean(a) == float(np.mean(a))
    assert moments.var(a) == float(np.var(a))
    assert moments.std(a) == float(np.std(a))


def test_no_samples_is_numpys_nan():
    with pytest.warns(RuntimeWarning):
        assert np.isnan(moments.mean(np.zeros(0)))
    with pytest.warns(RuntimeWarning):
        assert np.isnan(moments.var(np.zeros(0)))


@pytest.mark.parametrize("n", SIZES)
def test_the_median_is_numpys_to_the_bit(n):
    """Odd and even counts, ties, signed zeros and a NaN (numpy's median is then NaN), against numpy's own."""
    rng = np.random.default_rng(100 + n)
    x = rng.standard_normal(n) ** 3
    ties = np.round(x * 2) / 2
    zeros = np.where(rng.random(n) < 0.5, 0.0, -0.0)
    for a in (x, ties, zeros, x[::-1].copy()):
        before = a.copy()
        assert moments.median(a) == float(np.median(a))
        assert np.array_equal(a, before, equal_nan=True)              # the input is not reordered
        assert np.signbit(moments.median(a)) == np.signbit(np.median(a))
    y = x.copy()
    y[n // 3] = np.nan
    assert np.isnan(moments.median(y)) and np.isnan(np.median(y))
