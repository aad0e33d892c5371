"""Offline analysis of a recording: windows of four revolutions, HHT and FFT orders per channel.

A recording is a dict of 1-D arrays named like the simulator's channels
(``lateral_y_m``, ``lateral_z_m``, ``torsional_rad``, optionally ``time_s``,
``shaft_angle_deg``, ...), plus the sample rate and the shaft speed.
:func:`analyze_arrays` does the work; :func:`hht_monitor_node.recordings.load_recording`
turns a file into ``(arrays, fs, f_rot)``. :func:`window_summary` is the HHT summary of one
window (also of the windows :func:`hht_monitor_node.analyze_mcap.analyze_mcap` analyses).

``probes`` (:class:`msgs_util.probes.ProbeGeometry`): the two lateral channels are the probes'
signals as recorded and are turned into the rotor frame (y up, z 90 deg in the direction of
rotation) before anything else: decisions, zones (S_pp along each probe), HHT summary, figures.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .hht import fft_spectrum, fft_window_for, hht, spectral_peaks
from .hht._checks import check_positive_int, check_rate, check_signal
from .recordings import CHANNELS

__all__ = ["window_summary", "analyze_arrays"]


def _num(v: float, digits: int = 6):
    v = float(v)
    return None if not math.isfinite(v) else round(v, digits)


def window_summary(x, fs: float, f_rot: float, result=None, **hht_options) -> dict:
    """Per-IMF mean IF (Hz, f/fs, order) and energy share, and the FFT peaks, of one window."""
    r = result if result is not None else hht(x, fs, **hht_options)
    mf = r.mean_frequency
    share = r.energy_share
    imfs = [{"imf": i + 1, "mean_if_hz": _num(mf[i], 4), "mean_if_norm": _num(mf[i] / fs, 6),
             "mean_if_order": _num(mf[i] / f_rot, 3), "energy_share": _num(share[i], 4)}
            for i in range(r.n_imf)]
    f, a = fft_spectrum(r.signal, fs, window=fft_window_for(r.signal.size, fs, f_rot))
    peaks = spectral_peaks(f, a, f_rot)
    return {"imfs": imfs,
            "fft_orders": [p.as_dict() for p in peaks if p.synchronous],
            "fft_other_peaks": [p.as_dict() for p in peaks if not p.synchronous],
            "decision": None}


def _decisions(arrays: dict, fs: float, f_rot: float, revolutions: int, win: int, n_win: int,
               torsional_hz, detector_config, probes=None) -> dict:
    """Detector decision per analysis window (start sample -> decision dict), via the monitor
    pipeline when the keyphasor angle is recorded (the same decisions as the ROS node), else
    window by window at the recorded speed. A window without a decision says why (``reason``).
    Without ``lateral_z_m`` or ``torsional_rad`` the decision is the mode of what is there
    (``note``: e.g. "torsional channel absent: lateral rules only"). Also returns the detector's baseline at
    the end (:meth:`~hht_monitor_node.baseline.Baseline.report`)."""
    from .detector import Detector, InvalidWindow
    from .features import window_features
    from .pipeline import run_arrays
    out = {}
    keys = ("index", "decision", "level", "window_decision", "mode", "note", "scores", "fired", "reason", "contact",
            "novelty", "baseline")
    if "shaft_angle_deg" in arrays:
        results, pipe = run_arrays(arrays, fs, revolutions=revolutions, torsional_hz=torsional_hz,
                                   detector_config=detector_config, probes=probes)
        for r in results:
            d = r.as_dict()
            out[r.first_index] = {k: d[k] for k in keys}
        for e in pipe.events:
            if e.kind == "window_discarded" and e.first_index is not None and e.first_index not in out:
                out[e.first_index] = {"index": e.window, "decision": None,
                                      "reason": e.detail.split("discarded: ", 1)[-1]}
        return out, pipe.detector.baseline.report()
    det = Detector(detector_config)
    if probes is not None:                           # the pipeline does it in the branch above
        arrays = probes.to_rotor_frame_dict(arrays, "lateral_y_m", "lateral_z_m")
    for w in range(n_win):
        sl = slice(w * win, (w + 1) * win)
        z = arrays["lateral_z_m"][sl] if "lateral_z_m" in arrays else None
        t = arrays["torsional_rad"][sl] if "torsional_rad" in arrays else None
        try:
            f = window_features(arrays["lateral_y_m"][sl], z, t, fs, f_rot, torsional_hz=torsional_hz,
                                config=det.config.features)
            d = det.update(f).as_dict()
        except InvalidWindow as exc:
            out[w * win] = {"index": w, "decision": None, "reason": f"invalid ({exc.reason})"}
            continue
        except ValueError as exc:
            out[w * win] = {"index": w, "decision": None, "reason": f"error ({exc})"}
            continue
        out[w * win] = {"index": w, **{k: d.get(k) for k in keys if k != "index"}}
    return out, det.baseline.report()


def _time_warnings(arrays: dict, fs: float) -> list[str]:
    """Jumps in ``time_s`` (a step other than 1/fs): the windows then span a gap."""
    t = arrays.get("time_s")
    if t is None or np.size(t) < 2:
        return []
    dt = np.diff(np.asarray(t, dtype=float))
    bad = np.flatnonzero(np.abs(dt * fs - 1.0) > 1e-3)
    if bad.size == 0:
        return []
    i = int(bad[0])
    return [f"time_s is not evenly sampled at {fs:g} Hz: {bad.size} step(s) differ from 1/fs, the first after "
            f"sample {i} (t = {float(t[i]):.6g} s to {float(t[i + 1]):.6g} s); windows spanning a jump mix "
            "unrelated data"]


def analyze_arrays(arrays: dict, fs: float, f_rot: float, out_dir=None, *, channels=None,
                   revolutions: int = 4, figures: bool = True, figure_windows: int = 1,
                   source: str | None = None, hht_options: dict | None = None,
                   torsional_hz: float | None = None, detector_config=None, probes=None,
                   probes_info: dict | None = None) -> dict:
    """Analyse a recording window by window (``revolutions`` revolutions each, not overlapping).

    Parameters
    ----------
    arrays : dict of 1-D arrays
        Channels (see :data:`CHANNELS`); ``shaft_angle_deg`` is used for the figures if present.
    fs, f_rot : float
        Sample rate and shaft speed, Hz.
    out_dir : path, optional
        Where the figures and ``analysis.json`` go (nothing is written if None).
    channels : list of str, optional
        Default: those of :data:`CHANNELS` present in ``arrays``.
    figures : bool
        Write the four-panel view of the first ``figure_windows`` windows of each
        channel and the orbit of the first window.

    Returns
    -------
    dict
        JSON-ready: rates, window length, per channel a list of windows, each with
        ``imfs`` (mean IF and energy share), ``fft_orders``, ``fft_other_peaks`` and
        ``decision`` (the detector's class for the window; None, with ``reason``, when it has
        none), ``decisions`` (scores, level, mode, note, fired evidence per window; a window
        without a decision has ``reason``), ``warnings`` (e.g. a jump in ``time_s``), ``zones``
        (the shaft-vibration zone of each window, :func:`hht_monitor_node.zones.assess`) and the
        figure paths. ``torsional_hz``: the torsional natural frequency from the user's modal
        analysis; None (default) estimates it from the data, as the monitor node does, whatever
        the file type. ``probes``: the probe geometry (None: the simulator's frame); ``probes_info``:
        the report's ``probes`` (:func:`hht_monitor_node.recordings.resolve_probes`; default: given).
    """
    fs = check_rate(fs, "fs")
    f_rot = check_rate(f_rot, "f_rot")
    revolutions = check_positive_int(revolutions, "revolutions")
    names = [c for c in CHANNELS if c in arrays] if channels is None else list(channels)
    if not names:
        raise ValueError(f"arrays has channels {sorted(arrays)}: allowed at least one of {', '.join(CHANNELS)}")
    data = {}
    for c in names:
        if c not in arrays:
            raise ValueError(f"channels has {c!r}, not in the recording: allowed {', '.join(sorted(arrays))}")
        data[c] = check_signal(arrays[c], c)
    lengths = {c: int(np.size(arrays[c])) for c in list(CHANNELS) + ["time_s", "shaft_angle_deg"] if c in arrays}
    if len(set(lengths.values())) > 1:
        raise ValueError("recording channels have unequal lengths ("
                         + ", ".join(f"{c} {k}" for c, k in lengths.items()) + "): allowed equal lengths")
    from msgs_util.probes import ProbeGeometry, describe
    if probes is not None and not isinstance(probes, ProbeGeometry):
        raise ValueError(f"probes = {probes!r} is invalid: allowed a msgs_util.probes.ProbeGeometry or None")
    geom = probes or ProbeGeometry()
    data = geom.to_rotor_frame_dict(data, "lateral_y_m", "lateral_z_m")        # the rotor frame
    n = min(v.size for v in data.values())
    warnings = _time_warnings(arrays, fs)
    win = int(round(revolutions * fs / f_rot))
    if win < 8 or n < win:
        raise ValueError(f"recording has {n} samples: allowed at least one window of {win} samples "
                         f"({revolutions} revolutions at {f_rot:g} Hz, fs {fs:g} Hz)")
    n_win = n // win
    opts = dict(hht_options or {})
    out = Path(out_dir) if out_dir is not None else None
    report = {"source": source, "sample_rate_hz": fs, "speed_hz": f_rot, "revolutions_per_window": revolutions,
              "window_samples": win, "n_windows": n_win, "unused_samples": n - n_win * win,
              "hht_options": opts, "channels": {}, "figures": [], "warnings": warnings,
              "probes": probes_info or describe(geom, "default" if probes is None else "given")}
    angle = arrays.get("shaft_angle_deg")
    decisions, report["baseline"] = {}, None
    if "lateral_y_m" in arrays:
        decisions, report["baseline"] = _decisions({k: check_signal(arrays[k], k) if k in CHANNELS else arrays[k] for k in arrays},
                               fs, f_rot, revolutions, win, n_win, torsional_hz, detector_config, probes=geom)
    else:
        decisions = {w * win: {"index": w, "decision": None, "reason": "no lateral_y_m channel: the detector needs "
                               "at least one lateral probe"} for w in range(n_win)}
        warnings.append("no detector decisions: the recording lacks lateral_y_m (the detector needs at least one "
                        "lateral probe)")
    report["decisions"] = [decisions.get(w * win) or {"index": w, "decision": None,
                                                      "reason": "not analysed (window not complete in the stream)"}
                           for w in range(n_win)]
    if "lateral_y_m" in data and "lateral_z_m" in data:
        from .zones import assess  # shaft-vibration zone of each window (S_pp per probe, limits)
        kw = {} if geom.is_default else {"probes": geom.zone_probes()}          # S_pp along each probe
        report["zones"] = [assess(data["lateral_y_m"][w * win:(w + 1) * win],
                                  data["lateral_z_m"][w * win:(w + 1) * win], f_rot, **kw) for w in range(n_win)]
    for c in names:
        label, unit = CHANNELS.get(c, (c, ""))
        windows = []
        for w in range(n_win):
            seg = data[c][w * win:(w + 1) * win]
            r = hht(seg, fs, **opts)
            s = {"index": w, "start_sample": w * win}
            s.update(window_summary(seg, fs, f_rot, result=r))
            dw = report["decisions"][w]
            s["decision"] = dw["decision"]
            if dw["decision"] is None:
                s["reason"] = dw.get("reason")
            windows.append(s)
            if figures and out is not None and w < figure_windows:
                from .figures import four_panel_figure
                path = out / f"{c}_w{w}.png"
                ang = None if angle is None else np.asarray(angle, dtype=float)[w * win:(w + 1) * win]
                four_panel_figure(seg, fs, f_rot, path, unit=unit, result=r, shaft_angle_deg=ang,
                                  title=f"{source or 'recording'}: {label} response, window {w}")
                report["figures"].append(str(path))
        report["channels"][c] = {"name": label, "unit": unit, "windows": windows}
    if figures and out is not None and "lateral_y_m" in arrays and "lateral_z_m" in arrays:
        from .figures import orbit_figure
        path = out / "orbit_w0.png"
        y, z = geom.to_rotor_frame(check_signal(arrays["lateral_y_m"], "lateral_y_m"),
                                   check_signal(arrays["lateral_z_m"], "lateral_z_m"))
        y, z = y[:win], z[:win]
        orbit_figure(y, z, path, title=f"{source or 'recording'}: orbit, window 0")
        report["figures"].append(str(path))
    if out is not None:
        from .messages import json_safe
        from .report_json import report_json_text
        out.mkdir(parents=True, exist_ok=True)
        (out / "analysis.json").write_text(report_json_text(json_safe(report)), encoding="utf-8")
    return report
