"""Numba kernels of the IMFs' energy binned by instantaneous frequency: the Hilbert-Huang spectrum (each
IMF sample's energy ``a^2 / 2`` added to its (time bin, frequency bin) cell) and the energy ``a^2`` of a
frequency band per sample (:func:`band_energy`).

:func:`bin_energy` visits the samples in the order ``numpy.bincount`` does over the row-major (IMF,
sample) arrays of :func:`~hht_monitor_node.hht.spectrum.hilbert_spectrum`'s numpy form, with the same
bin arithmetic, so each cell's sum is the same sum in the same order (the same bits). A sample with a negative, non-finite or
out-of-range IF is skipped; one outside the mask adds its energy times 0. ``cache=True``, ``fastmath``
off; nothing allocates. :func:`band_energy` sums the IMFs of each sample in row order, as
``np.sum(np.where(band, a ** 2, 0.0), axis=0)`` does.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import types as nt

__all__ = ["bin_energy", "band_energy"]


@nb.njit(nt.void(nt.float64[:, :], nt.float64[:, :], nt.float64, nt.float64, nt.int64, nt.int64,
                 nt.boolean[::1], nt.boolean, nt.float64[:, ::1]), cache=True, fastmath=False)
def bin_energy(a, f, f_min, f_max, n_freq, time_bin, mask, use_mask, out):
    """``out[t, j] += 0.5 a^2`` over the samples of time bin t whose IF falls in frequency bin j
    (``floor((f - f_min) / (f_max - f_min) n_freq)``); ``out`` (n_t, n_freq) holds zeros on entry."""
    k, n = a.shape
    span = f_max - f_min
    for r in range(k):
        for i in range(n):
            fi = f[r, i]
            b = np.floor((fi - f_min) / span * n_freq)
            if not (b >= 0.0 and b < n_freq and fi >= 0.0):      # also false for a NaN bin
                continue
            e = 0.5 * a[r, i] * a[r, i]
            if use_mask:
                e = e * (1.0 if mask[i] else 0.0)               # as numpy's e * mask (a NaN stays NaN)
            out[i // time_bin, int(b)] += e


@nb.njit(nt.void(nt.float64[:, :], nt.float64[:, :], nt.float64, nt.float64, nt.float64[::1]), cache=True,
         fastmath=False)
def band_energy(a, f, lo, hi, out):
    """``out[i] = sum_r a[r, i]^2`` over the IMFs r whose IF ``f[r, i]`` is in [lo, hi]."""
    k, n = a.shape
    for i in range(n):
        s = 0.0
        for r in range(k):
            fi = f[r, i]
            s += a[r, i] * a[r, i] if (fi >= lo and fi <= hi) else 0.0
        out[i] = s
