"""rotor_hht as a ROS 2 package, checked without starting ROS: names, launch file, package.xml,
parameter ranges, the launcher's argument checks (they run before any ROS process starts)."""
from __future__ import annotations

import ast
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from msgs_util import topics as T
from msgs_util.chunk import vibration_chunk
from msgs_util.mcap_read import load_stream, read_chunks
from msgs_util.mcap_write import McapError, McapRecorder

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = ROOT / "launch" / "rotor_hht.launch.py"
CLI = [sys.executable, "-m", "rotor_hht.cli"]


# --------------------------------------------------------------------------- names

def test_relative_names_resolve_like_rcl():
    assert T.VIBRATION_TOPIC == "rotor/vibration" and T.FAULT_TOPIC == "hht_monitor/fault"
    assert T.DIAGNOSTICS_TOPIC == "/diagnostics" and T.CLOCK_TOPIC == "/clock"
    assert T.resolve(T.VIBRATION_TOPIC) == "/rotor/vibration"
    assert T.resolve(T.VIBRATION_TOPIC, "r1") == T.resolve(T.VIBRATION_TOPIC, "/r1/") == "/r1/rotor/vibration"
    assert T.resolve(T.DIAGNOSTICS_TOPIC, "/r1") == "/diagnostics"
    assert T.topic_matches("rotor/vibration", "/plant/r2/rotor/vibration")
    assert not T.topic_matches("rotor/vibration", "/r1/xrotor/vibration")
    assert not T.topic_matches("/rotor/vibration", "/r1/rotor/vibration")
    assert T.status_name("hht_monitor_node", T.FAULT_TASK, "r1") == "hht_monitor_node: r1 fault"
    assert T.is_status("hht_monitor_node: r1 fault", T.FAULT_TASK)
    assert T.is_status("hht_monitor: rotor fault", T.FAULT_TASK)            # earlier recordings
    assert not T.is_status("hht_monitor_node: r1 input stream", T.FAULT_TASK)
    assert T.default_rotor_id("/") == "rotor" and T.default_rotor_id("/plant/r1") == "plant_r1"
    assert T.FAULT_QOS.depth == 1 and T.FAULT_QOS.durability == "transient_local"


def _record(path, topics, n=6):
    fs = 5270.4
    with McapRecorder(path) as rec:
        for k in range(n):
            for i, topic in enumerate(topics):
                col = [float(i)] * 90
                c = vibration_chunk(fs, k * 90, k * 90 / fs, shaft_angle=col, lateral_y=col, lateral_z=col,
                                    torsional=col)
                rec.add_chunk(topic, c, 1_700_000_000_000_000_000 + k * 10**7 + i)


def test_readers_find_a_namespaced_stream(tmp_path):
    one = tmp_path / "one.mcap"
    _record(one, ["/r1/rotor/vibration"])
    assert len(read_chunks(one)) == 6                      # default: rotor/vibration in any namespace
    assert load_stream(one)["report"]["samples"] == 540
    two = tmp_path / "two.mcap"
    _record(two, ["/r1/rotor/vibration", "/r2/rotor/vibration"])
    with pytest.raises(McapError, match="matches several recorded topics"):
        read_chunks(two)
    r2 = read_chunks(two, "/r2/rotor/vibration")
    assert len(r2) == 6 and float(r2[0].data[0, -1]) == 1.0
    rel = tmp_path / "rel.mcap"
    _record(rel, ["rotor/vibration"])                      # a relative name is recorded resolved in /
    from msgs_util.mcap_read import ScanInfo, read_raw
    info = ScanInfo(str(rel))
    assert {m.topic for m in read_raw(rel, info=info)} == {"/rotor/vibration"}


# --------------------------------------------------------------------------- parameter ranges

def _specs():
    from hht_monitor_node.params import param_specs
    from rotor_sim_node.params import all_specs
    return [("sim", s) for s in all_specs()] + [("monitor", s) for s in param_specs()]


def _accepts(kind, spec, value) -> bool:
    from hht_monitor_node.params import detector_config_from
    from hht_monitor_node.zones import limits_from_params
    from rotor_sim_node.model.config import ConfigError, RotorConfig
    from rotor_sim_node.params import node_specs
    if kind == "sim" and spec.name not in {s.name for s in node_specs()}:
        # the flexible bearings' fields and a misalignment act only on flexible bearings (else one error)
        base = RotorConfig().replace(**{"bearings.model": "flexible"}) \
            if spec.name.startswith(("bearings.k_", "bearings.c_", "misalignment.")) else RotorConfig()
        try:
            base.replace(**{spec.name: value})
            return True
        except ConfigError:
            return False
    if kind == "monitor" and spec.name.startswith("detector."):
        try:
            detector_config_from({spec.name: value})
            return True
        except ValueError:
            return False
    if kind == "monitor" and spec.name.startswith("zones."):
        try:
            limits_from_params({spec.name: value})
            return True
        except ValueError:
            return False
    lo, hi = spec.closed_range                 # the node's own: the descriptor range is the check
    return lo <= value <= hi


# checks between parameters, not expressible as a range: (gamma + 1/2)^2 / 4 <= beta, the disc
# on an interior node and the crack in an element of the shaft, leave <= decide <= enter,
# burst_min_order < burst_max_order, k_ab < k_bc < k_cd, n_min_rpm < n_max_rpm (at the defaults of the
# others, one bound is refused)
_CROSS = {"integration.beta", "integration.gamma", "shaft.n_elements", "disc.node", "crack.element",
          "detector.decide", "detector.enter", "detector.leave",
          "detector.features.burst_max_order", "detector.features.burst_min_order",
          "zones.k_ab", "zones.k_bc", "zones.k_cd", "zones.n_min_rpm", "zones.n_max_rpm"}


def test_descriptor_ranges_are_exactly_the_accepted_values():
    """Both closed bounds published in the descriptor are accepted, the next double (integer) outside
    is refused: `ros2 param describe` advertises what the node takes."""
    checked = 0
    for kind, s in _specs():
        rng = s.closed_range
        if rng is None or isinstance(s.default, bool):
            continue
        lo, hi = rng
        isint = isinstance(s.default, int)
        below = lo - 1 if isint else math.nextafter(lo, -math.inf)
        above = hi + 1 if isint else math.nextafter(hi, math.inf)
        if s.name not in _CROSS:
            for v in (lo, hi):
                if math.isfinite(v):
                    assert _accepts(kind, s, v), (s.name, v)
        for v in (below, above):
            if math.isfinite(v) and abs(v) < 2**62:
                assert not _accepts(kind, s, v), (s.name, v)
        checked += 1
    assert checked > 60


def test_open_bounds_are_published_inside():
    from rotor_sim_node.params import all_specs
    specs = {s.name: s for s in all_specs()}
    assert specs["shaft.length_m"].closed_range == (5e-324, 1.7976931348623157e308)
    assert specs["shaft.poisson_ratio"].closed_range == (5e-324, math.nextafter(0.5, 0))
    assert specs["unbalance.eccentricity_m"].closed_range[0] == 0.0


# --------------------------------------------------------------------------- launch file

def _launch_tree():
    return ast.parse(LAUNCH.read_text())


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == name]


def _kw(call, key):
    for k in call.keywords:
        if k.arg == key:
            return ast.literal_eval(k.value) if not isinstance(k.value, (ast.Name, ast.Call)) else k.value
    return None


def test_launch_declares_the_arguments_of_rotor_hht_run():
    args = {ast.literal_eval(c.args[0]): c for c in _calls(_launch_tree(), "DeclareLaunchArgument")}
    assert {"case", "namespace", "rotor_id", "record", "real_time_factor", "use_sim_time"} <= set(args)
    from rotor_sim_node.model.config import CASES
    assert _kw(args["case"], "default_value") == "healthy" and _kw(args["use_sim_time"], "default_value") == "false"
    cases = ast.literal_eval([a for a in ast.walk(_launch_tree()) if isinstance(a, ast.Assign)
                              and getattr(a.targets[0], "id", "") == "CASES"][0].value)
    assert tuple(cases) == tuple(CASES)
    for c in CASES:                                # the params file the launch file names exists
        assert (ROOT / "config" / f"paper_{c}.yaml").is_file()
    import argparse

    from rotor_hht.cli_ros import register
    p = argparse.ArgumentParser()
    register(p.add_subparsers(dest="cmd"))
    run = p.parse_args(["run"])
    for name in ("case", "namespace", "rotor_id", "record", "real_time_factor", "use_sim_time"):
        assert hasattr(run, name), name


def test_launch_nodes_name_installed_executables():
    nodes = _calls(_launch_tree(), "Node")
    assert len(nodes) == 2
    exes = {_kw(n, "executable") for n in nodes}
    assert exes == {"rotor_sim_node", "hht_monitor_node"} and {_kw(n, "package") for n in nodes} == {"rotor_hht"}
    setup = (ROOT / "setup.py").read_text()
    for exe in exes:
        assert (ROOT / "scripts" / exe).is_file() and f"scripts/{exe}" in setup
    assert '"launch/*.launch.py"' in setup and '"config/*.yaml"' in setup


# --------------------------------------------------------------------------- package.xml, aggregator

def test_package_xml_lists_every_dependency():
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.get("format") == "3"
    deps = {e.text for e in root if e.tag in ("depend", "exec_depend")}
    used = set()
    for py in list(ROOT.glob("*_node/**/*.py")) + list(ROOT.glob("rotor_hht/**/*.py")) + list(ROOT.glob("msgs_util/*.py")):
        for node in ast.walk(ast.parse(py.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                used.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                used.update(a.name.split(".")[0] for a in node.names)
    ros = {m for m in used if m.endswith("_msgs") or m in ("rclpy", "ament_index_python")}
    assert ros <= deps, ros - deps
    for key in ("python3-numpy", "python3-scipy", "python3-yaml", "python3-matplotlib", "python3-tqdm"):
        assert key in deps, key
    text = (ROOT / "package.xml").read_text()
    for pypi in ("numba", "EMD-signal", "mcap-ros2-support"):
        assert pypi in text, pypi


def test_aggregator_groups_each_rotor():
    cfg = yaml.safe_load((ROOT / "config" / "diagnostic_aggregator.yaml").read_text())["analyzers"]["ros__parameters"]
    names = {ns: [T.status_name("hht_monitor_node", T.FAULT_TASK, ns), T.status_name("hht_monitor_node",
                  T.STREAM_TASK, ns), T.status_name("rotor_sim_node", T.REALTIME_TASK, ns)] for ns in ("r1", "r2")}
    for ns in ("r1", "r2"):
        a = cfg[ns]
        assert a["type"] == "diagnostic_aggregator/GenericAnalyzer"
        mine = [n for lst in names.values() for n in lst if any(c in n for c in a["contains"])]
        assert mine == names[ns] and set(a["expected"]) == set(names[ns])


# --------------------------------------------------------------------------- the launcher's argument checks

def _cli(*args):
    r = subprocess.run(CLI + list(map(str, args)), capture_output=True, text=True, cwd=ROOT, timeout=120)
    return r.returncode, r.stderr


def test_params_file_checks(tmp_path):
    from rotor_hht.launch_checks import check_params_file
    assert "missing.yaml: no such file" in check_params_file(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"shaft": {"length_m": -1.0}}}}))
    assert "shaft.length_m = -1.0 is invalid" in check_params_file(bad)
    rtf = tmp_path / "rtf.yaml"
    rtf.write_text(yaml.safe_dump({"rotor_sim_node": {"ros__parameters": {"real_time_factor": 5000.0}}}))
    assert "real_time_factor = 5000.0 is invalid: allowed [0, 1000]" in check_params_file(rtf)
    junk = tmp_path / "junk.yaml"
    junk.write_text("a: [1, 2\n")
    assert "not valid YAML" in check_params_file(junk)
    assert check_params_file(ROOT / "config" / "paper_crack_rub.yaml", "crack_rub") is None


def test_out_path_checks(tmp_path):
    from rotor_hht.launch_checks import check_out_path
    assert "is a directory" in check_out_path(tmp_path)
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert "is a file, not a directory" in check_out_path(afile / "x.mcap")
    assert "no directory" in check_out_path(tmp_path / "no" / "such" / "x.mcap")
    assert "cannot create the recording" in check_out_path("/proc/rotor_hht_test.mcap")   # read-only even for root
    assert "--record" in check_out_path(tmp_path, "--record")
    ok = tmp_path / "new.mcap"
    assert check_out_path(ok) is None and not ok.exists()                                 # leaves nothing behind


def test_playable_and_namespace_checks(tmp_path):
    from rotor_hht.launch_checks import check_namespace, check_playable
    txt = tmp_path / "notes.mcap"
    txt.write_text("hello")
    assert "not an MCAP file" in check_playable(txt)
    foreign = tmp_path / "foreign.mcap"
    with McapRecorder(foreign) as rec:
        rec.add("/chatter", "std_msgs/msg/String", {"data": "hi"}, 10**18)
    msg = check_playable(foreign)
    assert "no rotor_hht topics" in msg and "/chatter" in msg
    assert check_playable(ROOT / "bags" / "paper_rub.mcap") is None
    assert check_namespace("r1") is None and check_namespace("/plant/r1") is None
    for bad in ("1bad", "a//b", "r1/", "a-b"):
        msg = check_namespace(bad)
        assert isinstance(msg, str), bad
        assert f"--namespace {bad!r} is invalid" in msg, msg                     # names the option and the value
        assert "allowed /-separated names of letters, digits and _" in msg and "starting with a digit" in msg, msg


def test_cli_bad_input_is_one_error_exit_2(tmp_path):
    """Each command prints the check's sentence and exits 2 before any ROS process starts."""
    txt = tmp_path / "notes.mcap"
    txt.write_text("hello")
    for args, text in ((["run", "--params-file", tmp_path / "missing.yaml"], "missing.yaml: no such file"),
                       (["record", "--out", tmp_path], "is a directory"),
                       (["play", txt], "not an MCAP file")):
        rc, err = _cli(*args)
        assert rc == 2 and text in err and "Traceback" not in err and err.count("\n") == 1, (args, err)


# --------------------------------------------------------------------------- Foxglove

def test_foxglove_layout_is_complete():
    import json
    doc = json.loads((ROOT / "foxglove" / "rotor_hht.layout.json").read_text())
    leaves = []

    def walk(n):
        if isinstance(n, str):
            leaves.append(n)
        else:
            walk(n["first"])
            walk(n["second"])
    walk(doc["layout"])
    assert sorted(leaves) == sorted(doc["configById"])
    kinds = {k.split("!")[0] for k in leaves}
    assert {"Plot", "Image", "DiagnosticSummary", "RawMessages", "StateTransitions"} <= kinds
    text = json.dumps(doc)
    for topic in ("/rotor/vibration", "/hht_monitor/hhs_figure", "/hht_monitor/fault", "/diagnostics"):
        assert topic in text, topic
    assert T.resolve(T.HHS_FIGURE_TOPIC) == "/hht_monitor/hhs_figure"
    orbit = doc["configById"]["Plot!orbit"]
    assert not {"minXValue", "maxXValue", "minYValue", "maxYValue"} & set(orbit)     # autoscaled, no fixed range
    src = next(iter(doc["userNodes"].values()))["sourceCode"]
    # the script finds its columns by the names the wire format's channel label carries
    for name in ("time", "lateral_y", "lateral_z", "torsional"):
        assert f'col("{name}")' in src
    from msgs_util.chunk import VIBRATION_CHANNELS
    assert {"lateral_y", "lateral_z", "torsional"} <= set(VIBRATION_CHANNELS)


def test_hhs_figure_is_readable():
    """The figure is the raw HHS with axes: its plot area holds the colour-mapped spectrum (the
    colour of the window's maximum appears), the colour bar spans the map from -60 dB to 0 dB."""
    from types import SimpleNamespace

    from hht_monitor_node.hhs_figure import hhs_figure_rgb
    from hht_monitor_node.hhs_image import _lut
    e = np.zeros((180, 100))
    e[:, 5] = 1.0                                         # a 1X line: 14.64 Hz in bin 5 of 2.928 Hz
    r = SimpleNamespace(hhs=e, hhs_freq_edges_hz=np.linspace(0, 292.8, 101), hhs_time_s=(np.arange(180) + 0.5) * 8 / 5270.4,
                        f_rot=14.64, features={"torsional_hz": 95.35}, index=3, decision="healthy",
                        scores={"crack": 0.1, "rub": 0.2})
    rgb = hhs_figure_rgb(r)
    assert rgb.shape == (400, 640, 3) and rgb.dtype == np.uint8
    lut = _lut("viridis")
    top, bottom = lut[-1], lut[0]
    def has(colour):
        return bool(np.any(np.all(np.abs(rgb.astype(int) - colour.astype(int)) <= 2, axis=-1)))
    assert has(top) and has(bottom)
    assert (rgb == 255).all(axis=-1).mean() > 0.2           # white margins with axes and labels
