"""Hilbert transform of IMFs: instantaneous amplitude, phase and frequency.

For each IMF c(t) the analytic signal is (Huang et al. 1998)::

    H[c](t) = (1 / pi) P.V. integral c(s) / (t - s) ds
    z(t) = c(t) + j H[c](t) = a(t) exp(j theta(t)),    f(t) = (1 / 2 pi) d theta / dt

computed with :func:`scipy.signal.hilbert` (FFT, so the window is treated as one
period of a periodic signal).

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
from scipy.signal import hilbert

from ._checks import check_rate

__all__ = ["PAD_MODES", "analytic_signal", "instantaneous_amplitude", "instantaneous_phase",
           "instantaneous_frequency", "interior_mask", "DEFAULT_EDGE_FRACTION"]

PAD_MODES = ("mirror", "none")
DEFAULT_EDGE_FRACTION = 0.10


def _extrema(x: np.ndarray) -> np.ndarray:
    d = np.diff(x)
    return np.nonzero((d[:-1] > 0) & (d[1:] <= 0) | (d[:-1] < 0) & (d[1:] >= 0))[0] + 1


def _vertex_offset(x: np.ndarray, e: int) -> float:
    """Sub-sample offset of the parabola through x[e-1], x[e], x[e+1]."""
    den = x[e - 1] - 2.0 * x[e] + x[e + 1]
    return 0.0 if den == 0.0 else 0.5 * (x[e - 1] - x[e + 1]) / den


def _reflect(x: np.ndarray, e: int, m: int, left: bool) -> np.ndarray:
    """m samples continuing x past one end by reflection about extremum e."""
    d = _vertex_offset(x, e)
    if left:
        mode, start = ("reflect", e) if abs(d) <= 0.25 else ("symmetric", e if d < 0 else e + 1)
        core = x[start:]
        return np.pad(core, (start + m, 0), mode=mode)[:m]
    mode, stop = ("reflect", e + 1) if abs(d) <= 0.25 else ("symmetric", e + 1 if d > 0 else e)
    core = x[:stop]
    return np.pad(core, (0, x.size - stop + m), mode=mode)[-m:]


def _mirror_pad(x: np.ndarray, m: int) -> np.ndarray:
    ext = _extrema(x)
    if ext.size < 2:
        return np.pad(x, m, mode="reflect")
    return np.concatenate((_reflect(x, int(ext[0]), m, True), x, _reflect(x, int(ext[-1]), m, False)))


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
    if a.ndim not in (1, 2) or a.shape[-1] < 1:
        raise ValueError(f"x has shape {a.shape}: allowed (n,) or (k, n) with n >= 1")
    if pad not in PAD_MODES:
        raise ValueError(f"pad = {pad!r} is invalid: allowed one of {', '.join(PAD_MODES)}")
    rows = np.atleast_2d(a)
    n = rows.shape[1]
    if pad == "none" or n < 4:
        return hilbert(a, axis=-1)
    m = n // 2 if pad_len is None else int(pad_len)
    if m < 1:
        raise ValueError(f"pad_len = {pad_len!r} is invalid: allowed an integer >= 1")
    padded = np.stack([_mirror_pad(r, m) for r in rows])
    z = hilbert(padded, axis=-1)[:, m:m + n]
    return z.reshape(a.shape)


def instantaneous_amplitude(z: np.ndarray) -> np.ndarray:
    """a(t) = |z(t)|, the envelope."""
    return np.abs(z)


def instantaneous_phase(z: np.ndarray) -> np.ndarray:
    """theta(t) = unwrapped arg z(t), radians."""
    return np.unwrap(np.angle(z), axis=-1)


def instantaneous_frequency(z: np.ndarray, fs: float) -> np.ndarray:
    """f(t) = (1 / 2 pi) d theta / dt = fs / (2 pi) d theta / dn, Hz; central differences, one-sided at the ends.

    Exact for a constant-frequency phase. Values may be negative where an IMF is
    not monocomponent (a riding wave); they are returned as computed.
    """
    fs = check_rate(fs, "fs")
    theta = instantaneous_phase(z)
    if theta.shape[-1] < 2:
        return np.zeros_like(theta)
    return np.gradient(theta, axis=-1) * (fs / (2.0 * np.pi))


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
