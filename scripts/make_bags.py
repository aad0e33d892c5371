#!/usr/bin/env python3
"""Write the reference recordings of the four paper cases into ``bags/`` (deterministic).

    .venv/bin/python scripts/make_bags.py            # bags/paper_<case>.mcap + bags/manifest.json
    .venv/bin/python scripts/make_bags.py --check    # regenerate in a temporary folder and compare

Each bag is what ``rotor-hht record`` writes from the live ``rotor_sim_node`` of that case
(``case:=<case>``, ``model:=reduced``, ``chunk_samples:=90``), without ROS: the same streaming
simulator (:class:`rotor_sim_node.model.simulate.Stream`, reduced model, the preset's 100 revolutions of
warm-up discarded), the same wire format (``msgs_util.chunk``), the same topics
(``/rotor/vibration`` and ``/rotor/ground_truth``, ``std_msgs/msg/Float64MultiArray``) and
the offered QoS the node publishes with (``rotor_sim_node.node.CHUNK_QOS``: RELIABLE,
VOLATILE, KEEP_LAST 1000). The messages' ``log_time`` is a fixed epoch
(:data:`BASE_NS`, 2026-01-01T00:00:00Z) plus the simulated time at which the chunk is
complete, i.e. a live run at real-time factor 1 with no latency. The MCAP chunks are
zstd-compressed; no time-based flushing, so the file is a pure function of the inputs.

``bags/manifest.json`` records per bag the case, samples, duration, size, SHA-256 and the
versions of the libraries that shape the bytes (mcap, zstandard, numpy, numba); the tests
regenerate the bags and require the same messages, and the same bytes when those versions
match.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CASES = ("healthy", "crack", "rub", "crack_rub")
WINDOWS = 12                  # four-revolution windows per bag: 12 x 1440 samples = 3.28 s at 14.64 Hz
CHUNK_SAMPLES = 90            # rotor_sim_node's chunk_samples default
BASE_NS = 1_767_225_600 * 10**9     # 2026-01-01T00:00:00Z
COMPRESSION = "zstd"
#: offered_qos_profiles of rotor_sim_node's chunk topics (CHUNK_QOS in rotor_sim_node/node.py)
QOS = dict(reliability="reliable", durability="volatile", history="keep_last", depth=1000)


def bag_name(case: str) -> str:
    return f"paper_{case}.mcap"


def library_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    out = {}
    for name in ("mcap", "zstandard", "numpy", "numba"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def make_bag(case: str, path, *, windows: int = WINDOWS, chunk_samples: int = CHUNK_SAMPLES,
             compression: str = COMPRESSION) -> dict:
    """Simulate ``windows`` x 4 revolutions of ``case`` and record them to ``path``; return a summary."""
    from msgs_util.cdr import chunk_to_cdr
    from msgs_util.mcap_write import McapRecorder, qos_profile_yaml
    from msgs_util.topics import GROUND_TRUTH_TOPIC, MSG_TYPE, VIBRATION_TOPIC
    from rotor_sim_node.chunks import stream_to_chunks
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.simulate import Stream

    if case not in CASES:
        raise ValueError(f"case = {case!r} is invalid: allowed one of {', '.join(CASES)}")
    model = "reduced"
    cfg = preset("paper", case).replace(**{"integration.model": model})     # as rotor_sim_node builds it
    stream = Stream(cfg, model=model)
    fs = cfg.sample_rate_hz
    n_total = int(windows) * 4 * 360
    qos = qos_profile_yaml(**QOS)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n_chunks = 0
    with McapRecorder(path, compression=compression, flush_every_s=None) as rec:
        rec.register_topic(VIBRATION_TOPIC, MSG_TYPE, qos_profiles=qos)
        rec.register_topic(GROUND_TRUTH_TOPIC, MSG_TYPE, qos_profiles=qos)
        done = 0
        while done < n_total:
            n = min(chunk_samples, n_total - done)
            out = stream.next(n)                      # the node's _publish_chunk, message for message
            vib, truth = stream_to_chunks(out, fs)
            t0 = vib.t0
            log_ns = BASE_NS + int(round((t0 + n / fs) * 1e9))
            rec.add_raw(VIBRATION_TOPIC, MSG_TYPE, chunk_to_cdr(vib), log_ns)
            rec.add_raw(GROUND_TRUTH_TOPIC, MSG_TYPE, chunk_to_cdr(truth), log_ns)
            done += n
            n_chunks += 1
    data = path.read_bytes()
    return {"file": path.name, "case": case, "model": model, "speed_hz": cfg.speed_hz, "fs": fs,
            "samples": n_total, "duration_s": round(n_total / fs, 6), "windows": int(windows),
            "chunk_samples": chunk_samples, "messages": 2 * n_chunks, "compression": compression,
            "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def make_all(out_dir, cases=CASES, *, windows: int = WINDOWS, log=print) -> dict:
    out_dir = Path(out_dir)
    bags = []
    for case in cases:
        s = make_bag(case, out_dir / bag_name(case), windows=windows)
        bags.append(s)
        if log:
            log(f"{out_dir / s['file']}: {s['case']}, {s['samples']} samples ({s['duration_s']:.3f} s), "
                f"{s['messages']} messages, {s['bytes'] / 1024:.0f} KiB")
    manifest = {"generator": "scripts/make_bags.py", "command": ".venv/bin/python scripts/make_bags.py",
                "log_time_base_ns": BASE_NS, "versions": library_versions(), "bags": bags,
                "total_bytes": sum(b["bytes"] for b in bags)}
    return manifest


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out-dir", "--out", dest="out", default=str(ROOT / "bags"), metavar="DIR",
                   help="output folder (default bags/; --out is the old spelling)")
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), metavar="CASE",
                   help=f"cases to write, names from {', '.join(CASES)} (default all)")
    p.add_argument("--windows", type=int, default=WINDOWS, help=f"four-revolution windows per bag (default {WINDOWS})")
    p.add_argument("--check", action="store_true",
                   help="regenerate into a temporary folder and compare with --out-dir (files and messages)")
    args = p.parse_args(argv)
    if args.check:
        from msgs_util.mcap_read import read_raw
        bad = 0
        with tempfile.TemporaryDirectory() as tmp:
            make_all(tmp, args.cases, windows=args.windows, log=None)
            for case in args.cases:
                a, b = Path(args.out) / bag_name(case), Path(tmp) / bag_name(case)
                same_bytes = a.exists() and a.read_bytes() == b.read_bytes()
                same_msgs = a.exists() and [(m.topic, m.log_time_ns, m.data) for m in read_raw(a)] == \
                    [(m.topic, m.log_time_ns, m.data) for m in read_raw(b)]
                print(f"{a}: bytes {'identical' if same_bytes else 'DIFFER'}, messages "
                      f"{'identical' if same_msgs else 'DIFFER'}")
                bad += not same_msgs
        return 1 if bad else 0
    manifest = make_all(args.out, args.cases, windows=args.windows)
    mpath = Path(args.out) / "manifest.json"
    if set(args.cases) != set(CASES) and mpath.exists():       # keep the other bags' entries
        old = json.loads(mpath.read_text())
        keep = [b for b in old.get("bags", []) if b["case"] not in args.cases]
        manifest["bags"] = sorted(keep + manifest["bags"], key=lambda b: CASES.index(b["case"]))
        manifest["total_bytes"] = sum(b["bytes"] for b in manifest["bags"])
    mpath.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    print(f"{mpath}: {len(manifest['bags'])} bags, {manifest['total_bytes'] / 1024:.0f} KiB in total")
    return 0


if __name__ == "__main__":
    sys.exit(main())
