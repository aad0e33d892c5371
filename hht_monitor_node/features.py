"""Fault features of one monitor window (four revolutions): scale-free numbers from HHT and orders.

    f = window_features(y, z, tors, fs, f_rot, torsional_hz=95.35)     # dict of floats (+ burst angles)
    f, hhts = compute_features(y, z, tors, fs, f_rot)                  # also the HHTResult per channel

Every channel is centred and scaled to unit standard deviation before the HHT and
every feature is a ratio (shares of energy, amplitude ratios, depths, orders,
counts per revolution), so the values do not depend on units, unbalance level or
speed (amplitudes do; the ratios between them much less).

Rotation orders are taken by projecting on the shaft angle (order tracking):
``X_k = (2 / N) sum_n x_n exp(-j k theta_n)``; ``theta_n`` is the keyphasor angle
when given, else ``2 pi f_rot n / fs``. Over whole revolutions the orders are
orthogonal (exact, no leakage). The orbit ``q = y + j z`` (y up, z horizontal, so a
forward whirl turns y toward z) gives forward and backward whirl components
``Q_{+k} = (1/N) sum q exp(-j k theta)``, ``Q_{-k} = (1/N) sum q exp(+j k theta)``.

Features (keys of the dict; see ``docs/detector.md`` for the physics):

``tors_tn_share``
    Share of the torsional IMF energy (window interior) at samples whose
    instantaneous frequency lies within +-``tn_band`` of the torsional natural
    frequency (from configuration, or estimated: ``tors_tn_source``).
``tors_tn_lateral``
    The only cross-channel feature: amplitude of that band (``sqrt(2 share var)``,
    rad) times the disc radius (a displacement at the rim), relative to the forward
    1X orbit radius (m). A rub drives the torsional mode by friction, whatever the
    crack does to the torsional 1X and 2X, so a ring that is weak beside a crack's
    strong torsional 1X/2X (small share) still stands out against the lateral motion.
``tors_tn_mod_depth``, ``tors_tn_mod_order``, ``tors_tn_mod_periodicity``
    Amplitude modulation of that band: envelope ``e(t) = sqrt(sum a_i^2)`` over the
    in-band IMF samples, smoothed over one period of the mode. Depth
    ``sqrt(2) std(e) / mean(e)`` (1 for full sinusoidal AM); order of the largest
    envelope spectral line among the half orders 0.5X ... ``mod_max_order``;
    periodicity = share of the envelope's fluctuation power at those half orders.
``tors_1x``, ``tors_2x``, ``tors_12_share``, ``tors_2x_1x``
    Torsional 1X and 2X amplitude relative to sqrt(2) x the torsional RMS (1 for a
    pure tone), the share of the torsional variance in 1X + 2X, and 2X / 1X.
``lat_1x_share``
    Share of the lateral variance (both planes) at 1X: about 1 for a healthy rotor,
    about 2 / N for noise alone (then no order ratio below means anything).
``lat_y_2x``, ``lat_y_3x``, ``lat_z_2x``, ``lat_z_3x``
    Lateral 2X and 3X amplitude relative to 1X in each plane.
``lat_2x_whirl``, ``lat_3x_whirl``
    Minor semi-axis of the 2X (3X) orbit ellipse, ``| |Q_{+k}| - |Q_{-k}| |``, relative
    to the forward 1X radius ``|Q_{+1}|``. A crack breathing under gravity whirls at 2X
    (a near-circular forward 2X orbit: the minor axis is close to the major); a rub
    pushes along the contact normal, so its harmonics are nearly straight lines
    (minor axis ~ 0). Independent of the orientation of the axes.
``burst_rate``, ``burst_angles_deg``, ``burst_angle_spread_deg``, ``burst_energy``
    Time-localised bursts of high instantaneous frequency in the lateral response:
    the instantaneous energy of the IMF samples whose IF lies between
    ``burst_min_order`` and ``burst_max_order`` (both planes, smoothed over
    ``burst_smooth_deg``) above ``burst_factor`` x its median and above
    ``burst_min_level`` x the 1X energy. Count per revolution, the shaft angle of each
    burst's peak (0-360), the circular spread of those angles, and the burst energy
    relative to the 1X energy.
``if1x_fluct_y``, ``if1x_fluct_z``, ``if1x_fluct``
    Within-revolution fluctuation of the 1X IMF's instantaneous frequency: the
    amplitude-weighted IF averaged per ``if_bin_deg`` shaft-angle bin over the
    revolutions of the window (interior only); its standard deviation over the
    bins, divided by f_rot. ``if1x_fluct`` is the larger of the planes.

Non-finite or degenerate input (a flat channel) yields zeros for the affected
features, never NaN in the dict; bad arguments raise ``ValueError``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .hht import hht
from .hht._checks import check_rate, check_signal

__all__ = ["PAPER_TORSIONAL_HZ", "FeatureConfig", "window_features", "compute_features", "estimate_torsional_frequency",
           "order_amplitudes", "whirl_components", "FEATURE_KEYS"]


#: first torsional natural frequency of the paper's rotor (modal analysis of the model; paper: 95.5 Hz)
PAPER_TORSIONAL_HZ = 95.35


def _fail(name: str, value, allowed: str):
    raise ValueError(f"{name} = {value!r} is invalid: allowed {allowed}")


@dataclass(frozen=True)
class FeatureConfig:
    """Tunables of the feature extraction (defaults documented in docs/detector.md)."""

    #: half-width of the band around the torsional natural frequency, as a fraction of it
    tn_band: float = 0.12
    #: where the torsional natural frequency is searched when it is estimated (Hz; also >= 2.5X)
    tn_search_hz: tuple = (20.0, 500.0)
    #: highest modulating order searched (half orders 0.5X ... this)
    mod_max_order: float = 6.0
    #: lateral burst band, in orders of rotation
    burst_min_order: float = 3.5
    burst_max_order: float = 15.0
    #: a burst: smoothed band energy > burst_factor x its median and > burst_min_level x 1X energy
    burst_factor: float = 4.0
    burst_min_level: float = 2e-3
    burst_smooth_deg: float = 10.0
    #: bursts closer than this (shaft degrees) are merged
    burst_merge_deg: float = 30.0
    #: shaft-angle bin of the 1X IF profile, degrees
    if_bin_deg: float = 10.0
    #: disc radius (m): turns the torsional ring (rad) into a rim displacement for ``tors_tn_lateral``
    disc_radius_m: float = 0.09

    def __post_init__(self):
        def pos(name, lo=0.0, hi=math.inf):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo < v <= hi:
                _fail(f"FeatureConfig.{name}", v, f"a finite number in ({lo}, {hi}]")
        pos("tn_band", 0.0, 0.5)
        pos("mod_max_order", 0.5, 50.0)
        pos("burst_min_order", 1.0, 1000.0)
        pos("burst_max_order", 1.0, 1000.0)
        pos("burst_factor", 1.0, 1e6)
        pos("burst_min_level", 0.0, 1e6)
        pos("burst_smooth_deg", 0.0, 360.0)
        pos("burst_merge_deg", 0.0, 360.0)
        pos("if_bin_deg", 0.0, 180.0)
        pos("disc_radius_m", 0.0, 100.0)
        if self.burst_max_order <= self.burst_min_order:
            _fail("FeatureConfig.burst_max_order", self.burst_max_order,
                  f"a number > burst_min_order = {self.burst_min_order}")
        s = self.tn_search_hz
        if (not isinstance(s, (tuple, list)) or len(s) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in s)
                or not 0 < s[0] < s[1]):
            _fail("FeatureConfig.tn_search_hz", s, "a pair (lo, hi) of frequencies in Hz with 0 < lo < hi")
        object.__setattr__(self, "tn_search_hz", (float(s[0]), float(s[1])))

    def as_dict(self) -> dict:
        d = asdict(self)
        d["tn_search_hz"] = list(self.tn_search_hz)
        return d


#: the numeric feature keys, in a fixed order
FEATURE_KEYS = (
    "f_rot_hz", "fs_hz", "torsional_hz", "tn_order",
    "tors_tn_share", "tors_tn_lateral", "tors_tn_mod_depth", "tors_tn_mod_order", "tors_tn_mod_periodicity",
    "tors_1x", "tors_2x", "tors_12_share", "tors_2x_1x",
    "lat_1x_share", "lat_y_2x", "lat_y_3x", "lat_z_2x", "lat_z_3x", "lat_2x_whirl", "lat_3x_whirl",
    "burst_rate", "burst_angle_spread_deg", "burst_energy",
    "if1x_fluct_y", "if1x_fluct_z", "if1x_fluct",
)


# --------------------------------------------------------------------------- helpers

def _normalise(x: np.ndarray) -> np.ndarray:
    """``(x - mean) / std``; zeros when x is flat (its variation at the rounding level of its offset)."""
    c = x - x.mean()
    s = float(np.std(c))
    peak = float(np.max(np.abs(x))) if x.size else 0.0
    if not math.isfinite(s) or s == 0.0 or s <= 1e-12 * peak:
        return np.zeros_like(c)
    return c / s


def _angle(n: int, fs: float, f_rot: float, shaft_angle_deg) -> np.ndarray:
    """Shaft angle in radians per sample (keyphasor if given, else uniform speed)."""
    if shaft_angle_deg is None:
        return 2.0 * np.pi * f_rot * np.arange(n) / fs
    a = np.asarray(shaft_angle_deg, dtype=np.float64)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        _fail("shaft_angle_deg", f"array of shape {a.shape}", f"a finite 1-D array of {n} samples")
    # unwrap an angle given in [0, 360)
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


def _ratio(a: float, b: float) -> float:
    return float(a / b) if b > 0 and math.isfinite(a / b) else 0.0


def _moving_average(x: np.ndarray, m: int) -> np.ndarray:
    if m <= 1:
        return x
    k = np.ones(m) / m
    pad = m // 2
    xp = np.pad(x, (pad, m - 1 - pad), mode="edge")
    return np.convolve(xp, k, mode="valid")


def _band_energy(r, lo: float, hi: float) -> np.ndarray:
    """Instantaneous energy a^2 summed over the IMF samples with IF in [lo, hi] (per sample)."""
    if r.n_imf == 0:
        return np.zeros(r.signal.size)
    m = (r.frequency >= lo) & (r.frequency <= hi)
    return np.sum(np.where(m, r.amplitude ** 2, 0.0), axis=0)


def estimate_torsional_frequency(torsional, fs: float, f_rot: float, *, config: FeatureConfig | None = None,
                                 result=None) -> tuple[float, float]:
    """Estimate the torsional natural frequency from one window of the torsional response.

    The peak of the Hilbert marginal spectrum (a^2 over the interior, 1 %-wide
    bins, smoothed over five) between ``max(tn_search_hz[0], 2.5 f_rot)`` and
    ``min(tn_search_hz[1], 0.4 fs)``. Returns ``(frequency_hz, share)``: share is the
    fraction of the torsional IMF energy within +-``tn_band`` of it (a confidence:
    the estimate means little when it is small). ``(nan, 0.0)`` if there is nothing to find.
    """
    cfg = config or FeatureConfig()
    fs = check_rate(fs, "fs")
    f_rot = check_rate(f_rot, "f_rot")
    r = result if result is not None else hht(_normalise(check_signal(torsional, "torsional", 8)), fs)
    lo = max(cfg.tn_search_hz[0], 2.5 * f_rot)
    hi = min(cfg.tn_search_hz[1], 0.4 * fs)
    if r.n_imf == 0 or not lo < hi:
        return float("nan"), 0.0
    m = r.interior
    a2 = (r.amplitude[:, m] ** 2).ravel()
    f = r.frequency[:, m].ravel()
    sel = (f >= lo) & (f <= hi)
    if not np.any(sel) or a2[sel].sum() <= 0:
        return float("nan"), 0.0
    edges = np.geomspace(lo, hi, max(8, int(math.log(hi / lo) / math.log(1.01)) + 1))
    h, _ = np.histogram(f[sel], bins=edges, weights=a2[sel])
    hs = np.convolve(h, np.ones(5) / 5, mode="same")
    k = int(np.argmax(hs))
    j0, j1 = max(0, k - 2), min(h.size, k + 3)
    centres = np.sqrt(edges[:-1] * edges[1:])
    fk = float(np.sum(centres[j0:j1] * h[j0:j1]) / max(h[j0:j1].sum(), 1e-300))
    band = (f >= fk * (1 - cfg.tn_band)) & (f <= fk * (1 + cfg.tn_band))
    share = float(a2[band].sum() / a2.sum()) if a2.sum() > 0 else 0.0
    return fk, share


def _tn_features(r, fs: float, f_rot: float, tn: float, n_rev: float, cfg: FeatureConfig) -> dict:
    out = {"tors_tn_share": 0.0, "tors_tn_mod_depth": 0.0, "tors_tn_mod_order": 0.0,
           "tors_tn_mod_periodicity": 0.0}
    if r.n_imf == 0 or not (math.isfinite(tn) and tn > 0):
        return out
    m = r.interior
    total = float(np.sum(r.amplitude[:, m] ** 2))
    e = _band_energy(r, tn * (1 - cfg.tn_band), tn * (1 + cfg.tn_band))
    if total <= 0:
        return out
    out["tors_tn_share"] = float(e[m].sum() / total)
    env = _moving_average(np.sqrt(e), max(1, int(round(fs / tn))))
    ei = env[m]
    mean = float(ei.mean())
    if mean <= 0:
        return out
    out["tors_tn_mod_depth"] = float(math.sqrt(2.0) * ei.std() / mean)
    # envelope spectrum over the whole window (bins of 1 / n_rev orders); half orders 0.5X .. max
    spec = np.abs(np.fft.rfft(env - env.mean())) ** 2
    n = env.size
    bins = np.arange(spec.size)
    orders = bins * (fs / n) / f_rot
    half = np.abs(orders * 2 - np.round(orders * 2)) < 0.5 / max(n_rev, 1.0)
    cand = half & (orders >= 0.5 - 1e-9) & (orders <= cfg.mod_max_order + 1e-9)
    allb = (orders > 0.5 / max(n_rev, 1.0) * 0.999) & (orders <= cfg.mod_max_order + 1e-9)
    if np.any(cand) and spec[allb].sum() > 0:
        k = int(bins[cand][np.argmax(spec[cand])])
        out["tors_tn_mod_order"] = float(round(2 * orders[k]) / 2)
        out["tors_tn_mod_periodicity"] = float(spec[cand].sum() / spec[allb].sum())
    return out


def _imf_1x(r, f_rot: float) -> int | None:
    if r.n_imf == 0:
        return None
    mf = r.mean_frequency
    share = r.energy_share
    ok = np.isfinite(mf) & (mf > 0.6 * f_rot) & (mf < 1.6 * f_rot)
    if np.any(ok):
        return int(np.flatnonzero(ok)[np.argmax(share[ok])])
    good = np.isfinite(mf) & (mf > 0)
    if not np.any(good):
        return None
    idx = np.flatnonzero(good)
    return int(idx[np.argmin(np.abs(np.log(mf[good] / f_rot)))])


def _if_fluct(r, f_rot: float, theta: np.ndarray, cfg: FeatureConfig) -> float:
    k = _imf_1x(r, f_rot)
    if k is None:
        return 0.0
    m = r.interior
    f = r.frequency[k, m]
    w = r.amplitude[k, m] ** 2
    ang = np.mod(np.rad2deg(theta[m]), 360.0)
    nb = max(1, int(round(360.0 / cfg.if_bin_deg)))
    b = np.minimum((ang / 360.0 * nb).astype(int), nb - 1)
    sw = np.bincount(b, weights=w, minlength=nb)
    sf = np.bincount(b, weights=w * f, minlength=nb)
    ok = sw > 0
    if ok.sum() < 2:
        return 0.0
    prof = sf[ok] / sw[ok]
    return float(np.std(prof) / f_rot)


def _bursts(ry, rz, f_rot: float, fs: float, theta: np.ndarray, e1x: float, cfg: FeatureConfig) -> dict:
    out = {"burst_rate": 0.0, "burst_angle_spread_deg": 0.0, "burst_energy": 0.0, "burst_angles_deg": []}
    lo, hi = cfg.burst_min_order * f_rot, cfg.burst_max_order * f_rot
    e = _band_energy(ry, lo, hi) + _band_energy(rz, lo, hi)
    n = e.size
    spr = fs / f_rot                                   # samples per revolution
    e = _moving_average(e, max(1, int(round(cfg.burst_smooth_deg / 360.0 * spr))))
    m = ry.interior
    if e1x <= 0 or not np.any(m):
        return out
    med = float(np.median(e[m]))
    thr = max(cfg.burst_factor * med, cfg.burst_min_level * e1x)
    above = (e > thr) & m
    if not np.any(above):
        return out
    # segments of consecutive samples above the threshold, merged when closer than burst_merge_deg
    idx = np.flatnonzero(above)
    gap = max(1, int(round(cfg.burst_merge_deg / 360.0 * spr)))
    splits = np.flatnonzero(np.diff(idx) > gap) + 1
    segs = np.split(idx, splits)
    peaks = [int(s[np.argmax(e[s])]) for s in segs]
    angles = [float(np.mod(np.rad2deg(theta[p]), 360.0)) for p in peaks]
    n_rev_int = float(m.sum()) / spr
    out["burst_rate"] = float(len(segs) / n_rev_int) if n_rev_int > 0 else 0.0
    out["burst_angles_deg"] = [round(a, 1) for a in angles]
    if len(angles) > 1:
        z = np.exp(1j * np.deg2rad(angles))
        R = min(1.0, float(abs(z.mean())))
        out["burst_angle_spread_deg"] = float(np.rad2deg(math.sqrt(max(0.0, -2.0 * math.log(max(R, 1e-12))))))
    out["burst_energy"] = float(e[above].sum() / (e1x * n))
    return out


# --------------------------------------------------------------------------- public API

def compute_features(lateral_y, lateral_z, torsional, fs: float, f_rot: float, *, torsional_hz: float | None = None,
                     config: FeatureConfig | None = None, shaft_angle_deg=None, hht_options: dict | None = None
                     ) -> tuple[dict, dict]:
    """Features of one window and the HHT of each (normalised) channel.

    Parameters
    ----------
    lateral_y, lateral_z, torsional : array_like, 1-D, same length, finite
        Vertical and horizontal displacement of the disc (any unit), torsional twist.
    fs, f_rot : float
        Sample rate and shaft speed, Hz.
    torsional_hz : float, optional
        Torsional natural frequency (configuration); None estimates it from the window.
    config : FeatureConfig, optional
    shaft_angle_deg : array_like, optional
        Keyphasor angle of each sample (unwrapped or wrapped to [0, 360)); default
        uniform rotation at ``f_rot`` from angle 0 at the first sample.
    hht_options : dict, optional
        Passed to :func:`~hht_monitor_node.hht.hht`.

    Returns
    -------
    features : dict
        See the module notes; ``burst_angles_deg`` is a list, ``tors_tn_source`` a string.
    hhts : dict
        ``{"lateral_y": HHTResult, "lateral_z": ..., "torsional": ...}`` of the normalised channels.
    """
    cfg = config or FeatureConfig()
    if not isinstance(cfg, FeatureConfig):
        _fail("config", cfg, "a FeatureConfig")
    fs = check_rate(fs, "fs")
    f_rot = check_rate(f_rot, "f_rot")
    y = check_signal(lateral_y, "lateral_y", 16)
    z = check_signal(lateral_z, "lateral_z", 16)
    t = check_signal(torsional, "torsional", 16)
    if not y.size == z.size == t.size:
        _fail("lateral_y, lateral_z, torsional", (y.size, z.size, t.size), "three arrays of the same length")
    if torsional_hz is not None:
        torsional_hz = check_rate(torsional_hz, "torsional_hz")
    if f_rot >= fs / 8:
        _fail("f_rot", f_rot, f"a shaft speed below fs / 8 = {fs / 8:g} Hz (at least 8 samples per revolution)")
    opts = dict(hht_options or {})
    n = y.size
    theta = _angle(n, fs, f_rot, shaft_angle_deg)
    n_rev = float((theta[-1] - theta[0]) / (2 * np.pi) + 1.0 / (fs / f_rot)) if n > 1 else 0.0
    yn, zn, tnorm = _normalise(y), _normalise(z), _normalise(t)
    hhts = {"lateral_y": hht(yn, fs, **opts), "lateral_z": hht(zn, fs, **opts), "torsional": hht(tnorm, fs, **opts)}

    feats: dict = {"f_rot_hz": f_rot, "fs_hz": fs}
    if torsional_hz is None:
        tn, _share = estimate_torsional_frequency(tnorm, fs, f_rot, config=cfg, result=hhts["torsional"])
        feats["tors_tn_source"] = "estimated"
    else:
        tn = torsional_hz
        feats["tors_tn_source"] = "config"
    feats["torsional_hz"] = float(tn) if math.isfinite(tn) else 0.0
    feats["tn_order"] = float(tn / f_rot) if math.isfinite(tn) else 0.0
    feats.update(_tn_features(hhts["torsional"], fs, f_rot, tn, n_rev, cfg))
    # the ring at the disc rim against the forward 1X orbit radius (both in metres)
    fwd, bwd = whirl_components(y, z, theta, (1, 2, 3))
    r1 = float(abs(fwd[0]))
    ring = cfg.disc_radius_m * math.sqrt(2.0 * feats["tors_tn_share"] * float(np.var(t)))
    feats["tors_tn_lateral"] = _ratio(ring, r1)

    # torsional orders
    ct = order_amplitudes(tnorm, theta, (1, 2))
    a1, a2 = float(abs(ct[0])), float(abs(ct[1]))
    ref = math.sqrt(2.0) * float(np.std(tnorm))
    feats["tors_1x"] = _ratio(a1, ref)
    feats["tors_2x"] = _ratio(a2, ref)
    feats["tors_12_share"] = _ratio(0.5 * (a1 * a1 + a2 * a2), float(np.var(tnorm)))
    feats["tors_2x_1x"] = _ratio(a2, a1)

    # lateral orders, per plane and as whirl
    cy = np.abs(order_amplitudes(yn, theta, (1, 2, 3)))
    cz = np.abs(order_amplitudes(zn, theta, (1, 2, 3)))
    feats["lat_1x_share"] = 0.25 * float(cy[0] ** 2 + cz[0] ** 2)     # unit-variance channels: (A^2/2 + A^2/2) / 2
    feats["lat_y_2x"], feats["lat_y_3x"] = _ratio(cy[1], cy[0]), _ratio(cy[2], cy[0])
    feats["lat_z_2x"], feats["lat_z_3x"] = _ratio(cz[1], cz[0]), _ratio(cz[2], cz[0])
    feats["lat_2x_whirl"] = _ratio(abs(abs(fwd[1]) - abs(bwd[1])), r1)
    feats["lat_3x_whirl"] = _ratio(abs(abs(fwd[2]) - abs(bwd[2])), r1)

    # bursts (normalised channels: the 1X energy per sample is (|cy1|^2 + |cz1|^2) / 2)
    e1x = 0.5 * float(cy[0] ** 2 + cz[0] ** 2)
    b = _bursts(hhts["lateral_y"], hhts["lateral_z"], f_rot, fs, theta, e1x, cfg)
    angles = b.pop("burst_angles_deg")
    feats.update(b)

    fy = _if_fluct(hhts["lateral_y"], f_rot, theta, cfg)
    fz = _if_fluct(hhts["lateral_z"], f_rot, theta, cfg)
    feats["if1x_fluct_y"], feats["if1x_fluct_z"], feats["if1x_fluct"] = fy, fz, max(fy, fz)

    for k in FEATURE_KEYS:
        v = feats[k]
        feats[k] = float(v) if math.isfinite(v) else 0.0
    feats["burst_angles_deg"] = angles
    return feats, hhts


def window_features(lateral_y, lateral_z, torsional, fs: float, f_rot: float, *, torsional_hz: float | None = None,
                    config: FeatureConfig | None = None, shaft_angle_deg=None, hht_options: dict | None = None
                    ) -> dict:
    """The feature dict of one window (see :func:`compute_features`)."""
    return compute_features(lateral_y, lateral_z, torsional, fs, f_rot, torsional_hz=torsional_hz, config=config,
                            shaft_angle_deg=shaft_angle_deg, hht_options=hht_options)[0]
