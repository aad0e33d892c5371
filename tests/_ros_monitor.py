"""Scenario: hht_monitor_node alone, fed by this process: parameters, then clean and bad input.

1. Parameters over the services: list, describe, the values of ``--params-file``,
   run-time changes accepted and refused.
2. A synthetic stream (1 sample per shaft degree, 90-sample chunks = 16 per window)
   with, in this order: three clean windows; three malformed messages (a
   Float64MultiArray with wrong labels, bytes that are no CDR at all, a chunk without
   the vibration channels); NaN samples (window 3); a gap (window 4); a duplicated
   chunk (window 5); two chunks swapped (window 6); a new sample rate (from inside
   window 7 on); then clean windows 8-10 at the new rate. Then the stream stops.
3. The node must stay up, report each anomaly, go STALE, and exit 0 on ``--signal``.
"""
from __future__ import annotations

import argparse
import signal
import sys

import numpy as np
import ros_harness as h

h.require_private_netns()

import rclpy  # noqa: E402
from _ros_common import ParamClient  # noqa: E402
from _ros_e2e import FAULT, STREAM, Listener, level, monitor_cmd  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64MultiArray, MultiArrayDimension  # noqa: E402

from msgs_util.cdr import chunk_to_cdr
from msgs_util.chunk import ground_truth_chunk, vibration_chunk
from msgs_util.topics import VIBRATION_TOPIC
from rotor_sim_node.node import CHUNK_QOS  # noqa: E402

N = 90
FS0, FS1 = 5270.4, 5400.0


def chunk_bytes(i: int, fs: float, t0: float, nan: bool = False) -> bytes:
    """Chunk i (samples 90 i .. 90 i + 89): a 1X orbit with a little 2X, angle = sample index (deg)."""
    k = np.arange(i * N, (i + 1) * N, dtype=np.float64)
    th = np.deg2rad(k)
    rng = np.random.default_rng(i)
    y = 1e-5 * np.cos(th) + 1e-7 * rng.standard_normal(N)
    z = 1e-5 * np.sin(th) + 1e-7 * rng.standard_normal(N)
    tors = 1e-8 * rng.standard_normal(N)             # a torsional sensor that sees only its noise (no twist)
    if nan:
        y[10:13] = np.nan
    return chunk_to_cdr(vibration_chunk(fs, i * N, t0, shaft_angle=k, lateral_y=y, lateral_z=z, torsional=tors))


def _plain(values: dict) -> dict:
    return {k: list(v) if not isinstance(v, (str, bytes, int, float, bool)) and v is not None else v
            for k, v in values.items()}


def plan():
    """(label, payload) in publishing order; payload is bytes or a Float64MultiArray."""
    out = []
    t = 0.0
    times = {}
    for i in range(0, 176):
        fs = FS0 if i < 120 else FS1
        times[i] = (t, fs)
        t += N / fs
    def c(i, **kw):  # noqa: E306
        return (f"chunk {i}", chunk_bytes(i, times[i][1], times[i][0], **kw))
    out += [c(i) for i in range(0, 48)]                                   # windows 0-2 clean
    bad = Float64MultiArray(data=[1.0, 2.0, 3.0])
    bad.layout.dim = [MultiArrayDimension(label="bogus", size=3, stride=3)]
    out.append(("malformed: wrong labels", bad))
    out.append(("malformed: not CDR", b"\x00\x01\x00\x00garbage, not a Float64MultiArray"))
    gt = ground_truth_chunk(FS0, 0, 0.0, contact=np.zeros(5), crack_open_fraction=np.zeros(5),
                            penetration=np.zeros(5), normal_force=np.zeros(5))
    out.append(("malformed: no vibration channels", chunk_to_cdr(gt)))
    out += [c(i, nan=(i == 52)) for i in range(48, 64)]                 # window 3: NaN
    out += [c(i) for i in range(64, 80) if i != 70]                       # window 4: gap (chunk 70)
    out += [c(i) for i in range(80, 86)] + [c(85)] + [c(i) for i in range(86, 96)]   # window 5: duplicate
    out += [c(i) for i in range(96, 99)] + [c(100), c(99)] + [c(i) for i in range(101, 112)]  # window 6: swapped
    out += [c(i) for i in range(112, 176)]                                # window 7: fs change at 120; 8-10 clean
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--params-file", default=None)
    ap.add_argument("--record", default="")
    ap.add_argument("--signal", default="INT")
    a = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("scenario_monitor")
    lis = Listener(node)
    spin = lambda t: rclpy.spin_once(node, timeout_sec=t)  # noqa: E731
    margs = ["-p", "stale_timeout_s:=1", "-p", "event_hold_s:=30.0"]      # an integer for a double: accepted
    if a.params_file:
        margs = ["--params-file", a.params_file] + margs
    if a.record:
        margs += ["-p", f"record:={a.record}"]
    mon = h.spawn(monitor_cmd(*margs))
    res = {}

    # ---- 1. parameters
    pc = ParamClient(node, "/hht_monitor_node")
    res["services"] = pc.wait(60)
    names = pc.list()
    res["n_params"] = len(names)
    res["param_names"] = sorted(n for n in names if not n.startswith("detector.") and n != "use_sim_time")
    res["detector_params"] = sorted(n for n in names if n.startswith("detector."))
    desc = {d.name: {"read_only": d.read_only, "description": d.description,
                     "fp_range": [[r.from_value, r.to_value] for r in d.floating_point_range],
                     "int_range": [[r.from_value, r.to_value] for r in d.integer_range]}
            for d in pc.describe(["revolutions", "torsional_hz", "stale_timeout_s", "record",
                                  "detector.min_1x_share", "detector.enter"])}
    res["desc"] = desc
    res["values"] = _plain(pc.get(["rotor_id", "revolutions", "torsional_hz", "stale_timeout_s",
                            "detector.min_1x_share", "detector.features.max_order", "publish_image"]))
    res["set_threshold"] = pc.set("detector.min_1x_share", 0.011)
    res["set_threshold_int"] = pc.set("detector.features.burst_factor", 4)
    res["set_bad_hysteresis"] = pc.set("detector.enter", 0.3)
    res["set_negative"] = pc.set("detector.min_1x_share", -1.0)
    res["set_zero_threshold"] = pc.set("detector.features.tn_band", 0.9)
    res["set_read_only"] = pc.set("revolutions", 8)
    res["set_colormap_bad"] = pc.set("image_colormap", "no_such_map")
    res["set_colormap"] = pc.set("image_colormap", "inferno")
    res["set_type"] = pc.set("stale_timeout_s", "soon", Parameter.Type.STRING)
    res["after_set"] = pc.get(["detector.min_1x_share", "detector.features.burst_factor",
                               "detector.enter", "revolutions", "image_colormap"])

    # ---- 2. the stream
    pub = node.create_publisher(Float64MultiArray, VIBRATION_TOPIC, CHUNK_QOS)
    h.wait_until(lambda: pub.get_subscription_count() >= 1, 30, spin)
    h.wait_until(lambda: False, 1.0, spin)                  # discovery is not symmetric: a grace period
    sent = []
    for label, payload in plan():
        pub.publish(payload)
        sent.append(label)
        spin(0.002)
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
    h.wait_until(lambda: any(level(st) == 3 for st in lis.statuses(FAULT)
                             if lis.diag.values(st).get("decision") == "stale"
                             and lis.diag.values(st).get("silent_s") not in (None, "never received")), 15, spin)
    alive = mon.poll() is None
    rc = h.stop(mon, getattr(signal, "SIG" + a.signal))
    h.wait_until(lambda: False, 0.2, spin)

    streams = lis.statuses(STREAM)
    kinds = set()
    for st in streams:
        kinds.update(k.strip() for k in lis.diag.values(st).get("recent_kinds", "").split(",") if k.strip())
    res.update(
        alive=alive, rc=rc, sent=len(sent),
        faults=[{k: f.get(k) for k in ("window", "fault", "first_index", "last_index", "fs", "events")}
                for f in lis.faults if f["fault"] != "stale"],
        stale=[f for f in lis.faults if f["fault"] == "stale"],
        stream_levels=sorted({level(st) for st in streams}),
        warn_messages=sorted({st.message for st in streams if level(st) == 1}),
        kinds=sorted(kinds),
        event_lines=sorted({v for st in streams for k, v in lis.diag.values(st).items() if k.startswith("event.")}),
        final=lis.last_values(STREAM), fault_final=lis.last_values(FAULT),
        fault_levels=[level(st) for st in lis.statuses(FAULT)],
        image_sizes=sorted({i[:3] for i in lis.images}),
    )
    h.result(**res)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
