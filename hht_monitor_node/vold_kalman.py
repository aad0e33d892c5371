"""Order tracking through a speed change with the Vold-Kalman filter (second generation).

The block tracker (:func:`hht_monitor_node.order_tracking.track_orders`) projects a few revolutions onto
e^(-ik theta): anything else in the block (the free vibration of a mode after a critical
speed, at its own fixed frequency) leaks into every order, and a short block cannot separate
a fixed frequency from an order sweeping past it. The Vold-Kalman filter (Vold & Leuridan
1993; Tuma 2005) instead estimates, sample by sample, a slowly varying complex envelope A_k(t)
of every order k jointly,

    x(t_n) = sum_k Re(A_k(n) e^(i k theta_n)) + eta(n),        (data equation)
    nabla^p A_k(n) = eps_k(n),                                 (structural equation, p = 2)

by minimising sum_n |eta(n)|^2 + sum_k sum_n r_k(n)^2 |nabla^p A_k(n)|^2: a banded,
symmetric positive definite linear system (``scipy.linalg.solveh_banded``), solved once for
all channels. ``|A_k|`` is the 0-peak amplitude and ``arg A_k`` the phase to the keyphasor,
as in the block tracker (x ~ |A| cos(k theta + arg A)).

The weight r sets the bandwidth: for one order the filter passes a component offset by f from
the order with the zero-phase gain 1 / (1 + 2 r^2 (2 sin(pi f / fs))^(2p)) (the real data
equation weighs the analytic signal by 1/2, hence the 2), so a half-bandwidth B (gain 1/sqrt(2)
at f = B) is r = sqrt((sqrt(2) - 1) / 2) / (2 sin(pi B / fs))^p.

Bandwidth against the sweep rate. An order whose frequency k f(t) sweeps at k alpha (alpha = df/dt)
through a resonance varies on the time scale 1 / sqrt(k alpha) at the fastest (a fast passage;
a slow one is slower still), so the filter must pass an envelope bandwidth of that order:
B_k(t) = max(``min_bandwidth_hz``, ``bandwidth_factor`` x sqrt(k |alpha(t)|)), alpha(t) the sweep
rate smoothed over about a second. A component at a fixed frequency f_n lies |k f(t) - f_n| from
order k and is rejected once that exceeds a few B_k; right after a critical speed the free
vibration and the 1X response are at nearly the same frequency and no filter can tell them apart
within ~1 / sqrt(alpha) seconds (the time-frequency uncertainty of the sweep itself).

What the orders do not explain is the residual; :func:`non_synchronous` finds the components of
the residual that keep their frequency while the speed changes (free vibration of a mode), which
are reported as such and never as an order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solveh_banded
from scipy.signal import decimate

from msgs_util.errors import fail

from .order_tracking import OrderTrack
from .orders import unwrap_angle_deg

__all__ = ["VKTrack", "vk_weight", "vk_gain", "vold_kalman", "track_orders_vk", "non_synchronous",
           "DEFAULT_BANDWIDTH_FACTOR", "DEFAULT_MIN_BANDWIDTH_HZ"]

#: B_k = factor x sqrt(k |alpha|): the envelope bandwidth of a fast resonance passage of order k
DEFAULT_BANDWIDTH_FACTOR = 1.0
#: the narrowest band (Hz), where the speed hardly changes
DEFAULT_MIN_BANDWIDTH_HZ = 0.25


def vk_weight(bandwidth_hz, fs: float, p: int = 2):
    """r of the structural equation for a half-bandwidth B (gain 1/sqrt(2) at B from the order)."""
    b = np.asarray(bandwidth_hz, dtype=float)
    return math.sqrt(0.5 * (math.sqrt(2.0) - 1.0)) / (2.0 * np.sin(np.pi * b / fs)) ** p


def vk_gain(offset_hz, bandwidth_hz: float, fs: float, p: int = 2):
    """Steady zero-phase gain of the filter of one order for a component ``offset_hz`` away from it."""
    r = vk_weight(bandwidth_hz, fs, p)
    return 1.0 / (1.0 + 2.0 * r * r * (2.0 * np.sin(np.pi * np.asarray(offset_hz, dtype=float) / fs)) ** (2 * p))


def _difference_gram(n: int, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Row coefficients of the p-th difference (length p + 1) and the number of rows (n - p)."""
    c = np.array([(-1) ** (p - j) * math.comb(p, j) for j in range(p + 1)], dtype=float)
    return c, n - p


def vold_kalman(phases, channels: dict, weights, p: int = 2, offset_weight=None, inactive=None):
    """Complex envelopes A_k (n, K) per channel of the components whose phases (rad, one array of n per
    component) are ``phases``: k x theta for order k, 2 pi f t for a component at a fixed frequency f.

    ``weights``: (K, n - p) array of r_k per difference row (or (K,) constants). Uniform time steps
    are assumed by the structural equation (the bandwidth is in samples). ``offset_weight`` (a weight
    as ``weights``, one row): also estimate a slowly varying real offset (the shaft's mean position,
    e.g. its static sag) with that smoothness; returned under the key ``"_offset"`` per channel as
    ``{channel: (envelopes, offset)}``. Without it the return is ``{channel: envelopes}``.
    ``inactive``: optional {component index: (n,) bool}, samples where that component is held at zero
    (a free vibration before it starts must not take an order that passes its frequency then)."""
    ph = [np.asarray(x, dtype=float) for x in phases]
    n = ph[0].size
    K = len(ph)
    if n < 4 * (p + 1):
        fail("samples", n, f"at least {4 * (p + 1)}")
    off = offset_weight is not None
    m = 2 * K + (1 if off else 0)              # unknowns per sample: (u_k, v_k), A_k = u_k + i v_k (, offset)
    nu = n * m
    c, rows = _difference_gram(n, p)
    w = np.asarray(weights, dtype=float)
    if w.ndim == 1:
        w = np.repeat(w[:, None], rows, axis=1)
    if w.shape != (K, rows) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        fail("weights", f"array of shape {w.shape}", f"finite weights > 0 of shape ({K}, {rows})")
    fam = [(w[i], (2 * i, 2 * i + 1)) for i in range(K)]
    if off:
        w0 = np.broadcast_to(np.asarray(offset_weight, dtype=float), (rows,))
        fam.append((w0, (2 * K,)))
    u = p * m                                   # lower bandwidth of the normal matrix
    ab = np.zeros((u + 1, nu))
    # data term C^T C: per sample the 2K x 2K block of the regressors cos(k theta), -sin(k theta)
    reg = np.empty((n, m))
    for i, phi in enumerate(ph):
        reg[:, 2 * i] = np.cos(phi)
        reg[:, 2 * i + 1] = -np.sin(phi)
    if off:
        reg[:, 2 * K] = 1.0
    for a in range(m):
        for b in range(a, m):                   # M[n*m + b, n*m + a], offset d = b - a
            ab[b - a, np.arange(n) * m + a] += reg[:, a] * reg[:, b]
    # structural term: sum over rows j of w^2 (sum_l c_l a[j + l])^2 for each unknown family
    for wi, comps in fam:
        w2 = wi ** 2
        for l1 in range(p + 1):
            for l2 in range(l1, p + 1):
                coef = c[l1] * c[l2] * w2      # couples samples j + l1 and j + l2 (offset (l2 - l1) m)
                for comp in comps:             # the lower band holds M[(j + l2) m + comp, (j + l1) m + comp]
                    ab[(l2 - l1) * m, (np.arange(rows) + l1) * m + comp] += coef
    for i, mask in (inactive or {}).items():
        for comp in (2 * i, 2 * i + 1):
            ab[0, np.flatnonzero(mask) * m + comp] += 1e6
    names = list(channels)
    rhs = np.empty((nu, len(names)))
    for j, name in enumerate(names):
        x = np.asarray(channels[name], dtype=float)
        rhs[:, j] = (reg * x[:, None]).reshape(-1)
    sol = solveh_banded(ab, rhs, lower=True, check_finite=False)
    out = {}
    for j, name in enumerate(names):
        s = sol[:, j].reshape(n, m)
        env = s[:, 0:2 * K:2] + 1j * s[:, 1:2 * K:2]
        out[name] = (env, s[:, 2 * K].copy()) if off else env
    return out


@dataclass
class VKTrack:
    """Vold-Kalman tracking of a run: the envelopes on the filter's time grid, the per-revolution
    :class:`OrderTrack` view of them, the residual and the bandwidths used."""

    track: OrderTrack                       # one point per revolution (speed, time, amplitude, phase)
    time_s: np.ndarray                      # the filter's uniform grid
    fs: float
    theta_deg: np.ndarray
    speed_hz: np.ndarray                    # on the grid
    sweep_rate_hz_s: np.ndarray             # on the grid, smoothed
    envelopes: dict = field(default_factory=dict)     # channel -> (n, K) complex A_k
    residual: dict = field(default_factory=dict)      # channel -> (n,) what the orders leave
    bandwidth_hz: dict = field(default_factory=dict)  # order label -> (min, max) Hz over the run
    decimation: int = 1
    offset: dict = field(default_factory=dict)        # channel -> (n,) the slowly varying mean (e.g. static sag)
    fixed_hz: tuple = ()                              # components at fixed frequencies estimated with the orders
    fixed: dict = field(default_factory=dict)         # channel -> (n, len(fixed_hz)) their complex envelopes
    settled_mask: np.ndarray | None = None            # (n,) on the grid: away from the filter's start and end


def _uniform(time_s, theta_deg, channels):
    """The samples on a uniform time grid (cubic interpolation where the time steps differ by > 1e-6)."""
    from scipy.interpolate import CubicSpline
    t = np.asarray(time_s, dtype=float)
    dt = np.diff(t)
    if np.allclose(dt, dt[0], rtol=1e-6):
        return t, theta_deg, channels, 1.0 / float(dt[0])
    step = float(np.median(dt))
    tg = t[0] + step * np.arange(int(math.floor((t[-1] - t[0]) / step)) + 1)
    return tg, CubicSpline(t, theta_deg)(tg), {c: CubicSpline(t, x)(tg) for c, x in channels.items()}, 1.0 / step


def _smooth(x, n):
    n = max(1, int(n))
    if n == 1 or x.size < 3:
        return x
    n = min(n, x.size)
    ker = np.ones(n) / n
    pad = np.r_[np.full(n, x[0]), x, np.full(n, x[-1])]
    return np.convolve(pad, ker, mode="same")[n:-n]


def track_orders_vk(time_s, angle_deg, channels: dict, *, orders=(0.5, 1.0, 2.0, 3.0), p: int = 2,
                    bandwidth_factor: float = DEFAULT_BANDWIDTH_FACTOR,
                    min_bandwidth_hz: float = DEFAULT_MIN_BANDWIDTH_HZ, bandwidth_hz: float | None = None,
                    min_rate_per_order: float = 8.0, fixed_hz=(), fixed_spans=None) -> VKTrack:
    """Vold-Kalman envelopes of ``orders`` for every channel (see the module notes).

    The signals are low-pass filtered and decimated (zero-phase FIR) to a rate of at least
    ``min_rate_per_order`` x the highest order's highest frequency first (the filter's cost is
    linear in the samples). ``bandwidth_hz`` fixes one half-bandwidth for every order instead of
    the sweep-rate rule. ``fixed_hz``: components at fixed frequencies (e.g. a mode's free vibration
    found by :func:`non_synchronous`) estimated jointly with the orders, so that they are taken
    out of the orders once these have moved away (never within two bands of an order: there the
    order keeps the content), with the bandwidth of 1X. ``fixed_spans``: per fixed component the
    (start, end) time (s) where it may be non-zero (default: everywhere)."""
    for name, v in (("bandwidth_factor", bandwidth_factor), ("min_bandwidth_hz", min_bandwidth_hz)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            fail(name, v, "a finite number > 0")
    if bandwidth_hz is not None and not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0):
        fail("bandwidth_hz", bandwidth_hz, "a finite bandwidth > 0 Hz")
    orders = tuple(float(k) for k in orders)
    if not orders or any(not (k > 0 and math.isfinite(k)) for k in orders):
        fail("orders", orders, "orders > 0")
    theta = unwrap_angle_deg(angle_deg)
    t, theta, chans, fs = _uniform(time_s, theta, {c: np.asarray(x, dtype=float) for c, x in channels.items()})
    spd = np.gradient(theta, t) / 360.0
    fixed_hz = tuple(float(f) for f in fixed_hz)
    if any(not (math.isfinite(f) and f > 0) for f in fixed_hz):
        fail("fixed_hz", fixed_hz, "frequencies > 0 Hz")
    f_top = max([max(orders) * float(np.max(spd))] + list(fixed_hz))
    q = max(1, int(fs // (min_rate_per_order * f_top)))
    if q > 1:
        stages, left = [], q
        while left > 1:                          # scipy recommends factors <= 13 a call
            f = next(d for d in range(min(left, 13), 1, -1) if left % d == 0) if left > 13 else left
            if left > 13 and f == 1:
                f = 13
            stages.append(f)
            left //= f
        q = int(np.prod(stages))
        for f in stages:
            chans = {c: decimate(x, f, ftype="fir", zero_phase=True) for c, x in chans.items()}
        n = min(x.size for x in chans.values())
        t, theta = t[::q][:n], theta[::q][:n]
        chans = {c: x[:n] for c, x in chans.items()}
        fs = fs / q
    n = t.size
    spd = np.gradient(theta, t) / 360.0
    rate = np.gradient(_smooth(spd, round(0.25 * fs)), t)
    alpha = np.abs(_smooth(rate, round(1.0 * fs)))
    a_rows = np.interp(np.arange(n - p) + p / 2.0, np.arange(n), alpha)        # at the middle of each row
    bw, weights, settle, b_orders = {}, [], [], []
    for k in orders:
        b = np.full(n - p, float(bandwidth_hz)) if bandwidth_hz is not None else \
            np.maximum(min_bandwidth_hz, bandwidth_factor * np.sqrt(k * a_rows))
        b = np.minimum(b, 0.2 * fs)
        b_orders.append(np.r_[b, np.full(p, b[-1])])
        bw[f"{k:g}X"] = (float(b.min()), float(b.max()))
        weights.append(vk_weight(b, fs, p))
        settle.append((1.0 / float(b[0]), 1.0 / float(b[-1])))      # ~4 time constants of the filter
    for _f in fixed_hz:
        b = np.full(n - p, float(bandwidth_hz)) if bandwidth_hz is not None else \
            np.maximum(min_bandwidth_hz, bandwidth_factor * np.sqrt(a_rows))
        weights.append(vk_weight(np.minimum(b, 0.2 * fs), fs, p))
    # the shaft's mean position (static sag, centreline) is estimated with the orders, at the lowest
    # order's smoothness: left in the data, it would leak into the lowest orders at low speed
    low = int(np.argmin(orders))
    phases = [k * np.radians(theta) for k in orders] + [2 * np.pi * f * (t - t[0]) for f in fixed_hz]
    # a fixed component is held at zero outside its span and wherever an order is within two of its
    # bands of it: there the two cannot be told apart, and the order (e.g. 1X through its critical
    # speed) keeps what it has; the free vibration is what rings on once the order has moved away
    inactive = {}
    for j, f in enumerate(fixed_hz):
        near = np.zeros(n, bool)
        for k, b in zip(orders, b_orders):
            near |= np.abs(k * spd - f) < 2.0 * b
        span = (fixed_spans or [None] * len(fixed_hz))[j]
        if span is not None:
            near |= (t < span[0]) | (t > span[1])
        inactive[len(orders) + j] = near
    both = vold_kalman(phases, chans, np.array(weights), p, offset_weight=weights[low], inactive=inactive)
    env, residual, offset, fixed = {}, {}, {}, {}
    K = len(orders)
    for c, (A, m0) in both.items():
        env[c] = A[:, :K]
        fixed[c] = A[:, K:]
        offset[c] = m0
        synth = np.real(np.sum(A * np.exp(1j * np.stack(phases, axis=1)), axis=1)) + m0
        residual[c] = chans[c] - synth
    # one point a revolution (its middle), as the block tracker's hop of one revolution
    r0, r1 = math.ceil(theta[0] / 360.0), math.floor(theta[-1] / 360.0)
    marks = 360.0 * (np.arange(r0, r1) + 0.5)
    if marks.size < 2:
        fail("shaft_angle_deg", f"{theta[0]:.1f}..{theta[-1]:.1f} deg", "a recording of at least 2 revolutions")
    t_mark = np.interp(marks, theta, t)
    edges = np.interp(360.0 * np.arange(r0, r1 + 1), theta, t)
    sp_mark = 1.0 / np.diff(edges)
    amp, ph = {}, {}
    for c, A in env.items():
        Am = np.stack([np.interp(t_mark, t, A[:, i].real) + 1j * np.interp(t_mark, t, A[:, i].imag)
                       for i in range(len(orders))], axis=1)
        amp[c] = np.abs(Am)
        ph[c] = np.degrees(np.unwrap(np.angle(Am), axis=0))
    settled = np.stack([(t_mark - t[0] >= a) & (t[-1] - t_mark >= b) for a, b in settle], axis=1)
    tr = OrderTrack(orders=orders, speed_hz=sp_mark, time_s=t_mark, angle_deg=marks - 180.0, amplitude=amp,
                    phase_deg=ph, revs=1, points_per_rev=0, settled=settled)
    t_set = max(max(a for a, _ in settle), 0.0), max(max(b for _, b in settle), 0.0)
    return VKTrack(track=tr, time_s=t, fs=fs, theta_deg=theta, speed_hz=spd, sweep_rate_hz_s=alpha,
                   envelopes=env, residual=residual, bandwidth_hz=bw, decimation=q, offset=offset,
                   fixed_hz=fixed_hz, fixed=fixed, settled_mask=(t - t[0] >= t_set[0]) & (t[-1] - t >= t_set[1]))


def non_synchronous(vk: VKTrack, channel: str, *, block_s: float | None = None, threshold: float = 0.02,
                    reference: float | None = None, max_components: int = 3, fixed_tol: float = 0.25) -> list[dict]:
    """Components of the residual of ``channel`` that keep their frequency while the speed changes.

    The residual (what the tracked orders do not explain) is cut into Hann blocks of ``block_s``
    (default: 1 s, or a tenth of the run if shorter), half overlapping. The largest spectral peak is
    followed over the blocks where it stands above a tenth of its maximum; it is reported if its
    amplitude exceeds ``threshold`` x ``reference`` (default: the largest tracked order amplitude of
    the channel) and its frequency changes by less than ``fixed_tol`` of what an order would over the
    same speed change (fixed: a mode's free vibration; else it is an order that was not tracked, and
    reported with its ratio to the speed). Then its band is removed and the next is sought."""
    x = vk.residual[channel]
    fs = vk.fs
    dur = vk.time_s[-1] - vk.time_s[0]
    block_s = block_s or min(1.0, max(dur / 10.0, 16.0 / fs))
    nb = int(round(block_s * fs))
    if nb < 16 or nb > x.size:
        return []
    hop = nb // 2
    starts = np.arange(0, x.size - nb + 1, hop)
    win = np.hanning(nb)
    segs = np.stack([x[s:s + nb] - x[s:s + nb].mean() for s in starts]) * win
    spec = 2.0 * np.abs(np.fft.rfft(segs, axis=1)) / win.sum()
    freq = np.fft.rfftfreq(nb, 1.0 / fs)
    tb = vk.time_s[starts + nb // 2]
    sb = np.interp(tb, vk.time_s, vk.speed_hz)
    ref = reference if reference is not None else float(np.max(np.abs(vk.envelopes[channel]))) or 1.0
    df = freq[1] - freq[0]
    out = []
    S = spec.copy()
    S[:, freq < 2 * df] = 0.0                  # the mean and the slowest drift are no component
    for _ in range(max_components):
        b, j = np.unravel_index(int(np.argmax(S)), S.shape)
        a_max = float(S[b, j])
        if not a_max > threshold * ref:
            break
        band = max(2, int(round(1.5 / (df * block_s))))
        lo, hi = max(0, j - 3 * band), min(freq.size, j + 3 * band + 1)
        on = S[:, lo:hi].max(axis=1) > 0.1 * a_max
        idx = np.flatnonzero(on)
        fk = []
        for bb in idx:
            jj = lo + int(np.argmax(S[bb, lo:hi]))
            if 0 < jj < freq.size - 1:
                y0, y1, y2 = np.log(spec[bb, jj - 1:jj + 2] + 1e-300)
                d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) if (y0 - 2 * y1 + y2) < 0 else 0.0
            else:
                d = 0.0
            fk.append(freq[jj] + d * df)
        fk = np.array(fk)
        f_c = float(np.median(fk))
        s_span = (float(sb[idx].min()), float(sb[idx].max()))
        ds = s_span[1] - s_span[0]
        if idx.size >= 3 and ds > 0:
            slope = float(np.polyfit(sb[idx], fk, 1)[0])
        else:
            slope = float("nan")
        ratio = f_c / float(np.mean(sb[idx]))
        fixed = bool(math.isfinite(slope) and abs(slope) < fixed_tol * ratio)
        out.append({"channel": channel, "frequency_hz": f_c, "amplitude": a_max,
                    "time_s": (float(tb[idx].min() - 0.5 * block_s), float(tb[idx].max() + 0.5 * block_s)),
                    "speed_hz": s_span, "orders": (float(f_c / s_span[1]), float(f_c / s_span[0])),
                    "fixed_frequency": fixed,
                    "kind": "non-synchronous" if fixed else
                            ("untracked order" if math.isfinite(slope) else "undetermined (too short)"),
                    "order_estimate": None if fixed else float(ratio)})
        S[:, lo:hi] = 0.0
    return out
