"""``python -m hht_monitor_node``, the ``hht_monitor_node`` entry point and ``lib/rotor_hht/hht_monitor_node``.

With ``--rotors N`` or ``--namespaces LIST``: one monitor per namespace in this process
(:mod:`hht_monitor_node.fleet`).

The SIGINT / SIGTERM handlers (msgs_util.signals) are installed before the heavy imports (rclpy,
numpy, numba ...), so a Ctrl-C while they load is a clean stop (exit 0, no traceback).
"""
import sys

from msgs_util.signals import StopSignals


def main(args=None) -> int:
    StopSignals.install("hht_monitor_node")
    argv = list(sys.argv if args is None else args)
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if any(a.partition("=")[0] in ("--rotors", "--namespaces") for a in own):   # many rotors, one process
        from hht_monitor_node.fleet import main as fleet_main

        return fleet_main(argv)
    from hht_monitor_node.node import main as node_main

    return node_main(args)


if __name__ == "__main__":
    sys.exit(main())
