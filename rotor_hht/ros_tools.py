"""``rotor-hht record | play | delay``: record, replay and time the ROS 2 topics (``run``: :mod:`rotor_hht.ros_run`).

Every ROS 2 process of this project runs inside a private network namespace
with only loopback up (DDS discovery multicasts on every interface it sees).
Each command here checks that it is inside one (the only network interface is
``lo``) and otherwise re-executes itself under::

    unshare -n sh -c 'ip link set lo up && exec "$@"' sh <python> -m rotor_hht.cli ...

with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` held
by no other rotor_hht namespace on the machine (FastDDS shared-memory segments
are shared across network namespaces, so the domains must differ too;
:mod:`rotor_hht.netns`). Processes that must talk to each other have to share
one namespace: ``run`` starts the simulator, the monitor and (``--record``) the
recorder inside its own; ``record`` and ``play`` on their own only see nodes
started inside the same namespace (for instance from a shell started with
``unshare -n sh -c 'ip link set lo up; exec bash'``).

rclpy is imported only inside the commands. A bad option or file is a
:class:`~rotor_hht.cli_checks.CliError`, printed by :mod:`rotor_hht.cli`.
"""
from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path

from msgs_util.signals import run_node
from msgs_util.topics import DEFAULT_RECORD_TOPICS, QosSpec, qos_for_topic, resolve
from rotor_hht.cli_checks import CliError
from rotor_hht.launch_checks import check_namespace, check_out_path, check_playable
from rotor_hht.netns import _ensure_netns, _pending_loop_guard

__all__ = ["cmd_record", "cmd_play", "cmd_delay", "matching_qos"]


# --------------------------------------------------------------------------- ROS helpers

def _msg_class(type_name: str):
    """``pkg/msg/Type`` -> the generated Python class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def matching_qos(node, topic: str, depth: int = 1000):
    """A subscription QoS that matches every publisher of ``topic`` (as rosbag2 adapts)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(topic)
    reliable = bool(infos) and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _offered_qos_yaml(infos) -> str:
    """rosbag2's ``offered_qos_profiles`` of the publishers found (for ``ros2 bag play`` later)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    from msgs_util.mcap_write import qos_profile_yaml

    rel = {ReliabilityPolicy.RELIABLE: "reliable", ReliabilityPolicy.BEST_EFFORT: "best_effort"}
    dur = {DurabilityPolicy.VOLATILE: "volatile", DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}
    hist = {HistoryPolicy.KEEP_LAST: "keep_last", HistoryPolicy.KEEP_ALL: "keep_all"}
    out = []
    for i in infos:
        q = i.qos_profile
        out.append(qos_profile_yaml(rel.get(q.reliability, "system_default"), dur.get(q.durability, "system_default"),
                                    hist.get(q.history, "unknown"), q.depth))
    return "\n".join(out) if out else qos_profile_yaml()


def _publish_qos(topic: str):
    import rclpy.qos

    spec = qos_for_topic(topic)
    return QosSpec("reliable", "volatile", max(spec.depth, 100)).to_rclpy(rclpy.qos)


def _ros_main(body, name: str) -> int:
    """rclpy.init, node, body(node, stop) -> int, with the nodes' bounded shutdown
    (msgs_util.signals.run_node): the first SIGINT / SIGTERM sets ``stop.stopped`` (body's loop
    returns), so the cleanup runs with a valid context and never gets a KeyboardInterrupt."""
    import rclpy
    import rclpy.executors  # noqa: F401
    import rclpy.signals  # noqa: F401
    from rclpy.impl import implementation_singleton  # noqa: F401

    return run_node(rclpy, lambda: rclpy.create_node(name), prog="rotor-hht", body=body)


# --------------------------------------------------------------------------- record

class _Recorder:
    """Subscribes (raw CDR) to the wanted topics as their publishers appear; writes MCAP."""

    def __init__(self, node, out: str, topics: list[str]):
        from msgs_util.mcap_write import McapRecorder

        self.node = node
        self.topics = list(topics)
        self.types: dict[str, str] = {}
        self.subs: dict[str, object] = {}
        self.count = 0
        self.recorder = McapRecorder(out)
        self.timer = node.create_timer(0.2, self.discover)
        self.discover()

    def discover(self):
        for topic in self.topics:
            if topic in self.subs:
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            type_name = infos[0].topic_type
            try:
                cls = _msg_class(type_name)
            except (ImportError, AttributeError, ValueError):
                self.node.get_logger().warning(f"{topic}: message type {type_name} not importable; skipped")
                self.subs[topic] = None
                continue
            qos = matching_qos(self.node, topic)
            self.types[topic] = type_name
            self.recorder.register_topic(topic, type_name, qos_profiles=_offered_qos_yaml(infos))
            self.subs[topic] = self.node.create_subscription(
                cls, topic, lambda data, t=topic: self.write(t, data), qos, raw=True)
            self.node.get_logger().info(f"recording {topic} [{type_name}]")

    def write(self, topic: str, data: bytes):
        self.recorder.add_raw(topic, self.types[topic], data, time.time_ns())
        self.count += 1

    def close(self):
        self.recorder.close()


def cmd_record(args) -> int:
    problem = check_out_path(args.out) or check_namespace(args.namespace)
    if problem:
        raise CliError(problem)
    rc = _ensure_netns(["record", "--out", args.out, "--namespace", args.namespace, *args.topics])
    if rc is not None:
        return rc
    _pending_loop_guard()
    import rclpy

    topics = [resolve(t, args.namespace) for t in (args.topics or DEFAULT_RECORD_TOPICS)]

    def body(node, stop):
        rec = _Recorder(node, args.out, topics)      # a McapError ends the command (rotor_hht.cli)
        try:
            while rclpy.ok() and not stop.stopped:
                rclpy.spin_once(node, timeout_sec=0.1)
        finally:
            rec.close()
            print(f"rotor-hht record: {rec.count} messages on {len(rec.types)} topics -> {args.out}",
                  file=sys.stderr)
        return 0

    return _ros_main(body, "rotor_hht_recorder")


# --------------------------------------------------------------------------- play

def _read_mcap(path: str):
    """(topic, type_name, cdr_bytes, log_time_ns) in file order (robust to a cut-off file)."""
    from msgs_util.mcap_read import read_raw

    for m in read_raw(path):
        if m.message_encoding == "cdr":
            yield m.topic, m.type_name, m.data, m.log_time_ns


def cmd_play(args) -> int:
    if args.rate <= 0:
        raise CliError("--rate must be > 0")
    if not Path(args.file).exists():
        raise CliError(f"{args.file}: no such file")
    problem = check_playable(args.file)
    if problem:
        raise CliError(problem)
    argv = ["play", args.file, "--rate", repr(args.rate), "--wait-for-subscribers", str(args.wait_for_subscribers)]
    rc = _ensure_netns(argv + (["--loop"] if args.loop else []))
    if rc is not None:
        return rc
    _pending_loop_guard()
    import rclpy

    def body(node, stop):
        pubs = {}
        for topic, type_name, _, _ in _read_mcap(args.file):
            if topic not in pubs:
                pubs[topic] = node.create_publisher(_msg_class(type_name), topic, _publish_qos(topic))
        if args.wait_for_subscribers:
            deadline = time.monotonic() + 60.0
            while sum(p.get_subscription_count() for p in pubs.values()) < args.wait_for_subscribers:
                if time.monotonic() > deadline:
                    print("rotor-hht play: still waiting for subscribers after 60 s; playing", file=sys.stderr)
                    break
                if stop.stopped:
                    return 0
                rclpy.spin_once(node, timeout_sec=0.05)
        n = 0
        while not stop.stopped:
            wall0 = first = None
            for topic, _, data, log_ns in _read_mcap(args.file):
                if first is None:
                    wall0, first = time.monotonic(), log_ns
                due = wall0 + (log_ns - first) * 1e-9 / args.rate
                while (delay := due - time.monotonic()) > 0 and not stop.stopped:
                    rclpy.spin_once(node, timeout_sec=min(delay, 0.05))
                if stop.stopped:
                    break
                pubs[topic].publish(data)
                n += 1
            if not args.loop:
                break
        for p in pubs.values():
            from rclpy.duration import Duration
            p.wait_for_all_acked(Duration(seconds=2.0))
        print(f"rotor-hht play: {n} messages on {len(pubs)} topics", file=sys.stderr)
        return 0

    return _ros_main(body, "rotor_hht_player")


# --------------------------------------------------------------------------- delay

def cmd_delay(args) -> int:
    """``ros2 topic delay`` for the chunk topics: this node's clock at receipt less the chunk's ``stamp``
    (the clock's time of its first sample; msgs_util/README.md), over a moving window."""
    problem = check_namespace(args.namespace)
    if problem:
        raise CliError(problem)
    argv = ["delay", "--topic", args.topic, "--namespace", args.namespace, "--count", str(args.count),
            "--window", str(args.window)] + (["--use-sim-time"] if args.use_sim_time else []) + \
        (["--json"] if args.json else [])
    rc = _ensure_netns(argv)
    if rc is not None:
        return rc
    _pending_loop_guard()
    import statistics
    from collections import deque

    import rclpy
    import rclpy.qos
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64MultiArray

    from msgs_util.cdr import chunk_from_cdr
    from msgs_util.chunk import MessageError

    topic = resolve(args.topic, args.namespace)

    def body(node, stop):
        if args.use_sim_time:
            node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        seen, window, unstamped = [], deque(maxlen=args.window), [0]

        def on_msg(data):
            now = node.get_clock().now().nanoseconds
            try:
                stamp = chunk_from_cdr(data).stamp_ns
            except MessageError:
                return
            if stamp is None:
                unstamped[0] += 1
                return
            seen.append((now - stamp) * 1e-9)
            window.append(seen[-1])

        def show():
            if window and not args.json:
                w = list(window)
                print(f"average delay: {statistics.fmean(w):.6f} s  min: {min(w):.6f} s  max: {max(w):.6f} s  "
                      f"std dev: {statistics.pstdev(w):.6f} s  window: {len(w)}", flush=True)

        node.create_subscription(Float64MultiArray, topic, on_msg, QosSpec("best_effort", "volatile", 100).to_rclpy(
            rclpy.qos), raw=True)
        node.create_timer(1.0, show)
        while rclpy.ok() and not stop.stopped and not (args.count and len(seen) >= args.count):
            rclpy.spin_once(node, timeout_sec=0.1)
        show()
        if args.json:
            d = seen or [float("nan")]
            print(json.dumps({"topic": topic, "messages": len(seen), "unstamped": unstamped[0],
                              "clock": "sim" if args.use_sim_time else "ros", "mean_s": statistics.fmean(d),
                              "min_s": min(d), "max_s": max(d), "std_s": statistics.pstdev(d)}))
        return 0

    return _ros_main(body, "rotor_hht_delay")
