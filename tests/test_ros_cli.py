"""``rotor-hht run | record | play`` (rotor_hht.ros_run, rotor_hht.ros_tools), inside private network namespaces."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from ros_harness import ROOT, run_in_netns, run_scenario, test_env

from msgs_util.bag_info import bag_info
from msgs_util.mcap_read import read_raw
from rotor_hht.netns import in_private_netns, netns_argv

pytestmark = pytest.mark.ros

CLI = [sys.executable, "-m", "rotor_hht.cli"]


def test_netns_helpers():
    assert netns_argv(["a b", "c"])[-2:] == ["a b", "c"]
    r = run_in_netns([sys.executable, "-c", "from rotor_hht.netns import in_private_netns as f; print(f())"])
    assert r.stdout.strip() == "True"
    env = test_env(17)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and env["ROS_DOMAIN_ID"] == "17"
    assert sys.prefix in env["AMENT_PREFIX_PATH"].split(":")


def test_run_records_every_sample(tmp_path):
    out = tmp_path / "run.mcap"
    r = run_in_netns(CLI + ["run", "--case", "crack", "--duration", "2", "--record", str(out)], timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    info = bag_info(out)
    assert info["complete"]
    for topic in ("/rotor/vibration", "/rotor/ground_truth"):
        s = info["streams"][topic]
        assert s["ok"] and s["first_index"] == 0 and s["samples"] == 10541, s
    assert "/diagnostics" in info["topics"]


@pytest.mark.skipif(in_private_netns(), reason="tests the re-exec from outside a namespace")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_run_enters_a_namespace_and_stops_cleanly(tmp_path, sig):
    """Started outside a namespace, ``run`` re-executes itself under unshare -n; a signal stops it all."""
    out = tmp_path / "run.mcap"
    proc = subprocess.Popen(CLI + ["run", "--case", "rub", "--record", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 100_000):
        time.sleep(0.2)
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        import os
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    assert proc.returncode == 0, err[-3000:]
    assert "Traceback" not in err
    info = bag_info(out)
    assert info["complete"] and info["streams"]["/rotor/vibration"]["ok"]
    assert info["streams"]["/rotor/vibration"]["samples"] > 0


@pytest.mark.parametrize("sig", ["INT", "TERM"])
def test_record_closes_the_file_on_a_signal(tmp_path, sig):
    out = tmp_path / "rec.mcap"
    r = run_scenario("record", "--out", out, "--signal", sig)
    assert r["sim_rc"] == 0 and r["rec_rc"] == 0, r["_stderr"][-3000:]
    info = bag_info(out)
    assert info["complete"] and info["has_summary"]
    s = info["streams"]["/rotor/vibration"]
    assert s["ok"] and s["first_index"] == 0 and s["samples"] == 10541
    chan = info["topics"]["/rotor/vibration"]
    assert chan["type"] == "std_msgs/msg/Float64MultiArray"


def test_record_keeps_the_offered_qos(tmp_path):
    out = tmp_path / "rec.mcap"
    run_scenario("record", "--out", out, "--seconds", "0.5")
    from msgs_util.mcap_read import ScanInfo
    info = ScanInfo(str(out))
    list(read_raw(out, info=info))
    qos = info.channels["/rotor/vibration"]["metadata"]["offered_qos_profiles"]
    assert "reliability: reliable" in qos and "durability: volatile" in qos   # DDS does not tell the depth


def test_play_republishes_with_timing(tmp_path):
    out = tmp_path / "rec.mcap"
    r = run_scenario("record", "--out", out)
    assert r["rec_rc"] == 0
    r = run_scenario("play", out, "--rate", "2")
    assert r["rc"] == 0, r["_stderr"][-3000:]
    assert r["received"] == r["recorded"] > 0 and r["identical"]
    assert r["report"]["ok"] and r["report"]["samples"] == 10541
    assert abs(r["span_played_s"] - r["span_recorded_s"] / 2) < 0.3


def test_play_missing_file():
    r = subprocess.run(CLI + ["play", "/nonexistent.mcap"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2 and "no such file" in r.stderr


def test_run_rejects_bad_arguments():
    r = subprocess.run(CLI + ["run", "--duration", "-1"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 2 and "--duration" in r.stderr


def test_run_prints_the_monitor_decisions(tmp_path):
    """With a stand-in monitor (tests/_ros_fake_monitor.py): both nodes start, decisions are printed."""
    from ros_harness import TESTS

    cmd = f"{sys.executable} {TESTS / '_ros_fake_monitor.py'}"
    r = run_in_netns(CLI + ["run", "--case", "healthy", "--duration", "3"], timeout=300,
                     env={"ROTOR_HHT_MONITOR_CMD": cmd})
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("hht_monitor:")]
    assert len(lines) == 3, r.stdout
    assert lines[0].startswith("hht_monitor: t=1.0") and "fault=healthy" in lines[0]
    assert lines[-1].startswith("hht_monitor: t=3.0 s") and "3 monitor decisions" in r.stderr
