"""Order analysis on the shaft angle: the keyphasor angle, order components, the order spectrum of a
monitor window (order tracking through a run-up, on the same projection: :mod:`.order_tracking`).

    theta = shaft_angle_rad(angle_deg)                      # unwrapped keyphasor angle, 0 at the first sample
    basis = OrderBasis(theta, n_rev=4, n_bins=160)          # the projection on the orders k / n_rev
    s = order_spectrum(x, theta, n_rev=4, max_order=40)     # OrderSpectrum: power share per 1/n_rev order bin
    fwd, bwd = whirl_components(y, z, theta, (1, 2))        # forward / backward whirl of the orbit y + j z
    w = window_orders(angle_deg, {"lateral_y": y})          # 1/2X .. 3X of one window (the fault JSON's orders)

**One angle.** :func:`unwrap_angle_deg` is the one unwrapper of a keyphasor angle (wrapped to
[0, 360) or not): a drop of more than 180 deg is a new revolution, the shaft turns one way.

**One projection.** Order k of a signal on the shaft angle theta is (:class:`OrderBasis`)
``X_k = (2 / N) sum_n (x_n - mean) exp(-j k theta_n)``, so that ``x ~ |X_k| cos(k theta + arg X_k)``.
Over whole revolutions the orders k / n_rev are orthogonal, so the power of bin k is exact for a
signal periodic in the shaft angle and white noise spreads evenly over all bins; on a uniform grid
(one sample per degree) the bins are those of one real FFT, and the features take each channel's
components from it once (:attr:`OrderSpectrum.components`; the orbit's whirl from one FFT of
``y + j z``). With four revolutions the bins are quarter
orders: a motion that repeats after one revolution (1X, 2X, ...) or after two (1/2X, 3/2X, ... the
period-2 motion of a rub) has no power at the odd quarter orders (1/4X, 3/4X, 5/4X, ...), which
therefore measure the noise floor of the window (:attr:`OrderSpectrum.noise`).

**The one 1X of a window.** The fault JSON's ``orders`` (:func:`window_orders`) are this
projection of the window's own samples on its keyphasor angle, the same numbers the features
are made of (``lat_1x_share``, ``lat_2x_1x``, ... from :func:`order_spectrum`), only with the
phase on the keyphasor (theta = 0) instead of the window's first sample: so the JSON carries one
1X estimate, not a second one from resampled data. At the monitor's one sample per degree it is
exact and needs no interpolation. A window of a run-up recorded at a fixed sample rate is not
uniform in angle: through 10 -> 11.8 Hz within one window of four revolutions (sampled at 3 kHz) 1X
is then within 0.15 %, 2X and 3X within 2.5 %, 1/2X within 9 % (the run-up analysis,
:mod:`.order_tracking`, resamples instead; the resampled projection of the window was within 1e-8 at one sample per degree).
"""
from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from msgs_util.errors import fail

from .hht import moments

__all__ = ["CHANNEL_NAMES", "DEFAULT_ORDERS", "unwrap_angle_deg", "shaft_angle_rad", "wrap_phase_deg", "order_label",
           "whirl_components", "remove_orders", "OrderSpectrum", "phasors", "OrderBasis", "order_spectrum",
           "keyphasor_orders", "window_orders"]

#: recording channel -> (name in reports, unit, micro-unit label)
CHANNEL_NAMES = {"lateral_y_m": ("vertical y", "m", "um"), "lateral_z_m": ("horizontal z", "m", "um"),
                 "torsional_rad": ("torsional", "rad", "urad")}

DEFAULT_ORDERS = (0.5, 1.0, 2.0, 3.0)


def unwrap_angle_deg(angle_deg) -> np.ndarray:
    """An increasing keyphasor angle: a drop of more than 180 deg is a new revolution (+360)."""
    a = np.asarray(angle_deg, dtype=np.float64)
    if a.ndim != 1 or a.size < 2:
        fail("shaft_angle_deg", f"array of shape {a.shape}", "a 1-D array of at least 2 angles")
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        fail(f"shaft_angle_deg[{k}]", float(a[k]), "a finite angle in degrees")
    d = np.diff(a)
    return a + np.concatenate(([0.0], np.cumsum(np.where(d < -180.0, 360.0, 0.0))))


def shaft_angle_rad(shaft_angle_deg, n: int | None = None, fs: float | None = None, f_rot: float | None = None):
    """Shaft angle in radians from 0 at the first sample: the keyphasor angle (wrapped to [0, 360) or
    unwrapped: :func:`unwrap_angle_deg`), or, without it, uniform rotation ``2 pi f_rot k / fs`` for ``n``
    samples."""
    if shaft_angle_deg is None:
        return 2.0 * np.pi * f_rot * np.arange(n) / fs
    a = unwrap_angle_deg(shaft_angle_deg)
    return np.deg2rad(a - a[0])


def wrap_phase_deg(p):
    """Phase in (-360, 0] deg (a lag)."""
    return -np.mod(-np.asarray(p, dtype=float), 360.0)


def order_label(k: float) -> str:
    """'1X', '2X', '0.5X'."""
    return f"{k:g}X"


def whirl_components(y, z, theta, orders, basis: OrderBasis | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward whirl components ``Q_{+k}``, ``Q_{-k}`` of the orbit ``y + j z``,
    ``(1 / N) sum q exp(-+j k theta)``. ``basis``: the :class:`OrderBasis` of ``theta`` if made; on its
    uniform grid the orders that are multiples of ``1 / n_rev`` are bins of one FFT of ``q``."""
    y, z = np.asarray(y, float), np.asarray(z, float)
    q = (y - moments.mean(y)) + 1j * (z - moments.mean(z))
    if basis is not None and basis.uniform and basis.theta.size == q.size:
        b = [k * basis.n_rev for k in orders]
        if all(abs(v - round(v)) < 1e-9 and 0 < round(v) < q.size / 2 for v in b):
            b = np.round(b).astype(np.intp)
            Q = np.fft.fft(q) / q.size
            return Q[b], Q[q.size - b]
    k = np.asarray(orders, dtype=np.float64)[:, None]
    e = np.exp(-1j * k * theta[None, :])          # exp(+j k theta) is its conjugate
    fwd = (e @ q) / q.size
    bwd = (np.conj(e) @ q) / q.size
    return fwd, bwd


def remove_orders(x, theta, orders) -> np.ndarray:
    """``x`` without its mean and its components at ``orders`` (projected out one after the other)."""
    c = np.asarray(x, dtype=np.float64)
    c = c - moments.mean(c)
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
    ``measured_noise`` is the mean power of the other bins (nan when there are none, e.g. two
    revolutions). ``floor_min`` is a stated resolution: every ratio to the floor (:meth:`snr`,
    :meth:`above`) is taken as if white noise of that power per bin were added to the window, the
    floor ``noise = measured_noise + floor_min`` and the bins' power alike, so that a noise-free
    window (a simulation, whose floor is round-off, ~1e-30) gives ratios to that resolution instead of
    1e24 to its round-off, and an empty band a ratio of 1, as in a noisy window. The shares
    (``power``, :meth:`at`, :meth:`excess`) are the window's own.
    """

    orders: np.ndarray
    power: np.ndarray
    synchronous: np.ndarray
    noise: float
    n_rev: int
    measured_noise: float = float("nan")
    floor_min: float = 0.0
    #: the complex order components ``X_k`` of each channel given (:class:`OrderBasis`), k = 1 .. len(orders)
    components: tuple = field(default=(), repr=False, compare=False)

    def __post_init__(self):      # bins k / n_rev, k = 1 .. (order_spectrum's): an order's bin is found by index
        grid = _bins(np.size(self.orders), int(self.n_rev))[0]
        object.__setattr__(self, "_grid", bool(self.orders is grid or (
            np.ndim(self.orders) == 1 and np.array_equal(self.orders, grid))))

    def at(self, order: float) -> float:
        """Power share at one order (0 when that order is not a bin)."""
        tol, i = 0.25 / self.n_rev, -2
        if self._grid and math.isfinite(order):         # at most one bin within tol: that of the nearest k
            i = int(round(order * self.n_rev)) - 1
            if 0 <= i < self.orders.size and abs(self.orders[i] - order) < tol:
                return float(self.power[i])
        if -1 <= i <= self.orders.size:
            return 0.0
        i = np.flatnonzero(np.abs(self.orders - order) < tol)
        return float(self.power[i[0]]) if i.size else 0.0

    def band(self, lo: float, hi: float, synchronous_only: bool = True) -> np.ndarray:
        """Mask of the bins with lo <= order <= hi (synchronous bins only, by default)."""
        m = (self.orders >= lo - 1e-9) & (self.orders <= hi + 1e-9)
        return m & self.synchronous if synchronous_only else m

    def excess(self, mask: np.ndarray) -> float:
        """Power share in ``mask`` above the (measured) noise floor (>= 0)."""
        n = self.measured_noise if np.isfinite(self.measured_noise) else 0.0
        return float(max(0.0, self.power[mask].sum() - n * int(mask.sum())))

    def snr(self, mask: np.ndarray, drop: int = 0) -> float:
        """Mean power in ``mask`` over the noise floor (nan without bins or noise reference); ``drop``: leave
        out the ``drop`` strongest bins first (a comb of many lines is then told from one or two strong
        ones, e.g. a harmonic near a resonance)."""
        if not mask.any() or not (np.isfinite(self.noise) and self.noise > 0):
            return float("nan")
        p = self.power[mask]
        if drop > 0:
            if p.size <= drop:
                return float("nan")
            p = np.sort(p)[:p.size - drop]
        return float((moments.mean(p) + self.floor_min) / self.noise)

    def ring_peak(self, lo: float) -> float:
        """The strongest bin between the synchronous lines (orders >= ``lo``) over their median (both with the
        floor's resolution added): white noise gives ~8 (the largest of ~150 exponential powers over their
        median), a free vibration that each contact rings up and that is not synchronous (a natural
        frequency between the orders) stands far above; nan without such bins."""
        m = (~self.synchronous) & (self.orders >= lo - 1e-9)
        if m.sum() < 8:
            return float("nan")
        p = self.power[m] + self.floor_min
        med = moments.median(p)
        return float(p.max() / med) if med > 0 else float("nan")

    def above(self, order: float, factor: float) -> bool:
        """Whether the power at ``order`` stands above ``factor`` x the noise floor (False without a floor)."""
        return bool(np.isfinite(self.noise) and self.at(order) + self.floor_min > factor * self.noise)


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
        c = c - moments.mean(c)
        if self.uniform:                       # the real FFT's bins (those of the complex FFT of real data)
            return (2.0 / c.size) * np.fft.rfft(c)[1:self.n_bins + 1]
        return (2.0 / c.size) * (self.rows @ c)


@functools.lru_cache(maxsize=64)
def _bins(n_bins: int, n_rev: int) -> tuple[np.ndarray, np.ndarray]:
    """The orders ``k / n_rev``, k = 1 .. n_bins, and the mask of the half and whole ones (read-only: shared)."""
    orders = np.arange(1, n_bins + 1) / float(n_rev)
    sync = np.abs(orders * 2 - np.round(orders * 2)) < 1e-9
    orders.flags.writeable = sync.flags.writeable = False
    return orders, sync


def order_spectrum(channels, theta, n_rev: int, max_order: float, phasor_rows=None,
                   floor_min: float = 0.0) -> OrderSpectrum:
    """The :class:`OrderSpectrum` of one or more channels (their powers summed, shares of their
    summed variance) at the orders ``k / n_rev`` up to ``max_order``; ``phasor_rows``: an
    :class:`OrderBasis` of ``theta`` (or its :func:`phasors`) if already made; ``floor_min``: the lowest
    noise floor per bin, as a share of the variance (0: the measured floor alone)."""
    chans = [np.asarray(c, dtype=np.float64) for c in (channels if isinstance(channels, (list, tuple))
                                                       else [channels])]
    n_bins = int(np.floor(max_order * n_rev + 1e-9))
    orders, sync = _bins(n_bins, int(n_rev))
    if isinstance(phasor_rows, OrderBasis) and phasor_rows.n_bins >= n_bins:
        basis = phasor_rows
        def coef(x):
            return (basis.coefficients(x)[:n_bins])
    else:
        E = phasors(theta, n_bins, n_rev) if phasor_rows is None else phasor_rows[:n_bins]
        def coef(x):
            return ((2.0 / x.size) * (E @ (x - moments.mean(x))))
    var = 0.0
    p = np.zeros(orders.size)
    comps = []
    for c in chans:
        var += moments.var(c)
        comps.append(coef(c))
        p += np.abs(comps[-1]) ** 2 / 2.0
    power = p / var if var > 0 else np.full(orders.size, np.nan)
    other = ~sync
    measured = moments.mean(power[other]) if other.any() else float("nan")
    return OrderSpectrum(orders=orders, power=power, synchronous=sync, noise=measured + float(floor_min),
                         n_rev=int(n_rev), measured_noise=measured, floor_min=float(floor_min),
                         components=tuple(comps))


def keyphasor_orders(x, angle_deg, orders, n_rev: int) -> np.ndarray:
    """Complex components of ``x`` at ``orders`` (multiples of 1 / n_rev, over ``n_rev`` whole revolutions
    of the unwrapped keyphasor angle ``angle_deg``), phase on the keyphasor (theta = 0): the
    :class:`OrderBasis` projection on the angle from the first sample, turned by ``k theta_0``."""
    basis, rows, turn = _keyphasor_basis(angle_deg, orders, n_rev)
    return basis.coefficients(x)[rows] * turn


def _keyphasor_basis(angle_deg, orders, n_rev: int) -> tuple:
    """:func:`keyphasor_orders`' OrderBasis, rows of ``orders`` and turn ``exp(-j k theta_0)`` (for many channels)."""
    a, bins = np.asarray(angle_deg, dtype=np.float64), [int(round(k * n_rev)) for k in orders]
    return (OrderBasis(np.deg2rad(a - a[0]), n_rev, max(bins)), np.asarray(bins) - 1,
            np.exp(-1j * np.asarray(orders, dtype=np.float64) * np.deg2rad(a[0])))


def window_orders(angle_deg, channels: dict, *, orders=DEFAULT_ORDERS, revolutions: int = 4) -> dict:
    """Orders of one monitor window (its first ``revolutions`` whole revolutions: all of a pipeline
    window), per channel: ``{channel: {"1X": {"amplitude": a, "phase_deg": p}, ...}}`` by
    :func:`keyphasor_orders` of the samples (the module notes: the features' projection); {} when the
    samples do not span that many revolutions."""
    theta, revs = unwrap_angle_deg(angle_deg), int(revolutions)
    orders = tuple(float(k) for k in orders if abs(k * revs - round(k * revs)) < 1e-9)
    step = moments.median(np.diff(theta))
    r0 = math.ceil((theta[0] - 1.5 * step) / 360.0)            # a start within 1.5 samples of a revolution
    if not (step > 0 and orders and theta[-1] >= 360.0 * (r0 + revs) - 1.5 * step):
        return {}
    keep = (theta >= 360.0 * r0 - 0.5 * step) & (theta < 360.0 * (r0 + revs) - 0.5 * step)
    every = bool(keep.all())                       # a pipeline window: all of it
    basis, rows, turn = _keyphasor_basis(theta if every else theta[keep], orders, revs)
    out = {}
    labels = [order_label(k) for k in orders]
    for c, x in channels.items():
        a = np.asarray(x, dtype=np.float64)
        if a.shape != theta.shape or not np.all(np.isfinite(a if every else a[keep])):
            fail(c, f"array of shape {a.shape}", f"finite values, one per angle ({theta.size})")
        X = (basis.coefficients(a if every else a[keep])[rows] * turn).tolist()      # Python complex numbers
        out[c] = {lab: {"amplitude": abs(v), "phase_deg": (math.degrees(cmath.phase(v)) + 180.0) % 360.0 - 180.0}
                  for lab, v in zip(labels, X)}
    return out
