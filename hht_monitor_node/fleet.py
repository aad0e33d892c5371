"""Many rotors in one process: one :class:`~hht_monitor_node.node.HhtMonitorNode` per namespace, one executor.

    hht_monitor_node --rotors 3 [--executor poll|single] [--poll-ms 20] [--ros-args --params-file F.yaml ...]
    hht_monitor_node --namespaces /r1,/plant/r2 [--ros-args ...]

Each rotor is watched by exactly the node a single ``hht_monitor_node`` would start in that
namespace: its own topics (``/r1/rotor/vibration`` in, ``/r1/hht_monitor/fault`` ... out), its
own parameters (a params file's ``/r1/hht_monitor_node:`` section applies to that rotor only,
``/**:`` and ``-p NAME:=VALUE`` to every rotor; ``ros2 param set /r1/hht_monitor_node ...`` at
run time), its own ``/diagnostics`` statuses and hardware_id (the ``rotor_id`` parameter, by
default the namespace), its own recording (``record``). ``--rotors N`` is ``/r1`` .. ``/rN``.
Only the process, the rclpy context and the executor are shared. Both executors call the nodes'
callbacks one at a time in this thread, so a window's analysis delays the other rotors' chunks
(they wait in their subscriptions' queues, 1000 chunks deep: nothing is lost) but never changes
their results. ``single`` is rclpy's ``SingleThreadedExecutor``: it builds a wait set of every
node's entities (subscriptions, timer, seven services, a dozen QoS event handlers) anew for each
callback, a cost that grows as rotors x callbacks (50 idle monitors: about half a core).
``poll`` (default, :class:`PollingExecutor`) takes each node's messages and calls its timers
itself every ``--poll-ms`` (default 20) and leaves the rest (parameter services, QoS events) to
one pass of rclpy's executor twice a second: the same callbacks with the same arguments,
up to ``--poll-ms`` later.

Shutdown: SIGINT / SIGTERM stop the spin; every node then closes (its recording first) and is
destroyed; exit 0. A bad option or parameter is one ``hht_monitor_node: error:`` line, exit 2.
"""
from __future__ import annotations

import inspect
import math
import re
import sys
import time

import rclpy
import rclpy.executors
from rclpy.exceptions import InvalidHandle, ParameterException

from hht_monitor_node.node import HhtMonitorNode
from msgs_util.signals import run_node, split_ros_args

__all__ = ["Fleet", "PollingExecutor", "parse_fleet_args", "fleet_namespaces", "main", "MAX_ROTORS", "EXECUTORS"]

#: the largest --rotors / namespace list accepted
MAX_ROTORS = 1000
#: --executor choices
EXECUTORS = ("poll", "single")
#: --poll-ms bounds
POLL_MS = (0.0, 1000.0)
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class FleetArgError(ValueError):
    """A bad fleet option (the message names option, value and what is allowed)."""


class FleetParameterError(ValueError):
    """A parameter one of the monitors cannot start with (the message names its namespace)."""


def _check_namespace(ns: str) -> str:
    body = ns.strip("/")
    if not body or ns.endswith("/") or "//" in ns or not all(_TOKEN.fullmatch(t) for t in body.split("/")):
        raise FleetArgError(f"--namespaces: {ns!r} is invalid: allowed /-separated names of letters, digits and _, "
                            "none starting with a digit (e.g. r1 or /plant/r1)")
    return "/" + body


def fleet_namespaces(rotors: str | None = None, namespaces: str | None = None) -> list[str]:
    """The namespaces of ``--rotors N`` (``/r1`` .. ``/rN``) or of a comma-separated ``--namespaces`` list."""
    if (rotors is None) == (namespaces is None):
        raise FleetArgError("give exactly one of --rotors N and --namespaces NS[,NS...]")
    if rotors is not None:
        try:
            n = int(rotors)
        except ValueError:
            n = 0
        if not 1 <= n <= MAX_ROTORS or str(n) != rotors.strip():
            raise FleetArgError(f"--rotors = {rotors!r} is invalid: allowed an integer in [1, {MAX_ROTORS}]")
        return [f"/r{k}" for k in range(1, n + 1)]
    out = [_check_namespace(s.strip()) for s in namespaces.split(",") if s.strip()]
    if not out or len(out) > MAX_ROTORS:
        raise FleetArgError(f"--namespaces = {namespaces!r} is invalid: allowed 1 to {MAX_ROTORS} namespaces")
    dup = sorted({ns for ns in out if out.count(ns) > 1})
    if dup:
        raise FleetArgError(f"--namespaces = {namespaces!r} is invalid: {', '.join(dup)} given twice "
                            "(one monitor per rotor)")
    return out


def parse_fleet_args(own: list[str]) -> tuple[list[str], str]:
    """(namespaces, executor, poll_s) of the options before ``--ros-args``."""
    opts = {"--rotors": None, "--namespaces": None, "--executor": "poll", "--poll-ms": "20"}
    it = iter(own)
    for a in it:
        key, eq, val = a.partition("=")
        if key not in opts:
            raise FleetArgError(f"unknown option {a!r}: allowed --rotors N, --namespaces NS[,NS...], "
                                f"--executor {'|'.join(EXECUTORS)}, --poll-ms MS")
        if not eq:
            val = next(it, None)
            if val is None:
                raise FleetArgError(f"{key} needs a value")
        opts[key] = val
    if opts["--executor"] not in EXECUTORS:
        raise FleetArgError(f"--executor = {opts['--executor']!r} is invalid: allowed one of {', '.join(EXECUTORS)}")
    try:
        poll_ms = float(opts["--poll-ms"])
    except ValueError:
        poll_ms = math.nan
    if not POLL_MS[0] <= poll_ms <= POLL_MS[1]:
        raise FleetArgError(f"--poll-ms = {opts['--poll-ms']!r} is invalid: allowed milliseconds in "
                            f"[{POLL_MS[0]:g}, {POLL_MS[1]:g}]")
    return fleet_namespaces(opts["--rotors"], opts["--namespaces"]), opts["--executor"], poll_ms * 1e-3


def _takes_two(callback) -> bool:
    """True if ``callback`` wants (message, message info), as rclpy decides it for a subscription."""
    try:
        inspect.signature(callback).bind(object())
        return False
    except TypeError:
        return True


class PollingExecutor:
    """The nodes' callbacks, run in this thread at fixed moments instead of on every wake-up.

    Every ``poll_s``: each node's subscriptions are emptied, a message of each rotor in turn
    (``take_message``, then the subscription's own callback with the message and its info, as
    rclpy's executors call it; no pause while messages keep coming), and each node's timers that
    are due are called (their rclpy
    timers are cancelled: the same callbacks on the same periods, from here). Every
    ``services_s``: one pass of rclpy's ``SingleThreadedExecutor`` over all the nodes for the rest
    (parameter services, QoS events, a message that came meanwhile). So no wait set of every
    node's entities is built per callback (rclpy's executor does, a cost that grows as rotors x
    callbacks); the price is up to ``poll_s`` of latency.
    """

    def __init__(self, nodes, poll_s: float = 0.02, services_s: float = 0.5):
        self.poll_s, self.services_s = poll_s, services_s
        self.rest = rclpy.executors.SingleThreadedExecutor()
        self.subs, self.timers = [], []
        now = time.monotonic()
        for node in nodes:
            self.rest.add_node(node)
            self.subs += [(sub, _takes_two(sub.callback)) for sub in node.subscriptions]
            for t in node.timers:
                period = t.timer_period_ns * 1e-9
                self.timers.append([now + period, period, t.callback])
                t.cancel()
        self._next_rest = now
        self._busy = False

    def _take(self, sub, two: bool) -> bool:
        try:
            with sub.handle:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
        except InvalidHandle:           # destroyed meanwhile (shutdown)
            return False
        if got is None:
            return False
        sub.callback(*got) if two else sub.callback(got[0])
        return True

    def spin_batch(self) -> bool:
        """One round: the pause (unless the last round found messages), a message of each rotor that
        has one, the timers that are due, the rest when it is due; True if a message was taken.
        Called in a loop that checks for a stop between rounds, also while a backlog is worked off."""
        if not self._busy:
            time.sleep(self.poll_s)
        taken = [self._take(sub, two) for sub, two in self.subs]
        self._busy = any(taken)
        now = time.monotonic()
        for t in self.timers:
            if now >= t[0]:
                t[0] = max(t[0] + t[1], now)
                t[2]()
        if now >= self._next_rest:
            self._next_rest = now + self.services_s
            # a budget: while chunks queue up, every subscription is ready again at each wait, and
            # rclpy's executor would work the backlog off itself, a wait set per callback round
            for _ in range(len(self.subs) + 16):
                try:
                    handler, _, _ = self.rest.wait_for_ready_callbacks(timeout_sec=0.0)
                except (rclpy.executors.TimeoutException, rclpy.executors.ShutdownException):
                    break
                handler()
                if handler.exception() is not None:
                    raise handler.exception()
        return self._busy

    def remove_node(self, node) -> None:
        self.rest.remove_node(node)

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        return self.rest.shutdown(timeout_sec=timeout_sec)


class Fleet:
    """The monitor nodes of ``namespaces`` in one executor; ``close`` / ``destroy_node`` do it for each."""

    def __init__(self, namespaces: list[str], executor: str = "poll", poll_s: float = 0.02):
        self.nodes: list[HhtMonitorNode] = []
        try:
            for ns in namespaces:
                self.nodes.append(HhtMonitorNode(namespace=ns))
        except Exception as exc:
            self.destroy_node()
            if isinstance(exc, (ValueError, ParameterException)):
                raise FleetParameterError(f"{namespaces[len(self.nodes)]}: {exc}") from None
            raise
        if executor == "poll":
            self.executor = PollingExecutor(self.nodes, poll_s)
        else:
            self.executor = rclpy.executors.SingleThreadedExecutor()
            for node in self.nodes:
                self.executor.add_node(node)
        self.nodes[0].get_logger().info(f"fleet: {len(self.nodes)} monitors in one process ({executor} executor"
                                        + (f", every {poll_s * 1e3:g} ms" if executor == "poll" else "") + "): "
                                        + ", ".join(n.get_namespace() for n in self.nodes))

    def spin(self, stop) -> int:
        batch = getattr(self.executor, "spin_batch", None)
        while rclpy.ok() and not stop.stopped:
            if batch is not None:
                batch()
            else:
                self.executor.spin_once(timeout_sec=0.1)
        return 0

    def close(self) -> None:
        for node in self.nodes:
            node.close()

    def destroy_node(self) -> None:
        ex = getattr(self, "executor", None)
        for node in self.nodes:
            if ex is not None:
                ex.remove_node(node)
            node.destroy_node()
        self.nodes = []
        if ex is not None:
            ex.shutdown(timeout_sec=1.0)


def _usage() -> str:
    return __doc__.split("\n\n")[1] + "\n\n" + __doc__.split("\n\n")[0]


def main(args=None) -> int:
    """``hht_monitor_node --rotors N | --namespaces LIST [--executor E] [--ros-args ...]``; the exit code."""
    argv = list(sys.argv if args is None else args)
    own, ros = split_ros_args(argv)
    if any(a in ("-h", "--help") for a in own):
        print(_usage())
        return 0
    try:
        namespaces, executor, poll_s = parse_fleet_args(own)
    except FleetArgError as exc:
        print(f"hht_monitor_node: error: {exc}", file=sys.stderr)
        return 2
    fleet_argv = [argv[0]] + ros
    return run_node(rclpy, lambda: Fleet(namespaces, executor, poll_s), prog="hht_monitor_node", argv=fleet_argv,
                    errors={FleetParameterError: (2, "invalid parameter")}, body=lambda fleet, stop: fleet.spin(stop))


if __name__ == "__main__":
    sys.exit(main())
