"""``rotor-hht bag info FILE.mcap [--json]``, ``rotor-hht bag recover CUT.mcap OUT.mcap``,
``rotor-hht bench-mcap [--json]``."""
from __future__ import annotations

import argparse
import json
import sys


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
    rec.add_argument("output", help="the new .mcap file")
    rec.set_defaults(func=_cmd_bag_recover)

    bench = subparsers.add_parser("bench-mcap", help="benchmark MCAP recording speed vs. the live data rate")
    bench.add_argument("--seconds", type=float, default=60.0, help="seconds of data to record (default 60)")
    bench.add_argument("--compression", choices=("none", "zstd", "lz4"), default="none")
    bench.add_argument("--json", action="store_true", help="print JSON instead of text")
    bench.set_defaults(func=_cmd_bench)


def _fmt_bytes(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return str(n)


def _cmd_bag_info(args: argparse.Namespace) -> int:
    from .mcap_io import McapError, bag_info

    try:
        info = bag_info(args.file)
    except McapError as exc:
        print(f"rotor-hht bag info: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    state = "complete" if info["complete"] else f"INCOMPLETE ({info['stop_reason']})"
    print(f"File:      {info['path']}")
    print(f"Size:      {_fmt_bytes(info['bytes'])}, {info['chunks']} MCAP chunk(s), profile {info['profile']!r}, {state}")
    print(f"Messages:  {info['messages']}")
    print(f"Duration:  {info['duration_s']:.3f} s (log time)")
    print("Topics:")
    w = max((len(t) for t in info["topics"]), default=5)
    for topic, t in info["topics"].items():
        print(f"  {topic:<{w}}  {t['type']:<40} {t['count']:>8} msgs")
    for topic, s in info["streams"].items():
        print(f"Stream {topic}:")
        if "error" in s:
            print(f"  not in the rotor_hht wire format: {s['error']}")
            continue
        print(f"  fs {s['fs']!r} Hz, {s['samples']} samples in {s['chunks']} chunks "
              f"(index {s['first_index']}..{s['last_index']}, {s['duration_s']:.3f} s of data)")
        print(f"  channels: {', '.join(s['channels'])}")
        if s["ok"]:
            print("  no gaps, duplicates or reordering")
        else:
            print(f"  gaps: {s['gaps']} ({s['missing_samples']} samples missing), "
                  f"out of order: {s['out_of_order_samples']} samples, duplicates: {s['duplicate_samples']} "
                  f"samples, fs changes: {s['fs_changes']}")
            for start, count in s["missing"][:20]:
                print(f"    missing {count} samples from index {start}")
            if len(s["missing"]) > 20:
                print(f"    ... {len(s['missing']) - 20} more")
    return 0 if info["complete"] else 1


def _cmd_bag_recover(args: argparse.Namespace) -> int:
    from .mcap_io import McapError, recover, scan

    try:
        src = recover(args.file, args.output)
    except McapError as exc:
        print(f"rotor-hht bag recover: error: {exc}", file=sys.stderr)
        return 2
    out = scan(args.output)
    state = f"cut: {src.stop_reason}" if src.truncated else "complete"
    print(f"{args.file}: {state}; wrote {args.output} ({out.chunks} MCAP chunk(s), summary written)")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from .mcap_io import bench_record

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
