"""Fault features of one window from its Hilbert-Huang transform: the ring band of the torsional natural
frequency, the 1X IMF's instantaneous-frequency fluctuation, and lateral high-frequency bursts.

    tn_features(r, fs, f_rot, tn, n_rev, cfg)         # tors_tn_share, tors_tn_mod_depth / order / periodicity
    if_fluct(r, f_rot, theta, cfg)                    # if1x_fluct of one probe
    bursts([r_y, r_z], f_rot, fs, theta, e1x, cfg)    # burst_rate, burst_angle_spread_deg, burst_energy, angles

``r`` is the :class:`~hht_monitor_node.hht.HHTResult` of a normalised channel; the keys are
described in :mod:`.features`, which calls these.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import uniform_filter1d

from .feature_config import FeatureConfig
from .hht import moments
from .hht._hhs_bins import band_energy

__all__ = ["tn_features", "if_fluct", "bursts"]


def _moving_average(x: np.ndarray, m: int) -> np.ndarray:
    """Mean of the ``m`` samples ``x[i - m // 2 .. i - m // 2 + m - 1]`` at each i, the ends extended by their
    end samples (``np.pad``'s "edge"): scipy's running-sum ``uniform_filter1d``."""
    if m <= 1:
        return x
    return uniform_filter1d(x, m, mode="nearest")


def _band_energy(r, lo: float, hi: float) -> np.ndarray:
    """Instantaneous energy a^2 summed over the IMF samples with IF in [lo, hi] (per sample)."""
    out = np.zeros(r.signal.size)
    if r.n_imf:
        band_energy(r.amplitude, r.frequency, float(lo), float(hi), out)       # compiled, in one pass
    return out


def tn_features(r, fs: float, f_rot: float, tn: float, n_rev: float, cfg: FeatureConfig) -> dict:
    """HHT of the ring band: share of the IMF energy whose IF is within +-tn_band of ``tn``, and the
    amplitude modulation of that band (depth, order, periodicity). Depth and order are NaN when the
    band holds no energy."""
    nan = math.nan
    out = {"tors_tn_share": 0.0, "tors_tn_mod_depth": nan, "tors_tn_mod_order": nan,
           "tors_tn_mod_periodicity": nan}
    m = r.interior
    total = float(np.sum(r.amplitude[:, m] ** 2)) if r.n_imf else 0.0
    if total <= 0 or not (math.isfinite(tn) and tn > 0):
        return out
    e = _band_energy(r, tn * (1 - cfg.tn_band), tn * (1 + cfg.tn_band))
    out["tors_tn_share"] = float(e[m].sum() / total)
    env = _moving_average(np.sqrt(e), max(1, int(round(fs / tn))))
    ei = env[m]
    mean = moments.mean(ei)
    if mean <= 0:
        return out
    out["tors_tn_mod_depth"] = float(math.sqrt(2.0) * moments.std(ei) / mean)
    spec = np.abs(np.fft.rfft(env - moments.mean(env))) ** 2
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


def if_fluct(r, f_rot: float, theta: np.ndarray, cfg: FeatureConfig) -> float:
    """Std over shaft-angle bins of the 1X IMF's amplitude-weighted IF, / f_rot (NaN without a 1X IMF)."""
    k = _imf_1x(r, f_rot)
    if k is None:
        return math.nan
    m = r.interior_index
    f = r.frequency[k, m]
    w = r.amplitude[k, m] ** 2
    ang = np.mod(np.rad2deg(theta[m]), 360.0)
    nb = max(1, int(round(360.0 / cfg.if_bin_deg)))
    b = np.minimum((ang / 360.0 * nb).astype(int), nb - 1)
    sw = np.bincount(b, weights=w, minlength=nb)
    sf = np.bincount(b, weights=w * f, minlength=nb)
    ok = sw > 0
    if ok.sum() < 2:
        return math.nan
    prof = sf[ok] / sw[ok]
    return float(moments.std(prof) / f_rot)


def bursts(hhts: list, f_rot: float, fs: float, theta: np.ndarray, e1x: float, cfg: FeatureConfig) -> dict:
    out = {"burst_rate": 0.0, "burst_angle_spread_deg": 0.0, "burst_energy": 0.0, "burst_angles_deg": []}
    lo, hi = cfg.burst_min_order * f_rot, cfg.burst_max_order * f_rot
    e = sum(_band_energy(r, lo, hi) for r in hhts)
    n = e.size
    spr = fs / f_rot                                   # samples per revolution
    e = _moving_average(e, max(1, int(round(cfg.burst_smooth_deg / 360.0 * spr))))
    m = hhts[0].interior
    if not (e1x > 0) or not np.any(m):
        return {k: (math.nan if k != "burst_angles_deg" else []) for k in out}
    med = moments.median(e[hhts[0].interior_index])
    thr = max(cfg.burst_factor * med, cfg.burst_min_level * e1x)
    above = (e > thr) & m
    if not np.any(above):
        return out
    idx = np.flatnonzero(above)
    gap = max(1, int(round(cfg.burst_merge_deg / 360.0 * spr)))
    cut = [0, *(np.flatnonzero(np.diff(idx) > gap) + 1).tolist(), idx.size]
    segs = [idx[a:b] for a, b in zip(cut[:-1], cut[1:])]          # the runs of samples above the threshold
    peaks = [int(s[np.argmax(e[s])]) for s in segs]
    angles = [float(np.mod(np.rad2deg(theta[p]), 360.0)) for p in peaks]
    n_rev_int = float(m.sum()) / spr
    out["burst_rate"] = float(len(segs) / n_rev_int) if n_rev_int > 0 else math.nan
    out["burst_angles_deg"] = [round(a, 1) for a in angles]
    if len(angles) > 1:
        zc = np.exp(1j * np.deg2rad(angles))
        R = min(1.0, float(abs(zc.mean())))
        out["burst_angle_spread_deg"] = float(np.rad2deg(math.sqrt(max(0.0, -2.0 * math.log(max(R, 1e-12))))))
    out["burst_energy"] = float(e[above].sum() / (e1x * n))
    return out
