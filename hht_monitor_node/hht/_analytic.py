"""Numba kernels of the Hilbert stage: the mirror padding, the quadrature filter, amplitude / phase / IF.

- :func:`mirror_pad`: each row extended at both ends by even reflection about its
  first / last local extremum (``hilbert.py`` explains the end treatment), written
  into a preallocated array. The samples are those of ``numpy.pad`` with mode
  ``"reflect"`` (about a sample) or ``"symmetric"`` (about the half sample beside
  it), a pad longer than the row reflecting again as numpy's does.
- :func:`quadrature`: on the ``rfft`` of a row, the spectrum of its Hilbert transform
  (-j on the positive frequencies, 0 at DC and Nyquist), in place: ``irfft`` of it is
  the imaginary part of ``scipy.signal.hilbert``'s analytic signal.
- :func:`polar`: amplitude ``sqrt(re^2 + im^2)`` (``hypot`` where the squares would over- or
  underflow), phase ``atan2`` unwrapped as ``numpy.unwrap``
  does (the same wrapped differences, corrections summed left to right), IF as
  ``numpy.gradient`` of the phase (central differences, one-sided at the ends) times
  ``fs / 2 pi``, in one pass per row.

``cache=True``, ``fastmath`` off; nothing allocates.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types as nt

F1, F2, A2, i8, f8, b1 = nt.float64[::1], nt.float64[:, ::1], nt.float64[:, :], nt.int64, nt.float64, nt.boolean

__all__ = ["mirror_pad", "quadrature", "polar"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@nb.njit(f8(F1, i8, i8, i8, b1, b1), cache=True, fastmath=False)
def _reflected(x, base, length, q, symmetric, forward):
    """The sample ``q`` >= 1 places beyond one end of ``x[base:base + length]`` (forward: past its
    last sample, else before its first), reflected about that end sample (or about the half sample
    beyond it when ``symmetric``), periodically when ``q`` exceeds the core."""
    if symmetric:
        per = 2 * length
        r = (q - 1) % per
        i = r if r < length else per - 1 - r
    else:
        per = 2 * (length - 1)
        r = q % per
        i = r if r <= length - 1 else per - r
    return x[base + length - 1 - i] if forward else x[base + i]


@nb.njit(f8(F1, i8), cache=True, fastmath=False)
def _vertex_offset(x, e):
    den = x[e - 1] - 2.0 * x[e] + x[e + 1]
    return 0.0 if den == 0.0 else 0.5 * (x[e - 1] - x[e + 1]) / den


@nb.njit(nt.void(F2, i8, F2), cache=True, fastmath=False)
def mirror_pad(rows, m, out):
    """``out[r] = [m samples before, rows[r], m samples after]`` (``out`` shape (k, n + 2 m))."""
    k, n = rows.shape
    for r in range(k):
        x = rows[r]
        first, last = -1, -1
        for i in range(1, n - 1):
            d1 = x[i] - x[i - 1]
            d2 = x[i + 1] - x[i]
            if (d1 > 0.0 and d2 <= 0.0) or (d1 < 0.0 and d2 >= 0.0):
                if first < 0:
                    first = i
                last = i
        for i in range(n):
            out[r, m + i] = x[i]
        if first < 0 or first == last:                 # fewer than two extrema: about the end samples
            for p in range(m):
                out[r, p] = _reflected(x, 0, n, m - p, False, False)
                out[r, m + n + p] = _reflected(x, 0, n, p + 1, False, True)
            continue
        d = _vertex_offset(x, first)
        sym = abs(d) > 0.25
        start = first if not sym or d < 0.0 else first + 1
        for p in range(m):                             # pad of start + m before x[start:], its first m
            out[r, p] = _reflected(x, start, n - start, start + m - p, sym, False)
        d = _vertex_offset(x, last)
        sym = abs(d) > 0.25
        stop = last + 1 if not sym or d > 0.0 else last
        for p in range(m):                             # pad of n - stop + m after x[:stop], its last m
            out[r, m + n + p] = _reflected(x, 0, stop, n - stop + 1 + p, sym, True)


@nb.njit(nt.void(nt.complex128[:, ::1], i8), cache=True, fastmath=False)
def quadrature(spec, n):
    """The rfft ``spec`` (k, n // 2 + 1) of k real rows of length n -> that of their Hilbert transforms."""
    k, h = spec.shape
    for r in range(k):
        spec[r, 0] = 0.0
        for i in range(1, h):
            v = spec[r, i]
            spec[r, i] = complex(v.imag, -v.real)
        if n % 2 == 0:
            spec[r, h - 1] = 0.0


@nb.njit(f8(f8, f8), cache=True, fastmath=False)
def _modulus(x, y):
    """``|x + j y|``: ``sqrt(x^2 + y^2)`` (within one rounding of ``hypot``, a quarter of its time) where the
    squares neither overflow nor lose digits to underflow, else ``hypot``."""
    s = x * x + y * y
    if 1e-290 < s < 1e290:
        return math.sqrt(s)
    return math.hypot(x, y)


@nb.njit(nt.void(A2, A2, f8, F2, F2, F2), cache=True, fastmath=False)
def polar(re, im, c, amp, phase, freq):
    """Amplitude, unwrapped phase (rad) and ``c`` x d phase / d sample of ``re + j im`` (rows)."""
    k, n = re.shape
    for r in range(k):
        prev = math.atan2(im[r, 0], re[r, 0])
        phase[r, 0] = prev
        amp[r, 0] = _modulus(re[r, 0], im[r, 0])
        cum = 0.0
        for i in range(1, n):
            a = math.atan2(im[r, i], re[r, i])
            amp[r, i] = _modulus(re[r, i], im[r, i])
            dd = a - prev
            if not abs(dd) < _PI:
                mod = np.fmod(dd + _PI, _TWO_PI)     # numpy's mod: the sign of the divisor
                if mod < 0.0:
                    mod += _TWO_PI
                elif mod == 0.0:
                    mod = 0.0
                ddmod = mod - _PI
                if ddmod == -_PI and dd > 0.0:
                    ddmod = _PI
                cum += ddmod - dd
            phase[r, i] = a + cum
            prev = a
        if n < 2:
            freq[r, 0] = 0.0
            continue
        freq[r, 0] = (phase[r, 1] - phase[r, 0]) * c
        for i in range(1, n - 1):
            freq[r, i] = (phase[r, i + 1] - phase[r, i - 1]) / 2.0 * c
        freq[r, n - 1] = (phase[r, n - 1] - phase[r, n - 2]) * c
