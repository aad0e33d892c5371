"""Speed of the HHT of one monitor window (four revolutions, 1440 samples).

:func:`bench_hht` times :func:`~hht_monitor_node.hht.hht` on the lateral and the
torsional channel of one window, on one core, and reports the median and the
headroom ``window duration / compute time`` (a window of four revolutions at
14.64 Hz lasts 0.273 s; target <= 2 ms). The default window is
:func:`paper_like_window`, a synthetic stand-in for the crack + rub case, so the
figure does not depend on the simulator; ``source="sim"`` times a window from the
simulator instead.

``stages_median_ms`` splits one window's time (both channels, each stage timed on
its own after the main loop, medians): ``emd`` (the decomposition with its input
checks and scaling), ``hilbert`` (mirror padding, FFT, amplitude / phase / IF),
``rest`` (what ``hht`` adds: the interior mask, the result), and beside it ``hhs``,
the Hilbert spectrum the monitor draws of the lateral channel per window (not in
the median). ``docs/hht.md`` (Speed) says where the time goes inside the stages.
"""
from __future__ import annotations

import os
import platform
import time

import numpy as np

from hht_monitor_node.hht import DEFAULT_MAX_SIFTS, DEFAULT_S_NUMBER, emd, hht
from hht_monitor_node.hht.hilbert import amplitude_phase_frequency

__all__ = ["paper_like_window", "sim_window", "bench_hht", "pin_single_core"]

SPEED_HZ = 14.64
FS_HZ = 360.0 * SPEED_HZ
WINDOW = 1440
TARGET_MS = 2.0
#: the monitor's HHS image (pipeline defaults): up to 20X, 100 frequency bins, 8 samples a time bin
HHS = {"max_order": 20.0, "n_freq": 100, "time_bin": 8}


def paper_like_window(noise: float = 1e-3, seed: int = 0) -> dict:
    """Synthetic crack + rub window of four revolutions (lateral in m, torsional in rad).

    Lateral: static sag, 1X with 2X and 3X from the crack, a 12X burst during a
    60 degree contact arc each revolution. Torsional: 1X and 2X from the crack
    and the 95.5 Hz torsional mode ringing down after each contact. White noise
    of ``noise`` times the 1X amplitude stands for measurement noise.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(WINDOW) / FS_HZ
    th = 2 * np.pi * SPEED_HZ * t
    ph = np.mod(th, 2 * np.pi)
    since = ph / (2 * np.pi * SPEED_HZ)                        # s since contact start
    contact = ph < np.pi / 3
    a1 = 1.0e-4
    lat = (-2.0e-4 + a1 * (np.cos(th) + 0.25 * np.cos(2 * th + 0.4) + 0.08 * np.cos(3 * th + 1.1))
           + 0.1 * a1 * contact * np.sin(np.pi * ph / (np.pi / 3)) * np.sin(2 * np.pi * 12 * SPEED_HZ * t))
    b1 = 1.0e-4
    tor = (b1 * (np.cos(th + 0.3) + 0.3 * np.cos(2 * th))
           + 0.6 * b1 * np.exp(-30.0 * since) * np.sin(2 * np.pi * 95.5 * since))
    lat = lat + noise * a1 * rng.standard_normal(WINDOW)
    tor = tor + noise * b1 * rng.standard_normal(WINDOW)
    return {"lateral_y_m": lat, "torsional_rad": tor, "sample_rate_hz": FS_HZ, "speed_hz": SPEED_HZ}


def sim_window(case: str = "crack_rub") -> dict:
    """Four revolutions of the paper preset from the simulator (needs rotor_sim_node)."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import run
    res = run(preset("paper", case), revolutions=4)
    return {"lateral_y_m": np.asarray(res.lateral_y_m)[:WINDOW],
            "torsional_rad": np.asarray(res.torsional_rad)[:WINDOW],
            "sample_rate_hz": float(res.sample_rate_hz), "speed_hz": float(res.config.speed_hz)}


def pin_single_core(cpu: int | None = 0) -> str:
    """Restrict this process (and numba) to one core; returns what was done."""
    done = []
    try:
        import numba
        numba.set_num_threads(1)
        done.append("numba threads = 1")
    except Exception:  # noqa: BLE001 - numba is optional for the benchmark
        pass
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {cpu})
            done.append(f"affinity = cpu {cpu}")
        except OSError as exc:
            done.append(f"affinity not set ({exc})")
    return ", ".join(done) or "not pinned"


def _median_ms(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e3


def stage_times(window: dict, repeats: int, **hht_options) -> dict:
    """Median ms per window of the stages of :func:`hht` (both channels) and of the lateral HHS."""
    fs = float(window["sample_rate_hz"])
    chans = ("lateral_y_m", "torsional_rad")
    emd_opts = {k: v for k, v in hht_options.items() if k not in ("pad", "edge")}
    pad = hht_options.get("pad", "mirror")
    out = {"emd": 0.0, "hilbert": 0.0, "rest": 0.0}
    for c in chans:
        x = window[c]
        imfs, _ = emd(x, **emd_opts)
        t_emd = _median_ms(lambda: emd(x, **emd_opts), repeats)
        t_hil = _median_ms(lambda: amplitude_phase_frequency(imfs, fs, pad=pad), repeats) if imfs.shape[0] else 0.0
        t_all = _median_ms(lambda: hht(x, fs, **hht_options), repeats)
        out["emd"] += t_emd
        out["hilbert"] += t_hil
        out["rest"] += max(0.0, t_all - t_emd - t_hil)
    r = hht(window[chans[0]], fs, **hht_options)
    f_max = min(HHS["max_order"] * float(window.get("speed_hz", SPEED_HZ)), fs / 2)
    out["hhs"] = _median_ms(lambda: r.spectrum(f_max=f_max, n_freq=HHS["n_freq"], time_bin=HHS["time_bin"]),
                            repeats)
    return {k: round(v, 3) for k, v in out.items()}


def bench_hht(repeats: int = 50, *, window: dict | None = None, source: str = "synthetic",
              cpu: int | None = 0, **hht_options) -> dict:
    """Median wall time of ``hht`` on the lateral plus torsional channel of one window.

    Returns a dict with ``median_ms``, ``p90_ms``, ``min_ms``, per-channel medians and
    IMF counts, ``window_s``, ``headroom`` (window_s / median), ``stages_median_ms`` (module
    notes), the settings and the machine.
    """
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} is invalid: allowed an integer >= 1")
    if source not in ("synthetic", "sim"):
        raise ValueError(f"source = {source!r} is invalid: allowed 'synthetic' or 'sim'")
    pinned = pin_single_core(cpu)
    if window is None:
        window = sim_window() if source == "sim" else paper_like_window()
    fs = float(window["sample_rate_hz"])
    chans = ("lateral_y_m", "torsional_rad")
    for c in chans:                                     # warm-up (imports, caches)
        hht(window[c], fs, **hht_options)
    per = {c: [] for c in chans}
    total = []
    for _ in range(repeats):
        t_all = 0.0
        for c in chans:
            t0 = time.perf_counter()
            hht(window[c], fs, **hht_options)
            dt = time.perf_counter() - t0
            per[c].append(dt)
            t_all += dt
        total.append(t_all)
    total = np.asarray(total) * 1e3
    window_s = len(window[chans[0]]) / fs
    med = float(np.median(total))
    opts = {"s_number": DEFAULT_S_NUMBER, "max_sifts": DEFAULT_MAX_SIFTS, "spline_kind": "cubic", "fast_spline": True,
            "method": "emd", "pad": "mirror"}
    opts.update(hht_options)
    return {
        "median_ms": round(med, 3), "p90_ms": round(float(np.percentile(total, 90)), 3),
        "min_ms": round(float(total.min()), 3), "repeats": repeats,
        "per_channel_median_ms": {c: round(float(np.median(per[c])) * 1e3, 3) for c in chans},
        "n_imf": {c: hht(window[c], fs, **hht_options).n_imf for c in chans},
        "window_samples": len(window[chans[0]]), "window_s": round(window_s, 5),
        "headroom": round(window_s / (med * 1e-3), 1), "target_ms": TARGET_MS,
        "stages_median_ms": stage_times(window, repeats, **hht_options),
        "source": source, "settings": opts, "pinning": pinned,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
