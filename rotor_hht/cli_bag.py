"""``rotor-hht bag info FILE.mcap [--json]``, ``rotor-hht bag recover CUT.mcap OUT.mcap``,
``rotor-hht bag report FILE.mcap --out-dir DIR [--json]``, ``rotor-hht bench-mcap [--json]``,
``rotor-hht bench-offline [FILE.mcap] [--workers N] [--json]``.

Errors (a missing, foreign or unreadable file, a bad option) are one line and exit 2
(``rotor_hht.cli.main``); ``bag recover`` writes its output under a temporary name and renames
it when complete, so a failure leaves no partial file."""
from __future__ import annotations

import argparse
import json
import sys

from msgs_util.bag_info import _fmt_bytes
from rotor_hht.cli_checks import MAX_REPEATS, atomic_output, deprecated_alias, finite_float_arg, input_file, int_arg, output_dir, output_file


def register(subparsers) -> None:
    bag = subparsers.add_parser("bag", help="inspect MCAP recordings",
                                description="Inspect MCAP recordings (rosbag2 conventions).")
    bag_sub = bag.add_subparsers(dest="bag_command", required=True, metavar="BAG_COMMAND")
    info = bag_sub.add_parser("info", help="topics, counts, duration, sample rate and gaps of a recording")
    info.add_argument("file", help="an .mcap file (or a rosbag2 directory holding one)")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(func=_cmd_bag_info)
    rec = bag_sub.add_parser("recover", help="copy the complete messages of a cut recording into a closed file")
    rec.add_argument("file", help="the (truncated) .mcap file")
    rec.add_argument("output", help="the new .mcap file (its folder must exist; not the input file)")
    rec.set_defaults(func=_cmd_bag_recover)
    rep = bag_sub.add_parser("report", help="bag info, decisions over time and four-panel figures of a recording",
                             description="Write the bag info (text, JSON), a plot of the monitor's decisions over "
                                         "time (from the recording's /hht_monitor/fault or /diagnostics messages "
                                         "if present, else from the monitor pipeline run offline on "
                                         "/rotor/vibration) and the four-panel figures of the first window(s).")
    rep.add_argument("file", help="an .mcap file (complete or cut by a crash)")
    rep.add_argument("--out-dir", default="out/report", metavar="DIR",
                     help="output folder, created if missing (default out/report)")
    deprecated_alias(rep, "--out", "--out-dir", "out_dir")
    rep.add_argument("--decisions", choices=("auto", "recorded", "offline"), default="auto",
                     help="where the decisions come from (default auto: recorded if present, else offline)")
    rep.add_argument("--figure-windows", type=int_arg(0), default=1, metavar="N",
                     help="four-panel figures of the first N analysed windows (default 1)")
    rep.add_argument("--no-figures", action="store_true", help="no four-panel figures (the decisions plot stays)")
    rep.add_argument("--json", action="store_true", help="print the report as JSON instead of text")
    rep.set_defaults(func=_cmd_bag_report)

    bench = subparsers.add_parser("bench-mcap", help="benchmark MCAP recording speed vs. the live data rate")
    bench.add_argument("--seconds", type=finite_float_arg(1.0, 86400.0, " s"), default=60.0, metavar="S",
                       help="seconds of data to record, 1 to 86400 (default 60)")
    bench.add_argument("--compression", choices=("none", "zstd", "lz4"), default="none",
                       help="MCAP chunk compression (default none, as the recorder)")
    bench.add_argument("--json", action="store_true", help="print JSON instead of text")
    bench.set_defaults(func=_cmd_bench)

    bo = subparsers.add_parser("bench-offline", help="benchmark offline analysis of a recording vs. real time",
                               description="Time rotor-hht analyze's work on a recording (default: the reference "
                                           "bag bags/paper_crack_rub.mcap): MCAP decoding alone, the monitor "
                                           "pipeline with the results MCAP, and with the per-channel HHT summary; "
                                           "as multiples of real time (targets, on one core, e.g. taskset -c 1 "
                                           "... --workers 1: >= 40x, <= 4 ms per window; with workers: faster "
                                           "than serially). Exit 1 when one is missed.")
    bo.add_argument("file", nargs="?", default=None, help="the .mcap recording (default: the crack_rub reference bag)")
    bo.add_argument("--repeats", type=int_arg(1, MAX_REPEATS), default=3, metavar="N",
                    help="timed repetitions, median (default 3)")
    bo.add_argument("--seconds", type=finite_float_arg(1.0, 86400.0, " s"), default=60.0, metavar="S",
                    help="without FILE: seconds of data (the reference bag repeated; default 60)")
    bo.add_argument("--workers", type=int, default=2, metavar="N",
                    help="processes computing the windows, as rotor-hht analyze (default 2; the serial "
                         "figure, 1, is reported too)")
    bo.add_argument("--json", action="store_true", help="print JSON instead of text")
    bo.set_defaults(func=_cmd_bench_offline)


def _cmd_bag_info(args: argparse.Namespace) -> int:
    from msgs_util.bag_info import bag_info
    from msgs_util.mcap_write import McapError

    input_file(args.file, "FILE", allow_dir=True)
    try:
        info = bag_info(args.file)
    except McapError as exc:
        print(f"rotor-hht bag info: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    from msgs_util.bag_info import format_info

    print(format_info(info))
    return 0 if info["complete"] else 1


def _cmd_bag_recover(args: argparse.Namespace) -> int:
    from pathlib import Path

    from msgs_util.mcap_read import recover, scan
    from msgs_util.mcap_write import McapError

    input_file(args.file, "FILE")
    out = output_file(args.output, "OUTPUT", (".mcap",))
    if out.exists() and out.resolve() == Path(args.file).resolve():
        raise McapError(f"OUTPUT = {args.output!r} is the input file: allowed a different file")
    with atomic_output(out) as tmp:       # a place that takes no file is the output's error, named as such
        try:
            src = recover(args.file, tmp)
        except McapError:
            raise
        except OSError as exc:
            if exc.filename is not None and Path(exc.filename) == Path(tmp):
                raise McapError(f"OUTPUT = {args.output!r}: cannot write it ({exc.strerror}); nothing written") \
                    from None
            raise
        except (ValueError, KeyError, UnicodeDecodeError) as exc:
            raise McapError(f"{args.file}: not a ROS 2 (cdr) recording that bag recover can rewrite ({exc}); "
                            "nothing written") from None
    info = scan(out)
    state = f"cut: {src.stop_reason}" if src.truncated else "complete"
    print(f"{args.file}: {state}; wrote {out} ({info.chunks} MCAP chunk(s), summary written)")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from rotor_hht.benchmarks.mcap_bench import bench_record

    r = bench_record(seconds_of_data=args.seconds, compression=args.compression)
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"recorded {r['seconds_of_data']:.1f} s of one rotor's vibration "
              f"({r['messages']} msgs x 90 samples x 6 columns, {_fmt_bytes(r['bytes'])}) "
              f"in {r['write_s']:.3f} s")
        print(f"recording rate: {r['x_realtime']:.0f}x live ({r['msgs_per_s']:.0f} msgs/s, "
              f"{r['samples_per_s'] / 1e6:.2f} M samples/s); read back {r.get('read_x_realtime', 0):.0f}x live, "
              f"verified={r.get('verified')}")
    return 0 if r.get("verified", True) else 1


def _cmd_bag_report(args: argparse.Namespace) -> int:
    from msgs_util.mcap_write import McapError
    from rotor_hht.bag_report import bag_report, format_report

    try:
        input_file(args.file, "FILE", allow_dir=True)
        output_dir(args.out_dir, "--out-dir")
        rep = bag_report(args.file, args.out_dir, decisions=args.decisions, figures=not args.no_figures,
                         figure_windows=args.figure_windows)
    except (McapError, ValueError, OSError) as exc:
        print(f"rotor-hht bag report: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(rep, indent=1, default=str))
    else:
        print(format_report(rep))
        print(f"wrote {rep['files']['report_txt']}, {rep['files']['report_json']}")
    return 0 if rep["info"]["complete"] else 1


def _cmd_bench_offline(args: argparse.Namespace) -> int:
    from msgs_util.mcap_write import McapError
    from rotor_hht.benchmarks.offline_bench import bench_offline

    if args.file is not None:
        input_file(args.file, "FILE", allow_dir=True)
    try:
        r = bench_offline(args.file, repeats=args.repeats, seconds=args.seconds, workers=args.workers)
    except (McapError, ValueError, RuntimeError, OSError) as exc:
        print(f"rotor-hht bench-offline: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(r, indent=2))
    else:
        print(f"offline analysis of {r['recording']} ({r['data_s']:.2f} s of data, {r['windows']} windows), "
              f"median of {r['repeats']}:")
        print(f"  MCAP read + decode:                    {r['decode_x_realtime']:7.0f}x real time "
              f"({1e3 * r['decode_s']:.1f} ms)")
        print(f"  + monitor pipeline + results MCAP:     {r['pipeline_x_realtime']:7.1f}x real time "
              f"({1e3 * r['pipeline_s']:.0f} ms, {r['workers']} worker(s); with workers: faster than serially)")
        print(f"    the same serially (one process):     {r['pipeline_serial_x_realtime']:7.1f}x real time "
              f"({1e3 * r['pipeline_serial_s']:.0f} ms; HHT + detector {r['window_processing_ms']:.1f} ms per "
              f"window; targets >= {r['target_x_realtime']:g}x and <= {r['target_window_ms']:g} ms on one core)")
        if "analyze_x_realtime" in r:
            print(f"  + per-channel HHT summary (analyze):   {r['analyze_x_realtime']:7.1f}x real time "
                  f"({1e3 * r['analyze_s']:.0f} ms)")
        print(f"  machine: {r['machine']}; load average {r['load_average']}")
        print("  met: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in r["met"].items()))
    return 0 if r["ok"] else 1
