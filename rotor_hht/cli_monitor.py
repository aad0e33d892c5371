"""``rotor-hht`` subcommands of the monitor: figures, analyze, bench-hht.

    rotor-hht figures --preset paper --out-dir DIR     # the seven figures of the paper's study
    rotor-hht figures --config FILE.yaml --out-dir DIR # vertical and torsional views of one configuration
    rotor-hht analyze FILE.npz --out-dir DIR [--json]  # windows of four revolutions, HHT + FFT orders
    rotor-hht analyze FILE.mcap --out-dir DIR [--json] # the monitor pipeline offline (hht_monitor_node.offline)
    rotor-hht bench-hht [--json]                       # median HHT time of one window, one core

``--out-dir`` names a folder (``--out`` still works, with a deprecation warning); the
simulator's ``--out`` names a file. ``analyze --config`` reads the monitor's parameters
(:mod:`rotor_hht.monitor_config`). The torsional natural frequency is estimated from the
data for every file type, as the monitor node does, unless ``--torsional-hz`` (or the
``--config`` file's ``torsional_hz``) gives one. The detector evaluation (``rotor-hht
evaluate``) lives in :mod:`rotor_hht.cli_evaluate`. ``analyze --probe-angles A1,A2 --rotation
cw|ccw`` override the recording's probe geometry (:mod:`msgs_util.probes`; the ``--config`` file's
``probe_angles_deg`` / ``rotation`` likewise); a recording that carries none is analysed in the
simulator's frame, and the report says so. ``analyze --save-baseline B.json`` stores the per-machine
baseline of a recording's first windows, ``--baseline B.json`` starts from a stored one
(:mod:`hht_monitor_node.baseline`).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

from hht_monitor_node.analyze_mcap import analyze_mcap, format_report
from rotor_hht.cli_checks import MAX_REPEATS, deprecated_alias, input_file, int_arg, output_dir, output_file, positive_float_arg, read_config
from rotor_hht.cli_checks import error_exit as _error

__all__ = ["register", "PAPER_FIGURES", "CASE_TITLES", "figure_title"]

#: (case, channel view) of the seven figures of Patel & Darpe (2009)
PAPER_FIGURES = (("healthy", "vertical"), ("crack", "vertical"), ("crack", "torsional"),
                 ("rub", "vertical"), ("rub", "torsional"), ("crack_rub", "vertical"),
                 ("crack_rub", "torsional"))
CASE_TITLES = {"healthy": "Unbalance only (healthy)", "crack": "Crack + unbalance",
               "rub": "Rub + unbalance", "crack_rub": "Crack + rub + unbalance"}
_VIEWS = {"vertical": ("lateral_y_m", "m"), "torsional": ("torsional_rad", "rad")}


def figure_title(view: str, case: str | None = None, config: str | None = None) -> str:
    """The one title of a four-panel figure of the simulator ('figures' and 'simulate --figure' alike):
    the case's name (or the configuration file's stem) and the view."""
    what = Path(config).stem if config else CASE_TITLES.get(case or "healthy", case or "healthy")
    return f"{what}: {view} response (last four revolutions)"


def register(subparsers) -> None:
    from rotor_sim_node.model.config import PRESETS
    p = subparsers.add_parser("figures", help="the paper's four-panel figures from the simulator",
                              description="Simulate four revolutions of steady state and write the four-panel "
                                          "views (waveform, FFT, IF, HHS) as PNG.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--preset", default=None, choices=sorted(PRESETS),
                     help="preset whose cases give the seven figures of the study (default: paper)")
    src.add_argument("--config", metavar="FILE.yaml", help="one configuration: its vertical and torsional views")
    p.add_argument("--out-dir", default="out/figures", metavar="DIR",
                   help="output folder, created if missing (default out/figures)")
    deprecated_alias(p, "--out", "--out-dir", "out_dir")
    p.add_argument("--orbits", action="store_true", help="also write the orbit of each simulated case")
    p.set_defaults(func=_cmd_figures)

    p = subparsers.add_parser("analyze", help="HHT and FFT orders of a recording, window by window",
                              description="Split each channel of a recording into windows of four revolutions; "
                                          "per window report each IMF's mean instantaneous frequency and energy "
                                          "share and the FFT orders found; write figures and analysis.json.")
    p.add_argument("file", metavar="FILE", help="recording: .npz, or .mcap (the monitor pipeline on its "
                                                "rotor/vibration chunks; writes DIR/<name>.results.mcap); or an "
                                                "archive: a folder of recordings or a quoted glob pattern "
                                                "(DIR/table.parquet, a row per file and window, and "
                                                "DIR/summary.json, on the study engine, resumable)")
    p.add_argument("--out-dir", default="out/analysis", metavar="DIR",
                   help="output folder, created if missing (default out/analysis)")
    deprecated_alias(p, "--out", "--out-dir", "out_dir")
    p.add_argument("--config", metavar="FILE.yaml", default=None,
                   help="hht_monitor_node parameters (params-file YAML: revolutions, torsional_hz, detector.*); "
                        "options given on the command line take precedence")
    p.add_argument("--json", action="store_true", help="print the analysis as JSON on stdout")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--revolutions", type=int_arg(1, 1000), default=None, metavar="N",
                   help="revolutions per window, 1 to 1000 (default 4)")
    p.add_argument("--sift", choices=("emd", "mask"), default="emd",
                   help="decomposition of the per-window IMF summary and figures: emd (default, the monitor's) or "
                        "mask (masked sifting with masks at fixed shaft orders: the same IMFs window after window, "
                        "~5x slower; docs/hht.md); the decisions always use the monitor's")
    p.add_argument("--torsional-hz", type=positive_float_arg(unit=" Hz"), default=None, metavar="HZ",
                   help="torsional natural frequency from your own modal analysis (default, for every file type "
                        "and as the monitor node: estimated from the data of each window)")
    from rotor_hht.cli_import import add_probe_options
    add_probe_options(p)
    p.add_argument("--baseline", default=None, metavar="B.json",
                   help="a stored per-machine baseline (written by --save-baseline): every window reports its change "
                        "from it from the first (default: learned from the first detector.baseline_windows decided "
                        "windows; the --config file's baseline_file likewise)")
    p.add_argument("--save-baseline", default=None, metavar="B.json",
                   help="write the baseline this recording's first decided windows give (one recording only)")
    p.add_argument("--estimate-tn", action="store_true",
                   help="estimate the torsional natural frequency from each window even when --config gives one "
                        "(the default without --config)")
    g = p.add_argument_group("MCAP recordings (hht_monitor_node.offline: the live monitor's pipeline)")
    g.add_argument("--figure-windows", type=int_arg(0, None, extra=(-1,)), default=1, metavar="N",
                   help="four-panel figures of the first N analysed windows (default 1; -1: all)")
    g.add_argument("--no-summary", action="store_true", help="skip the per-channel HHT summary of each window")
    g.add_argument("--no-hhs", action="store_true", help="leave the /hht_monitor/hhs images out of the results MCAP")
    g.add_argument("--topic", default="rotor/vibration", metavar="NAME",
                   help="vibration topic (default rotor/vibration: found in any namespace; give the full name, "
                        "e.g. /r1/rotor/vibration, when the recording holds several rotors)")
    g.add_argument("--workers", type=int, default=2, metavar="N",
                   help="processes computing the windows' HHT and features, 1 to 64 (default 2; 1: serial, "
                        "one process); the results do not depend on it. For an archive: Dask worker processes "
                        "of a local cluster on 127.0.0.1, a file per task (0: serially in this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an archive on an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (every worker needs "
                        "rotor_hht installed and the files at the same paths)")
    p.set_defaults(func=_cmd_analyze)

    p = subparsers.add_parser("bench-hht", help="time the HHT of one four-revolution window on one core",
                              description="Median time of the HHT of the lateral and torsional channel of one "
                                          "window (1440 samples) on one core, and the headroom.")
    p.add_argument("--repeats", type=int_arg(1, MAX_REPEATS), default=50, metavar="N",
                   help="timed repetitions (default 50)")
    p.add_argument("--source", choices=("synthetic", "sim"), default="synthetic",
                   help="window: synthetic crack+rub stand-in (default) or the simulator's crack_rub case")
    p.add_argument("--cpu", type=int_arg(-1, 4095), default=0, metavar="K",
                   help="pin to core K (default 0; -1: do not pin)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_cmd_bench)



def _simulate(cfg):
    try:
        from rotor_sim_node.model.simulate import run
    except ImportError as exc:
        raise RuntimeError(f"the simulator is not available ({exc})") from None
    return run(cfg, revolutions=4)


def _figure_for(res, view: str, out: Path, title: str) -> Path:
    from hht_monitor_node.figures import four_panel_figure
    key, unit = _VIEWS[view]
    four_panel_figure(getattr(res, key), float(res.sample_rate_hz), float(res.config.speed_hz), out,
                      unit=unit, title=title, shaft_angle_deg=getattr(res, "shaft_angle_deg", None))
    return out


def _orbit_for(res, out: Path, title: str) -> Path:
    from hht_monitor_node.figures import orbit_figure
    clearance, centre = None, (0.0, 0.0)
    rub = getattr(res.config, "rub", None)
    if rub is not None and getattr(rub, "enabled", False):
        clearance = getattr(rub, "clearance_m", None)
        centre = (getattr(rub, "offset_y_m", 0.0), getattr(rub, "offset_z_m", 0.0))
    orbit_figure(res.lateral_y_m, res.lateral_z_m, out, title=title, clearance=clearance, stator_centre=centre)
    return out


def _cmd_figures(args) -> int:
    from rotor_sim_node.model.config import preset
    out = output_dir(args.out_dir, "--out-dir")
    written = []
    try:
        if args.config:
            cfg = read_config(args.config)
            stem = Path(args.config).stem
            res = _simulate(cfg)
            for view in ("vertical", "torsional"):
                written.append(_figure_for(res, view, out / f"{stem}_{view}.png", figure_title(view, config=args.config)))
                print(written[-1], flush=True)
            if args.orbits:
                written.append(_orbit_for(res, out / f"{stem}_orbit.png", f"{stem}: orbit"))
                print(written[-1], flush=True)
        else:
            name = args.preset or "paper"
            results = {}
            for case, view in PAPER_FIGURES:
                if case not in results:
                    results[case] = _simulate(preset(name, case))
                    if args.orbits:
                        written.append(_orbit_for(results[case], out / f"{case}_orbit.png",
                                                  f"{CASE_TITLES[case]}: orbit"))
                        print(written[-1], flush=True)
                written.append(_figure_for(results[case], view, out / f"{case}_{view}.png",
                                           figure_title(view, case=case)))
                print(written[-1], flush=True)
    except RuntimeError as exc:
        return _error(str(exc))
    return 0


def _clean_json(obj):
    """NaN and inf are not JSON: replace them by null."""
    if isinstance(obj, float):
        return obj if obj == obj and abs(obj) != float("inf") else None
    if isinstance(obj, dict):
        return {k: _clean_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean_json(v) for v in obj]
    return obj


def _monitor_settings(args):
    """(revolutions, torsional_hz (None: estimate), whether it was given, detector_config) from --config
    and the options (the options take precedence)."""
    revolutions, tn, given, det = 4, None, False, None
    if args.config:
        from rotor_hht.monitor_config import load_monitor_params
        vals = load_monitor_params(args.config)
        revolutions = vals.get("revolutions", revolutions)
        given = "torsional_hz" in vals
        tn = vals.get("torsional_hz") or None          # 0: estimate per window (the node's rule)
        det = vals["_detector_config"]
    if args.revolutions is not None:
        revolutions = args.revolutions
    if args.torsional_hz is not None:
        tn, given = args.torsional_hz, True
    if getattr(args, "baseline", None) is not None:
        from dataclasses import replace

        from hht_monitor_node.baseline import load_baseline
        from hht_monitor_node.detector import DetectorConfig
        det = replace(det or DetectorConfig(), baseline=load_baseline(args.baseline, "--baseline"))
    return revolutions, tn, given, det


def _save_baseline(args, report: dict) -> int:
    """``--save-baseline``: write the report's baseline (0), or one error saying why there is none (2)."""
    if not args.save_baseline:
        return 0
    from hht_monitor_node.baseline import Baseline, save_baseline
    b = report.get("baseline") or {}
    if b.get("state") != "ready":
        return _error(f"--save-baseline = {args.save_baseline!r}: no baseline to store (the detector's baseline is "
                      f"{b.get('state', 'absent')}): allowed a recording with at least detector.baseline_windows "
                      "decided windows (the analysis itself is written)")
    try:
        path = save_baseline(Baseline.from_dict(b), args.save_baseline)
    except OSError as exc:
        return _error(f"--save-baseline = {args.save_baseline!r} cannot be written ({exc.strerror or exc}): "
                      "allowed a writable file path")
    if not args.json:
        print(f"wrote the baseline ({b['windows']} windows, mode {b['mode']}) to {path}")
    return 0


def _probe_overrides(args, angles=None, rotation=None) -> tuple:
    """(angles or None, rotation or None): ``--probe-angles`` / ``--rotation`` (validated already), else
    the ``--config`` file's ``probe_angles_deg`` / ``rotation`` (ValueError naming it)."""
    from msgs_util.probes import check_angles
    if args.config and (angles is None or rotation is None):
        from rotor_hht.monitor_config import load_monitor_params
        vals = load_monitor_params(args.config)
        if angles is None and "probe_angles_deg" in vals:
            angles = check_angles(vals["probe_angles_deg"], f"--config = {args.config!r}: probe_angles_deg")
        if rotation is None and "rotation" in vals:
            rotation = vals["rotation"]
    return angles, rotation


def _cmd_analyze_archive(args, angles=None, rotation=None) -> int:
    """``rotor-hht analyze DIR|GLOB``: every recording through the monitor on the study engine."""
    from rotor_hht.cli_engine import engine_kwargs
    from rotor_hht.studies.archive import analyze_archive, archive_files
    try:
        files = archive_files(args.file)
        output_dir(args.out_dir, "--out-dir")
        revolutions, tn, _given, det = _monitor_settings(args)
        angles, rotation = _probe_overrides(args, angles, rotation)
        if args.workers is not None and args.workers < 0:
            return _error(f"--workers = {args.workers} is invalid: allowed an integer >= 0 for an archive")
        eng = engine_kwargs(SimpleNamespace(workers=None if args.scheduler else args.workers,
                                            scheduler=args.scheduler, batch_size=1))
        summary = analyze_archive(files, args.out_dir, revolutions=revolutions,
                                  torsional_hz=None if args.estimate_tn else tn, detector_config=det,
                                  topic=args.topic, probe_angles=angles, rotation=rotation,
                                  progress=not args.json, log=None if args.json else print, **eng)
    except (ValueError, OSError) as exc:
        return _error(str(exc))
    if args.json:
        print(json.dumps(summary, indent=1))
        return 0
    for e in summary["per_file"]:
        what = e["error"] or ", ".join(f"{d} {n}" for d, n in sorted(e["decisions"].items()))
        gone = f", {e['discarded']} discarded (reasons in the table)" if e.get("discarded") else ""
        print(f"{e['file']}: {e['windows']} window(s){gone}; {what}")
    print(f"{summary['files']} file(s), {summary['windows']} window(s): "
          + ", ".join(f"{d} {n}" for d, n in sorted(summary["decisions"].items()))
          + (f"; {summary['files_failed']} file(s) not analysed" if summary["files_failed"] else ""))
    print(f"wrote {summary['table']} and {summary['summary']}")
    return 1 if summary["files_failed"] else 0


def _cmd_analyze(args) -> int:
    from hht_monitor_node.analysis import analyze_arrays
    from hht_monitor_node.hht.emd import resolve_options
    from hht_monitor_node.recordings import load_recording
    from rotor_hht.cli_import import probe_options
    from rotor_hht.studies.archive import is_archive
    angles, rotation = probe_options(args)            # bad options before anything is written
    if is_archive(args.file):
        if args.save_baseline:
            return _error(f"--save-baseline = {args.save_baseline!r} with an archive ({args.file!r}): allowed with one "
                          "recording (each file of an archive may be another machine)")
        return _cmd_analyze_archive(args, angles, rotation)
    if args.save_baseline:
        output_file(args.save_baseline, "--save-baseline", (".json",))
    src = Path(args.file)
    is_mcap = src.suffix.lower() == ".mcap" or src.is_dir()
    input_file(src, "FILE", allow_dir=is_mcap)
    output_dir(args.out_dir, "--out-dir")
    try:
        revolutions, tn, _tn_given, det = _monitor_settings(args)
    except ValueError as exc:                    # a stored baseline that cannot be used
        return _error(str(exc))
    if args.estimate_tn:
        tn = None                                # estimated from the data, as the node does
    angles, rotation = _probe_overrides(args, angles, rotation)
    if is_mcap:
        return cmd_analyze_mcap(args, revolutions, tn, det, angles, rotation)
    from hht_monitor_node.recordings import resolve_probes
    arrays, fs, f_rot = load_recording(args.file)
    probes, probes_info = resolve_probes(args.file, angles, rotation)
    opts = resolve_options({"method": "mask"} if args.sift == "mask" else None, fs, f_rot)
    report = analyze_arrays(arrays, fs, f_rot, args.out_dir, revolutions=revolutions,
                            figures=not args.no_figures, source=src.name, torsional_hz=tn, detector_config=det,
                            hht_options=opts, probes=probes, probes_info=probes_info)
    for w in report.get("warnings", []):
        print(f"rotor-hht analyze: warning: {w}", file=sys.stderr)
    report = _clean_json(report)
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        for c, ch in report["channels"].items():
            for w in ch["windows"]:
                orders = " ".join(p["label"] for p in w["fft_orders"])
                imfs = ", ".join(f"IMF{m['imf']} {m['mean_if_hz']} Hz {100 * (m['energy_share'] or 0):.0f}%"
                                 for m in w["imfs"])
                why = f" ({w['reason']})" if w.get("decision") is None and w.get("reason") else ""
                print(f"{c} window {w['index']}: orders [{orders}]  {imfs}  decision {w['decision']}{why}")
        print(report["probes"]["note"])
        notes = {d.get("note") for d in report.get("decisions", []) if d and d.get("note")}
        for n in sorted(notes):
            print(f"note: {n}")
        print(f"wrote {Path(args.out_dir) / 'analysis.json'}")
    return _save_baseline(args, report)


def _cmd_bench(args) -> int:
    from rotor_hht.benchmarks.hht_bench import bench_hht
    try:
        r = bench_hht(args.repeats, source=args.source, cpu=None if args.cpu < 0 else args.cpu)
    except (ValueError, RuntimeError, ImportError) as exc:
        return _error(str(exc))
    if args.json:
        print(json.dumps(r, indent=1))
    else:
        print(f"HHT of one window ({r['window_samples']} samples, lateral + torsional, {r['source']}): "
              f"median {r['median_ms']:.2f} ms (p90 {r['p90_ms']:.2f}, min {r['min_ms']:.2f}) over "
              f"{r['repeats']} repeats; headroom {r['headroom']:.0f}x of the {r['window_s'] * 1e3:.0f} ms window "
              f"(target <= {r['target_ms']:g} ms); {r['pinning']}; {r['machine']}")
        st = r.get("stages_median_ms") or {}
        if st:
            print("stages (median ms): " + ", ".join(f"{k} {v:.2f}" for k, v in st.items()))
    return 0


# --------------------------------------------------------------------------- CLI (rotor-hht analyze FILE.mcap)

def cmd_analyze_mcap(args, revolutions: int = 4, torsional_hz: float | None = None, detector_config=None,
                     probe_angles=None, rotation: str | None = None) -> int:
    """``rotor-hht analyze FILE.mcap --out-dir DIR [--json]``: 0 complete, 1 truncated (still analysed), 2 error.

    The torsional natural frequency is the node's default (estimated per window) unless
    ``--torsional-hz`` or the ``--config`` file gives one (as the node's ``torsional_hz`` parameter)."""
    fw = None if args.figure_windows is not None and args.figure_windows < 0 else args.figure_windows
    rep = analyze_mcap(args.file, args.out_dir, figures=not args.no_figures, figure_windows=fw,
                       summary=not args.no_summary, hhs=not args.no_hhs, revolutions=revolutions,
                       torsional_hz=torsional_hz, detector_config=detector_config,
                       workers=getattr(args, "workers", 2), topic=getattr(args, "topic", "rotor/vibration"),
                       hht_options={"method": "mask"} if getattr(args, "sift", "emd") == "mask" else None,
                       require_window=True, probe_angles=probe_angles, rotation=rotation)
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        print(format_report(rep))
        print(f"wrote {Path(args.out_dir) / 'analysis.json'}")
    rc = _save_baseline(args, rep)
    if rep["truncated"]:
        print(f"rotor-hht analyze: {rep['source']} is truncated ({rep['stop_reason']}); analysed its complete "
              "part", file=sys.stderr)
        return rc or 1
    return rc
