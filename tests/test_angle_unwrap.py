"""The compiled keyphasor-angle kernels of the pipeline give numpy's values bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from hht_monitor_node.angle_unwrap import step_median, unwrap_in_place


@pytest.mark.parametrize("n", [1, 2, 3, 90, 91])
def test_step_median_is_numpys_median_of_the_forward_steps(n):
    rng = np.random.default_rng(n)
    a = np.mod(np.cumsum(rng.uniform(0.5, 1.5, n)) + 350.0, 360.0)       # wraps once past 360
    d = np.diff(a)
    pos = d[d > -180.0]
    got = step_median(a)
    if pos.size == 0:
        assert np.isnan(got)
    else:
        assert got == float(np.median(pos))


def test_step_median_without_a_forward_step():
    assert np.isnan(step_median(np.array([359.0, 1.0])))              # the one step is a wrap


def test_unwrap_in_place_adds_the_offset_and_a_revolution_per_wrap():
    a = np.array([358.0, 359.0, 0.0, 1.0, 359.5, 0.5, 1.5])
    want = a + 720.0 + np.concatenate(([0.0], np.cumsum(np.where(np.diff(a) < -180.0, 360.0, 0.0))))
    x = a.copy()
    assert unwrap_in_place(x, 720.0) == 720.0                         # two wraps (1 -> 359.5 is none)
    assert np.array_equal(x, want)
    assert np.array_equal(x, [1078.0, 1079.0, 1080.0, 1081.0, 1439.5, 1440.5, 1441.5])
