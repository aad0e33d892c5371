"""Order analysis on the shaft angle, in one module: the keyphasor angle, order components, the order
spectrum of a monitor window, and order tracking through a run-up.

    theta = shaft_angle_rad(angle_deg)                      # unwrapped keyphasor angle, 0 at the first sample
    basis = OrderBasis(theta, n_rev=4, n_bins=160)          # the projection on the orders k / n_rev
    s = order_spectrum(x, theta, n_rev=4, max_order=40)     # OrderSpectrum: power share per 1/n_rev order bin
    fwd, bwd = whirl_components(y, z, theta, (1, 2))        # forward / backward whirl of the orbit y + j z
    w = window_orders(angle_deg, {"lateral_y": y})          # 1/2X .. 3X of one window (the fault JSON's orders)
    tr = track_orders(t, angle_deg, {"lateral_y": y})       # orders against speed, blocks of revolutions

**One angle.** :func:`unwrap_angle_deg` is the one unwrapper of a keyphasor angle (wrapped to
[0, 360) or not): a drop of more than 180 deg is a new revolution, the shaft turns one way.

**One projection.** Order k of a signal on the shaft angle theta is (:class:`OrderBasis`)
``X_k = (2 / N) sum_n (x_n - mean) exp(-j k theta_n)``, so that ``x ~ |X_k| cos(k theta + arg X_k)``.
Over whole revolutions the orders k / n_rev are orthogonal, so the power of bin k is exact for a
signal periodic in the shaft angle and white noise spreads evenly over all bins; on a uniform grid
(one sample per degree) the bins are those of one FFT. With four revolutions the bins are quarter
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
is then within 0.15 %, 2X and 3X within 2.5 %, 1/2X within 9 % (the run-up analysis below resamples
instead; the resampled projection of the window was within 1e-8 at one sample per degree).

**Tracking** (:func:`track_orders`, :func:`order_spectra`): each block of ``revs`` whole
revolutions [360 r, 360 (r + revs)) is resampled to ``points_per_rev`` points a revolution at
uniform angle (cubic spline in theta) and projected as above; ``amplitude`` is 0-peak,
``phase_deg`` the phase relative to the keyphasor, negative = lagging; with the unbalance at 0 deg
it is the phase of the response relative to the force (0 well below a critical speed, -90 at it,
-180 well above). Orders that are multiples of 1 / revs are orthogonal over a block: with the
default two revolutions a block, 1/2X, 1X, 2X, 3X. Blocks advance by ``hop`` revolutions; the speed
of a block is its angle span over its duration. :func:`hz_spectra` is the time-domain spectrum of
blocks (the waterfall in Hz). The run-up report's orders are the Vold-Kalman filter's
(:mod:`hht_monitor_node.vold_kalman`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from msgs_util.errors import fail

__all__ = ["CHANNEL_NAMES", "DEFAULT_ORDERS", "unwrap_angle_deg", "shaft_angle_rad", "wrap_phase_deg", "order_label",
           "whirl_components", "remove_orders", "OrderSpectrum", "phasors", "OrderBasis", "order_spectrum",
           "keyphasor_orders", "window_orders", "OrderTrack", "track_orders", "order_spectra", "hz_spectra"]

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


def whirl_components(y, z, theta, orders) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward whirl components ``Q_{+k}``, ``Q_{-k}`` of the orbit ``y + j z``."""
    q = (np.asarray(y, float) - np.mean(y)) + 1j * (np.asarray(z, float) - np.mean(z))
    k = np.asarray(orders, dtype=np.float64)[:, None]
    e = np.exp(-1j * k * theta[None, :])          # exp(+j k theta) is its conjugate
    fwd = (e @ q) / q.size
    bwd = (np.conj(e) @ q) / q.size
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

    def __post_init__(self):      # bins k / n_rev, k = 1 .. (order_spectrum's): an order's bin is found by index
        grid = np.arange(1, np.size(self.orders) + 1) / float(self.n_rev)
        object.__setattr__(self, "_grid", bool(np.ndim(self.orders) == 1 and np.array_equal(self.orders, grid)))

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
        return float((p.mean() + self.floor_min) / self.noise)

    def ring_peak(self, lo: float) -> float:
        """The strongest bin between the synchronous lines (orders >= ``lo``) over their median (both with the
        floor's resolution added): white noise gives ~8 (the largest of ~150 exponential powers over their
        median), a free vibration that each contact rings up and that is not synchronous (a natural
        frequency between the orders) stands far above; nan without such bins."""
        m = (~self.synchronous) & (self.orders >= lo - 1e-9)
        if m.sum() < 8:
            return float("nan")
        p = self.power[m] + self.floor_min
        med = float(np.median(p))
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
        c = c - c.mean()
        if self.uniform:
            return (2.0 / c.size) * np.fft.fft(c)[1:self.n_bins + 1]
        return (2.0 / c.size) * (self.rows @ c)


def order_spectrum(channels, theta, n_rev: int, max_order: float, phasor_rows=None,
                   floor_min: float = 0.0) -> OrderSpectrum:
    """The :class:`OrderSpectrum` of one or more channels (their powers summed, shares of their
    summed variance) at the orders ``k / n_rev`` up to ``max_order``; ``phasor_rows``: an
    :class:`OrderBasis` of ``theta`` (or its :func:`phasors`) if already made; ``floor_min``: the lowest
    noise floor per bin, as a share of the variance (0: the measured floor alone)."""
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
    measured = float(np.mean(power[other])) if other.any() else float("nan")
    return OrderSpectrum(orders=orders, power=power, synchronous=sync, noise=measured + float(floor_min),
                         n_rev=int(n_rev), measured_noise=measured, floor_min=float(floor_min))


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
    step = float(np.median(np.diff(theta)))
    r0 = math.ceil((theta[0] - 1.5 * step) / 360.0)            # a start within 1.5 samples of a revolution
    if not (step > 0 and orders and theta[-1] >= 360.0 * (r0 + revs) - 1.5 * step):
        return {}
    keep = (theta >= 360.0 * r0 - 0.5 * step) & (theta < 360.0 * (r0 + revs) - 0.5 * step)
    every = bool(keep.all())                       # a pipeline window: all of it
    basis, rows, turn = _keyphasor_basis(theta if every else theta[keep], orders, revs)
    out = {}
    for c, x in channels.items():
        a = np.asarray(x, dtype=np.float64)
        if a.shape != theta.shape or not np.all(np.isfinite(a if every else a[keep])):
            fail(c, f"array of shape {a.shape}", f"finite values, one per angle ({theta.size})")
        X = basis.coefficients(a if every else a[keep])[rows] * turn
        out[c] = {order_label(k): {"amplitude": float(abs(v)),
                                   "phase_deg": float((np.degrees(np.angle(v)) + 180.0) % 360.0 - 180.0)}
                  for k, v in zip(orders, X)}
    return out


@dataclass
class OrderTrack:
    """Order amplitudes (0-peak, signal units) and phases (deg) per block of revolutions."""

    orders: tuple
    speed_hz: np.ndarray          # (n_blocks,)
    time_s: np.ndarray            # block centre (mid-time of its first and last angle sample)
    angle_deg: np.ndarray         # block start angle (unwrapped)
    amplitude: dict = field(default_factory=dict)     # channel -> (n_blocks, n_orders)
    phase_deg: dict = field(default_factory=dict)     # channel -> (n_blocks, n_orders), unwrapped along blocks
    revs: int = 2
    points_per_rev: int = 64
    #: (n_blocks, n_orders) bool: False where an estimate is not settled (a tracking filter's start and
    #: end); peaks are sought among the settled points only. None: every point counts.
    settled: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.speed_hz.size)

    def index(self, order: float) -> int:
        for i, k in enumerate(self.orders):
            if abs(k - order) < 1e-9:
                return i
        fail("order", order, "one of " + ", ".join(order_label(k) for k in self.orders))

    def peaks(self, channel: str, speed_range: tuple | None = None) -> dict:
        """Per order: the largest amplitude (parabola through the three blocks around it, in speed),
        its speed (Hz), time (s), phase (deg, interpolated at that speed) and ``at_edge`` (the largest
        value is the first or last block: the run ends on a flank, no resonance peak inside it)."""
        if channel not in self.amplitude:
            fail("channel", channel, "one of " + ", ".join(self.amplitude))
        sp = self.speed_hz
        sel = np.ones(sp.size, bool) if speed_range is None else (sp >= speed_range[0]) & (sp <= speed_range[1])
        out = {}
        for i, k in enumerate(self.orders):
            ok = sel if self.settled is None or not np.any(sel & self.settled[:, i]) else sel & self.settled[:, i]
            amp = np.where(ok, self.amplitude[channel][:, i], -np.inf)
            if not np.isfinite(amp).any():
                continue
            j = int(np.argmax(amp))
            s_pk, a_pk = float(sp[j]), float(amp[j])
            if 0 < j < sp.size - 1 and np.isfinite(amp[j - 1]) and np.isfinite(amp[j + 1]):
                vx = _parabola_vertex(sp[j - 1:j + 2], amp[j - 1:j + 2])
                if vx is not None:
                    s_pk, a_pk = vx
            order_sp = np.argsort(sp)
            ph = float(np.interp(s_pk, sp[order_sp], self.phase_deg[channel][order_sp, i]))
            t_pk = float(np.interp(s_pk, sp[order_sp], self.time_s[order_sp]))
            valid = np.flatnonzero(np.isfinite(amp))
            out[order_label(k)] = {"order": float(k), "speed_hz": s_pk, "speed_rpm": 60.0 * s_pk,
                                   "amplitude": a_pk, "phase_deg": ph, "time_s": t_pk,
                                   "at_edge": bool(j in (valid[0], valid[-1]))}
        return out

    def as_dict(self) -> dict:
        return {"orders": [float(k) for k in self.orders], "revolutions_per_block": self.revs,
                "speed_hz": self.speed_hz.tolist(), "time_s": self.time_s.tolist(),
                "amplitude": {c: a.tolist() for c, a in self.amplitude.items()},
                "phase_deg": {c: p.tolist() for c, p in self.phase_deg.items()}}


def _parabola_vertex(x, y):
    """(x, y) of the top of the parabola through three points, None unless it is a maximum between them."""
    x0, x1, x2 = (float(v) for v in x)
    y0, y1, y2 = (float(v) for v in y)
    d = (x0 - x1) * (x0 - x2) * (x1 - x2)
    if not (x0 != x1 != x2 and d != 0.0):
        return None
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d
    if not a < 0:
        return None
    xv = -b / (2 * a)
    if not min(x0, x2) <= xv <= max(x0, x2):
        return None
    c = y1 - a * x1 * x1 - b * x1
    return xv, a * xv * xv + b * xv + c


def _blocks(theta_deg: np.ndarray, revs: int, hop: int, points_per_rev: int):
    """Start revolutions of the blocks whose resampling grid lies inside the recorded angle range."""
    step = 360.0 / points_per_rev
    r0 = math.ceil((theta_deg[0] - step) / 360.0)     # a start within one grid step of a revolution is taken
    last = theta_deg[-1]
    starts = []
    r = r0
    while 360.0 * (r + revs) - step <= last + 1e-9:
        starts.append(r)
        r += hop
    return np.array(starts, dtype=np.int64)


def _resample(theta_deg, time_s, channels, starts, revs, points_per_rev):
    n_b = revs * points_per_rev
    grid = 360.0 * starts[:, None] + np.arange(n_b)[None, :] * (360.0 / points_per_rev)     # (blocks, N)
    t = np.interp(grid, theta_deg, time_s)
    # cubic splines in the angle: linear interpolation would damp 3X by ~0.3 % at 100 samples a revolution
    g = np.clip(grid, theta_deg[0], theta_deg[-1])
    from scipy.interpolate import CubicSpline

    xs = {c: CubicSpline(theta_deg, x)(g) for c, x in channels.items()}
    return grid, t, xs


def _check(time_s, angle_deg, channels):
    theta = unwrap_angle_deg(angle_deg)
    t = np.asarray(time_s, dtype=np.float64)
    if t.shape != theta.shape or not np.all(np.isfinite(t)):
        fail("time_s", f"array of shape {t.shape}", f"finite times, one per angle ({theta.size})")
    if not np.all(np.diff(theta) > 0):
        k = int(np.flatnonzero(np.diff(theta) <= 0)[0]) + 1
        fail(f"shaft_angle_deg[{k}]", float(np.asarray(angle_deg)[k]), "an angle increasing with time (the shaft "
                                                                       "turns one way)")
    chans = {}
    for c, x in channels.items():
        a = np.asarray(x, dtype=np.float64)
        if a.shape != theta.shape:
            fail(c, f"array of shape {a.shape}", f"one value per angle ({theta.size})")
        if not np.all(np.isfinite(a)):
            k = int(np.flatnonzero(~np.isfinite(a))[0])
            fail(f"{c}[{k}]", float(a[k]), "a finite value")
        chans[c] = a
    return theta, t, chans


def track_orders(time_s, angle_deg, channels: dict, *, orders=DEFAULT_ORDERS, revs: int = 2, hop: int = 1,
                 points_per_rev: int = 64) -> OrderTrack:
    """Order amplitude and phase of every channel per block of ``revs`` revolutions (see the module notes)."""
    for name, v, lo in (("revs", revs, 1), ("hop", hop, 1), ("points_per_rev", points_per_rev, 8)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            fail(name, v, f"an integer >= {lo}")
    orders = tuple(float(k) for k in orders)
    for k in orders:
        if not (k > 0 and abs(k * revs - round(k * revs)) < 1e-9 and 2 * k < points_per_rev):
            fail("orders", k, f"orders > 0, multiples of 1/revs = 1/{revs}, below points_per_rev / 2")
    theta, t, chans = _check(time_s, angle_deg, channels)
    starts = _blocks(theta, revs, hop, points_per_rev)
    if starts.size == 0:
        fail("shaft_angle_deg", f"{theta[0]:.1f}..{theta[-1]:.1f} deg",
             f"a recording of at least {revs} whole revolutions")
    grid, tt, xs = _resample(theta, t, chans, starts, revs, points_per_rev)
    n_b = grid.shape[1]
    step = 360.0 / points_per_rev
    dur = tt[:, -1] - tt[:, 0]
    speed = (n_b - 1) * step / 360.0 / np.where(dur > 0, dur, np.nan)
    centre = 0.5 * (tt[:, 0] + tt[:, -1])          # at this time the speed equals the block's mean (linear ramp)
    amp, ph = {}, {}
    X = {c: np.array([keyphasor_orders(xb, gb, orders, revs) for xb, gb in zip(x, grid)]) for c, x in xs.items()}
    for c in xs:
        amp[c] = np.abs(X[c])
        ph[c] = np.degrees(np.unwrap(np.angle(X[c]), axis=0))
    return OrderTrack(orders=orders, speed_hz=speed, time_s=centre, angle_deg=360.0 * starts.astype(float),
                      amplitude=amp, phase_deg=ph, revs=int(revs), points_per_rev=int(points_per_rev))


def order_spectra(time_s, angle_deg, x, *, revs: int = 2, hop: int = 1, points_per_rev: int = 64):
    """Waterfall in orders: (orders axis, block speeds Hz, 0-peak amplitude [block, order]) of one channel,
    orders 0 .. points_per_rev / 2 in steps of 1 / revs."""
    theta, t, chans = _check(time_s, angle_deg, {"x": x})
    starts = _blocks(theta, revs, hop, points_per_rev)
    if starts.size == 0:
        fail("shaft_angle_deg", f"{theta[0]:.1f}..{theta[-1]:.1f} deg", f"at least {revs} whole revolutions")
    grid, tt, xs = _resample(theta, t, chans, starts, revs, points_per_rev)
    n_b = grid.shape[1]
    seg = xs["x"] - xs["x"].mean(axis=1, keepdims=True)
    spec = (2.0 / n_b) * np.abs(np.fft.rfft(seg, axis=1))
    dur = tt[:, -1] - tt[:, 0]
    speed = (n_b - 1) * (360.0 / points_per_rev) / 360.0 / dur
    return np.arange(spec.shape[1]) / revs, speed, spec


def hz_spectra(time_s, x, fs: float, *, block_s: float, hop_s: float | None = None, f_max_hz: float | None = None):
    """Waterfall in Hz: (frequency axis Hz, block centre times s, amplitude [block, freq]) of one channel,
    Hann-windowed blocks of ``block_s`` (amplitude-corrected: a tone of amplitude A reads A)."""
    x = np.asarray(x, dtype=np.float64)
    if not (math.isfinite(fs) and fs > 0):
        fail("fs", fs, "a finite sample rate > 0 Hz")
    n = int(round(block_s * fs))
    if n < 8 or n > x.size:
        fail("block_s", block_s, f"a block of 8 .. {x.size} samples at fs = {fs:g} Hz")
    hop = n // 2 if hop_s is None else max(1, int(round(hop_s * fs)))
    starts = np.arange(0, x.size - n + 1, hop)
    w = np.hanning(n)
    segs = np.stack([x[s:s + n] - x[s:s + n].mean() for s in starts]) * w
    spec = 2.0 * np.abs(np.fft.rfft(segs, axis=1)) / w.sum()
    f = np.fft.rfftfreq(n, 1.0 / fs)
    if f_max_hz is not None:
        keep = f <= f_max_hz
        f, spec = f[keep], spec[:, keep]
    t = np.asarray(time_s, dtype=np.float64)[starts + n // 2]
    return f, t, spec
