"""Stable windows: does the number and meaning of the IMFs hold from window to window of a steady signal?

    rep = run_stability(windows=100, snr_db=30.0)       # per case, channel and sifting method
    print(format_stability(rep))

For each case (the paper's four and four cases of the evaluation space's seed 3, each in
its steady state: a crack, a rub, a crack with rub, a crack), ``windows`` consecutive
windows of four revolutions (reduced model, one sample per degree, white noise at
``snr_db`` per channel; a channel without signal, the torsion of the healthy rotor, is left
out) are decomposed, each channel centred and scaled to unit variance as the monitor
does, by

* ``emd``: the monitor's EMD (:func:`hht_monitor_node.hht.emd`, PyEMD, S-number 1, <= 8 sifts);
* ``mask_sift``: the ``emd`` package's masked sift (Deering & Kaiser 2005; ``emd.sift.mask_sift``,
  first mask from the zero crossings, each next at half the frequency, four mask phases);
* ``mask_sift_orders``: the masked sift with masks at fixed shaft orders between the low orders, 45X, 23X,
  11X, 5.7X, 2.8X, 1.4X, 0.71X
  (frequencies known from the keyphasor, so every window gets the same masks).

Per case, channel and method: the IMF count of each window (its most common value and
the share of windows that have it), the IMF that holds 1X (the one with the largest
order-1 power) and how often it is the same index, the 1X purity (the order-1 power of
that IMF over the order-1 power of the signal: 1 when 1X is in one IMF, less when it is
mixed over neighbours; median and minimum), and what the monitor's HHT features see: the
share of the IMF energy (window interior) whose instantaneous frequency lies at 2.5X or
above (the band of the ring and burst features) against the same share from the exact
order spectrum, its median absolute error and window-to-window standard deviation; and the
time per window.
"""
from __future__ import annotations

import time

import numpy as np

__all__ = ["METHODS", "decompose", "window_stats", "stability_case", "run_stability", "format_stability"]

METHODS = ("emd", "mask_sift", "mask_sift_orders")
_PAPER = ("healthy", "crack", "rub", "crack_rub")


def decompose(x: np.ndarray, method: str, fs: float, f_rot: float) -> np.ndarray:
    """IMFs (n_imf, n) of the unit-variance signal ``x`` by ``method`` (see the module notes)."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is invalid: allowed one of {', '.join(METHODS)}")
    if method == "emd":
        from hht_monitor_node.hht import emd
        imfs, _ = emd(x)
        return imfs
    import emd as emdpkg
    if method == "mask_sift":
        imfs = emdpkg.sift.mask_sift(x, max_imfs=9, verbose="CRITICAL")
    elif method == "mask_sift_orders":                    # the monitor's option: hht(method="mask")
        from hht_monitor_node.hht.emd import emd, order_mask_freqs
        return emd(x, method="mask", mask_freqs=order_mask_freqs(fs, f_rot))[0]
    else:
        raise ValueError(f"method = {method!r} is invalid: allowed one of {', '.join(METHODS)}")
    return np.asarray(imfs).T


def window_stats(imfs: np.ndarray, x: np.ndarray, theta: np.ndarray, fs: float | None = None,
                 f_rot: float | None = None) -> dict:
    """IMF count, index of the 1X IMF and its 1X purity for one window; with ``fs`` and ``f_rot``
    also the high-band (>= 2.5X) energy share by instantaneous frequency and by orders."""
    e = np.exp(-1j * theta)
    p_sig = abs(e @ (x - x.mean())) ** 2
    p = np.array([abs(e @ (c - c.mean())) ** 2 for c in imfs]) if imfs.size else np.zeros(0)
    k = int(np.argmax(p)) if p.size else -1
    out = {"n_imf": int(imfs.shape[0]), "onex_imf": k,
           "onex_purity": float(p[k] / p_sig) if p_sig > 0 and k >= 0 else float("nan")}
    if fs is not None and f_rot is not None and imfs.size:
        from hht_monitor_node.hht.hilbert import analytic_signal, instantaneous_amplitude, instantaneous_frequency, interior_mask
        from hht_monitor_node.orders import order_spectrum
        z = analytic_signal(imfs)
        a, f = instantaneous_amplitude(z), instantaneous_frequency(z, fs)
        m = interior_mask(x.size)
        w = a[:, m] ** 2
        out["high_share_if"] = float(w[f[:, m] >= 2.5 * f_rot].sum() / w.sum()) if w.sum() > 0 else float("nan")
        spec = order_spectrum(x, theta - theta[0], 4, min(40.0, 0.4 * fs / f_rot))
        out["high_share_orders"] = float(spec.power[spec.orders >= 2.5].sum())
    return out


def _signals(case, windows: int, snr_db: float, seed: int):
    """(fs, f_rot, theta, {channel: array}, silent channels) of ``windows`` steady windows of ``case``."""
    from .space_cases import DISC_RADIUS_M, SILENT_CHANNEL, make_space_cases, noisy_channels, simulate_space_case
    if isinstance(case, str):
        from rotor_sim_node.model.config import preset
        from rotor_sim_node.model.simulate import run
        cfg = preset("paper", case).replace(**{"integration.model": "reduced"})       # after the preset's warm-up
        res = run(cfg, revolutions=4 * windows, model="reduced")
        base = {k: getattr(res, k) for k in ("lateral_y_m", "lateral_z_m", "torsional_rad")}
        fs, f_rot, ang = float(res.sample_rate_hz), float(cfg.speed_hz), res.shaft_angle_deg
        key = [seed, 5, windows, ("healthy", "crack", "rub", "crack_rub").index(case)]
    else:
        sim = simulate_space_case(make_space_cases(case + 1, seed)[case], windows=windows)
        base = {k: sim[k] for k in ("lateral_y_m", "lateral_z_m", "torsional_rad")}
        fs, f_rot, ang = sim["fs"], sim["speed_hz"], sim["shaft_angle_deg"]
        key = [seed, 6, windows, case]
    lat = np.sqrt(0.5 * (np.var(base["lateral_y_m"]) + np.var(base["lateral_z_m"])))
    silent = {"torsional_rad"} if np.std(base["torsional_rad"]) < SILENT_CHANNEL * lat / DISC_RADIUS_M else set()
    noisy = noisy_channels(base, snr_db, np.random.default_rng(key))
    return fs, f_rot, np.deg2rad(ang), noisy, silent


def stability_case(case, *, windows: int = 100, snr_db: float = 30.0, seed: int = 3,
                   channels=("lateral_y_m", "torsional_rad"), methods=METHODS) -> dict:
    """The statistics of one case (a paper case name or the index of a space case of ``seed``)."""
    fs, f_rot, theta, sig, silent = _signals(case, windows, snr_db, seed)
    out = {"case": case if isinstance(case, str) else f"space seed {seed} case {case}", "windows": windows,
           "snr_db": snr_db, "speed_hz": f_rot, "channels": {}}
    n = 1440
    for ch in channels:
        if ch in silent:
            continue
        per = {}
        for m in methods:
            rows, t = [], 0.0
            for w in range(windows):
                x = sig[ch][w * n:(w + 1) * n]
                x = (x - x.mean()) / (x.std() or 1.0)
                t0 = time.perf_counter()
                imfs = decompose(x, m, fs, f_rot)
                t += time.perf_counter() - t0
                rows.append(window_stats(imfs, x, theta[w * n:(w + 1) * n], fs, f_rot))
            counts = np.array([r["n_imf"] for r in rows])
            idx = np.array([r["onex_imf"] for r in rows])
            pur = np.array([r["onex_purity"] for r in rows])
            vals, cnt = np.unique(counts, return_counts=True)
            iv, ic = np.unique(idx, return_counts=True)
            hi_if = np.array([r.get("high_share_if", np.nan) for r in rows])
            hi_or = np.array([r.get("high_share_orders", np.nan) for r in rows])
            per[m] = {"count_mode": int(vals[np.argmax(cnt)]), "count_stability": float(cnt.max() / windows),
                      "count_min": int(counts.min()), "count_max": int(counts.max()),
                      "count_changes": int(np.sum(np.diff(counts) != 0)),
                      "onex_index_mode": int(iv[np.argmax(ic)]), "onex_index_stability": float(ic.max() / windows),
                      "onex_purity_median": float(np.nanmedian(pur)), "onex_purity_min": float(np.nanmin(pur)),
                      "high_share_orders": float(np.nanmedian(hi_or)),
                      "high_share_error": float(np.nanmedian(np.abs(hi_if - hi_or))),
                      "high_share_std": float(np.nanstd(hi_if)),
                      "ms_per_window": 1e3 * t / windows}
        out["channels"][ch] = per
    return out


def _task(items):
    return [stability_case(c, windows=w, snr_db=s) for c, w, s in items]


def run_stability(*, windows: int = 100, snr_db: float = 30.0, cases=None, workers=None, scheduler=None,
                  batch_size=None, progress: bool = False) -> dict:
    """All cases on the task engine; ``{"cases": [...], "summary": {method: means over cases and channels}}``."""
    from rotor_hht.engine import run_batches
    if isinstance(windows, bool) or not isinstance(windows, int) or windows < 2:
        raise ValueError(f"windows = {windows!r} is invalid: allowed an integer >= 2")
    cases = list(_PAPER) + [1, 2, 3, 5] if cases is None else list(cases)
    res = run_batches(_task, [(c, windows, snr_db) for c in cases], workers=workers, scheduler=scheduler,
                      batch_size=batch_size or 1, progress=progress, desc="imf-stability")
    summ = {}
    for m in METHODS:
        vals = [r["channels"][ch][m] for r in res for ch in r["channels"] if m in r["channels"][ch]]
        if vals:
            summ[m] = {k: float(np.mean([v[k] for v in vals])) for k in
                       ("count_stability", "count_changes", "onex_index_stability", "onex_purity_median",
                        "onex_purity_min", "high_share_error", "high_share_std", "ms_per_window")}
    return {"windows": windows, "snr_db": snr_db, "cases": res, "summary": summ}


def format_stability(rep: dict) -> str:
    lines = [f"IMF stability over {rep['windows']} consecutive windows at {rep['snr_db']:g} dB "
             "(count: modal count, share of windows with it, changes between consecutive windows; "
             "1X: index stability, purity median / min; ms per window)"]
    for r in rep["cases"]:
        for ch, per in r["channels"].items():
            for m, v in per.items():
                lines.append(f"  {r['case']:<22} {ch:<14} {m:<17} count {v['count_mode']} "
                             f"({100 * v['count_stability']:.0f} %, {v['count_changes']} changes)  1X IMF "
                             f"{v['onex_index_mode']} ({100 * v['onex_index_stability']:.0f} %), purity "
                             f"{v['onex_purity_median']:.3f} / {v['onex_purity_min']:.3f}; >= 2.5X share "
                             f"{v['high_share_orders']:.3f}, error {v['high_share_error']:.3f}, std "
                             f"{v['high_share_std']:.3f}  {v['ms_per_window']:.1f} ms")
    lines.append("mean over cases and channels:")
    for m, v in rep["summary"].items():
        lines.append(f"  {m:<17} count stability {100 * v['count_stability']:.0f} %, {v['count_changes']:.1f} "
                     f"changes, 1X index stability {100 * v['onex_index_stability']:.0f} %, purity median "
                     f"{v['onex_purity_median']:.3f}, min {v['onex_purity_min']:.3f}, >= 2.5X share error "
                     f"{v['high_share_error']:.3f} (std {v['high_share_std']:.3f}), {v['ms_per_window']:.1f} ms")
    return "\n".join(lines)
