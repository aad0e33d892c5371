"""EMD wrapper: completeness, separation, reproducibility, the spline kernel, bad input."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

try:
    import hht_monitor_node  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hht_monitor_node.hht import emd, hht
from hht_monitor_node.hht._spline import cubic_not_a_knot

FS = 5270.4
N = 1440
T = np.arange(N) / FS


def _rotor_like(seed=0):
    rng = np.random.default_rng(seed)
    th = 2 * np.pi * 14.64 * T
    return (-2e-4 + 1e-4 * (np.cos(th) + 0.25 * np.cos(2 * th + 0.4))
            + 3e-5 * np.exp(-30 * np.mod(T, 1 / 14.64)) * np.sin(2 * np.pi * 95.5 * T)
            + 1e-7 * rng.standard_normal(N))


@pytest.mark.parametrize("method", ["emd", "eemd", "ceemdan"])
def test_imfs_plus_residue_is_the_signal(method):
    x = _rotor_like()
    imfs, res = emd(x, method=method, trials=8)
    assert imfs.ndim == 2 and imfs.shape[1] == N and imfs.shape[0] >= 2
    assert res.shape == (N,)
    np.testing.assert_allclose(imfs.sum(axis=0) + res, x, rtol=0, atol=1e-10 * np.abs(x).max())


def test_two_tones_an_octave_and_more_apart_are_separated():
    hi = np.sin(2 * np.pi * 300.0 * T)
    lo = 0.8 * np.sin(2 * np.pi * 30.0 * T + 0.5)
    imfs, _ = emd(hi + lo)
    inner = slice(N // 10, N - N // 10)
    c_hi = np.corrcoef(imfs[0, inner], hi[inner])[0, 1]
    best_lo = max(np.corrcoef(m[inner], lo[inner])[0, 1] for m in imfs[1:])
    assert c_hi > 0.99
    assert best_lo > 0.98


def test_units_do_not_matter():
    x = _rotor_like()
    imfs_m, _ = emd(x)
    imfs_um, _ = emd(x * 1e6)                      # the same signal in micrometres
    assert imfs_m.shape == imfs_um.shape
    np.testing.assert_allclose(imfs_um * 1e-6, imfs_m, rtol=0, atol=1e-9 * 1e-4)


def test_a_static_sag_goes_to_the_residue():
    sag = -2e-4
    x = sag + 1e-4 * np.cos(2 * np.pi * 14.64 * T) + 2e-5 * np.sin(2 * np.pi * 95.5 * T)
    imfs, res = emd(x)
    assert np.abs(res - sag).max() < 0.03 * 1e-4    # within 3 % of the 1X amplitude
    assert np.abs(imfs.mean(axis=1)).max() < 0.03 * 1e-4


def test_constant_signal_has_no_imf():
    imfs, res = emd(np.full(100, 3.5))
    assert imfs.shape == (0, 100)
    np.testing.assert_array_equal(res, 3.5)


@pytest.mark.parametrize("method", ["eemd", "ceemdan"])
def test_noise_assisted_methods_are_seeded(method):
    x = _rotor_like()
    a, _ = emd(x, method=method, trials=6, seed=7)
    b, _ = emd(x, method=method, trials=6, seed=7)
    c, _ = emd(x, method=method, trials=6, seed=8)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.allclose(a, c)


def test_eemd_trials_use_different_noise():
    # The first trial is the EMD of x plus the first draw of the seeded generator (noise
    # width 0.05 of the range of the standardised signal). Were that draw reused in every
    # trial (PyEMD's parallel EEMD), a two-trial ensemble would equal the first trial.
    x = _rotor_like()
    std = x.std()
    s = (x - x.mean()) / std
    first_draw = np.random.RandomState(3).normal(0.0, 0.05 * (s.max() - s.min()), N) * std
    trial1, _ = emd(x + first_draw, max_imf=1)
    one, _ = emd(x, method="eemd", trials=1, seed=3, max_imf=1)
    two, _ = emd(x, method="eemd", trials=2, seed=3, max_imf=1)
    scale = np.abs(trial1[0]).max()
    np.testing.assert_allclose(one[0], trial1[0], rtol=0, atol=1e-9 * scale)
    assert np.abs(two[0] - trial1[0]).max() > 0.05 * scale


@pytest.mark.parametrize("n", [2, 3, 4, 5, 17, 60])
def test_spline_kernel_equals_scipy_cubic_spline(n):
    rng = np.random.default_rng(n)
    x = np.cumsum(rng.uniform(0.5, 40.0, n)) - 30.0
    y = rng.standard_normal(n)
    t = np.arange(np.ceil(x[0]), np.floor(x[-1]) + 1.0)
    np.testing.assert_allclose(cubic_not_a_knot(x, y, t), CubicSpline(x, y)(t), rtol=0, atol=1e-10)


def test_fast_spline_gives_pyemds_own_decomposition():
    x = _rotor_like(seed=2)
    fast, _ = emd(x, fast_spline=True)
    ref, _ = emd(x, fast_spline=False)
    assert fast.shape == ref.shape
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-9 * np.abs(x).max())


@pytest.mark.parametrize("bad, word", [
    (np.array([1.0, np.nan, 2.0, 3.0]), "NaN"),
    (np.array([1.0, np.inf, 2.0, 3.0]), "inf"),
    (np.array([]), "0 samples"),
    (np.ones((3, 4)), "shape"),
    ("abc", "dtype"),
])
def test_bad_signal_is_one_clear_value_error(bad, word):
    with pytest.raises(ValueError, match="signal") as info:
        emd(bad)
    assert word in str(info.value) and "allowed" in str(info.value)


@pytest.mark.parametrize("fs", [0.0, -5.0, float("nan"), "fast"])
def test_bad_sample_rate(fs):
    with pytest.raises(ValueError, match=r"fs = .* allowed a finite number > 0"):
        hht(np.sin(np.arange(100.0)), fs)


@pytest.mark.parametrize("kwargs, name", [({"method": "vmd"}, "method"), ({"max_imf": 0}, "max_imf"),
                                          ({"max_sifts": 0}, "max_sifts"), ({"spline_kind": "bezier"},
                                                                            "spline_kind")])
def test_bad_options_name_themselves(kwargs, name):
    with pytest.raises(ValueError, match=name):
        emd(np.sin(np.arange(200.0) / 5), **kwargs)
