"""Spectra: Hilbert-Huang spectrum, marginal spectrum, FFT amplitude and rotation orders.

Hilbert-Huang spectrum (Huang et al. 1998, here in energy form)::

    H(t, f) = sum_i  a_i(t)^2 / 2   over the IMFs whose f_i(t) falls in bin f

With the factor 1/2, ``H.sum()`` equals the IMF energy ``sum_i sum_t c_i(t)^2``
(for c = a cos(theta), the mean of c^2 is a^2 / 2), so the map reads in the
signal's units squared, summed over the samples of each time bin. Samples whose
IF is negative or outside ``[f_min, f_max)`` fall outside the map.

Marginal spectrum: h(f) = sum_t H(t, f), the discrete form of h(w) = integral H(w, t) dt.

FFT amplitude spectrum: single-sided, scaled so a tone A cos(2 pi f t) reads A
at its bin; with a rectangular window and a window of whole revolutions every
rotation order falls exactly on a bin (four revolutions: order k at bin 4k).
:func:`find_orders` names the peaks at k * f_rot (1/2X, 1X, 2X, ...).
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy.signal import get_window

from ._checks import check_positive_int, check_rate, check_signal
from ._hhs_bins import bin_energy

__all__ = ["HilbertSpectrum", "hilbert_spectrum", "marginal_spectrum", "fft_spectrum", "fft_window_for",
           "order_label", "Peak", "spectral_peaks", "find_orders", "DEFAULT_ORDERS"]

#: 1/2X, 1X, 3/2X, ... 10X, then 11X ... 100X
DEFAULT_ORDERS = tuple(k / 2 for k in range(1, 21)) + tuple(float(k) for k in range(11, 101))


@dataclass(frozen=True)
class HilbertSpectrum:
    """Energy map ``energy[time_bin, freq_bin]`` (signal units squared) and its axes."""

    energy: np.ndarray
    time_s: np.ndarray          # bin centres
    freq_edges_hz: np.ndarray   # n_freq + 1 edges
    fs: float

    @property
    def freq_hz(self) -> np.ndarray:
        e = self.freq_edges_hz
        return 0.5 * (e[1:] + e[:-1])

    @property
    def freq_norm(self) -> np.ndarray:
        """Bin centres as f / fs (the paper's axis: 1X = 14.64 / 5270.4 = 0.0028)."""
        return self.freq_hz / self.fs

    @property
    def freq_edges_norm(self) -> np.ndarray:
        return self.freq_edges_hz / self.fs


def hilbert_spectrum(amplitude, frequency, fs: float, *, f_max: float | None = None,
                     n_freq: int = 200, time_bin: int = 1, mask=None, f_min: float = 0.0) -> HilbertSpectrum:
    """Bin the IMFs' instantaneous energy a^2/2 on a time x frequency grid.

    Parameters
    ----------
    amplitude, frequency : array_like, shape (k, n)
        Instantaneous amplitude and frequency (Hz) of k IMFs.
    fs : float
        Sample rate, Hz.
    f_max : float, optional
        Upper edge of the frequency axis (default fs / 2).
    n_freq : int
        Frequency bins between ``f_min`` and ``f_max``.
    time_bin : int
        Samples per time bin.
    mask : array_like of bool, shape (n,), optional
        Only samples where True contribute (e.g. the interior mask).
    f_min : float
        Lower edge of the frequency axis (default 0; e.g. half a bin to centre
        the bins on rotation orders).
    """
    fs = check_rate(fs, "fs")
    a = np.atleast_2d(np.asarray(amplitude, dtype=np.float64))
    f = np.atleast_2d(np.asarray(frequency, dtype=np.float64))
    if a.shape != f.shape:
        raise ValueError(f"amplitude has shape {a.shape} but frequency has {f.shape}: allowed equal shapes")
    n_freq = check_positive_int(n_freq, "n_freq")
    time_bin = check_positive_int(time_bin, "time_bin")
    f_max = fs / 2.0 if f_max is None else check_rate(f_max, "f_max")
    if isinstance(f_min, bool) or not isinstance(f_min, (int, float)) or not 0.0 <= f_min < f_max:
        raise ValueError(f"f_min = {f_min!r} is invalid: allowed a number in [0, f_max = {f_max:g})")
    n = a.shape[1]
    n_t = max(1, -(-n // time_bin))
    edges = np.linspace(float(f_min), f_max, n_freq + 1)
    m = np.ones(n, dtype=bool) if mask is None else np.ascontiguousarray(mask, dtype=bool)
    if m.shape != (n,):
        raise ValueError(f"mask has shape {m.shape}: allowed ({n},)")
    energy = np.zeros((n_t, n_freq))
    bin_energy(a, f, float(f_min), float(f_max), n_freq, time_bin, m, mask is not None, energy)
    centres = (np.arange(n_t) * time_bin + 0.5 * (min(time_bin, n) - 1)) / fs
    return HilbertSpectrum(energy=energy, time_s=centres, freq_edges_hz=edges, fs=fs)


def marginal_spectrum(hs: HilbertSpectrum) -> tuple[np.ndarray, np.ndarray]:
    """h(f) = sum over time of H(t, f): (bin centres in Hz, energy per bin)."""
    return hs.freq_hz, hs.energy.sum(axis=0)


def fft_spectrum(x, fs: float, *, window: str = "boxcar", detrend: bool = True
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided FFT amplitude spectrum: A cos(2 pi f0 t) reads A at bin f0.

    ``detrend`` removes the mean first (the static sag would dominate bin 0).
    Returns (frequency in Hz, amplitude in the signal's units).
    """
    a = check_signal(x, "x", min_len=2)
    fs = check_rate(fs, "fs")
    if detrend:
        a = a - a.mean()
    w = get_window(window, a.size, fftbins=True)
    amp = np.abs(np.fft.rfft(a * w)) * (2.0 / w.sum())
    amp[0] *= 0.5
    if a.size % 2 == 0:
        amp[-1] *= 0.5
    return np.fft.rfftfreq(a.size, 1.0 / fs), amp


def fft_window_for(n: int, fs: float, f_rot: float, tol: float = 0.01) -> str:
    """"boxcar" when ``n`` samples hold a whole number of revolutions (every order on a bin, no
    leakage), else "hann" (leakage of a strong order would otherwise hide a weak neighbour)."""
    revs = n * check_rate(f_rot, "f_rot") / check_rate(fs, "fs")
    return "boxcar" if abs(revs - round(revs)) <= tol and round(revs) >= 1 else "hann"


def order_label(order: float) -> str:
    """'1X', '2X', '1/2X', '3/2X'; non-rational ratios as '6.52X'."""
    fr = Fraction(float(order)).limit_denominator(6)
    if abs(float(fr) - order) < 1e-9 and fr > 0:
        return f"{fr.numerator}X" if fr.denominator == 1 else f"{fr.numerator}/{fr.denominator}X"
    return f"{order:.2f}X"


@dataclass(frozen=True)
class Peak:
    """One FFT peak: label ('2X' or '6.52X'), order (f / f_rot), frequency, amplitude, synchronous."""

    label: str
    order: float
    freq_hz: float
    amplitude: float
    synchronous: bool

    def as_dict(self) -> dict:
        return {"label": self.label, "order": round(self.order, 4), "freq_hz": round(self.freq_hz, 4),
                "amplitude": self.amplitude, "synchronous": self.synchronous}


def _local_maxima(amp: np.ndarray) -> np.ndarray:
    left = np.r_[-np.inf, amp[:-1]]
    right = np.r_[amp[1:], -np.inf]
    idx = np.nonzero((amp >= left) & (amp >= right) & (amp > 0))[0]
    return idx[idx > 0]                                  # never the DC bin


def spectral_peaks(freq, amp, f_rot: float, *, orders=DEFAULT_ORDERS, rel_threshold: float = 0.02,
                   floor_factor: float = 5.0, tol_orders: float = 0.02, max_other: int = 5) -> list[Peak]:
    """Significant FFT peaks, each named by rotation order.

    A peak is a local maximum at least ``rel_threshold`` times the largest one
    and ``floor_factor`` times the median amplitude (the noise floor); its
    frequency is refined by a parabola through the log amplitudes of the three
    bins around it. A peak within ``tol_orders`` (or a quarter bin, whichever is
    larger) of a candidate order in ``orders`` is synchronous and takes that
    order's label; at most ``max_other`` of the strongest others are kept,
    labelled by their ratio. Sorted by frequency.
    """
    f = np.asarray(freq, dtype=np.float64)
    a = np.asarray(amp, dtype=np.float64)
    f_rot = check_rate(f_rot, "f_rot")
    if f.shape != a.shape or f.ndim != 1 or f.size < 3:
        raise ValueError(f"freq and amp have shapes {f.shape}, {a.shape}: allowed equal 1-D shapes, >= 3 bins")
    idx = _local_maxima(a)
    if idx.size == 0:
        return []
    top = a[idx].max()
    floor = floor_factor * float(np.median(a[1:]))
    idx = idx[(a[idx] >= rel_threshold * top) & (a[idx] > floor)]
    df = f[1] - f[0]
    tol_hz = max(tol_orders * f_rot, 0.25 * df)
    cand = np.asarray(sorted(orders), dtype=np.float64)
    la = np.log(np.maximum(a, np.finfo(float).tiny))
    sync, other = {}, []
    for i in idx:
        fi = f[i]
        if 0 < i < a.size - 1:
            den = la[i - 1] - 2.0 * la[i] + la[i + 1]
            if den < 0:
                fi += df * float(np.clip(0.5 * (la[i - 1] - la[i + 1]) / den, -0.5, 0.5))
        k = int(np.argmin(np.abs(cand * f_rot - fi)))
        if abs(cand[k] * f_rot - fi) <= tol_hz:
            if k not in sync or a[i] > sync[k][1]:
                sync[k] = (fi, a[i])
        else:
            other.append((fi, a[i]))
    peaks = [Peak(order_label(cand[k]), float(cand[k]), float(fi), float(ai), True) for k, (fi, ai) in sync.items()]
    other = sorted(other, key=lambda p: -p[1])[:max_other]
    peaks += [Peak(order_label(fi / f_rot), float(fi / f_rot), float(fi), float(ai), False) for fi, ai in other]
    return sorted(peaks, key=lambda p: p.freq_hz)


def find_orders(freq, amp, f_rot: float, **kwargs) -> list[Peak]:
    """The synchronous peaks of :func:`spectral_peaks` (1/2X, 1X, 2X, ...), sorted by order."""
    return [p for p in spectral_peaks(freq, amp, f_rot, **kwargs) if p.synchronous]
