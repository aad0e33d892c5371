"""Hilbert-Huang transform: EMD (PyEMD), Hilbert spectral analysis (scipy), spectra.

    from hht_monitor_node.hht import hht
    r = hht(x, fs)                       # HHTResult: imfs, residue, amplitude, phase, frequency, interior
    hs = r.spectrum(f_max=200.0)         # HilbertSpectrum: energy[time, freq], freq_hz, freq_norm
    f, a = fft_spectrum(x, fs); find_orders(f, a, f_rot)   # [Peak('1X', ...), Peak('2X', ...)]

Modules: ``emd`` (decomposition), ``hilbert`` (instantaneous amplitude, phase,
frequency, end treatment), ``spectrum`` (HHS, marginal, FFT orders),
``transform`` (``hht`` and ``HHTResult``).
"""
from .emd import DEFAULT_MAX_SIFTS, DEFAULT_S_NUMBER, METHODS, SPLINE_KINDS, emd
from .hilbert import (
                      DEFAULT_EDGE_FRACTION,
                      PAD_MODES,
                      analytic_signal,
                      instantaneous_amplitude,
                      instantaneous_frequency,
                      instantaneous_phase,
                      interior_mask,
)
from .spectrum import (
                      DEFAULT_ORDERS,
                      HilbertSpectrum,
                      Peak,
                      fft_spectrum,
                      fft_window_for,
                      find_orders,
                      hilbert_spectrum,
                      marginal_spectrum,
                      order_label,
                      spectral_peaks,
)
from .transform import HHTResult, hht, hht_many, warmup

__all__ = [
    "emd", "METHODS", "SPLINE_KINDS", "DEFAULT_S_NUMBER", "DEFAULT_MAX_SIFTS",
    "analytic_signal", "instantaneous_amplitude", "instantaneous_phase", "instantaneous_frequency",
    "interior_mask", "PAD_MODES", "DEFAULT_EDGE_FRACTION",
    "HilbertSpectrum", "hilbert_spectrum", "marginal_spectrum", "fft_spectrum", "fft_window_for", "order_label",
    "Peak", "spectral_peaks", "find_orders", "DEFAULT_ORDERS",
    "HHTResult", "hht", "hht_many", "warmup",
]
