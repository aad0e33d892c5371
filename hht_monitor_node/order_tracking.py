"""Order tracking through a run-up or coast-down: the orders of blocks of whole revolutions against speed.

    tr = track_orders(t, angle_deg, {"lateral_y": y})       # OrderTrack: orders against speed, blocks of revolutions
    tr.peaks("lateral_y")                                  # per order: the largest amplitude, its speed and phase
    o, speed, spec = order_spectra(t, angle_deg, y)        # waterfall in orders
    f, tb, spec = hz_spectra(t, y, fs, block_s=0.5)        # waterfall in Hz

**Tracking** (:func:`track_orders`, :func:`order_spectra`): each block of ``revs`` whole
revolutions [360 r, 360 (r + revs)) is resampled to ``points_per_rev`` points a revolution at
uniform angle (cubic spline in theta) and projected as a monitor window is
(:func:`~hht_monitor_node.orders.keyphasor_orders`); ``amplitude`` is 0-peak,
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

from .orders import DEFAULT_ORDERS, keyphasor_orders, order_label, unwrap_angle_deg

__all__ = ["OrderTrack", "track_orders", "order_spectra", "hz_spectra"]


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
