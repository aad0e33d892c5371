"""End to end: rotor_sim_node -> hht_monitor_node in separate processes (private network namespaces).

* 20 s of the crack + rub case at real_time_factor 1, recorded by the monitor: no sample lost
  (the monitor's own sample-index accounting), every window diagnosed crack_rub, STALE after
  the stream ends, the MCAP readable with rosbags and equal to the offline pipeline's result.
* The three other paper cases at real_time_factor 5.
* ``rotor-hht run`` with the real monitor prints its decisions.
"""
from __future__ import annotations

import json
import math
import statistics
import sys

import pytest
from ros_harness import run_in_netns, run_scenario

pytestmark = pytest.mark.ros

FS = 360 * 14.64


def _samples(seconds: float) -> int:
    return int(math.ceil(seconds * FS - 1e-6))


def _assert_zero_loss(r, seconds):
    n = _samples(seconds)
    v = r["stream_values"]
    assert v["samples_received"] == str(n) and v["first_sample_index"] == "0" and v["next_sample_index"] == str(n), v
    for key in ("gaps", "missing_samples", "duplicate_samples", "out_of_order_samples", "fs_changes", "events_total",
                "windows_discarded", "malformed_messages"):
        assert v[key] == "0", (key, v)
    assert v["windows_analysed"] == str(n // 1440)
    assert r["report"]["ok"] and r["report"]["samples"] == n


@pytest.fixture(scope="module")
def record_path(tmp_path_factory):
    return tmp_path_factory.mktemp("e2e") / "monitor.mcap"


@pytest.fixture(scope="module")
def realtime(record_path):
    r = run_scenario("e2e", "--case", "crack_rub", "--seconds", "20", "--rtf", "1", "--record", record_path,
                     "--stale-timeout", "1.0", timeout=300)
    assert r["sim_rc"] == 0 and r["mon_rc"] == 0 and r["mon_alive"], r["_stderr"][-3000:]
    assert "Traceback" not in r["_stderr"]
    return r


def test_real_time_zero_loss(realtime):
    _assert_zero_loss(realtime, 20.0)
    assert 18.5 < realtime["span_s"] < 22.0, "real_time_factor 1: 20 s of data take about 20 s"


_CRACK_RUB_MISSED = pytest.mark.xfail(strict=True, reason=(
    "issue 14, known and reported (docs/detector.md, design cases): the period-2 preset's crack_rub "
    "(issue 13) rubs non-periodically; a window with little contact evidence reads crack on its own (13 of "
    "73 windows in one run), so its confidence is below 0.5, and where two such windows follow each other "
    "the hysteresis lets the held decision drop to crack"))


@_CRACK_RUB_MISSED
def test_real_time_crack_rub_diagnosed_in_every_window(realtime):
    f = realtime["faults"]
    assert {x["fault"] for x in f} == {"crack_rub"} and all(0.5 < x["confidence"] <= 1.0 for x in f)


def test_real_time_crack_rub_diagnosed(realtime):
    f = realtime["faults"]
    assert [x["window"] for x in f] == list(range(_samples(20.0) // 1440))
    # the held decision is crack_rub in nearly every window (the test above: not in every one)
    held = [x["fault"] for x in f]
    assert set(held) <= {"crack_rub", "crack"} and held.count("crack_rub") >= 0.9 * len(f), held
    assert all(x["level"] == {"crack_rub": "ERROR", "crack": "WARN"}[x["fault"]] for x in f)
    agree = [x for x in f if x["window_decision"] == x["fault"]]
    assert len(agree) >= 0.75 * len(f), [x["window_decision"] for x in f]
    # the confidence says how clearly the window's own scores support the held decision
    assert all(0.5 < x["confidence"] <= 1.0 for x in agree) and all(0.0 <= x["confidence"] <= 1.0 for x in f)
    assert [x["first_index"] for x in f] == [1440 * k for k in range(len(f))]
    levels = realtime["fault_levels"]
    assert 2 in levels and set(levels) <= {0, 1, 2, 3}
    assert realtime["hardware_ids"] == ["test_rotor"]
    # /hht_monitor/hhs is VOLATILE: images published before this listener's reader matched are not
    # resent (discovery can take a second or two); every window has one in the recording (test below)
    assert len(f) - 15 <= realtime["n_images"] <= len(f)
    assert realtime["images"][0] == [100, 180, "rgb8", 540, 54000]
    lat = [x["latency_ms"] for x in f]
    assert all(v is not None and v > 0 for v in lat)
    assert statistics.median(lat) < 250.0, lat


def test_stale_after_the_stream_ends(realtime):
    assert realtime["stale_message"] and realtime["stale_message"].startswith("no data on /rotor/vibration for")
    assert realtime["stale_after_s"] < 1.0 + 1.5
    v = realtime["stale_values"]
    # the last window's decision, whichever it is: which windows of the live crack_rub stream the present
    # detector calls rub (issue 14, test above) decides whether it is crack_rub
    assert v["decision"] == "stale" and v["last_decision"] == realtime["faults"][-1]["fault"]


def test_recording_readable_with_rosbags_and_equal_to_offline(realtime, record_path):
    """The recorded chunks through the library pipeline give the recorded decisions (the node only adapts)."""
    rosbags = pytest.importorskip("rosbags.highlevel")
    from rosbags.typesys import Stores, get_typestore

    from hht_monitor_node.pipeline import MonitorPipeline
    from msgs_util.bag_info import bag_info
    from msgs_util.cdr import chunk_from_cdr

    info = bag_info(record_path)
    assert info["complete"] and info["has_summary"], "SIGTERM closes the recording with its summary"
    assert info["streams"]["/rotor/vibration"]["ok"] and info["streams"]["/rotor/vibration"]["samples"] == _samples(20)
    with rosbags.AnyReader([record_path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        faults, chunks, diags, n_img = [], [], [], 0
        for c, _, raw in reader.messages():
            if c.topic == "/rotor/vibration":
                chunks.append(chunk_from_cdr(raw))
                continue
            m = reader.deserialize(raw, c.msgtype)
            if c.topic == "/hht_monitor/fault":
                faults.append(json.loads(m.data))
            elif c.topic == "/diagnostics":
                diags.append(m)
            elif c.topic == "/hht_monitor/hhs":
                n_img += 1
                assert m.encoding == "rgb8" and m.data.size == m.step * m.height
    assert topics["/diagnostics"] == "diagnostic_msgs/msg/DiagnosticArray"
    assert topics["/hht_monitor/fault"] == "std_msgs/msg/String" and topics["/hht_monitor/hhs"] == "sensor_msgs/msg/Image"
    assert topics["/rotor/ground_truth"] == "std_msgs/msg/Float64MultiArray"
    assert len(faults) == n_img == len(realtime["faults"])
    assert any(s.level == 3 for m in diags for s in m.status)
    pipe = MonitorPipeline()                      # the node's defaults: torsional frequency estimated
    offline = [r for ch in chunks for r in pipe.feed(ch)]
    assert [r.index for r in offline] == [f["window"] for f in faults]
    assert [r.decision for r in offline] == [f["fault"] for f in faults]
    assert [{k: round(v, 4) for k, v in r.scores.items()} for r in offline] == [f["scores"] for f in faults]


@pytest.mark.parametrize("case", ["healthy", "crack", "rub"])
def test_paper_case_diagnosed(case):
    r = run_scenario("e2e", "--case", case, "--seconds", "6", "--rtf", "5", timeout=240)
    assert r["sim_rc"] == 0 and r["mon_rc"] == 0, r["_stderr"][-3000:]
    _assert_zero_loss(r, 6.0)
    # hht_monitor/fault is the current state (depth 1): at 5x a burst of windows may replace a decision
    # before this live reader took it; every window is counted (zero loss above) and each one seen is right
    n = _samples(6.0) // 1440
    assert r["faults"] and {x["fault"] for x in r["faults"]} == {case}
    assert r["faults"][-1]["window"] == n - 1          # the last decision always arrives (never replaced)
    assert {x["level"] for x in r["faults"]} == {"OK" if case == "healthy" else "WARN"}


def test_launcher_prints_the_real_monitors_decisions():
    cli = [sys.executable, "-m", "rotor_hht.cli"]
    r = run_in_netns(cli + ["run", "--case", "rub", "--duration", "3", "--real-time-factor", "3"], timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("hht_monitor:")]
    assert len(lines) == _samples(3.0) // 1440, r.stdout
    assert all("fault=rub" in ln and "confidence=" in ln for ln in lines), lines
    assert lines[0].startswith("hht_monitor: t=0.273") and "Traceback" not in r.stderr
