"""The install is registered in the ament index and its executables run, found as ``ros2 run`` finds them.

``ros2 run rotor_hht rotor_sim_node`` looks up ``get_package_prefix('rotor_hht')``
on ``AMENT_PREFIX_PATH`` and starts ``<prefix>/lib/rotor_hht/rotor_sim_node``.
This needs a real (non-editable) install: ``pip install '.[ros,test]'``; an
editable install has no data files, and these tests then skip saying so.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ros_harness import ROOT, ros_env, run_in_netns

pytestmark = pytest.mark.ros

EXECUTABLES = ("rotor_sim_node", "hht_monitor_node")


@pytest.fixture(scope="module")
def prefix(monkeypatch_module):
    ament = pytest.importorskip("ament_index_python")
    monkeypatch_module.setenv("AMENT_PREFIX_PATH", ros_env()["AMENT_PREFIX_PATH"])
    try:
        return Path(ament.get_package_prefix("rotor_hht"))
    except ament.PackageNotFoundError:
        pytest.skip("rotor_hht is not in the ament index of this prefix: install it non-editable "
                    "(pip install '.[ros,test]'), editable installs have no data files")


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def test_package_share(prefix):
    from ament_index_python import get_package_share_directory

    share = Path(get_package_share_directory("rotor_hht"))
    assert share == prefix / "share" / "rotor_hht"
    root = ET.parse(share / "package.xml").getroot()
    assert root.findtext("name") == "rotor_hht"
    assert root.find("export/build_type").text == "ament_python"
    for case in ("healthy", "crack", "rub", "crack_rub"):
        installed = (share / "config" / f"paper_{case}.yaml").read_text()
        assert installed == (ROOT / "config" / f"paper_{case}.yaml").read_text(), "install is stale"


@pytest.mark.parametrize("exe", EXECUTABLES)
def test_executable_is_installed(prefix, exe):
    path = prefix / "lib" / "rotor_hht" / exe
    assert path.is_file(), f"{path} missing"
    assert os.access(path, os.X_OK), f"{path} is not executable (mode {path.stat().st_mode:o})"


def test_sim_node_help_via_ament(prefix):
    r = run_in_netns([str(prefix / "lib" / "rotor_hht" / "rotor_sim_node"), "--help"], timeout=60,
                     cwd="/", env={"PYTHONPATH": ""})
    assert r.returncode == 0, r.stderr[-2000:]
    assert "shaft.length_m" in r.stdout and "real_time_factor" in r.stdout


def test_sim_node_runs_via_ament(prefix):
    """A short real run (reduced model) that exits by itself, with the installed params file."""
    from ament_index_python import get_package_share_directory

    params = Path(get_package_share_directory("rotor_hht")) / "config" / "paper_crack.yaml"
    exe = prefix / "lib" / "rotor_hht" / "rotor_sim_node"
    r = run_in_netns([str(exe), "--ros-args", "--params-file", str(params), "-p", "duration_s:=0.5",
                      "-p", "real_time_factor:=0.0"], timeout=300, cwd="/", env={"PYTHONPATH": ""})
    assert r.returncode == 0, r.stderr[-3000:]
    assert "crack True" in r.stderr and "published 2636 samples" in r.stderr, r.stderr[-3000:]


def test_monitor_executable_starts(prefix):
    """The installed monitor executable, outside the source tree, lists its parameters."""
    from hht_monitor_node.params import param_specs

    r = run_in_netns([str(prefix / "lib" / "rotor_hht" / "hht_monitor_node"), "--help"], timeout=60,
                     cwd="/", env={"PYTHONPATH": ""})
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("usage: hht_monitor_node"), r.stdout[:500]
    params = r.stdout.split("parameters (default; constraints):", 1)[1]      # after the options
    listed = [ln.split(" (", 1)[0].strip() for ln in params.splitlines() if ln.startswith("  ") and not
              ln.startswith("   ") and " (" in ln]
    assert listed == [s.name for s in param_specs()]
    assert {"rotor_id", "revolutions", "torsional_hz", "channel_mode", "stale_timeout_s"} <= set(listed)


def test_scripts_in_the_tree_are_executable():
    for exe in EXECUTABLES:
        assert os.access(ROOT / "scripts" / exe, os.X_OK), f"chmod +x scripts/{exe}"
