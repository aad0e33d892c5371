"""Scenario: hht_monitor_node started from a stored baseline (``baseline_file``), and with a bad one.

argv: GOOD.json BAD.json. The node with ``baseline_file:=GOOD.json`` gets 2 windows of a forward 1X orbit
(one sample per shaft degree, 90-sample chunks, a silent torsional sensor: lateral mode); each window's
fault JSON and diagnostics carry the change from the stored baseline from the first window. The node with
``baseline_file:=BAD.json`` must refuse to start: exit 2 with one error naming the parameter.
"""
from __future__ import annotations

import sys

import numpy as np
import ros_harness as h

h.require_private_netns()

import rclpy  # noqa: E402
from _ros_e2e import FAULT, Listener, monitor_cmd  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from msgs_util.cdr import chunk_to_cdr
from msgs_util.chunk import vibration_chunk
from msgs_util.topics import VIBRATION_TOPIC
from rotor_sim_node.node import CHUNK_QOS  # noqa: E402

N, FS = 90, 5270.4


def chunk_bytes(i: int) -> bytes:
    k = np.arange(i * N, (i + 1) * N, dtype=np.float64)
    th = np.deg2rad(k)
    rng = np.random.default_rng(i)
    y = 1e-5 * np.cos(th) + 1e-8 * rng.standard_normal(N)
    z = 1e-5 * np.sin(th) + 1e-8 * rng.standard_normal(N)
    return chunk_to_cdr(vibration_chunk(FS, i * N, i * N / FS, shaft_angle=k, lateral_y=y, lateral_z=z,
                                        torsional=1e-9 * rng.standard_normal(N)))


def main():
    good, bad = sys.argv[1], sys.argv[2]
    res = {}
    refused = h.spawn(monitor_cmd("-p", f"baseline_file:={bad}"), stderr=h.subprocess.PIPE, text=True)
    try:
        _, err = refused.communicate(timeout=60)
    except h.subprocess.TimeoutExpired:
        res["bad_rc"] = h.stop(refused)
        err = ""
    else:
        res["bad_rc"] = refused.returncode
    res["bad_err"] = err

    rclpy.init()
    node = rclpy.create_node("scenario_baseline")
    lis = Listener(node)
    spin = lambda t: rclpy.spin_once(node, timeout_sec=t)  # noqa: E731
    mon = h.spawn(monitor_cmd("-p", f"baseline_file:={good}", "-p", "stale_timeout_s:=60.0"))
    pub = node.create_publisher(Float64MultiArray, VIBRATION_TOPIC, CHUNK_QOS)
    h.wait_until(lambda: pub.get_subscription_count() >= 1, 60, spin)
    h.wait_until(lambda: False, 1.0, spin)
    for i in range(32):                                                   # windows 0-1
        pub.publish(chunk_bytes(i))
        spin(0.002)
    h.wait_until(lambda: len(lis.faults) >= 2, 30, spin)
    res["faults"] = [{k: f.get(k) for k in ("window", "fault", "mode", "baseline")} for f in lis.faults[:2]]
    h.wait_until(lambda: False, 0.5, spin)
    res["diag"] = lis.last_values(FAULT)
    res["alive"] = mon.poll() is None
    res["rc"] = h.stop(mon)
    h.result(**res)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
