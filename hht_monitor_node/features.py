"""Fault features of one monitor window (whole revolutions): scale-free numbers from orders and the HHT.

    f = window_features(y, z, tors, fs, f_rot, shaft_angle_deg=angle)   # dict (floats, a few strings / lists)
    f, hhts = compute_features(y, z, tors, fs, f_rot)                   # also the HHTResult per channel
    f = window_features(y, None, None, fs, f_rot)                       # one probe, no torsional channel

Only what a plant measures goes in: lateral displacement from one or two probes
(``lateral_y``, ``lateral_z``, y vertical), the shaft angle of each sample (from the
keyphasor; without it uniform rotation at ``f_rot``) and, where it exists, the
torsional vibration. Nothing about the rotor: its torsional natural frequency is
estimated from the data (:mod:`.torsional_estimate`) unless the user gives
``torsional_hz`` from their own modal analysis. Every feature is a ratio within a
channel (shares of variance, amplitude ratios, ratios to the window's own noise
floor), so units, gains and the unbalance level cancel.

Orders (:mod:`.orders`): the window holds ``n_rev`` whole revolutions, so the order
bins k / n_rev are orthogonal; for four revolutions the odd quarter orders carry only
noise (a steady motion repeats after one or two revolutions) and give the window's
noise floor: their mean power, plus ``floor_db`` (-80 dB) of the channel's variance per bin on
every bin, as if white noise of that level were added, so that a noise-free window (a
simulation, whose floor is round-off, ~1e-30) is analysed as a window with that noise instead
of giving ratios of 1e24 (an empty band then has a ratio of 1 to the floor, as in a noisy
window). Powers are shares of the channel's variance (both probes summed).

Bounded features: every ratio is to a quantity a decided window has, bounded away from zero
(the 1X share, the whole 1X of the orbit, the floor above), and an order (2X, 3X) counts in the
ratio and orbit features only where its power stands ``order_snr_min`` (10) x above the floor;
below, the feature is 0 (that order is not in the window), not a ratio of noise.

Features (keys; physics in ``docs/detector.md``):

torsional (absent without a torsional channel or when it is flat in the window)
    ``torsional_hz``, ``tn_order``, ``tors_tn_source`` (``estimated`` / ``config``),
    ``tn_method``, ``tn_agreement``, ``tn_damping_ratio``: the natural frequency used;
    ``tors_signal_share``: the share of the torsional variance in its synchronous lines (0.5X
    to the highest order) above the window's noise floor: the detector uses the torsional
    channel only when it holds something (``DetectorConfig.min_torsional_share``);
    ``tors_1x_share``, ``tors_2x_share``, ``tors_3x_share``: variance shares at 1X-3X
    (a breathing crack twists the shaft at 1X and 2X);
    ``tors_high_share``: share at the synchronous orders >= 2.5X above the noise floor;
    ``tors_ring_share``: share within one order of the natural frequency (the ring
    each contact leaves: a rub's friction impulse);
    ``tors_comb_snr``: mean power of the synchronous lines from 2.5 orders above the
    natural frequency to the highest order analysed, less the ``comb_drop`` strongest, over
    the noise floor (an impulse excites every order; a smooth crack forcing only the first few);
    ``tors_ring_peak``: as ``lat_ring_peak``, of the torsional channel;
    ``tors_subharmonic_share``, ``tors_subharmonic_snr``: at the half orders 0.5X, 1.5X ...
    (period-2 motion);
    HHT of the ring band (+-``tn_band``): ``tors_tn_share`` (IMF energy whose IF is in
    the band), ``tors_tn_mod_depth`` (``sqrt 2 std / mean`` of its envelope),
    ``tors_tn_mod_order``, ``tors_tn_mod_periodicity``.
lateral (one or two probes)
    ``lat_1x_share``: variance share at 1X (about 1 for a rotor, 2 / N for noise alone);
    ``lat_2x_1x``, ``lat_3x_1x``: amplitude ratios to 1X; ``lat_high_share``,
    ``lat_high_snr``: synchronous orders >= 4X (contact impulses) above / over the noise
    floor; ``lat_comb_snr``: mean power of the synchronous lines from ``comb_min_order`` (8X)
    to the highest order, less the ``comb_drop`` (2) strongest, over the noise floor: impacts
    excite every order, a breathing crack only its first few harmonics (white noise alone
    gives 0.9 +- 0.15); ``lat_ring_peak``: the strongest bin between the synchronous lines from
    ``ring_min_order`` (1.5X) up over their median (white noise ~8; a natural frequency rung by
    contacts that is not synchronous stands far above); ``lat_subharmonic_share``,
    ``lat_subharmonic_snr``; per probe ``lat_y_2x``,
    ``lat_y_3x`` (``lat_z_...``); HHT: ``burst_rate``, ``burst_angles_deg``,
    ``burst_angle_spread_deg``, ``burst_energy`` (high-IF bursts), ``if1x_fluct`` (the 1X
    IMF's IF fluctuation within a revolution).
two probes only (the orbit ``q = y + j z`` in the rotor frame: y up, z at 90 deg in the sense of
rotation, so forward whirl ``Q_{+k}`` turns with the shaft and ``Q_{-k}`` against it; a plant's
probe angles and direction of rotation are turned into this frame before the features,
``msgs_util.probes``). Each order is over the whole 1X, ``|Q_1| = sqrt(|Q_{+1}|^2 + |Q_{-1}|^2)``,
which a decided window has whichever way it whirls:
    ``lat_2x_whirl``, ``lat_3x_whirl``: the forward minor semi-axis of the 2X (3X) orbit ellipse,
    ``max(0, |Q_{+k}| - |Q_{-k}|)`` / ``|Q_1|`` (a crack breathing under gravity whirls forward at
    2X; a rub's harmonics are straight lines along the contact normal; a 2X whirling backward, as
    a misaligned coupling on anisotropic supports can give, is no crack whirl: 0); ``lat_2x_major``,
    ``lat_3x_major``: major semi-axis / ``|Q_1|`` (0 where the order is below the floor);
    ``lat_2x_roundness``, ``lat_3x_roundness``: minor / major semi-axis of the 2X (3X) orbit ellipse,
    ``||Q_{+k}| - |Q_{-k}|| / (|Q_{+k}| + |Q_{-k}|)``, in [0, 1], whichever way it whirls (1 a circle,
    0 a straight line; 0 where the order is below the floor): a rub's own harmonics are straight
    lines along the contact normal, a breathing crack's 2X an ellipse, so with contact it is the
    part of the orbit that is not a line that tells a crack;
    ``lat_1x_backward``: ``|Q_{-1}| / |Q_1|``, in [0, 1] (reported; no score uses it: a
    backward 1X orbit is no crack or rub by itself).

``channels`` (e.g. ``"lateral_y,lateral_z,torsional"``) and ``torsional_status``
(``ok``, ``absent``, ``flat``) say what was used. A feature that cannot be computed is
NaN, never a silent 0: :func:`invalid_features` lists them with the reason and the
detector refuses a window whose model needs one. Bad arguments raise ``ValueError``.
"""
from __future__ import annotations

import math

import numpy as np

from msgs_util.errors import fail

from .feature_config import HIGH_ORDER, FeatureConfig
from .hht import hht_many, moments
from .hht._checks import check_rate, check_signal
from .hht_features import bursts, if_fluct, tn_features
from .orders import OrderBasis, order_spectrum, shaft_angle_rad, whirl_components
from .torsional_estimate import MIN_ORDER, estimate_torsional_frequency

__all__ = ["FeatureConfig", "window_features", "compute_features", "invalid_features", "drop_torsional",
           "whirl_components", "FEATURE_KEYS", "LATERAL_KEYS", "ORBIT_KEYS", "TORSIONAL_KEYS",
           "HIGH_ORDER"]


#: numeric feature keys by group (present when the group's channels are)
LATERAL_KEYS = ("f_rot_hz", "fs_hz", "n_rev", "lat_1x_share", "lat_2x_1x", "lat_3x_1x", "lat_high_share",
                "lat_high_snr", "lat_comb_snr", "lat_ring_peak", "lat_subharmonic_share", "lat_subharmonic_snr", "lat_y_2x", "lat_y_3x",
                "burst_rate", "burst_angle_spread_deg", "burst_energy", "if1x_fluct_y", "if1x_fluct")
ORBIT_KEYS = ("lat_z_2x", "lat_z_3x", "lat_2x_whirl", "lat_2x_major", "lat_3x_whirl", "lat_3x_major",
              "lat_2x_roundness", "lat_3x_roundness", "lat_1x_backward", "if1x_fluct_z")
TORSIONAL_KEYS = ("torsional_hz", "tn_order", "tn_agreement", "tn_damping_ratio", "tors_signal_share", "tors_1x_share",
                  "tors_2x_share", "tors_3x_share", "tors_high_share", "tors_ring_share", "tors_comb_snr",
                  "tors_subharmonic_share", "tors_subharmonic_snr", "tors_ring_peak", "tors_tn_share", "tors_tn_mod_depth",
                  "tors_tn_mod_order", "tors_tn_mod_periodicity")
#: every numeric key (a window has those of its channels)
FEATURE_KEYS = LATERAL_KEYS + ORBIT_KEYS + TORSIONAL_KEYS


# --------------------------------------------------------------------------- helpers

def _normalise(x: np.ndarray) -> np.ndarray:
    """``(x - mean) / std``; zeros when x is flat (its variation at the rounding level of its offset)."""
    c = x - moments.mean(x)
    s = moments.std(c)
    peak = float(np.max(np.abs(x))) if x.size else 0.0
    if not math.isfinite(s) or s == 0.0 or s <= 1e-12 * peak:
        return np.zeros_like(c)
    return c / s


def _ratio(a: float, b: float) -> float:
    """a / b; NaN when b is not > 0 (undefined, never a silent 0)."""
    return float(a / b) if b > 0 and math.isfinite(a / b) else math.nan


def _subharmonic(spec):
    """Mask of the half orders 0.5X, 1.5X, ... of an order spectrum."""
    o = spec.orders
    return spec.synchronous & (np.abs(o - np.round(o)) > 0.25)


def _torsional_orders(t: np.ndarray, theta, fs, f_rot, n_rev, hi, E, torsional_hz, cfg: FeatureConfig
                      ) -> tuple[dict, float]:
    spec = order_spectrum(t, theta, n_rev, hi, E, floor_min=cfg.floor_share)
    est = estimate_torsional_frequency(t, fs, f_rot, theta, n_rev=n_rev, max_order=hi, spectrum=spec,
                                       phasor_rows=E)
    f: dict = {"tn_agreement": est.agreement, "tn_damping_ratio": est.damping_ratio}
    if torsional_hz is None:
        tn = est.frequency_hz
        f.update(tors_tn_source="estimated", tn_method=est.method)
    else:
        tn = float(torsional_hz)
        f.update(tors_tn_source="config", tn_method="config")
    k = tn / f_rot if math.isfinite(tn) else math.nan
    f["torsional_hz"] = tn
    f["tn_order"] = k
    f["tors_signal_share"] = spec.excess(spec.band(0.5, hi))
    f["tors_1x_share"], f["tors_2x_share"], f["tors_3x_share"] = spec.at(1.0), spec.at(2.0), spec.at(3.0)
    f["tors_high_share"] = spec.excess(spec.band(MIN_ORDER, hi))
    if math.isfinite(k):
        f["tors_ring_share"] = spec.excess(spec.band(k - 1.0, k + 1.0))
        f["tors_comb_snr"] = spec.snr(spec.band(min(k + 2.5, hi - 5.0), hi), drop=cfg.comb_drop)
    else:
        f["tors_ring_share"] = f["tors_comb_snr"] = math.nan
    sub = _subharmonic(spec)
    f["tors_subharmonic_share"], f["tors_subharmonic_snr"] = spec.excess(sub), spec.snr(sub)
    f["tors_ring_peak"] = spec.ring_peak(cfg.ring_min_order)
    return f, tn


def _lateral_orders(chans: list, theta, n_rev, hi, E, cfg: FeatureConfig) -> tuple[dict, object]:
    spec = order_spectrum(chans, theta, n_rev, hi, E, floor_min=cfg.floor_share)
    s1 = spec.at(1.0)
    keep = {k: spec.above(float(k), cfg.order_snr_min) for k in (2, 3)}    # the order stands above the floor

    def amp_ratio(k):
        return math.sqrt(_ratio(spec.at(float(k)), s1)) if keep[k] else 0.0
    f = {"lat_1x_share": s1, "lat_2x_1x": amp_ratio(2) if s1 > 0 else math.nan,
         "lat_3x_1x": amp_ratio(3) if s1 > 0 else math.nan}
    high = spec.band(HIGH_ORDER, hi)
    f["lat_high_share"], f["lat_high_snr"] = spec.excess(high), spec.snr(high)
    f["lat_comb_snr"] = spec.snr(spec.band(min(cfg.comb_min_order, hi - 5.0), hi), drop=cfg.comb_drop)
    f["lat_ring_peak"] = spec.ring_peak(cfg.ring_min_order)
    sub = _subharmonic(spec)
    f["lat_subharmonic_share"], f["lat_subharmonic_snr"] = spec.excess(sub), spec.snr(sub)
    rows = [n_rev - 1, 2 * n_rev - 1, 3 * n_rev - 1]           # orders 1, 2, 3 among the k / n_rev bins
    for name, X in zip(("y", "z"), spec.components):       # each probe's order components (the projection once)
        a = np.abs(X[rows])
        f[f"lat_{name}_2x"] = _ratio(a[1], a[0]) if keep[2] else 0.0
        f[f"lat_{name}_3x"] = _ratio(a[2], a[0]) if keep[3] else 0.0
    return f, spec


def _orbit(y, z, theta, spec, E: OrderBasis, cfg: FeatureConfig) -> dict:
    """Whirl of the orbit ``y + j z`` (rotor frame: forward = the sense of rotation; the whirl features count the
    forward part only), each order over the whole 1X, ``sqrt(|Q+1|^2 + |Q-1|^2)``, which a window that gets a
    decision has (``min_1x_share``) whichever way it whirls; 2X and 3X count only above the noise floor
    (``order_snr_min``), else 0."""
    fwd, bwd = whirl_components(y, z, theta, (1, 2, 3), E)
    F, B = np.abs(fwd), np.abs(bwd)
    r1 = float(math.hypot(F[0], B[0]))
    out = {"lat_1x_backward": _ratio(B[0], r1)}
    for k in (2, 3):
        on = spec.above(float(k), cfg.order_snr_min)
        out[f"lat_{k}x_whirl"] = _ratio(max(0.0, F[k - 1] - B[k - 1]), r1) if on else 0.0
        out[f"lat_{k}x_major"] = _ratio(F[k - 1] + B[k - 1], r1) if on else 0.0
        # minor / major semi-axis, either sense: the major axis is at least the order's amplitude, which stands
        # above the floor wherever the order counts
        out[f"lat_{k}x_roundness"] = _ratio(abs(F[k - 1] - B[k - 1]), F[k - 1] + B[k - 1]) if on else 0.0
    return out


# --------------------------------------------------------------------------- public API

def compute_features(lateral_y, lateral_z, torsional, fs: float, f_rot: float, *, torsional_hz: float | None = None,
                     config: FeatureConfig | None = None, shaft_angle_deg=None, hht_options: dict | None = None
                     ) -> tuple[dict, dict]:
    """Features of one window and the HHT of each (normalised) channel.

    Parameters
    ----------
    lateral_y : array_like, 1-D, finite
        A lateral displacement probe (any unit), y (vertical) if there are two.
    lateral_z, torsional : array_like or None
        The second (horizontal) probe and the torsional vibration, same length; None when
        the plant does not measure them.
    fs, f_rot : float
        Sample rate and shaft speed (from the keyphasor), Hz.
    torsional_hz : float, optional
        Torsional natural frequency from the user's modal analysis; None (default) estimates it.
    config : FeatureConfig, optional
    shaft_angle_deg : array_like, optional
        Keyphasor angle of each sample (unwrapped or wrapped to [0, 360)); default uniform
        rotation at ``f_rot`` from angle 0 at the first sample.
    hht_options : dict, optional
        Passed to :func:`~hht_monitor_node.hht.hht`.

    Returns
    -------
    features : dict
        See the module notes.
    hhts : dict
        HHTResult of each normalised channel present (``lateral_y``, ``lateral_z``, ``torsional``).
    """
    cfg = config or FeatureConfig()
    if not isinstance(cfg, FeatureConfig):
        fail("config", cfg, "a FeatureConfig")
    fs = check_rate(fs, "fs")
    f_rot = check_rate(f_rot, "f_rot")
    y = check_signal(lateral_y, "lateral_y", 16)
    z = None if lateral_z is None else check_signal(lateral_z, "lateral_z", 16)
    t = None if torsional is None else check_signal(torsional, "torsional", 16)
    sizes = [a.size for a in (y, z, t) if a is not None]
    if len(set(sizes)) != 1:
        fail("lateral_y, lateral_z, torsional", tuple(None if a is None else a.size for a in (y, z, t)),
             "arrays of the same length")
    if torsional_hz is not None:
        torsional_hz = check_rate(torsional_hz, "torsional_hz")
    if f_rot >= fs / 8:
        fail("f_rot", f_rot, f"a shaft speed below fs / 8 = {fs / 8:g} Hz (at least 8 samples per revolution)")
    n = y.size
    if shaft_angle_deg is not None:
        a = np.asarray(shaft_angle_deg, dtype=np.float64)
        if a.shape != (n,) or not np.all(np.isfinite(a)):
            fail("shaft_angle_deg", f"array of shape {a.shape}", f"a finite 1-D array of {n} samples")
    theta = shaft_angle_rad(shaft_angle_deg, n, fs, f_rot)
    n_rev = int(round(float(theta[-1] - theta[0]) / (2 * np.pi) + f_rot / fs))
    if n_rev < 3:
        fail("window", f"{n_rev} revolution(s)", "at least 3 whole revolutions (the order features need "
                                                   "bins between the half orders for the noise floor)")
    norm = {}                                    # each channel normalised once: the flat test and the HHT
    for name, a in (("lateral_y", y), ("lateral_z", z)):
        if a is not None:
            norm[name] = _normalise(a)
            if not np.any(norm[name]):
                fail(name, "a flat signal", "a lateral probe that measures the rotor (its variance is at the "
                                             "rounding level of its offset)")
    if t is not None:
        norm["torsional"] = _normalise(t)
    t_status = "absent" if t is None else (
        "flat" if not np.any(norm["torsional"]) or moments.std(t) < cfg.torsional_floor_rad else "ok")
    opts = dict(hht_options or {})
    hi = min(cfg.max_order, 0.4 * fs / f_rot)
    E = OrderBasis(theta, n_rev, int(np.floor(hi * n_rev + 1e-9)))
    lat = [y] + ([z] if z is not None else [])
    names = ["lateral_y"] + (["lateral_z"] if z is not None else [])
    with_t = names + (["torsional"] if t_status == "ok" else [])
    hhts = dict(zip(with_t, hht_many([norm[k] for k in with_t], fs, **opts)))       # one Hilbert pass for all
    feats: dict = {"f_rot_hz": f_rot, "fs_hz": fs, "n_rev": float(n_rev), "max_order": hi,
                   "channels": ",".join(with_t),
                   "torsional_status": t_status}
    lat_f, lat_spec = _lateral_orders(lat, theta, n_rev, hi, E, cfg)
    feats.update(lat_f)
    if z is not None:
        feats.update(_orbit(y, z, theta, lat_spec, E, cfg))
    # HHT lateral features (normalised channels: the 1X energy per sample is sum |A1|^2 / 2 / n_chan)
    e1x = feats["lat_1x_share"]
    b = bursts([hhts[k] for k in names], f_rot, fs, theta, e1x * len(names), cfg)
    angles = b.pop("burst_angles_deg")
    feats.update(b)
    feats["if1x_fluct_y"] = if_fluct(hhts["lateral_y"], f_rot, theta, cfg)
    if z is not None:
        feats["if1x_fluct_z"] = if_fluct(hhts["lateral_z"], f_rot, theta, cfg)
    feats["if1x_fluct"] = float(np.nanmax([feats.get("if1x_fluct_y", math.nan), feats.get("if1x_fluct_z", math.nan)])) \
        if np.isfinite([feats.get("if1x_fluct_y", math.nan), feats.get("if1x_fluct_z", math.nan)]).any() else math.nan
    if t_status == "ok":
        tf, tn = _torsional_orders(t, theta, fs, f_rot, n_rev, hi, E, torsional_hz, cfg)
        feats.update(tf)
        feats.update(tn_features(hhts["torsional"], fs, f_rot, tn, float(n_rev), cfg))
    for k, v in list(feats.items()):
        if isinstance(v, (np.floating, np.integer)):
            feats[k] = float(v)
    feats["burst_angles_deg"] = angles
    return feats, hhts


def window_features(lateral_y, lateral_z, torsional, fs: float, f_rot: float, *, torsional_hz: float | None = None,
                    config: FeatureConfig | None = None, shaft_angle_deg=None, hht_options: dict | None = None
                    ) -> dict:
    """The feature dict of one window (see :func:`compute_features`)."""
    return compute_features(lateral_y, lateral_z, torsional, fs, f_rot, torsional_hz=torsional_hz, config=config,
                            shaft_angle_deg=shaft_angle_deg, hht_options=hht_options)[0]


def invalid_features(features: dict, keys=None) -> dict:
    """``{key: reason}`` of the numeric features (``keys``, default all present) that are not finite."""
    out = {}
    for k in (keys if keys is not None else [k for k in FEATURE_KEYS if k in features]):
        if k not in features:
            out[k] = "not computed (channel absent)"
            continue
        v = features[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            out[k] = f"not a number ({v!r})"
        elif not math.isfinite(v):
            out[k] = f"not finite ({v!r})"
    return out


#: string keys that belong to the torsional channel
_TORSIONAL_TEXT = ("tors_tn_source", "tn_method")


def drop_torsional(features: dict) -> dict:
    """The features a window has without its torsional channel (the lateral features do not depend on it:
    they are computed from the lateral channels alone)."""
    out = {k: v for k, v in features.items() if k not in TORSIONAL_KEYS and k not in _TORSIONAL_TEXT}
    out["channels"] = ",".join(c for c in str(features.get("channels", "")).split(",") if c and c != "torsional")
    out["torsional_status"] = "absent"
    return out
