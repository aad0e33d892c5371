"""launch/fleet.launch.py: one ``hht_monitor_node --rotors N`` process started the way Jazzy's launch
and launch_ros start it, and its substitutions performed in a real ``LaunchContext`` (as ``ros2 launch``
does) give the command line the fleet parses: ``--rotors N --poll-ms MS``, then ``--ros-args`` with
``--params-file FILE`` when a params file is given (on the command line, so that a missing file is
rcl's error, not dropped by launch_ros with a warning) and no parameters at all when it is ''.

launch and launch_ros are not on PyPI: the second part runs wherever they are importable (a
sourced ROS 2, or a venv with them) and is skipped otherwise; the first part always runs.
"""
from __future__ import annotations

import ast
import importlib.util
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "launch" / "fleet.launch.py"
FLEET = ROOT / "hht_monitor_node" / "fleet.py"


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == name]


def _kw(call, name):
    return next((k.value for k in call.keywords if k.arg == name), None)


def _declared(tree) -> dict:
    """{argument name: default} of the DeclareLaunchArgument calls."""
    out = {}
    for call in _calls(tree, "DeclareLaunchArgument"):
        out[ast.literal_eval(call.args[0])] = ast.literal_eval(_kw(call, "default_value"))
    return out


def _fleet_option_defaults() -> dict:
    """The option defaults of ``parse_fleet_args`` (the ``opts = {...}`` dict), read from fleet.py as text."""
    tree = ast.parse(FLEET.read_text())
    (fn,) = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "parse_fleet_args"]
    (assign,) = [n for n in fn.body if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "opts"]
    return ast.literal_eval(assign.value)


def test_fleet_arguments_and_their_defaults():
    """The three documented arguments and nothing else; ``poll_ms`` left out is what the node does
    without ``--poll-ms`` (its own default, read from fleet.py), so the launch adds no second default."""
    declared = _declared(ast.parse(LAUNCH.read_text()))
    assert declared == {"rotors": "3", "params_file": "", "poll_ms": "20"}
    assert declared["poll_ms"] == _fleet_option_defaults()["--poll-ms"]


def test_fleet_nodes_get_no_name_namespace_or_remapping():
    """launch_ros turns ``name=`` / ``namespace=`` / ``remappings=`` into ``--ros-args -r __node:=`` /
    ``-r __ns:=`` / ``-r from:=to``: process-wide rules in rcl, so every monitor of the process would get
    the one name or namespace and the N nodes would collide. The fleet names its nodes (/rK/hht_monitor_node)
    itself; the launch must give only the executable, its arguments and the params file."""
    tree = ast.parse(LAUNCH.read_text())
    nodes = _calls(tree, "Node")
    assert len(nodes) == 2, "one Node with the params file, one without"
    for call in nodes:
        assert ast.literal_eval(_kw(call, "package")) == "rotor_hht"
        assert ast.literal_eval(_kw(call, "executable")) == "hht_monitor_node"
        given = {k.arg for k in call.keywords}
        assert not given & {"name", "namespace", "remappings", "ros_arguments"}, f"line {call.lineno}: {given}"


def test_fleet_starts_exactly_one_node_whatever_the_params_file():
    """The two Nodes are gated by IfCondition(g) and UnlessCondition(g) of one expression, so exactly one
    starts; neither has ``parameters`` (launch_ros would drop a missing file with a warning); the
    IfCondition one's arguments are the other's followed by ``--ros-args --params-file params_file``, so
    the two differ only in the params file."""
    tree = ast.parse(LAUNCH.read_text())
    gates = {}
    for call in _calls(tree, "Node"):
        cond = _kw(call, "condition")
        assert isinstance(cond, ast.Call) and cond.func.id in ("IfCondition", "UnlessCondition"), ast.dump(call)
        (expr,) = cond.args
        gates[cond.func.id] = (ast.dump(expr), call)
    assert set(gates) == {"IfCondition", "UnlessCondition"}
    (g_if, with_file), (g_unless, without) = gates["IfCondition"], gates["UnlessCondition"]
    assert g_if == g_unless, "both conditions test the same expression"
    assert _kw(without, "parameters") is None and _kw(with_file, "parameters") is None
    plain = _kw(without, "arguments")
    assert isinstance(plain, ast.Name)
    extended = _kw(with_file, "arguments")
    assert isinstance(extended, ast.List) and len(extended.elts) == 4
    star, *rest = extended.elts
    assert isinstance(star, ast.Starred) and ast.dump(star.value) == ast.dump(plain)
    assert [ast.literal_eval(e) for e in rest[:2]] == ["--ros-args", "--params-file"]
    assert getattr(rest[2], "id", None) == "params_file"


def _have_launch() -> bool:
    return all(importlib.util.find_spec(m) is not None for m in ("launch", "launch_ros"))


needs_launch = pytest.mark.skipif(not _have_launch(), reason="launch / launch_ros not importable (not on PyPI)")


def _installed_executable() -> Path | None:
    """The installed lib/rotor_hht/hht_monitor_node of this interpreter's prefix (pip install . puts it there)."""
    p = Path(sys.prefix) / "lib" / "rotor_hht" / "hht_monitor_node"
    return p if p.is_file() else None


needs_install = pytest.mark.skipif(_installed_executable() is None,
                                   reason="rotor_hht is not installed in this interpreter's prefix")


def _context(args: dict, monkeypatch):
    """(context, nodes that start): the description loaded, ``name:=value`` set, defaults applied and
    each Node's condition evaluated, as ``ros2 launch`` does before it executes an action."""
    from launch.actions import DeclareLaunchArgument
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from launch_ros.actions import Node

    from launch import LaunchContext

    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([sys.prefix, *prefixes]))
    ctx = LaunchContext()
    desc = PythonLaunchDescriptionSource(str(LAUNCH)).get_launch_description(ctx)
    ctx.launch_configurations.update(args)
    started = []
    for entity in desc.entities:
        if isinstance(entity, DeclareLaunchArgument):
            entity.visit(ctx)
        elif isinstance(entity, Node) and (entity.condition is None or entity.condition.evaluate(ctx)):
            started.append(entity)
    return ctx, started


def _command(ctx, node) -> list[str]:
    """The node's command line as Node.execute builds it: substitutions (parameters included), then the
    process description's final cmd (what launch hands to the OS)."""
    node._perform_substitutions(ctx)
    ctx.extend_locals({"ros_specific_arguments": {}})   # what Node.execute adds: no name, no namespace
    node.prepare(ctx)
    return list(node.process_details["cmd"])


def _params_file(tmp_path) -> Path:
    p = tmp_path / "fleet.yaml"
    p.write_text("/**:\n  ros__parameters:\n    torsional_hz: 31.5\n"
                 "/r2/hht_monitor_node:\n  ros__parameters:\n    rotor_id: pump-2\n")
    return p


@needs_launch
@needs_install
def test_fleet_defaults_in_a_context(monkeypatch):
    """No arguments: the declared defaults, one node, ``--rotors 3 --poll-ms 20`` and nothing after
    ``--ros-args`` (no params file: the node's own defaults)."""
    ctx, started = _context({}, monkeypatch)
    assert {k: ctx.launch_configurations[k] for k in ("rotors", "params_file", "poll_ms")} == \
        {"rotors": "3", "params_file": "", "poll_ms": "20"}
    (node,) = started
    cmd = _command(ctx, node)
    assert cmd == [str(_installed_executable()), "--rotors", "3", "--poll-ms", "20", "--ros-args"]
    assert node.expanded_node_namespace == node.UNSPECIFIED_NODE_NAMESPACE, "no -r __ns:= for the process"


@needs_launch
@needs_install
@pytest.mark.parametrize("rotors, poll_ms", [("3", None), ("20", "50")])
def test_fleet_params_file_in_a_context(rotors, poll_ms, tmp_path, monkeypatch):
    """``params_file:=FILE``: one node, the arguments as given and ``--params-file FILE`` verbatim (its
    ``/**`` and ``/r2/hht_monitor_node`` sections are the node's to apply, not launch's)."""
    path = _params_file(tmp_path)
    args = {"rotors": rotors, "params_file": str(path)} | ({"poll_ms": poll_ms} if poll_ms else {})
    ctx, started = _context(args, monkeypatch)
    (node,) = started
    cmd = _command(ctx, node)
    assert cmd == [str(_installed_executable()), "--rotors", rotors, "--poll-ms", poll_ms or "20",
                   "--ros-args", "--params-file", str(path), "--ros-args"]


@needs_launch
@needs_install
def test_fleet_empty_params_file_in_a_context(monkeypatch):
    """``params_file:=''`` given explicitly is the same as leaving it out: no ``--params-file`` at all."""
    ctx, started = _context({"rotors": "5", "params_file": ""}, monkeypatch)
    (node,) = started
    cmd = _command(ctx, node)
    assert cmd == [str(_installed_executable()), "--rotors", "5", "--poll-ms", "20", "--ros-args"]
    assert "--params-file" not in cmd


@needs_launch
@needs_install
def test_fleet_missing_params_file_reaches_the_node(tmp_path, monkeypatch):
    """A params file that does not exist stays on the command line (rcl then refuses it: exit 2 with its
    error), where ``parameters=[FILE]`` would have launch_ros drop it with a warning and start the
    monitors on their defaults."""
    missing = tmp_path / "no_such.yaml"
    ctx, started = _context({"params_file": str(missing)}, monkeypatch)
    (node,) = started
    cmd = _command(ctx, node)
    assert cmd[cmd.index("--params-file") + 1] == str(missing)
