"""The fault topics of many rotors, heard live: arrival time and JSON of every decision (``bench-fleet``).

:class:`FaultListener` subscribes to ``<namespace>/hht_monitor/fault`` of each namespace (RELIABLE,
TRANSIENT_LOCAL as the monitor publishes it, a deep queue so that a busy moment loses nothing) and
keeps, per namespace, ``(arrival wall time ns, JSON text)`` of every message; parsing waits until
the run is over, so the listener costs as little as it can while the monitors run.
"""
from __future__ import annotations

import time

import rclpy
import rclpy.qos
import rclpy.signals
from std_msgs.msg import String

from msgs_util.topics import FAULT_TOPIC, QosSpec, resolve

__all__ = ["FaultListener", "spin_until", "init", "shutdown"]

_QOS = QosSpec("reliable", "transient_local", 200)


class FaultListener:
    """``heard[namespace]``: a list of ``(arrival ns, JSON text)`` in arrival order."""

    def __init__(self, namespaces: list[str], node_name: str = "rotor_hht_fleet_listener"):
        self.node = rclpy.create_node(node_name)
        self.heard: dict[str, list] = {ns: [] for ns in namespaces}
        qos = _QOS.to_rclpy(rclpy.qos)
        self.subs = [self.node.create_subscription(String, resolve(FAULT_TOPIC, ns),
                                                   lambda m, h=self.heard[ns]: h.append((time.time_ns(), m.data)), qos)
                     for ns in namespaces]
        from rclpy.experimental import EventsExecutor

        self.executor = EventsExecutor()
        self.executor.add_node(self.node)

    def matched(self) -> bool:
        """Every fault topic has its publisher (discovery done: no decision can pass unheard)."""
        return all(sub.get_publisher_count() >= 1 for sub in self.subs)

    def count(self) -> int:
        return sum(len(v) for v in self.heard.values())

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=min(left, 0.1))

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown(timeout_sec=1.0)


def spin_until(listener: FaultListener, predicate, timeout_s: float) -> bool:
    """Spin the listener until ``predicate()`` or ``timeout_s``; True if the predicate came true."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return False
        listener.spin_for(0.1)
    return True


def init(argv=None) -> None:
    """rclpy's init for a process that only listens (no signal handlers of rclpy's own)."""
    rclpy.init(args=argv, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)


def shutdown() -> None:
    rclpy.try_shutdown()
