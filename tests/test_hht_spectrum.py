"""Hilbert-Huang spectrum, marginal spectrum, FFT amplitude and the rotation-order finder."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

try:
    import hht_monitor_node  # noqa: F401
except ModuleNotFoundError:          # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hht_monitor_node.hht import (
    fft_spectrum,
    fft_window_for,
    find_orders,
    hht,
    hilbert_spectrum,
    marginal_spectrum,
    order_label,
    spectral_peaks,
)

FR = 14.64
FS = 360 * FR
N = 1440
T = np.arange(N) / FS


def _orders(x, fs=FS, window="boxcar"):
    f, a = fft_spectrum(x, fs, window=window)
    return [p.label for p in find_orders(f, a, FR)]


def test_hhs_puts_a_constant_tone_in_one_bin_with_energy_a2_over_2():
    a = np.full((1, 500), 2.0)
    f = np.full((1, 500), 100.0)
    hs = hilbert_spectrum(a, f, 1000.0, f_max=500.0, n_freq=100)       # 5 Hz bins
    assert hs.energy.shape == (500, 100)
    assert hs.energy.sum() == pytest.approx(500 * 2.0 ** 2 / 2)
    col = np.nonzero(hs.energy.sum(axis=0))[0]
    assert col.tolist() == [20] and hs.freq_edges_hz[20] <= 100.0 < hs.freq_edges_hz[21]
    freq, h = marginal_spectrum(hs)
    assert h.sum() == pytest.approx(1000.0) and freq[20] == pytest.approx(102.5)


def test_hhs_time_bins_and_out_of_range_samples():
    a = np.ones((2, 10))
    f = np.vstack([np.full(10, 50.0), np.r_[np.full(5, -3.0), np.full(5, 600.0)]])  # 2nd IMF: out of range
    hs = hilbert_spectrum(a, f, 1000.0, f_max=500.0, n_freq=10, time_bin=4)
    assert hs.energy.shape == (3, 10)
    np.testing.assert_allclose(hs.energy[:, 1], [2.0, 2.0, 1.0])       # 4, 4 and 2 samples of 0.5
    assert hs.energy.sum() == pytest.approx(5.0)


@pytest.mark.parametrize("time_bin, f_min, masked", [(1, 0.0, False), (3, 12.5, True), (7, 0.0, True)])
def test_hhs_cells_are_sums_of_their_samples_energy(time_bin, f_min, masked):
    """Each cell is the sum of a^2 / 2 over its samples (an independent accumulation, ``np.add.at`` over the
    samples in row-major order: the same sums to the bit), samples with a negative, NaN, infinite or
    out-of-range IF left out, masked ones counted as 0."""
    rng = np.random.default_rng(time_bin)
    k, n, n_freq, f_max = 5, 301, 40, 500.0
    a = rng.random((k, n)) * 3.0
    f = rng.uniform(-50.0, 560.0, (k, n))
    f[0, :7] = [np.nan, np.inf, -np.inf, f_min, f_max, -0.0, np.nextafter(f_max, 0.0)]
    mask = rng.random(n) < 0.8 if masked else None
    hs = hilbert_spectrum(a, f, 1000.0, f_max=f_max, n_freq=n_freq, time_bin=time_bin, mask=mask, f_min=f_min)
    want = np.zeros((-(-n // time_bin), n_freq))
    for r in range(k):
        for i in range(n):
            with np.errstate(invalid="ignore"):
                b = np.floor((f[r, i] - f_min) / (f_max - f_min) * n_freq)
            if np.isfinite(b) and 0 <= b < n_freq and f[r, i] >= 0.0:
                e = 0.5 * a[r, i] * a[r, i] * (1.0 if mask is None or mask[i] else 0.0)
                np.add.at(want, (i // time_bin, int(b)), e)
    np.testing.assert_array_equal(hs.energy, want)
    assert want.sum() > 0


def test_hhs_total_energy_matches_the_imf_energy():
    x = np.sin(2 * np.pi * 95.5 * T) + 0.5 * np.cos(2 * np.pi * FR * T) + 0.2 * np.sin(2 * np.pi * 400 * T)
    r = hht(x, FS)
    hs = r.spectrum()                      # 0 .. fs/2: every sample with a positive IF
    inside = (r.frequency >= 0).mean()
    assert inside > 0.99
    assert hs.energy.sum() == pytest.approx(r.energy.sum(), rel=0.03)
    assert r.energy.sum() == pytest.approx(np.sum((x - x.mean()) ** 2), rel=0.03)


def test_normalised_axis_is_f_over_fs():
    hs = hilbert_spectrum(np.ones((1, 8)), np.full((1, 8), 10.0), FS, f_max=0.01 * FS, n_freq=10)
    np.testing.assert_allclose(hs.freq_norm, hs.freq_hz / FS)
    assert hs.freq_edges_norm[-1] == pytest.approx(0.01)
    assert FR / FS == pytest.approx(0.0028, abs=5e-5)                 # the paper's 1X


def test_fft_amplitude_reads_the_tone_amplitude():
    x = 3.0 + 1.5 * np.cos(2 * np.pi * 3 * FR * T + 0.3) + 0.25 * np.sin(2 * np.pi * FR * T)
    f, a = fft_spectrum(x, FS)
    assert f[1] == pytest.approx(FS / N)
    assert a[12] == pytest.approx(1.5, abs=1e-9) and a[4] == pytest.approx(0.25, abs=1e-9)
    assert a[0] == pytest.approx(0.0, abs=1e-9)                       # mean removed


@pytest.mark.parametrize("amps, expected", [
    ({1: 1.0}, ["1X"]),
    ({1: 1.0, 2: 0.3, 3: 0.1}, ["1X", "2X", "3X"]),
    ({1: 1.0, 3: 0.2}, ["1X", "3X"]),
    ({0.5: 0.4, 1: 1.0}, ["1/2X", "1X"]),
    ({0.5: 0.1, 1: 1.0, 1.5: 0.05, 2: 0.2}, ["1/2X", "1X", "3/2X", "2X"]),
    ({1: 0.2, 2: 1.0, 7: 0.3}, ["1X", "2X", "7X"]),
])
def test_order_finder_names_the_orders(amps, expected):
    rng = np.random.default_rng(1)
    x = sum(a * np.cos(2 * np.pi * o * FR * T + rng.uniform(0, 6)) for o, a in amps.items())
    assert _orders(x + 1e-3 * rng.standard_normal(N)) == expected


@pytest.mark.parametrize("n", [1500, 1333])
def test_order_finder_off_whole_revolutions_uses_hann(n):
    t = np.arange(n) / FS
    x = np.cos(2 * np.pi * FR * t) + 0.3 * np.cos(4 * np.pi * FR * t + 1) + 0.1 * np.cos(6 * np.pi * FR * t + 2)
    assert fft_window_for(n, FS, FR) == "hann" and fft_window_for(N, FS, FR) == "boxcar"
    assert _orders(x, window=fft_window_for(n, FS, FR)) == ["1X", "2X", "3X"]


def test_a_non_synchronous_peak_is_labelled_by_its_ratio():
    t = np.arange(16 * 360) / FS                           # sixteen revolutions: 1/16-order bins
    x = np.cos(2 * np.pi * FR * t) + 0.5 * np.sin(2 * np.pi * 95.5 * t)
    f, a = fft_spectrum(x, FS, window="hann")
    peaks = spectral_peaks(f, a, FR)
    assert [(p.label, p.synchronous) for p in peaks] == [("1X", True), ("6.52X", False)]
    assert peaks[1].freq_hz == pytest.approx(95.5, abs=0.1)
    assert [p.label for p in find_orders(f, a, FR)] == ["1X"]


def test_order_labels():
    assert [order_label(o) for o in (0.5, 1, 1.5, 2, 3, 1 / 3)] == ["1/2X", "1X", "3/2X", "2X", "3X", "1/3X"]
    assert order_label(95.5 / FR) == "6.52X"


@pytest.mark.parametrize("call, name", [
    (lambda: fft_spectrum([1.0, np.nan, 2.0], FS), "x"),
    (lambda: fft_spectrum(np.ones(8), 0), "fs"),
    (lambda: hilbert_spectrum(np.ones((1, 4)), np.ones((1, 5)), FS), "amplitude"),
    (lambda: hilbert_spectrum(np.ones((1, 4)), np.ones((1, 4)), FS, n_freq=0), "n_freq"),
    (lambda: find_orders(np.arange(8.0), np.ones(8), -1.0), "f_rot"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_the_band_energy_of_each_sample():
    """The energy a^2 of the IMF samples whose IF lies in a band, per sample (the burst and ring-band features'
    input): the masked sum over the IMFs as numpy writes it, to the bit; a NaN IF is in no band."""
    from hht_monitor_node.hht._hhs_bins import band_energy
    rng = np.random.default_rng(4)
    a, f = rng.random((6, 500)) * 2.0, rng.uniform(0.0, 300.0, (6, 500))
    f[2, ::7] = np.nan
    f[1, 3], f[4, 5] = 40.0, 120.0                   # on the band's edges: inside
    out = np.zeros(500)
    band_energy(a, f, 40.0, 120.0, out)
    with np.errstate(invalid="ignore"):
        want = np.sum(np.where((f >= 40.0) & (f <= 120.0), a ** 2, 0.0), axis=0)
    np.testing.assert_array_equal(out, want)
    assert out[3] >= a[1, 3] ** 2 and out[5] >= a[4, 5] ** 2
