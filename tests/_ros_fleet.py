"""Scenario: three rotors' monitors in one process (``hht_monitor_node --namespaces /r1,/r2,/r3``).

One player process (``rotor_hht.fleet_player``) publishes the crack bag on ``/r1``, the rub bag
on ``/r2`` and the crack_rub bag on ``/r3`` at 1x, each once (12 windows), time-shifted. A params
file gives every rotor ``stale_timeout_s`` 1.0 (``/**``) and each its own settings: ``/r1`` records
to an MCAP file, ``/r2`` has ``rotor_id`` ``rotor_two``, ``/r3`` ``publish_image`` false. This
process hears the fault topics, ``/diagnostics`` and the HHS image topics, reads the parameters
over each node's services, sets one on ``/r1`` at run time, waits until all are STALE and stops
the process with SIGTERM. Printed: per rotor the fault messages, status names and hardware_ids,
image counts, parameters; the exit code and stderr checks.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import tempfile
from pathlib import Path

import ros_harness as h

h.require_private_netns()

import rclpy  # noqa: E402
from _ros_common import DiagCollector, ParamClient  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import Image  # noqa: E402
from std_msgs.msg import String  # noqa: E402

LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
ROTORS = {"r1": "crack", "r2": "rub", "r3": "crack_rub"}
PARAMS = ("rotor_id", "publish_image", "record", "stale_timeout_s", "event_hold_s")


def level(st) -> int:
    return int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = Path(a.out)
    params = out / "fleet.yaml"
    params.write_text(
        "/**:\n  ros__parameters:\n    stale_timeout_s: 1.0\n"
        f"/r1/hht_monitor_node:\n  ros__parameters:\n    record: {out / 'r1.mcap'}\n"
        "/r2/hht_monitor_node:\n  ros__parameters:\n    rotor_id: rotor_two\n"
        "/r3/hht_monitor_node:\n  ros__parameters:\n    publish_image: false\n")
    spec = {"streams": [{"namespace": f"/{ns}", "bag": str(h.ROOT / "bags" / f"paper_{case}.mcap"), "delay_s": 0.09 * k}
                        for k, (ns, case) in enumerate(ROTORS.items())],
            "samples": 17280, "log": str(out / "play_log.json"), "wait_s": 120}
    (out / "spec.json").write_text(json.dumps(spec))

    rclpy.init()
    node = rclpy.create_node("scenario_fleet")
    diag = DiagCollector(node)
    faults = {ns: [] for ns in ROTORS}
    images = {ns: 0 for ns in ROTORS}
    for ns in ROTORS:
        node.create_subscription(String, f"/{ns}/hht_monitor/fault",
                                 lambda m, ns=ns: faults[ns].append(json.loads(m.data)), LATCHED)
        node.create_subscription(Image, f"/{ns}/hht_monitor/hhs",
                                 lambda m, ns=ns: images.__setitem__(ns, images[ns] + 1), 50)

    def spin(t):
        rclpy.spin_once(node, timeout_sec=t)

    err = tempfile.TemporaryFile(mode="w+")
    fleet = h.spawn([sys.executable, "-m", "hht_monitor_node", "--namespaces", ",".join(f"/{ns}" for ns in ROTORS),
                     "--ros-args", "--params-file", params], stderr=err)
    clients = {ns: ParamClient(node, f"/{ns}/hht_monitor_node") for ns in ROTORS}
    up = all(c.wait(120) for c in clients.values())
    before = {ns: c.get(PARAMS) for ns, c in clients.items()} if up else {}
    player = h.spawn([sys.executable, "-m", "rotor_hht.fleet_player", out / "spec.json"], stdout=sys.stderr)
    h.wait_until(lambda: player.poll() is not None, 120, spin)
    windows = 12
    h.wait_until(lambda: all(sum(f["fault"] != "stale" for f in v) >= windows for v in faults.values()), 60, spin)
    set_r1 = clients["r1"].set("event_hold_s", 3.0) if up else None
    after = {ns: c.get(PARAMS) for ns, c in clients.items()} if up else {}

    def stale(ns):
        return any(st.name.endswith(" fault") and level(st) == 3 and "no data on" in st.message
                   and st.name.startswith(f"hht_monitor_node: {'rotor_two' if ns == 'r2' else ns}")
                   for _, st in diag.statuses)
    h.wait_until(lambda: all(stale(ns) for ns in ROTORS), 20, spin)
    h.wait_until(lambda: False, 0.3, spin)
    rc = h.stop(fleet, signal.SIGTERM, timeout=20)
    err.seek(0)
    stderr = err.read()
    sys.stderr.write(stderr)
    h.result(
        up=up, player_rc=player.returncode, fleet_rc=rc, traceback="Traceback" in stderr,
        faults={ns: [f for f in v if f["fault"] != "stale"] for ns, v in faults.items()},
        stale_faults={ns: [f for f in v if f["fault"] == "stale"] for ns, v in faults.items()},
        status_names=sorted({(st.name, st.hardware_id) for _, st in diag.statuses}),
        stale={ns: stale(ns) for ns in ROTORS}, images=images, params_before=before, params_after=after,
        set_r1=set_r1, record=str(out / "r1.mcap"))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
