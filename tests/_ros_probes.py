"""Scenario: hht_monitor_node's probe-geometry parameters (probe_angles_deg, rotation) over ROS 2.

The node starts with ``probe_angles_deg:=[45, -45]`` (an integer array) and the default rotation
``cw``; this process publishes what probes 45 deg right and left of vertical read of a forward 1X
orbit (rotor frame, one sample per shaft degree, 90-sample chunks = 16 per window). Windows 0-2
are analysed with that geometry (forward: lat_1x_backward ~ 0); then bad values are refused at run
time, ``probe_angles_deg`` is set to the simulator's [0.0, 90.0], and windows 3-5 are read in the
simulator's frame, where the 45-degree pair is a mirror image (backward: lat_1x_backward ~ 1).
"""
from __future__ import annotations

import math
import sys

import numpy as np
import ros_harness as h

h.require_private_netns()

import rclpy  # noqa: E402
from _ros_common import ParamClient  # noqa: E402
from _ros_e2e import FAULT, Listener, monitor_cmd  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from msgs_util.cdr import chunk_to_cdr
from msgs_util.chunk import vibration_chunk
from msgs_util.topics import VIBRATION_TOPIC
from rotor_sim_node.node import CHUNK_QOS  # noqa: E402

N, FS = 90, 5270.4


def chunk_bytes(i: int) -> bytes:
    """Chunk i: probes at +45 / -45 deg (cw) reading a forward 1X orbit y + j z = 1e-5 exp(j theta)."""
    k = np.arange(i * N, (i + 1) * N, dtype=np.float64)
    th = np.deg2rad(k)
    rng = np.random.default_rng(i)
    y = 1e-5 * np.cos(th) + 1e-8 * rng.standard_normal(N)
    z = 1e-5 * np.sin(th) + 1e-8 * rng.standard_normal(N)
    s = math.sqrt(0.5)
    p1, p2 = s * y + s * z, s * y - s * z           # up cos a + right sin a, a = +45, -45
    tors = 1e-6 * np.cos(th) + 1e-8 * rng.standard_normal(N)
    return chunk_to_cdr(vibration_chunk(FS, i * N, i * N / FS, shaft_angle=k, lateral_y=p1, lateral_z=p2,
                                        torsional=tors))


def main():
    rclpy.init()
    node = rclpy.create_node("scenario_probes")
    lis = Listener(node)
    spin = lambda t: rclpy.spin_once(node, timeout_sec=t)  # noqa: E731
    mon = h.spawn(monitor_cmd("-p", "probe_angles_deg:=[45, -45]", "-p", "stale_timeout_s:=60.0"))
    pc = ParamClient(node, "/hht_monitor_node")
    res = {"services": pc.wait(60)}
    res["desc"] = {d.name: {"read_only": d.read_only, "description": d.description,
                            "constraints": d.additional_constraints, "type": d.type}
                   for d in pc.describe(["probe_angles_deg", "rotation"])}
    res["start"] = {k: list(v) if not isinstance(v, str) else v
                    for k, v in pc.get(["probe_angles_deg", "rotation"]).items()}

    pub = node.create_publisher(Float64MultiArray, VIBRATION_TOPIC, CHUNK_QOS)
    h.wait_until(lambda: pub.get_subscription_count() >= 1, 30, spin)
    h.wait_until(lambda: False, 1.0, spin)
    for i in range(48):                                                  # windows 0-2
        pub.publish(chunk_bytes(i))
        spin(0.002)
    h.wait_until(lambda: len(lis.faults) >= 3, 30, spin)
    res["first"] = [{k: f.get(k) for k in ("window", "fault", "probes")} | {
        "backward": f["features"].get("lat_1x_backward")} for f in lis.faults[:3]]
    res["first_diag"] = lis.last_values(FAULT)

    res["set_parallel"] = pc.set("probe_angles_deg", [0.0, 5.0])
    res["set_three"] = pc.set("probe_angles_deg", [0.0, 90.0, 180.0])
    res["set_rotation_bad"] = pc.set("rotation", "left")
    res["set_type"] = pc.set("probe_angles_deg", "0,90", Parameter.Type.STRING)
    res["after_bad"] = {k: list(v) if not isinstance(v, str) else v
                        for k, v in pc.get(["probe_angles_deg", "rotation"]).items()}
    res["set_default"] = pc.set("probe_angles_deg", [0.0, 90.0])
    res["set_rotation"] = pc.set("rotation", "cw")
    for i in range(48, 96):                                              # windows 3-5
        pub.publish(chunk_bytes(i))
        spin(0.002)
    h.wait_until(lambda: len(lis.faults) >= 6, 30, spin)
    res["second"] = [{k: f.get(k) for k in ("window", "fault", "probes")} | {
        "backward": f["features"].get("lat_1x_backward")} for f in lis.faults[3:6]]
    h.wait_until(lambda: False, 0.5, spin)
    res["second_diag"] = lis.last_values(FAULT)
    res["alive"] = mon.poll() is None
    res["rc"] = h.stop(mon)
    h.result(**res)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
