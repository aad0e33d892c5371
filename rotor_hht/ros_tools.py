"""``rotor-hht run | record | play``: start, record and replay the ROS 2 nodes.

Every ROS 2 process of this project runs inside a private network namespace
with only loopback up (DDS discovery multicasts on every interface it sees).
Each command here checks that it is inside one (the only network interface is
``lo``) and otherwise re-executes itself under::

    unshare -n sh -c 'ip link set lo up && exec "$@"' sh <python> -m rotor_hht.cli ...

with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` held
by no other rotor_hht namespace on the machine (FastDDS shared-memory segments
are shared across network namespaces, so the domains must differ too).
Processes that must talk to each other have to share one namespace: ``run``
starts the simulator, the monitor and (``--record``) the recorder inside its
own; ``record`` and ``play`` on their own only see nodes started inside the
same namespace (for instance from a shell started with
``unshare -n sh -c 'ip link set lo up; exec bash'``).

rclpy is imported only inside the commands, so the namespace helpers
(:func:`ros_env`, :func:`netns_argv`, :func:`in_private_netns`,
:func:`allocate_domain_id`) also serve the test harness without ROS.
"""
from __future__ import annotations

import importlib
import importlib.util
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

from msgs_util.signals import StopSignals, run_node
from msgs_util.topics import DEFAULT_RECORD_TOPICS, FAULT_TOPIC, QosSpec, qos_for_topic, resolve
from rotor_hht.cli_checks import CliError
from rotor_hht.launch_checks import check_namespace, check_out_path, check_params_file, check_playable
from rotor_hht.netns import _ensure_netns, _pending_loop_guard, ensure_netns, in_private_netns, netns_problem, ros_env  # noqa: F401

__all__ = ["DEFAULT_RECORD_TOPICS", "FAULT_TOPIC"]


#: how long ``rotor-hht run`` waits to hear the monitor before it starts the simulator anyway
MONITOR_MATCH_TIMEOUT_S = 60.0


# --------------------------------------------------------------------------- ROS helpers

def _msg_class(type_name: str):
    """``pkg/msg/Type`` -> the generated Python class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _matching_qos(node, topic: str, depth: int = 1000):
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
            qos = _matching_qos(self.node, topic)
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


def _cmd_record(args) -> int:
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


def _cmd_play(args) -> int:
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

def _cmd_delay(args) -> int:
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


# --------------------------------------------------------------------------- run

def _node_cmd(module: str, *ros_args: str) -> list[str]:
    return [sys.executable, "-m", module, "--ros-args", *ros_args]


def _describe_fault(text: str) -> str:
    try:
        obj = json.loads(text)
    except ValueError:
        return text
    if not isinstance(obj, dict):
        return text
    head = [f"t={obj[k]} s" for k in ("time_s", "t_s", "stamp") if k in obj][:1]
    label = [f"{k}={obj[k]}" for k in ("fault", "decision", "label", "diagnosis", "confidence") if k in obj]
    return " ".join(head + label) if label else text


def _stop_group(pgid: int, procs: list, timeout: float = 15.0) -> None:
    """SIGINT to the node group, then SIGTERM, then SIGKILL, each after waiting."""
    for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if all(p.poll() is not None for p in procs):
            return
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            return
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline and any(p.poll() is None for p in procs):
            time.sleep(0.05)


def _popen_in_group(cmd, env, pgid: int) -> subprocess.Popen:
    """Start ``cmd`` in process group ``pgid`` (0: a new group led by it)."""
    if sys.version_info >= (3, 11):
        return subprocess.Popen(cmd, env=env, process_group=pgid)
    return subprocess.Popen(cmd, env=env, preexec_fn=lambda: os.setpgid(0, pgid))


def _cmd_run(args) -> int:
    if args.duration is not None and args.duration <= 0:
        raise CliError("--duration must be > 0")
    if args.real_time_factor < 0:
        raise CliError("--real-time-factor must be >= 0")
    problem = (check_namespace(args.namespace)
               or (check_params_file(args.params_file, args.case) if args.params_file else None)
               or (check_out_path(args.record, "--record") if args.record else None))
    if problem:
        raise CliError(problem)
    argv = ["run", "--case", args.case, "--real-time-factor", repr(args.real_time_factor),
            "--model", args.model, "--namespace", args.namespace, "--rotor-id", args.rotor_id]
    if args.duration is not None:
        argv += ["--duration", repr(args.duration)]
    if args.record:
        argv += ["--record", args.record]
    if args.params_file:
        argv += ["--params-file", str(Path(args.params_file).resolve())]
    if args.no_monitor:
        argv += ["--no-monitor"]
    if args.use_sim_time:
        argv += ["--use-sim-time"]
    rc = _ensure_netns(argv)
    if rc is not None:
        return rc
    _pending_loop_guard()
    # first SIGINT / SIGTERM: stop the nodes and finish; later ones ignored (no watchdog: _stop_group
    # escalates to SIGTERM and SIGKILL itself, and each node bounds its own shutdown)
    stop = StopSignals(prog="rotor-hht run", timeout_s=None)

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import String

    ns = "/" + args.namespace.strip("/")
    common = ["-r", f"__ns:={ns}"] if ns != "/" else []
    if args.rotor_id:
        common += ["-p", f"rotor_id:={args.rotor_id}"]
    # the monitor gets nothing from the simulator: it estimates the torsional natural frequency itself
    monitor_cmd = shlex.split(os.environ.get("ROTOR_HHT_MONITOR_CMD", "")) or _node_cmd(
        "hht_monitor_node", *common, *(["-p", "use_sim_time:=true"] if args.use_sim_time else []))
    have_monitor = not args.no_monitor and (
        "ROTOR_HHT_MONITOR_CMD" in os.environ or importlib.util.find_spec("hht_monitor_node.node") is not None)
    if not args.no_monitor and not have_monitor:
        print("rotor-hht run: hht_monitor_node.node is not available; running the simulator only",
              file=sys.stderr)
    sim_args = ["-p", f"real_time_factor:={float(args.real_time_factor)}", "-p", f"model:={args.model}",
                "-p", f"wait_for_subscribers:={int(have_monitor) + int(bool(args.record))}", *common]
    if args.use_sim_time:
        sim_args += ["-p", "publish_clock:=true"]       # the simulator is the clock
    if args.params_file:
        sim_args += ["--params-file", args.params_file]
    if args.case:
        sim_args += ["-p", f"case:={args.case}"]
    if args.duration is not None:
        sim_args += ["-p", f"duration_s:={float(args.duration)}"]
    cmds = []
    if args.record:
        cmds.append(("recorder", [sys.executable, "-m", "rotor_hht.cli", "record", "--out", args.record,
                                  "--namespace", ns]))
    if have_monitor:
        cmds.append(("hht_monitor_node", monitor_cmd))
    cmds.append(("rotor_sim_node", _node_cmd("rotor_sim_node", *sim_args)))

    env = ros_env()
    procs: dict[str, subprocess.Popen] = {}
    pgid = 0
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("rotor_hht_launcher")
    fault_topic = resolve(FAULT_TOPIC, ns)
    decisions = []

    def on_fault(msg):
        if '"fault":"stale"' in msg.data:      # no current decision (the input stopped): a state, not a window
            print(f"rotor-hht run: the monitor says stale: {json.loads(msg.data).get('message')}", file=sys.stderr)
            return
        decisions.append(msg.data)
        print(f"hht_monitor: {_describe_fault(msg.data)}", flush=True)

    fault_sub = None
    code = 0

    def listen(t: float) -> None:
        nonlocal fault_sub
        rclpy.spin_once(node, timeout_sec=t)
        if fault_sub is None and node.get_publishers_info_by_topic(fault_topic):
            # QoS of the monitor's publisher (TRANSIENT_LOCAL, depth 1)
            fault_sub = node.create_subscription(String, fault_topic, on_fault,
                                                 _matching_qos(node, fault_topic, depth=100))

    try:
        for name, cmd in cmds[:-1]:                 # recorder and monitor first
            p = _popen_in_group(cmd, env, pgid)
            pgid = pgid or p.pid
            procs[name] = p
        if have_monitor:
            # the simulator starts once this process hears the monitor: the fault topic keeps only the
            # last decision, so one published before the match would be lost (discovery of a new
            # participant can take seconds on a loaded machine)
            deadline = time.monotonic() + MONITOR_MATCH_TIMEOUT_S
            while not (fault_sub is not None and fault_sub.get_publisher_count() > 0) and not stop.stopped:
                if any(p.poll() is not None for p in procs.values()) or time.monotonic() > deadline:
                    print("rotor-hht run: the monitor's decisions are not heard yet; starting the simulator "
                          "anyway (early decisions may not be printed)", file=sys.stderr)
                    break
                listen(0.05)
        name, cmd = cmds[-1]
        p = _popen_in_group(cmd, env, pgid)
        pgid = pgid or p.pid
        procs[name] = p
        sim = procs["rotor_sim_node"]
        while sim.poll() is None and not stop.stopped:
            listen(0.1)
            dead = [n for n, p in procs.items() if p is not sim and p.poll() is not None]
            if dead:
                print(f"rotor-hht run: {', '.join(dead)} exited early (rc "
                      f"{', '.join(str(procs[n].returncode) for n in dead)})", file=sys.stderr)
                code = 1
                break
        if sim.poll() is not None and sim.returncode != 0:
            code = 1
        # the monitor may still be working through the last chunks: listen a little longer
        t_end = time.monotonic() + (2.0 if code == 0 and not stop.stopped else 0.0)
        while time.monotonic() < t_end and not stop.stopped:
            listen(0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if pgid:
            _stop_group(pgid, list(procs.values()))
        node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore()
    bad = {n: p.returncode for n, p in procs.items() if p.returncode not in (0, None)}
    if bad:
        print("rotor-hht run: exit codes " + ", ".join(f"{n}={c}" for n, c in bad.items()), file=sys.stderr)
        code = code or 1
    print(f"rotor-hht run: {len(decisions)} monitor decisions", file=sys.stderr)
    return code
