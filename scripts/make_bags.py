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

What is reproducible where (``bags/manifest.json`` says it per bag):

* **On the machine that made the bags** (the same ``machine`` fingerprint: CPU architecture,
  the BLAS libraries and the kernels they picked, and the ``versions`` of the libraries that
  shape the bytes): the same file, bit for bit (size and SHA-256).
* **On any machine**: LAPACK picks its kernels by CPU, so the complex modes of the reduced
  model, and with them every sample, differ in the last bits. The topics, message count,
  log times, sequence numbers, sample indices, times and shaft angles are exact everywhere.
  A **periodic** case (``period`` > 0: all four at the preset) keeps its orbit:
  every channel agrees within :data:`PERIODIC_TOL` of its peak-to-peak and the period is the
  same. A case that is **not periodic** (none at the preset; crack_rub at
  ``paper_light_damping``) turns any last-bit difference into another trajectory within a few revolutions, so only its statistics
  are reproducible: they lie within :data:`SIGMAS` standard deviations of an ensemble of
  :data:`ENSEMBLE` trajectories with the stator offset changed in the 9th digit
  (:data:`PERTURBATION` x k, k = 1 .. ENSEMBLE). Its decisions are statistics too: every
  window a fault, and over :data:`TEST_MEMBERS` more trajectories (k = 1001 ..) the share of
  windows the monitor calls crack_rub at least the ensemble's mean share less SIGMAS
  standard errors (``decisions.min_case_fraction``).

``--check`` and ``tests/test_bags.py`` regenerate the bags and apply exactly these checks
(:func:`compare`).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import sys
import tempfile
from pathlib import Path

import numpy as np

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
#: a periodic case regenerated on another machine: every channel within this fraction of its peak-to-peak
#: (measured across LAPACK kernel sets: about 1e-12)
PERIODIC_TOL = 1e-6
#: trajectories of the ensemble that bounds the statistics of a case that is not periodic
ENSEMBLE = 16
#: relative change of the stator offset between ensemble members (the 9th digit)
PERTURBATION = 1e-9
#: statistics bounds: the ensemble mean -+ SIGMAS standard deviations
SIGMAS = 5.0
#: members (k = 1001 ..) whose pooled decisions a check compares with the ensemble's: the share of windows
#: called the case is at least the ensemble's mean share less SIGMAS standard errors of a mean of this many
TEST_MEMBERS = 8
#: the channels of the vibration and ground-truth topics compared or summarised
SIGNALS = ("lateral_y", "lateral_z", "torsional")
TRUTH = ("contact", "crack_open_fraction", "penetration", "normal_force")
#: the statistics of a bag (see :func:`statistics`)
STATISTICS = ("contact_fraction", "contact_spans_per_rev", "y_rms_um", "z_rms_um", "torsion_rms_urad",
              "y_1x_um", "z_1x_um", "y_2x_um", "torsion_1x_urad", "crack_open_mean")


def bag_name(case: str) -> str:
    return f"paper_{case}.mcap"


def library_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    out = {}
    for name in ("mcap", "zstandard", "numpy", "scipy", "numba"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def machine() -> dict:
    """What decides the last bits of a simulation besides the code: the CPU architecture, the CPU
    numba compiles the kernels for (LLVM's host CPU name: two AMD EPYC VMs, one of them ``znver5``,
    gave the crack bags different last bits with the same libraries), and the BLAS / LAPACK libraries
    loaded with the kernels they picked for this CPU and the number of threads they use
    (threadpoolctl; OpenBLAS splits a product by threads, so one core visible, as under ``taskset -c
    1``, moves the last bits: 5e-13 relative in the healthy bag)."""
    import numpy  # noqa: F401  (load numpy's and scipy's BLAS before asking)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info
    blas = sorted({(Path(i.get("filepath", "")).name, str(i.get("internal_api")), str(i.get("architecture")),
                    str(i.get("version")), str(i.get("num_threads"))) for i in threadpool_info()
                   if i.get("user_api") == "blas"})
    from llvmlite import binding as llvm
    return {"arch": platform.machine(), "cpu": llvm.get_host_cpu_name(), "blas": [list(b) for b in blas]}


def _config(case: str, changes: dict | None = None):
    from rotor_sim_node.model.config import preset
    return preset("paper", case).replace(**{"integration.model": "reduced", **(changes or {})})


def make_bag(case: str, path, *, windows: int = WINDOWS, chunk_samples: int = CHUNK_SAMPLES,
             compression: str = COMPRESSION, changes: dict | None = None) -> dict:
    """Simulate ``windows`` x 4 revolutions of ``case`` and record them to ``path``; return a summary.
    ``changes``: configuration fields set on top of the preset (the ensemble's perturbations)."""
    from msgs_util.cdr import chunk_to_cdr
    from msgs_util.mcap_write import McapRecorder, qos_profile_yaml
    from msgs_util.topics import GROUND_TRUTH_TOPIC, MSG_TYPE, VIBRATION_TOPIC
    from rotor_sim_node.chunks import stream_to_chunks
    from rotor_sim_node.model.simulate import Stream

    if case not in CASES:
        raise ValueError(f"case = {case!r} is invalid: allowed one of {', '.join(CASES)}")
    model = "reduced"
    cfg = _config(case, changes)                      # as rotor_sim_node builds it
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


# --------------------------------------------------------------------------- what holds across machines

def read_bag(path) -> dict:
    """The bag's message headers (topic, log and publish time, sequence) and its samples: the columns of
    both topics by name, concatenated, plus ``fs``."""
    from msgs_util.cdr import chunk_from_cdr
    from msgs_util.mcap_read import read_raw
    from msgs_util.topics import GROUND_TRUTH_TOPIC, VIBRATION_TOPIC, resolve
    topics = {resolve(VIBRATION_TOPIC): ("sample_index", "time", "shaft_angle") + SIGNALS,
              resolve(GROUND_TRUTH_TOPIC): ("sample_index",) + TRUTH}
    headers, cols, fs = [], {}, None
    for m in read_raw(path):
        headers.append((m.topic, m.log_time_ns, m.publish_time_ns, m.sequence))
        c = chunk_from_cdr(m.data)
        fs = c.fs
        for name in topics.get(m.topic, ()):
            key = ("truth_" if m.topic == resolve(GROUND_TRUTH_TOPIC) and name == "sample_index" else "") + name
            cols.setdefault(key, []).append(c.column(name))
    out = {k: np.concatenate(v) for k, v in cols.items()}
    out["headers"], out["fs"] = headers, fs
    return out


def _order_amplitude(x: np.ndarray, order: float) -> float:
    """Amplitude (0-pk) of one order of a signal sampled once per degree over whole revolutions."""
    theta = 2.0 * np.pi * np.arange(x.size) / 360.0
    return float(2.0 / x.size * abs(np.sum((x - x.mean()) * np.exp(-1j * order * theta))))


def statistics(bag: dict) -> dict:
    """What stays comparable between trajectories of a motion that is not periodic: the contact fraction
    and the contact spans per revolution (runs of contact samples), the RMS of the dynamic part (mean
    removed) of y, z and the twist, their 1X (and y's 2X) amplitudes, the crack's mean open fraction."""
    y, z, t = (bag[c] for c in SIGNALS)
    contact = bag["contact"] > 0.5
    revs = contact.reshape(-1, 360)
    spans = [int(np.count_nonzero(np.diff(np.concatenate([[0], r.astype(np.int8)])) == 1)) for r in revs]
    return {"contact_fraction": float(contact.mean()),
            "contact_spans_per_rev": float(np.mean(spans)),
            "y_rms_um": 1e6 * float(np.std(y)), "z_rms_um": 1e6 * float(np.std(z)),
            "torsion_rms_urad": 1e6 * float(np.std(t)),
            "y_1x_um": 1e6 * _order_amplitude(y, 1.0), "z_1x_um": 1e6 * _order_amplitude(z, 1.0),
            "y_2x_um": 1e6 * _order_amplitude(y, 2.0), "torsion_1x_urad": 1e6 * _order_amplitude(t, 1.0),
            "crack_open_mean": float(np.mean(bag["crack_open_fraction"]))}


def bag_period(bag: dict) -> int:
    """Period in revolutions (0: none <= 8) of the disc's motion, the simulator node's own test."""
    from rotor_sim_node.model.config import preset
    from rotor_sim_node.model.periodicity import rim_motion, waveform_period
    return waveform_period(rim_motion(*(bag[c] for c in SIGNALS), preset("paper").disc.radius_m), common_scale=True)


def decisions(path) -> list:
    """The monitor's decision for each window of the bag (``rotor-hht analyze``)."""
    from hht_monitor_node.analyze_mcap import analyze_mcap
    return [w["decision"] for w in analyze_mcap(path, None, figures=False, summary=False)["windows"]]


def _members(case: str, ks, windows: int, changes: dict | None = None):
    """Bags (paths in a temporary folder, each deleted after use) of trajectories of ``case`` (with
    ``changes`` on the preset) with the stator offset changed by PERTURBATION x k for k in ``ks``."""
    base = _config(case, changes).rub.offset_y_m
    with tempfile.TemporaryDirectory() as tmp:
        for k in ks:
            p = Path(tmp) / f"member{k}.mcap"
            make_bag(case, p, windows=windows,
                     changes={**(changes or {}), "rub.offset_y_m": base * (1.0 + PERTURBATION * k)})
            yield k, p
            p.unlink()


def ensemble_bounds(case: str, *, members: int = ENSEMBLE, windows: int = WINDOWS, changes: dict | None = None,
                    log=print) -> dict:
    """Statistics bounds of ``case`` (with ``changes``) from ``members`` trajectories (k = 1 .. members):
    mean, standard deviation, lo/hi = mean -+ SIGMAS std sqrt(1 + 1/members) (the prediction interval of one new
    trajectory); and the decisions' bound (see the module notes)."""
    stats, hits = [], []
    for k, p in _members(case, range(1, members + 1), windows, changes):
        stats.append(statistics(read_bag(p)))
        d = decisions(p)
        hits.append(sum(x == case for x in d))
        if log:
            log(f"  ensemble member {k}: {hits[-1]} of {len(d)} windows {case}, contact {stats[-1]['contact_fraction']:.3f}")
    out = {}
    for name in STATISTICS:
        v = np.array([s[name] for s in stats])
        m, sd = float(v.mean()), float(v.std(ddof=1))
        # a new trajectory is a new draw, not the ensemble's mean: the prediction interval's sd sqrt(1 + 1/n)
        half = SIGMAS * sd * math.sqrt(1.0 + 1.0 / v.size)
        out[name] = {"mean": m, "std": sd, "lo": m - half, "hi": m + half}
    frac = np.array(hits, dtype=float) / windows
    bound = float(frac.mean() - SIGMAS * frac.std(ddof=1) / math.sqrt(TEST_MEMBERS))
    return {"members": members, "perturbation": PERTURBATION, "sigmas": SIGMAS, "statistics": out,
            "decisions": {"case_windows": hits, "case_fraction": float(frac.mean()), "test_members": TEST_MEMBERS,
                          "min_case_fraction": max(0.0, bound)}}


def ensemble_decisions(case: str, ks, *, windows: int = WINDOWS, changes: dict | None = None) -> list:
    """The monitor's decisions (one list per member) of the trajectories k in ``ks``."""
    return [decisions(p) for _, p in _members(case, ks, windows, changes)]


def compare(entry: dict, old, new) -> list[str]:
    """What differs between the bag ``old`` and its regeneration ``new`` beyond what the manifest ``entry``
    says holds across machines (see the module notes); an empty list when everything holds."""
    a, b = read_bag(old), read_bag(new)
    bad = []
    if a["headers"] != b["headers"]:
        bad.append("message headers (topic, log/publish time, sequence) differ")
    for c in ("sample_index", "time", "shaft_angle", "truth_sample_index"):
        if a[c].shape != b[c].shape or not np.array_equal(a[c], b[c]):
            bad.append(f"{c} differs")
    if bad:
        return bad
    across = entry["across_machines"]
    if across["period"] > 0:
        for c in SIGNALS + ("penetration", "normal_force", "crack_open_fraction"):
            scale = float(np.ptp(a[c]))
            d = float(np.max(np.abs(a[c] - b[c])))
            if d > PERIODIC_TOL * scale:
                bad.append(f"{c}: max difference {d:.3g} > {PERIODIC_TOL:g} x peak-to-peak {scale:.3g}")
        # contact is a threshold on the penetration: it may differ only where the penetration is ~0
        flip = (a["contact"] > 0.5) != (b["contact"] > 0.5)
        pen = float(np.ptp(a["penetration"]))
        if np.any(np.abs(a["penetration"][flip]) > PERIODIC_TOL * pen):
            bad.append(f"contact differs in {int(flip.sum())} samples away from the contact threshold")
        p = bag_period(b)
        if p != across["period"]:
            bad.append(f"period {p} revolutions, the bag's is {across['period']}")
    else:
        st = statistics(b)
        for name, bound in across["statistics"].items():
            if not bound["lo"] <= st[name] <= bound["hi"]:
                bad.append(f"{name} = {st[name]:.6g} outside the ensemble's [{bound['lo']:.6g}, {bound['hi']:.6g}]")
        d = decisions(new)
        if "healthy" in d or None in d:
            bad.append(f"decisions {d}: every window must be decided a fault")
    return bad


def compare_decisions(entry: dict, pooled: list) -> list[str]:
    """The pooled decisions of TEST_MEMBERS trajectories of a case that is not periodic against the ensemble's
    bound (manifest ``entry``); an empty list when it holds."""
    flat = [x for d in pooled for x in d]
    share = sum(x == entry["case"] for x in flat) / len(flat)
    bound = entry["across_machines"]["decisions"]["min_case_fraction"]
    bad = [] if share >= bound else [f"{share:.3f} of {len(flat)} windows {entry['case']}, the ensemble's bound {bound:.3f}"]
    if "healthy" in flat or None in flat:
        bad.append("a window decided healthy or not decided")
    return bad


def across_machines(case: str, path, *, members: int = ENSEMBLE, windows: int = WINDOWS,
                    changes: dict | None = None, log=print) -> dict:
    """The manifest's ``across_machines`` entry of one bag (of ``case`` with ``changes``): its period, and
    for a case that is not periodic the ensemble's statistics bounds."""
    bag = read_bag(path)
    p = bag_period(bag)
    out = {"period": p}
    if p > 0:
        out["tolerance_relative_to_peak_to_peak"] = PERIODIC_TOL
    else:
        if log:
            log(f"{case}: not periodic; ensemble of {members} for the statistics bounds")
        out.update(ensemble_bounds(case, members=members, windows=windows, changes=changes, log=log))
        out["statistics_of_this_bag"] = statistics(bag)
    return out


def make_all(out_dir, cases=CASES, *, windows: int = WINDOWS, log=print) -> dict:
    out_dir = Path(out_dir)
    bags = []
    for case in cases:
        s = make_bag(case, out_dir / bag_name(case), windows=windows)
        s["across_machines"] = across_machines(case, out_dir / s["file"], log=log)
        bags.append(s)
        if log:
            log(f"{out_dir / s['file']}: {s['case']}, {s['samples']} samples ({s['duration_s']:.3f} s), "
                f"{s['messages']} messages, {s['bytes'] / 1024:.0f} KiB, period {s['across_machines']['period']}")
    manifest = {"generator": "scripts/make_bags.py", "command": ".venv/bin/python scripts/make_bags.py",
                "log_time_base_ns": BASE_NS, "versions": library_versions(), "machine": machine(),
                "bit_for_bit": "the same file on the same machine (machine and versions equal); across machines "
                               "see each bag's across_machines (scripts/make_bags.py)",
                "bags": bags, "total_bytes": sum(b["bytes"] for b in bags)}
    return manifest


def same_machine(manifest: dict) -> bool:
    """True where the bags' bytes must be reproduced exactly: this machine and libraries made them."""
    return manifest.get("machine") == machine() and manifest.get("versions") == library_versions()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out-dir", "--out", dest="out", default=str(ROOT / "bags"), metavar="DIR",
                   help="output folder (default bags/; --out is the old spelling)")
    p.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), metavar="CASE",
                   help=f"cases to write, names from {', '.join(CASES)} (default all)")
    p.add_argument("--windows", type=int, default=WINDOWS, help=f"four-revolution windows per bag (default {WINDOWS})")
    p.add_argument("--check", action="store_true",
                   help="regenerate into a temporary folder and compare with --out-dir: the same bytes on the "
                        "machine that made them, what bags/manifest.json says holds across machines elsewhere")
    args = p.parse_args(argv)
    if args.check:
        manifest = json.loads((Path(args.out) / "manifest.json").read_text())
        exact = same_machine(manifest)
        bad = 0
        with tempfile.TemporaryDirectory() as tmp:
            for case in args.cases:
                entry = next(b for b in manifest["bags"] if b["case"] == case)
                a, b = Path(args.out) / bag_name(case), Path(tmp) / bag_name(case)
                make_bag(case, b, windows=args.windows)
                problems = compare(entry, a, b)
                if entry["across_machines"]["period"] == 0:
                    members = range(1001, 1001 + entry["across_machines"]["decisions"]["test_members"])
                    problems += compare_decisions(entry, ensemble_decisions(case, members, windows=args.windows))
                if exact and a.read_bytes() != b.read_bytes():
                    problems.append("bytes differ on the machine that made the bag")
                what = "bytes identical" if exact and not problems else "holds across machines" if not problems else \
                    "; ".join(problems)
                print(f"{a}: {what}")
                bad += bool(problems)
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
