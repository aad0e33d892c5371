"""Hilbert transform of IMFs: instantaneous amplitude, phase and frequency.

For each IMF c(t) the analytic signal is (Huang et al. 1998)::

    H[c](t) = (1 / pi) P.V. integral c(s) / (t - s) ds
    z(t) = c(t) + j H[c](t) = a(t) exp(j theta(t)),    f(t) = (1 / 2 pi) d theta / dt

computed by the FFT as :func:`scipy.signal.hilbert` does (so the window is treated
as one period of a periodic signal), with the real FFT: the real part is the IMF
itself, the imaginary part the inverse real FFT of -j times its positive
frequencies (:mod:`._analytic`, with the padding and the amplitude / phase / IF
kernels). :func:`amplitude_phase_frequency` gives all three of a set of IMFs in
one pass (what :func:`~hht_monitor_node.hht.hht` uses).

Window ends. ``pad="mirror"`` (default) extends each IMF before the transform by
even reflection about its first and last local extremum, the same end treatment
EMD uses for its envelopes: a locally sinusoidal IMF continues with its phase
unbroken (a reflection about the end sample would fold the phase back and
corrupt the analytic signal near the ends). The reflection axis is the sample
of the extremum or the half-sample next to it, whichever is closer to the
parabolic vertex. Pad length ``pad_len`` defaults to half the window on each
side; the padding is cut off again afterwards. ``pad="none"`` skips padding:
exact when the window holds a whole number of cycles of every component (a
steady-state record of whole revolutions), worst for a non-periodic record.

Either way the first and last few periods are less reliable than the middle:
:func:`interior_mask` marks the samples at least ``edge`` samples from both ends
(default 10 % of the window) for statistics that should ignore the ends.
"""
from __future__ import annotations

import numpy as np
import scipy.fft as sp_fft

from ._analytic import mirror_pad, polar, quadrature
from ._checks import check_rate

__all__ = ["PAD_MODES", "analytic_signal", "amplitude_phase_frequency", "instantaneous_amplitude",
           "instantaneous_phase", "instantaneous_frequency", "interior_mask", "DEFAULT_EDGE_FRACTION"]

PAD_MODES = ("mirror", "none")
DEFAULT_EDGE_FRACTION = 0.10


def _analytic_parts(rows: np.ndarray, pad: str, pad_len: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary part of the analytic signal of each row of ``rows`` (k, n): the rows themselves
    and their Hilbert transform, by the FFT (of the mirror-padded rows, the padding cut off again)."""
    k, n = rows.shape
    m = 0
    if pad == "mirror" and n >= 4:
        m = n // 2 if pad_len is None else int(pad_len)
        if m < 1:
            raise ValueError(f"pad_len = {pad_len!r} is invalid: allowed an integer >= 1")
    if m:
        padded = np.empty((k, n + 2 * m))
        mirror_pad(rows, m, padded)
    else:
        padded = rows
    spec = sp_fft.rfft(padded, axis=-1)
    quadrature(spec, padded.shape[1])
    return rows, sp_fft.irfft(spec, n=padded.shape[1], axis=-1, overwrite_x=True)[:, m:m + n]


def _rows(x, name: str = "x") -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim not in (1, 2) or a.shape[-1] < 1:
        raise ValueError(f"{name} has shape {a.shape}: allowed (n,) or (k, n) with n >= 1")
    return np.ascontiguousarray(np.atleast_2d(a))


def analytic_signal(x, pad: str = "mirror", pad_len: int | None = None) -> np.ndarray:
    """Analytic signal ``x + j H[x]`` of each row of ``x`` (1-D or 2-D, time last).

    Parameters
    ----------
    x : array_like, shape (n,) or (k, n), real
    pad : {"mirror", "none"}
        End treatment, see the module notes.
    pad_len : int, optional
        Samples added at each end for ``"mirror"`` (default ``n // 2``).

    Returns
    -------
    z : ndarray, complex, same shape as ``x``
    """
    a = np.asarray(x, dtype=np.float64)
    rows = _rows(a)
    if pad not in PAD_MODES:
        raise ValueError(f"pad = {pad!r} is invalid: allowed one of {', '.join(PAD_MODES)}")
    re, im = _analytic_parts(rows, pad, pad_len)
    return (re + 1j * im).reshape(a.shape)


def amplitude_phase_frequency(x, fs: float, pad: str = "mirror", pad_len: int | None = None
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Instantaneous amplitude, phase (rad) and frequency (Hz) of each row of ``x`` (k, n): those of
    :func:`analytic_signal` by :func:`instantaneous_amplitude`, :func:`instantaneous_phase` and
    :func:`instantaneous_frequency`, in one pass."""
    fs = check_rate(fs, "fs")
    rows = _rows(x)
    if pad not in PAD_MODES:
        raise ValueError(f"pad = {pad!r} is invalid: allowed one of {', '.join(PAD_MODES)}")
    re, im = _analytic_parts(rows, pad, pad_len)
    amp, ph, freq = np.empty_like(rows), np.empty_like(rows), np.empty_like(rows)
    polar(re, im, fs / (2.0 * np.pi), amp, ph, freq)
    return amp, ph, freq


def instantaneous_amplitude(z: np.ndarray) -> np.ndarray:
    """a(t) = |z(t)|, the envelope."""
    return np.abs(z)


def _polar(z, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    z = np.asarray(z)
    if z.ndim == 0 or z.shape[-1] == 0:
        raise ValueError(f"z has shape {z.shape}: allowed (n,) or (k, n) with n >= 1")
    rows = z.reshape(-1, z.shape[-1])
    re, im = np.ascontiguousarray(rows.real, dtype=np.float64), np.ascontiguousarray(rows.imag, dtype=np.float64)
    out = [np.empty_like(re) for _ in range(3)]
    polar(re, im, c, *out)
    return tuple(o.reshape(z.shape) for o in out)


def instantaneous_phase(z: np.ndarray) -> np.ndarray:
    """theta(t) = unwrapped arg z(t), radians (``numpy.unwrap`` of ``numpy.angle``)."""
    return _polar(z, 1.0)[1]


def instantaneous_frequency(z: np.ndarray, fs: float) -> np.ndarray:
    """f(t) = (1 / 2 pi) d theta / dt = fs / (2 pi) d theta / dn, Hz; central differences, one-sided at the ends.

    Exact for a constant-frequency phase. Values may be negative where an IMF is
    not monocomponent (a riding wave); they are returned as computed.
    """
    fs = check_rate(fs, "fs")
    return _polar(z, fs / (2.0 * np.pi))[2]


def interior_mask(n: int, edge: int | None = None) -> np.ndarray:
    """Boolean mask of samples at least ``edge`` samples from both ends (default 10 % of ``n``)."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n = {n!r} is invalid: allowed an integer >= 0")
    e = int(round(DEFAULT_EDGE_FRACTION * n)) if edge is None else edge
    if isinstance(e, bool) or not isinstance(e, (int, np.integer)) or e < 0:
        raise ValueError(f"edge = {edge!r} is invalid: allowed an integer >= 0 (samples)")
    mask = np.zeros(n, dtype=bool)
    if n > 2 * e:
        mask[e:n - e] = True
    return mask
