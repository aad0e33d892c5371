"""Many rotors' monitors in one process (``ros2 launch rotor_hht fleet.launch.py rotors:=20``).

    ros2 launch rotor_hht fleet.launch.py rotors:=20 params_file:=/path/fleet.yaml

Starts ``hht_monitor_node --rotors N`` (docs/fleet.md): one monitor per namespace ``/r1`` ..
``/rN`` in one process and one executor, each exactly the node a single ``hht_monitor_node``
would be in that namespace. Arguments:

* ``rotors``: how many (1 .. 1000); the namespaces are ``/r1`` .. ``/rN``.
* ``params_file``: a params file, ``/**:`` for every rotor and ``/rK/hht_monitor_node:`` for
  rotor K alone (e.g. ``record``, ``rotor_id``, ``publish_image``); '' = the node's defaults. A
  file that does not exist or does not parse stops the process (rcl's error, exit 2), never
  ignored.
* ``poll_ms``: the polling executor's period [ms] (``--poll-ms``, default 20).

The simulators (or recorded streams) are started elsewhere, one per namespace.
"""
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node

from launch import LaunchDescription


def generate_launch_description():
    rotors = LaunchConfiguration("rotors")
    params_file = LaunchConfiguration("params_file")
    poll_ms = LaunchConfiguration("poll_ms")
    given = PythonExpression(["'", params_file, "' != ''"])
    args = ["--rotors", rotors, "--poll-ms", poll_ms]
    return LaunchDescription([
        DeclareLaunchArgument("rotors", default_value="3", description="number of rotors: namespaces /r1 .. /rN"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="params file (/** for all, /rK/hht_monitor_node for rotor K); '' = defaults"),
        DeclareLaunchArgument("poll_ms", default_value="20", description="polling executor period [ms]"),
        # the params file on the node's own command line, not as parameters=[...]: launch_ros drops a
        # parameters file that does not exist with a warning, rcl refuses it (one error line, exit 2)
        Node(package="rotor_hht", executable="hht_monitor_node", output="screen", emulate_tty=True,
             arguments=[*args, "--ros-args", "--params-file", params_file], condition=IfCondition(given)),
        Node(package="rotor_hht", executable="hht_monitor_node", output="screen", emulate_tty=True,
             arguments=args, condition=UnlessCondition(given)),
    ])
