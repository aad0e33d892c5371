"""Order tracking over a window of whole revolutions: order components, whirl, order power spectrum.

    theta = shaft_angle_rad(angle_deg)                      # from the keyphasor, 0 at the first sample
    X = order_amplitudes(x, theta, (1, 2, 3))               # complex order components
    fwd, bwd = whirl_components(y, z, theta, (1, 2))        # forward / backward whirl of the orbit y + j z
    s = order_spectrum(x, theta, n_rev=4, max_order=40)     # OrderSpectrum: power share per 1/n_rev order bin

Order components are projections on the shaft angle (order tracking),
``X_k = (2 / N) sum_n (x_n - mean) exp(-j k theta_n)``: over whole revolutions the orders
k / n_rev are orthogonal, so the power of bin k is exact for a signal periodic in the
shaft angle and white noise spreads evenly over all bins. With four revolutions the bins
are quarter orders: a motion that repeats after one revolution (1X, 2X, ...) or after two
(1/2X, 3/2X, ... the period-2 motion of a rub) has no power at the odd quarter orders
(1/4X, 3/4X, 5/4X, ...), which therefore measure the noise floor of the window
(:attr:`OrderSpectrum.noise`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["shaft_angle_rad", "order_amplitudes", "whirl_components", "OrderSpectrum", "order_spectrum",
           "remove_orders", "phasors", "OrderBasis"]


def shaft_angle_rad(shaft_angle_deg, n: int | None = None, fs: float | None = None, f_rot: float | None = None):
    """Shaft angle in radians from 0 at the first sample: the keyphasor angle (wrapped to [0, 360) or
    unwrapped), or, without it, uniform rotation ``2 pi f_rot k / fs`` for ``n`` samples."""
    if shaft_angle_deg is None:
        return 2.0 * np.pi * f_rot * np.arange(n) / fs
    a = np.asarray(shaft_angle_deg, dtype=np.float64)
    a = np.rad2deg(np.unwrap(np.deg2rad(a)))
    return np.deg2rad(a - a[0])


def order_amplitudes(x, theta, orders) -> np.ndarray:
    """Complex order components ``(2/N) sum (x - mean) exp(-j k theta)`` for each k in ``orders``."""
    x = np.asarray(x, dtype=np.float64)
    c = x - x.mean()
    k = np.asarray(orders, dtype=np.float64)[:, None]
    return (2.0 / x.size) * (np.exp(-1j * k * theta[None, :]) @ c)


def whirl_components(y, z, theta, orders) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward whirl components ``Q_{+k}``, ``Q_{-k}`` of the orbit ``y + j z``."""
    q = (np.asarray(y, float) - np.mean(y)) + 1j * (np.asarray(z, float) - np.mean(z))
    k = np.asarray(orders, dtype=np.float64)[:, None]
    fwd = (np.exp(-1j * k * theta[None, :]) @ q) / q.size
    bwd = (np.exp(1j * k * theta[None, :]) @ q) / q.size
    return fwd, bwd


def remove_orders(x, theta, orders) -> np.ndarray:
    """``x`` without its mean and its components at ``orders`` (projected out one after the other)."""
    c = np.asarray(x, dtype=np.float64) - float(np.mean(x))
    for k in orders:
        e = np.exp(-1j * float(k) * theta)
        a = (2.0 / c.size) * (e @ c)
        c = c - np.real(a * np.conj(e))
    return c


@dataclass(frozen=True)
class OrderSpectrum:
    """Power per order bin (orders ``k / n_rev``, k = 1 ..), as a share of the window's variance.

    ``power[i]`` is ``|X|^2 / 2 / var`` at ``orders[i]`` (summed over the channels given);
    ``synchronous`` marks the half and whole orders (periodic after one or two revolutions),
    ``noise`` is the mean power of the other bins (nan when there are none, e.g. two revolutions).
    """

    orders: np.ndarray
    power: np.ndarray
    synchronous: np.ndarray
    noise: float
    n_rev: int

    def at(self, order: float) -> float:
        """Power share at one order (0 when that order is not a bin)."""
        i = np.flatnonzero(np.abs(self.orders - order) < 0.25 / self.n_rev)
        return float(self.power[i[0]]) if i.size else 0.0

    def band(self, lo: float, hi: float, synchronous_only: bool = True) -> np.ndarray:
        """Mask of the bins with lo <= order <= hi (synchronous bins only, by default)."""
        m = (self.orders >= lo - 1e-9) & (self.orders <= hi + 1e-9)
        return m & self.synchronous if synchronous_only else m

    def excess(self, mask: np.ndarray) -> float:
        """Power share in ``mask`` above the noise floor (>= 0)."""
        n = self.noise if np.isfinite(self.noise) else 0.0
        return float(max(0.0, self.power[mask].sum() - n * int(mask.sum())))

    def snr(self, mask: np.ndarray) -> float:
        """Mean power in ``mask`` over the noise floor (nan without bins or noise reference)."""
        if not mask.any() or not (np.isfinite(self.noise) and self.noise > 0):
            return float("nan")
        return float(self.power[mask].mean() / self.noise)


def phasors(theta, n_bins: int, n_rev: int) -> np.ndarray:
    """``exp(-j k theta / n_rev)`` for k = 1 .. n_bins (rows), by repeated multiplication of the first
    row (one complex exponential per sample; rounding grows like k eps, ~1e-13 at k = 160)."""
    u = np.exp(-1j * np.asarray(theta, dtype=np.float64) / n_rev)
    E = np.empty((n_bins, u.size), dtype=np.complex128)
    if n_bins:
        E[0] = u
        for k in range(1, n_bins):
            np.multiply(E[k - 1], u, out=E[k])
    return E


class OrderBasis:
    """Order components ``(2 / N) sum x exp(-j (k / n_rev) theta)``, k = 1 .. n_bins, of signals on one
    shaft-angle grid. On a uniform grid of whole revolutions (``theta_n = 2 pi n_rev n / N``, e.g. one
    sample per degree over a monitor window) they are the DFT bins 1 .. n_bins (one FFT); otherwise the
    projection on :func:`phasors` (built once per grid)."""

    def __init__(self, theta, n_rev: int, n_bins: int):
        self.theta = np.asarray(theta, dtype=np.float64)
        self.n_rev, self.n_bins = int(n_rev), int(n_bins)
        n = self.theta.size
        grid = 2.0 * np.pi * self.n_rev * np.arange(n) / n
        self.uniform = bool(n > 2 * self.n_bins and np.max(np.abs(self.theta - grid)) < 1e-9)
        self._E = None

    @property
    def rows(self) -> np.ndarray:
        """The phasor rows (built on first use)."""
        if self._E is None:
            self._E = phasors(self.theta, self.n_bins, self.n_rev)
        return self._E

    def coefficients(self, x) -> np.ndarray:
        """Complex order components of ``x - mean(x)`` at the orders k / n_rev, k = 1 .. n_bins."""
        c = np.asarray(x, dtype=np.float64)
        c = c - c.mean()
        if self.uniform:
            return (2.0 / c.size) * np.fft.fft(c)[1:self.n_bins + 1]
        return (2.0 / c.size) * (self.rows @ c)


def order_spectrum(channels, theta, n_rev: int, max_order: float, phasor_rows=None) -> OrderSpectrum:
    """The :class:`OrderSpectrum` of one or more channels (their powers summed, shares of their
    summed variance) at the orders ``k / n_rev`` up to ``max_order``; ``phasor_rows``: an
    :class:`OrderBasis` of ``theta`` (or its :func:`phasors`) if already made."""
    chans = [np.asarray(c, dtype=np.float64) for c in (channels if isinstance(channels, (list, tuple))
                                                       else [channels])]
    n_bins = int(np.floor(max_order * n_rev + 1e-9))
    orders = np.arange(1, n_bins + 1) / float(n_rev)
    if isinstance(phasor_rows, OrderBasis) and phasor_rows.n_bins >= n_bins:
        basis = phasor_rows
        def coef(x):
            return (basis.coefficients(x)[:n_bins])
    else:
        E = phasors(theta, n_bins, n_rev) if phasor_rows is None else phasor_rows[:n_bins]
        def coef(x):
            return ((2.0 / x.size) * (E @ (x - x.mean())))
    var = 0.0
    p = np.zeros(orders.size)
    for c in chans:
        var += float(np.var(c))
        p += np.abs(coef(c)) ** 2 / 2.0
    power = p / var if var > 0 else np.full(orders.size, np.nan)
    sync = np.abs(orders * 2 - np.round(orders * 2)) < 1e-9
    other = ~sync
    noise = float(np.mean(power[other])) if other.any() else float("nan")
    return OrderSpectrum(orders=orders, power=power, synchronous=sync, noise=noise, n_rev=int(n_rev))
