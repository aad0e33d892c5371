"""``analyze_mcap``: the offline analysis of a recording with the live monitor's pipeline.

    rep = analyze_mcap("bags/paper_crack.mcap", "out/crack")      # dict, JSON-ready

Runs :func:`hht_monitor_node.offline.run_mcap` (the node's pipeline and defaults on every
recorded ``/rotor/vibration`` message), adds per analysed window the per-channel HHT summary
of :func:`hht_monitor_node.analysis.window_summary`, draws the four-panel figures and writes
a results MCAP ``<name>.results.mcap`` holding what the node publishes
(:mod:`hht_monitor_node.results_mcap`). A recording cut by a crash is read up to its last
complete chunk; the report says so (``truncated``, ``stop_reason``).

Probe geometry: the recording's (MCAP metadata record ``rotor_hht.probes``), overridden by
``probe_angles`` / ``rotation``; a recording that says nothing is analysed in the simulator's frame
and ``probes`` in the report (``source`` ``default``, ``note``) says so. The pipeline turns each
window's probes into the rotor frame; the HHT summary and figures show the rotor frame too.
"""
from __future__ import annotations

import time
from pathlib import Path

from msgs_util.topics import VIBRATION_TOPIC

from .analysis import window_summary
from .messages import json_safe
from .offline import results_path, run_mcap
from .orders import unwrap_angle_deg
from .pipeline import WindowResult
from .recordings import CHANNELS, resolve_probes
from .report_json import report_json_text
from .results_mcap import write_results_mcap

__all__ = ["analyze_mcap", "format_report"]


def _window_record(r: WindowResult, log_ns: int) -> dict:
    d = r.as_dict()
    d.pop("hhs_shape", None)
    d["t_end"] = r.t0 + (r.n - 1) / r.fs
    d["log_time_ns"] = int(log_ns)
    return d


def analyze_mcap(path, out_dir=None, *, figures: bool = True, figure_windows: int | None = 1,
                 summary: bool = True, hhs: bool = True, results: bool = True,
                 revolutions: int = 4, torsional_hz: float | None = None, detector_config=None,
                 hht_options: dict | None = None, topic: str = VIBRATION_TOPIC, max_windows: int | None = None,
                 write_json: bool = True, workers: int = 2, require_window: bool = False,
                 probe_angles=None, rotation: str | None = None) -> dict:
    """Run the monitor pipeline over a recording; return the report (JSON-ready dict).

    Parameters
    ----------
    out_dir : path, optional
        Where ``<name>.results.mcap``, the figures and ``analysis.json`` go (nothing written if None).
    figures : bool
        Four-panel figures (vertical, horizontal, torsional) of the first ``figure_windows``
        analysed windows (None: all) and the orbit of the first.
    summary : bool
        Per analysed window and channel the HHT summary (IMFs' mean IF and energy share, FFT orders).
    hhs : bool
        Also write the ``/hht_monitor/hhs`` images to the results MCAP.
    results : bool
        Write the results MCAP.
    max_windows : int, optional
        Stop after that many analysed windows (the rest of the file is not read).
    write_json : bool
        Write ``out_dir/analysis.json`` (the returned report).
    workers : int
        Processes computing the windows' features (:func:`run_mcap`; default 2, 1: serial); the
        results do not depend on it.
    revolutions, torsional_hz, detector_config
        The pipeline's settings (default: the monitor node's: 4 revolutions, the torsional natural
        frequency estimated per window, the default detector).
    probe_angles, rotation
        Override the recording's probe geometry (:mod:`msgs_util.probes`: angles in deg from vertical up,
        clockwise seen from the drive end; ``cw`` / ``ccw``); None: the recording's, or the default.

    The report holds: ``source``, ``truncated`` / ``stop_reason`` / ``complete`` of the file,
    ``stream`` (gaps, duplicates: :meth:`StreamChecker.report`), ``windows`` (per analysed
    window: decision, level, window_decision, scores, fired, evidence, features, events, and
    ``channels`` with the HHT summary), ``discarded`` (window, reason), ``events``
    (``kind: count``), ``decisions`` (count per class), ``majority``, ``pending_samples``
    (samples of an unfinished last window), ``results_mcap`` and ``figures``.
    """
    t_start = time.perf_counter()
    probes, probes_info = resolve_probes(path, probe_angles, rotation)
    run = run_mcap(path, topic=topic, keep_samples=summary or figures, revolutions=revolutions,
                   torsional_hz=torsional_hz, detector_config=detector_config, max_windows=max_windows,
                   workers=workers, probes=probes)
    pipe = run.pipeline
    out = Path(out_dir) if out_dir is not None else None
    info = run.info
    src = Path(info.path)
    stream = pipe.checker.report()
    if require_window and not run.results and not pipe.n_discarded:
        # shorter than one window (the .npz path refuses the same): an error, before anything is written
        n = int(stream.get("samples") or 0)
        raise ValueError(f"FILE = {str(path)!r} holds {n} vibration sample(s) on {topic}, less than one analysis "
                         f"window of {revolutions} revolutions: allowed a recording of at least {revolutions} "
                         f"revolutions ({int(revolutions) * 360} samples at one sample per degree)")
    windows = [_window_record(r, ns) for r, ns in zip(run.results, run.log_times)]
    counts: dict = {}
    for r in run.results:
        counts[r.decision] = counts.get(r.decision, 0) + 1
    majority = max(counts, key=lambda k: counts[k]) if counts else None
    discarded = [{"window": e.window, "first_index": e.first_index, "samples": e.count,
                  "reason": e.detail.split("discarded: ", 1)[-1]}
                 for e in pipe.events if e.kind == "window_discarded"]
    report = {
        "source": src.name, "path": str(src), "topic": topic,
        "complete": info.complete, "truncated": info.truncated, "stop_reason": info.stop_reason,
        "messages": run.messages, "stream": stream,
        "recording_s": (stream["samples"] / stream["fs"]) if stream.get("fs") else 0.0,
        "pipeline": {"revolutions": pipe.revolutions, "torsional_hz": pipe.torsional_hz,
                     "channels": dict(pipe.channels)},
        "probes": probes_info,
        "n_windows": len(run.results), "n_discarded": pipe.n_discarded,
        "pending_samples": pipe.pending_samples,
        "decisions": counts, "majority": majority, "baseline": pipe.detector.baseline.report(),
        "windows": windows, "discarded": discarded,
        "events": dict(pipe.event_counts, **({"malformed": len(run.malformed)} if run.malformed else {})),
        "malformed": run.malformed,
        "results_mcap": None, "results_topics": {}, "figures": [],
        "stopped_after": max_windows if max_windows is not None and len(run.results) >= max_windows else None,
    }
    if info.truncated:
        report["note"] = (f"recording cut ({info.stop_reason}): analysed up to the last complete MCAP chunk; "
                          f"{pipe.pending_samples} samples of an unfinished window not analysed")
    if summary or figures:
        from .hht import hht
        from .hht.emd import resolve_options
        opts = dict(hht_options or {})
        n_fig = len(run.results) if figure_windows is None else max(0, int(figure_windows))
        for k, (r, arrays) in enumerate(zip(run.results, run.samples)):
            if arrays is None:
                continue
            arrays = probes.to_rotor_frame_dict(arrays, "lateral_y_m", "lateral_z_m")
            want_fig = figures and out is not None and k < n_fig
            chans = {}
            for c in CHANNELS:
                if not (summary or want_fig):
                    break
                if c not in arrays:
                    continue
                h = hht(arrays[c], r.fs, **resolve_options(opts, r.fs, r.f_rot))
                if summary:
                    s = window_summary(arrays[c], r.fs, r.f_rot, result=h)
                    s.pop("decision", None)
                    chans[c] = s
                if want_fig:
                    from .figures import four_panel_figure
                    label, unit = CHANNELS[c]
                    fp = out / f"{src.stem}_w{r.index}_{c}.png"
                    four_panel_figure(arrays[c], r.fs, r.f_rot, fp, unit=unit, result=h,
                                      shaft_angle_deg=unwrap_angle_deg(arrays["shaft_angle_deg"]),
                                      title=f"{src.name}: {label} response, window {r.index} "
                                            f"(decision {r.decision})")
                    report["figures"].append(str(fp))
            if want_fig and k == 0 and "lateral_z_m" in arrays:
                from .figures import orbit_figure
                fp = out / f"{src.stem}_w{r.index}_orbit.png"
                orbit_figure(arrays["lateral_y_m"], arrays["lateral_z_m"], fp,
                             title=f"{src.name}: orbit, window {r.index}")
                report["figures"].append(str(fp))
            if summary:
                windows[k]["channels"] = chans
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        if results:
            rp = results_path(src, out)
            report["results_topics"] = write_results_mcap(rp, run, hhs=hhs)
            report["results_mcap"] = str(rp)
    report["timing"] = {"decode_s": run.decode_s, "pipeline_s": run.pipeline_s,
                        "total_s": time.perf_counter() - t_start,
                        "x_realtime_pipeline": (report["recording_s"] / (run.decode_s + run.pipeline_s))
                        if run.decode_s + run.pipeline_s > 0 else None}
    report = json_safe(report)
    if out is not None and write_json:
        (out / "analysis.json").write_text(report_json_text(report), encoding="utf-8")
    return report


def format_report(rep: dict) -> str:
    """Text form of :func:`analyze_mcap`'s report (one line per window)."""
    lines = []
    st = rep["stream"]
    state = "complete" if rep["complete"] else f"TRUNCATED ({rep['stop_reason']})"
    lines.append(f"{rep['source']}: {rep['messages']} chunks, {st['samples']} samples "
                 f"({rep['recording_s']:.3f} s at {st['fs'] or 0:g} Hz), {state}")
    if not st["ok"]:
        lines.append(f"  stream: {st['gaps']} gap(s), {st['missing_samples']} samples missing, "
                     f"{st['duplicate_samples']} duplicated, {st['out_of_order_samples']} out of order")
    if rep.get("probes"):
        lines.append("  " + rep["probes"]["note"])
    for w in rep["windows"]:
        orders = ""
        ch = w.get("channels", {})
        if "lateral_y_m" in ch:
            orders = "  vertical [" + " ".join(p["label"] for p in ch["lateral_y_m"]["fft_orders"]) + "]"
        if "torsional_rad" in ch:
            orders += " torsional [" + " ".join(p["label"] for p in ch["torsional_rad"]["fft_orders"]) + "]"
        lines.append(f"window {w['index']:>3} [{w['first_index']}..{w['last_index']}] t0 {w['t0']:.3f} s: "
                     f"{w['decision']:<9} {w['level']:<5} (window {w['window_decision']}; crack "
                     f"{w['scores'].get('crack', 0):.2f}, rub {w['scores'].get('rub', 0):.2f})"
                     f"{'  fired ' + ','.join(w['fired']) if w['fired'] else ''}{orders}")
    for d in rep["discarded"]:
        lines.append(f"window {d['window']:>3} discarded: {d['reason']}")
    counts = ", ".join(f"{k} {v}" for k, v in sorted(rep["decisions"].items()))
    lines.append(f"{rep['n_windows']} window(s) analysed ({counts or 'none'}), {rep['n_discarded']} discarded; "
                 f"majority {rep['majority']}")
    if rep.get("pending_samples"):
        lines.append(f"{rep['pending_samples']} samples at the end do not complete a window (not analysed)")
    if rep.get("note"):
        lines.append("note: " + rep["note"])
    if rep.get("results_mcap"):
        lines.append(f"wrote {rep['results_mcap']} ({', '.join(f'{t} {n}' for t, n in rep['results_topics'].items())})")
    if rep.get("figures"):
        lines.append(f"wrote {len(rep['figures'])} figure(s)")
    return "\n".join(lines)
