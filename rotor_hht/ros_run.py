"""``rotor-hht run``: the simulator, the monitor and (``--record``) the recorder in one process group.

    cmd_run(args)        # check, re-execute in a private network namespace, start, listen, stop

Each step is one function: :func:`check_run_args` (bad options: one :class:`CliError`),
:func:`run_argv` (the command re-executed inside the namespace, :mod:`rotor_hht.netns`),
:func:`node_commands` (each process' command line), :class:`ProcessGroup` (start the
processes in one group; SIGINT, SIGTERM, SIGKILL to stop it) and :class:`FaultListener`
(prints the monitor's decisions from ``hht_monitor/fault``). The recorder and the monitor
start first; the simulator once this process hears the monitor (the fault topic keeps only
the last decision, so one published before the match would be lost). The run ends with the
simulator, with Ctrl-C / SIGTERM, or when another process exits early (exit status 1).
rclpy is imported only inside :func:`cmd_run`.
"""
from __future__ import annotations

import importlib.util
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

from msgs_util.signals import StopSignals
from msgs_util.topics import FAULT_TOPIC, resolve
from rotor_hht.cli_checks import CliError
from rotor_hht.launch_checks import check_namespace, check_out_path, check_params_file
from rotor_hht.netns import _ensure_netns, _pending_loop_guard, ros_env
from rotor_hht.ros_tools import matching_qos

__all__ = ["cmd_run", "check_run_args", "run_argv", "node_commands", "ProcessGroup", "FaultListener",
           "describe_fault", "MONITOR_MATCH_TIMEOUT_S"]

#: how long ``rotor-hht run`` waits to hear the monitor before it starts the simulator anyway
MONITOR_MATCH_TIMEOUT_S = 60.0


def cmd_run(args) -> int:
    check_run_args(args)
    rc = _ensure_netns(run_argv(args))
    if rc is not None:
        return rc
    _pending_loop_guard()
    # first SIGINT / SIGTERM: stop the nodes and finish; later ones ignored (no watchdog: the group's
    # stop escalates to SIGTERM and SIGKILL itself, and each node bounds its own shutdown)
    stop = StopSignals(prog="rotor-hht run", timeout_s=None)
    return _launch(node_commands(args), "/" + args.namespace.strip("/"), stop)


def check_run_args(args) -> None:
    """:class:`CliError` for the first bad option (``--duration``, ``--real-time-factor``, the namespace,
    the params file, the recording's path)."""
    if args.duration is not None and args.duration <= 0:
        raise CliError("--duration must be > 0")
    if args.real_time_factor < 0:
        raise CliError("--real-time-factor must be >= 0")
    problem = (check_namespace(args.namespace)
               or (check_params_file(args.params_file, args.case) if args.params_file else None)
               or (check_out_path(args.record, "--record") if args.record else None))
    if problem:
        raise CliError(problem)


def run_argv(args) -> list[str]:
    """The ``rotor-hht`` arguments that run the same inside the private network namespace."""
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
    return argv


def _node_cmd(module: str, *ros_args: str) -> list[str]:
    return [sys.executable, "-m", module, "--ros-args", *ros_args]


def node_commands(args) -> list[tuple[str, list[str]]]:
    """``[(name, command)]``: the recorder (``--record``), the monitor (unless ``--no-monitor`` or not
    installed; ``ROTOR_HHT_MONITOR_CMD`` replaces its command) and the simulator, last."""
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
    return cmds


class ProcessGroup:
    """Processes started in one process group (led by the first), stopped together."""

    def __init__(self, env: dict):
        self.env = env
        self.procs: dict[str, subprocess.Popen] = {}
        self.pgid = 0

    def start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        if sys.version_info >= (3, 11):
            p = subprocess.Popen(cmd, env=self.env, process_group=self.pgid)
        else:
            pgid = self.pgid
            p = subprocess.Popen(cmd, env=self.env, preexec_fn=lambda: os.setpgid(0, pgid))
        self.pgid = self.pgid or p.pid
        self.procs[name] = p
        return p

    def exited(self, but=None) -> list[str]:
        """The names of the processes that have ended (``but`` one)."""
        return [n for n, p in self.procs.items() if p is not but and p.poll() is not None]

    def stop(self, timeout: float = 15.0) -> None:
        """SIGINT to the group, then SIGTERM, then SIGKILL, each after waiting for the processes."""
        procs = list(self.procs.values())
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if not self.pgid or all(p.poll() is not None for p in procs):
                return
            try:
                os.killpg(self.pgid, sig)
            except ProcessLookupError:
                return
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and any(p.poll() is None for p in procs):
                time.sleep(0.05)

    def failures(self) -> dict:
        """``{name: exit code}`` of the processes that failed."""
        return {n: p.returncode for n, p in self.procs.items() if p.returncode not in (0, None)}


def describe_fault(text: str) -> str:
    """One line of a fault message: its time and decision (the text itself if it is not such JSON)."""
    try:
        obj = json.loads(text)
    except ValueError:
        return text
    if not isinstance(obj, dict):
        return text
    head = [f"t={obj[k]} s" for k in ("time_s", "t_s", "stamp") if k in obj][:1]
    label = [f"{k}={obj[k]}" for k in ("fault", "decision", "label", "diagnosis", "confidence") if k in obj]
    return " ".join(head + label) if label else text


class FaultListener:
    """Subscribes to the monitor's fault topic once it has a publisher (with its QoS: TRANSIENT_LOCAL,
    depth 1) and prints each window's decision; the stale notice is a state, not a decision."""

    def __init__(self, rclpy, node, topic: str):
        from std_msgs.msg import String

        self.rclpy, self.node, self.topic, self.cls = rclpy, node, topic, String
        self.sub = None
        self.decisions: list[str] = []

    @property
    def heard(self) -> bool:
        """The monitor's publisher is matched."""
        return self.sub is not None and self.sub.get_publisher_count() > 0

    def listen(self, t: float) -> None:
        """Spin ``t`` seconds at most; subscribe as soon as the topic has a publisher."""
        self.rclpy.spin_once(self.node, timeout_sec=t)
        if self.sub is None and self.node.get_publishers_info_by_topic(self.topic):
            self.sub = self.node.create_subscription(self.cls, self.topic, self._on_fault,
                                                     matching_qos(self.node, self.topic, depth=100))

    def _on_fault(self, msg) -> None:
        if '"fault":"stale"' in msg.data:      # no current decision (the input stopped): a state, not a window
            print(f"rotor-hht run: the monitor says stale: {json.loads(msg.data).get('message')}", file=sys.stderr)
            return
        self.decisions.append(msg.data)
        print(f"hht_monitor: {describe_fault(msg.data)}", flush=True)


def _wait_for_monitor(listener: FaultListener, group: ProcessGroup, stop) -> None:
    """Listen until the monitor is heard, a process ended, ``stop`` or :data:`MONITOR_MATCH_TIMEOUT_S`
    (discovery of a new participant can take seconds on a loaded machine)."""
    deadline = time.monotonic() + MONITOR_MATCH_TIMEOUT_S
    while not listener.heard and not stop.stopped:
        if group.exited() or time.monotonic() > deadline:
            print("rotor-hht run: the monitor's decisions are not heard yet; starting the simulator "
                  "anyway (early decisions may not be printed)", file=sys.stderr)
            return
        listener.listen(0.05)


def _supervise(listener: FaultListener, group: ProcessGroup, sim: subprocess.Popen, stop) -> int:
    """Listen while the simulator runs; 1 if it fails or another process exits early, else 0; then
    listen 2 s more (the monitor may still be working through the last chunks)."""
    code = 0
    while sim.poll() is None and not stop.stopped:
        listener.listen(0.1)
        dead = group.exited(but=sim)
        if dead:
            print(f"rotor-hht run: {', '.join(dead)} exited early (rc "
                  f"{', '.join(str(group.procs[n].returncode) for n in dead)})", file=sys.stderr)
            code = 1
            break
    if sim.poll() is not None and sim.returncode != 0:
        code = 1
    t_end = time.monotonic() + (2.0 if code == 0 and not stop.stopped else 0.0)
    while time.monotonic() < t_end and not stop.stopped:
        listener.listen(0.1)
    return code


def _launch(cmds: list, ns: str, stop) -> int:
    """Start ``cmds`` (the last one, the simulator, once the monitor is heard), supervise, stop them all."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    group = ProcessGroup(ros_env())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("rotor_hht_launcher")
    listener = FaultListener(rclpy, node, resolve(FAULT_TOPIC, ns))
    code = 0
    try:
        for name, cmd in cmds[:-1]:                 # recorder and monitor first
            group.start(name, cmd)
        if "hht_monitor_node" in group.procs:
            _wait_for_monitor(listener, group, stop)
        sim = group.start(*cmds[-1])
        code = _supervise(listener, group, sim, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        group.stop()
        node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore()
    bad = group.failures()
    if bad:
        print("rotor-hht run: exit codes " + ", ".join(f"{n}={c}" for n, c in bad.items()), file=sys.stderr)
        code = code or 1
    print(f"rotor-hht run: {len(listener.decisions)} monitor decisions", file=sys.stderr)
    return code
