"""``rotor-hht run | record | play | delay``: the argument parsing; the work is in :mod:`rotor_hht.ros_run`
(run) and :mod:`rotor_hht.ros_tools` (record, play, delay)."""
from __future__ import annotations

from msgs_util.topics import DEFAULT_RECORD_TOPICS
from rotor_hht.ros_run import cmd_run
from rotor_hht.ros_tools import cmd_delay, cmd_play, cmd_record

__all__ = ["register"]


def register(subparsers) -> None:
    from rotor_sim_node.model.config import CASES

    p = subparsers.add_parser("run", help="start rotor_sim_node and hht_monitor_node (private network namespace)",
                              description="Start the simulator and the monitor as separate processes in one "
                                          "process group inside a private network namespace; print the "
                                          "monitor's decisions; stop both on Ctrl-C / SIGTERM.")
    p.add_argument("--case", choices=CASES, default="healthy", help="paper case (default: healthy)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated seconds, then stop (default: until Ctrl-C)")
    p.add_argument("--record", metavar="FILE.mcap", help="also record the topics (in the namespace) to an MCAP file")
    p.add_argument("--real-time-factor", type=float, default=1.0, metavar="F",
                   help="simulated seconds per wall second; 0 = as fast as the subscribers take (default 1)")
    p.add_argument("--model", choices=("reduced", "full"), default="reduced", help="simulator model")
    p.add_argument("--params-file", metavar="YAML", help="extra rotor_sim_node ROS parameters file")
    p.add_argument("--namespace", default="/", metavar="NS",
                   help="ROS namespace of both nodes (their topics are relative: NS/rotor/vibration ...; "
                        "default /)")
    p.add_argument("--rotor-id", default="", metavar="ID",
                   help="rotor_id of both nodes: the hardware_id of their diagnostics (default: the namespace "
                        "without slashes, or 'rotor')")
    p.add_argument("--use-sim-time", action="store_true",
                   help="the simulator publishes /clock and the monitor uses it (use_sim_time)")
    p.add_argument("--no-monitor", action="store_true", help="start the simulator only "
                   "(the monitor command is ROTOR_HHT_MONITOR_CMD if set, else python -m hht_monitor_node)")
    p.set_defaults(func=cmd_run)

    p = subparsers.add_parser("record", help="record ROS 2 topics (raw CDR) to MCAP",
                              description="Subscribe to the topics as their publishers appear and write the raw "
                                          "messages to MCAP; SIGINT / SIGTERM close the file with its summary.")
    p.add_argument("--out", required=True, metavar="FILE.mcap")
    p.add_argument("--namespace", default="/", metavar="NS",
                   help="resolve relative topic names in this namespace (default /)")
    p.add_argument("topics", nargs="*", help="topics (default: " + " ".join(DEFAULT_RECORD_TOPICS) + ")")
    p.set_defaults(func=cmd_record)

    p = subparsers.add_parser("play", help="republish an MCAP recording with its original timing")
    p.add_argument("file", metavar="FILE.mcap")
    p.add_argument("--rate", type=float, default=1.0, metavar="F", help="playback speed factor (default 1)")
    p.add_argument("--loop", action="store_true", help="play again and again")
    p.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                   help="wait (up to 60 s) for N matched subscriptions before playing")
    p.set_defaults(func=cmd_play)

    p = subparsers.add_parser("delay", help="delay of a chunk topic: receive time less the chunk's stamp "
                              "(as ros2 topic delay)",
                              description="Subscribe to a chunk topic and print, every second, the delay between "
                                          "this node's clock at receipt and each chunk's stamp (the publisher's "
                                          "clock at its first sample) over the last WINDOW chunks.")
    p.add_argument("--topic", default="rotor/vibration", help="chunk topic (default rotor/vibration)")
    p.add_argument("--namespace", default="/", metavar="NS", help="resolve a relative topic here (default /)")
    p.add_argument("--window", type=int, default=100, metavar="N", help="chunks per average (default 100)")
    p.add_argument("--count", type=int, default=0, metavar="N", help="stop after N stamped chunks (default: Ctrl-C)")
    p.add_argument("--use-sim-time", action="store_true", help="measure against /clock (use_sim_time)")
    p.add_argument("--json", action="store_true", help="print one JSON summary at the end instead")
    p.set_defaults(func=cmd_delay)
