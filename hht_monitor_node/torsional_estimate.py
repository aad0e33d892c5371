"""The torsional natural frequency from the torsional response itself: no model, no configuration.

    est = estimate_torsional_frequency(tors, fs, f_rot, theta)
    est.frequency_hz, est.damping_ratio, est.method, est.confidence

A rub drives the torsional mode by a friction impulse at each contact; between
contacts the mode rings down freely, ``x(t) = A exp(-sigma t) cos(omega_d t + phi)``,
so the free decay gives its frequency (and damping) directly. Two estimators:

``ring_down``
    The torsional signal without its low orders (mean and every order below
    ``min_order`` = 2.5X, projected out on the shaft angle), its analytic signal
    (FFT, no end padding: :func:`~hht_monitor_node.hht.hilbert.amplitude_phase_frequency`),
    the envelope smoothed over 1/8 revolution. Every stretch
    at least 1/8 revolution long over which the log-envelope falls is a free decay:
    a least-squares line through the unwrapped phase gives ``omega_d``, one through the
    log-envelope ``sigma``; ``omega_n = sqrt(omega_d^2 + sigma^2)``,
    ``zeta = sigma / omega_n``. The estimate is the energy-weighted median over the
    decays; ``agreement`` is the energy share of the decays within 5 % of it. The damping
    is indicative only: removing the low orders also removes part of the ring's own
    quasi-static response, which bends the envelope (on a kicked mode of 2 % the estimate
    is 2-4 %); the frequency, from the phase, is within 0.5 %.
``order_peak``
    The strongest synchronous line of the torsional order spectrum at or above
    ``min_order``, refined by a parabola through the log power of it and its
    neighbours one order apart where both neighbours stand above the window's noise
    floor (``REFINE_NOISE_FACTOR`` x the mean power of the non-synchronous bins, and
    ``REFINE_REL_FLOOR`` of the peak); else the line's own order. In a periodic steady
    state the ring shows as the lines next to the natural frequency (a mode at 6.5X as
    6X and 7X).

:func:`estimate_torsional_frequency` takes the ring-down when at least ``min_agreement``
(0.5) of its decay energy agrees and it lies within one order of the order peak, else
the order peak. On the tuning seed of the evaluation space (rub windows, 30 dB) the
ring-down is within 0.2 % of the modal value in half the windows and within 3 % in 90 %
(the order peak: 1.8 % and 6 %); docs/detector.md has the figures of the report seed.

Without a rub there is nothing ringing: the estimate then finds the largest high-order
line (a crack harmonic, noise) and ``high_share`` (the torsional variance at and above
``min_order``, above the noise floor) says how little there is. The detector uses the
features built on the estimate, never the estimate alone.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numba as nb
import numpy as np
from numba import types as nt
from scipy.ndimage import uniform_filter1d

from .hht import moments
from .hht.hilbert import amplitude_phase_frequency
from .orders import OrderBasis, OrderSpectrum, order_spectrum, phasors, remove_orders

__all__ = ["TorsionalEstimate", "ring_down", "order_peak", "estimate_torsional_frequency", "MIN_ORDER"]

#: the torsional mode is searched at and above this order (below it: the crack's 1X and 2X)
MIN_ORDER = 2.5
#: the order peak is refined only with both neighbours above the noise floor: this many times the mean
#: power of the window's non-synchronous bins, and above this share of the peak's power (what a
#: noise-free window leaves in a bin is rounding, ~1e-30 of the peak: a parabola through it means nothing)
REFINE_NOISE_FACTOR = 4.0
REFINE_REL_FLOOR = 1e-10


@dataclass(frozen=True)
class TorsionalEstimate:
    """An estimate of the first torsional natural frequency from one window."""

    frequency_hz: float          # nan when nothing was found
    order: float                 # frequency_hz / f_rot
    method: str                  # "ring_down", "order_peak" or "none"
    damping_ratio: float         # from the ring-down (nan otherwise)
    agreement: float             # ring-down: energy share of the decays within 5 % of the estimate
    decays: int                  # ring-down: number of free decays found
    high_share: float            # torsional variance share at >= MIN_ORDER above the noise floor
    ring_down_hz: float          # both estimators' values, for the record
    order_peak_hz: float

    @property
    def found(self) -> bool:
        return math.isfinite(self.frequency_hz)

    def as_dict(self) -> dict:
        return asdict(self)


@nb.njit(nt.int64(nt.boolean[::1], nt.int64, nt.float64, nt.float64, nt.float64[::1], nt.float64[::1],
                  nt.float64[::1], nt.float64[:, ::1]), cache=True, fastmath=False)
def _decays(falling, m, min_len, fs, ph, la, a, out):
    """The free decays: each run of ``falling`` samples in ``[m, n - m)`` at least ``min_len`` long
    whose least-squares phase slope is > 0 and log-envelope slope <= 0; ``out[:, i]`` = (natural
    frequency Hz, damping ratio, energy) of the i-th; returns their count."""
    n = falling.size
    k = 0
    i = m
    while i < n - m:
        if not falling[i]:
            i += 1
            continue
        j = i
        while j < n - m and falling[j]:
            j += 1
        if j - i >= min_len:
            tm = 0.0
            for q in range(i, j):
                tm += q / fs
            tm /= j - i
            d = sp = sl = e = 0.0
            for q in range(i, j):
                tt = q / fs - tm
                d += tt * tt
                sp += tt * ph[q]
                sl += tt * la[q]
                e += a[q] * a[q]
            wd = sp / d                                   # least-squares slopes
            sig = -sl / d
            if wd > 0 and sig >= 0:
                wn = math.hypot(wd, sig)
                out[0, k] = wn / (2 * math.pi)
                out[1, k] = sig / wn
                out[2, k] = e
                k += 1
        i = j
    return k


def ring_down(torsional, fs: float, f_rot: float, theta, *, min_order: float = MIN_ORDER, n_rev: int = 4,
              phasor_rows: np.ndarray | None = None, components: np.ndarray | None = None
              ) -> tuple[float, float, float, int]:
    """``(frequency_hz, damping_ratio, agreement, decays)`` from the free decays of the torsional
    signal above ``min_order`` (see the module notes); ``(nan, nan, 0, 0)`` if there is none.
    ``phasor_rows``: :func:`~hht_monitor_node.orders.phasors` of ``theta`` if already computed (or its
    :class:`OrderBasis`, and then ``components``: its coefficients of ``torsional`` if already computed)."""
    x = np.asarray(torsional, dtype=np.float64)
    n_low = int(math.ceil(min_order * n_rev)) - 1
    if isinstance(phasor_rows, OrderBasis) and phasor_rows.n_bins >= n_low:
        c = x - moments.mean(x)
        a = (phasor_rows.coefficients(c) if components is None or len(components) < n_low else components)[:n_low]
        if phasor_rows.uniform:                            # the orders are DFT bins: their sum by one FFT
            spec = np.zeros(c.size // 2 + 1, dtype=np.complex128)
            spec[1:n_low + 1] = a * (0.5 * c.size)
            r = c - np.fft.irfft(spec, c.size)
        else:
            E = phasors(theta, n_low, n_rev)
            r = c - np.real(a @ np.conj(E))               # the low orders are orthogonal over whole revolutions
    elif phasor_rows is not None and phasor_rows.shape[0] >= n_low:
        c = x - moments.mean(x)
        E = phasor_rows[:n_low]
        a = (2.0 / c.size) * (E @ c)
        r = c - np.real(a @ np.conj(E))
    else:
        r = remove_orders(x, theta, [k / n_rev for k in range(1, n_low + 1)])
    n = r.size
    spr = fs / f_rot
    if not np.any(r):
        return math.nan, math.nan, 0.0, 0
    amp, ph, _ = amplitude_phase_frequency(r[None, :], fs, pad="none")
    a, ph = amp[0], ph[0]
    la = np.log(np.maximum(uniform_filter1d(a, max(3, int(spr / 8))), 1e-300))
    g = np.empty_like(la)                             # np.gradient(la): central differences, one-sided at the ends
    g[1:-1] = (la[2:] - la[:-2]) / 2.0
    g[0], g[-1] = la[1] - la[0], la[-1] - la[-2]
    falling = g < 0
    m = int(0.1 * n)                                  # keep clear of the window ends (Hilbert end effects)
    out = np.empty((3, n // 2 + 1))
    k = _decays(falling, m, spr / 8, fs, ph, la, a, out)
    if k == 0:
        return math.nan, math.nan, 0.0, 0
    f, d, w = out[0, :k], out[1, :k], out[2, :k]
    o = np.argsort(f)
    k = o[int(np.searchsorted(np.cumsum(w[o]) / w.sum(), 0.5))]
    near = np.abs(f / f[k] - 1.0) < 0.05
    return float(f[k]), moments.median(d[near]), float(w[near].sum() / w.sum()), int(f.size)


def order_peak(spec: OrderSpectrum, f_rot: float, *, min_order: float = MIN_ORDER,
               max_order: float | None = None) -> float:
    """Frequency (Hz) of the strongest synchronous line at or above ``min_order`` (parabolic refinement
    in log power over the lines one order apart); nan if the spectrum has no such line."""
    m = spec.band(min_order, spec.orders[-1] if max_order is None else max_order)
    if not m.any() or not np.all(np.isfinite(spec.power[m])):
        return math.nan
    ks, ps = spec.orders[m], spec.power[m]
    j = int(np.argmax(ps))
    k = float(ks[j])
    nb = [float(spec.at(k - 1.0)), float(ps[j]), float(spec.at(k + 1.0))]
    floor = max(REFINE_NOISE_FACTOR * spec.noise if np.isfinite(spec.noise) else 0.0, REFINE_REL_FLOOR * nb[1])
    if k - 1.0 >= min_order and min(nb[0], nb[2]) > floor:
        l0, l1, l2 = np.log(nb)
        den = l0 - 2 * l1 + l2
        if den < 0:
            k += float(np.clip(0.5 * (l0 - l2) / den, -0.5, 0.5))
    return k * f_rot


def estimate_torsional_frequency(torsional, fs: float, f_rot: float, theta, *, n_rev: int = 4,
                                 max_order: float | None = None, min_order: float = MIN_ORDER,
                                 min_agreement: float = 0.5, spectrum: OrderSpectrum | None = None,
                                 phasor_rows: np.ndarray | None = None) -> TorsionalEstimate:
    """The torsional natural frequency of one window (see the module notes).

    ``theta``: shaft angle per sample (rad, from the keyphasor); ``max_order`` caps the search
    (default ``0.4 fs / f_rot``, at most 40X); ``spectrum``, ``phasor_rows``: the torsional order
    spectrum and the phasors of ``theta`` if already computed.
    """
    hi = min(40.0, 0.4 * fs / f_rot) if max_order is None else float(max_order)
    spec = spectrum if spectrum is not None else order_spectrum(torsional, theta, n_rev, hi)
    fo = order_peak(spec, f_rot, min_order=min_order, max_order=hi)
    comps = spectrum.components[0] if spectrum is not None and len(spectrum.components) == 1 else None
    fr, zeta, agree, nd = ring_down(torsional, fs, f_rot, theta, min_order=min_order, n_rev=n_rev,
                                    phasor_rows=phasor_rows, components=comps)
    high = spec.excess(spec.band(min_order, hi))
    if math.isfinite(fr) and agree >= min_agreement and fr <= hi * f_rot and (
            not math.isfinite(fo) or abs(fr - fo) <= f_rot):
        f, method = fr, "ring_down"
    elif math.isfinite(fo):
        f, method, zeta = fo, "order_peak", math.nan
    else:
        f, method, zeta = math.nan, "none", math.nan
    return TorsionalEstimate(frequency_hz=f, order=f / f_rot if math.isfinite(f) else math.nan, method=method,
                             damping_ratio=zeta, agreement=agree, decays=nd, high_share=high,
                             ring_down_hz=fr, order_peak_hz=fo)
