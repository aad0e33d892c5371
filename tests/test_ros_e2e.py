"""End to end: rotor_sim_node -> hht_monitor_node in separate processes (private network namespaces).

* 20 s of the crack + rub case at real_time_factor 1, recorded by the monitor: no sample lost
  (the monitor's own sample-index accounting), every window decided, crack_rub in every one (period-1 at the
  preset: the same orbit on any machine), STALE after the stream ends, the MCAP readable
  with rosbags and equal to the offline pipeline's result.
* The three other paper cases at real_time_factor 5.
* ``rotor-hht run`` with the real monitor prints its decisions.
"""
from __future__ import annotations

import json
import math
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
    # how fast the nodes keep up with real time (CPU use, latency) is a figure of rotor-hht bench-ros


#: the level of each held decision (REP-107: OK healthy, WARN one fault, ERROR both)
_LEVELS = {"healthy": "OK", "crack": "WARN", "rub": "WARN", "crack_rub": "ERROR"}


@pytest.fixture(scope="module")
def recorded_faults(realtime, record_path):
    """The fault JSON of every window, as the monitor recorded it (the live topic is the current state,
    depth 1: a live reader that matched late or was slow misses some; the recording has them all)."""
    from msgs_util.mcap_read import read_messages
    recorded = [json.loads(m.msg.data) for m in read_messages(record_path, "/hht_monitor/fault")]
    return [f for f in recorded if f["fault"] != "stale"]          # the windows' decisions, not the stale notice


def test_real_time_crack_rub_diagnosed(realtime, recorded_faults):
    """crack_rub is period-1 at the preset (docs/rub_regime.md), the same orbit on any machine: every one of
    the 73 windows reads crack_rub, on its own and held."""
    f = recorded_faults
    n = _samples(20.0) // 1440
    # every window decided, in order, each over its own 1440 samples
    assert [x["window"] for x in f] == list(range(n))
    assert [x["first_index"] for x in f] == [1440 * k for k in range(n)]
    assert [x["last_index"] for x in f] == [1440 * k + 1439 for k in range(n)]
    held = [x["fault"] for x in f]
    own = [x["window_decision"] for x in f]
    assert own == ["crack_rub"] * n, own
    assert held == ["crack_rub"] * n, held
    assert all(x["scores"]["crack"] > 0.5 and x["scores"]["rub"] > 0.5 for x in f), [x["scores"] for x in f]
    # each decision with its level, and a confidence that says how clearly the window supports it
    assert all(x["level"] == _LEVELS[x["fault"]] for x in f)
    assert all(0.0 <= x["confidence"] <= 1.0 for x in f)
    assert all(x["confidence"] > 0.5 for x in f if x["window_decision"] == x["fault"])
    # every decision carries the time it took (the figures: rotor-hht bench-ros)
    assert all(x["latency_ms"] is not None and x["latency_ms"] > 0 for x in f)
    assert all(x["processing_ms"] is not None and x["processing_ms"] > 0 for x in f)


def test_the_live_reader_gets_recorded_decisions_and_the_last(realtime, recorded_faults):
    """What the live listener took from hht_monitor/fault (reliable, transient local, depth 1) are the
    recorded decisions of those windows, in order, and always the last one."""
    live = realtime["faults"]
    n = _samples(20.0) // 1440
    assert live and live[-1]["window"] == n - 1
    windows = [x["window"] for x in live]
    assert windows == sorted(set(windows))
    by_window = {x["window"]: x for x in recorded_faults}
    for x in live:
        rec = by_window[x["window"]]
        for k in ("fault", "window_decision", "level", "confidence", "scores", "first_index", "last_index"):
            assert x[k] == rec[k], (x["window"], k, x[k], rec[k])
    levels = realtime["fault_levels"]
    assert set(levels) <= {0, 1, 2, 3}
    # the diagnostics (every window, and each second) say ERROR when crack_rub is held
    assert (2 in levels) == ("crack_rub" in [x["fault"] for x in recorded_faults])
    assert realtime["hardware_ids"] == ["test_rotor"]
    # /hht_monitor/hhs is VOLATILE: images published before this listener's reader matched are not resent
    # (discovery takes its time); every window has one in the recording (test below)
    assert 0 < realtime["n_images"] <= n
    assert realtime["images"][0] == [100, 180, "rgb8", 540, 54000]


def test_stale_after_the_stream_ends(realtime):
    assert realtime["stale_message"] and realtime["stale_message"].startswith("no data on /rotor/vibration for")
    v = realtime["stale_values"]
    # STALE only once the monitor has had no data for longer than stale_timeout_s (1.0 s here), by its own clock
    assert float(v["silent_s"]) > 1.0, v
    # the last window's decision, whichever it is, is kept in the STALE status
    assert v["decision"] == "stale" and v["last_decision"] == realtime["faults"][-1]["fault"]
    # the fault topic says so too: a stale notice naming the last window's decision, never that decision alone
    st = realtime["stale"]
    assert st and st[-1]["stale"] is True and st[-1]["last_fault"] == realtime["faults"][-1]["fault"]
    assert st[-1]["last_window"] == realtime["faults"][-1]["window"]
    assert v["last_window"] == str(realtime["faults"][-1]["window"])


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
            if c.topic == "/hht_monitor/fault" and json.loads(m.data)["fault"] != "stale":
                faults.append(json.loads(m.data))
            elif c.topic == "/diagnostics":
                diags.append(m)
            elif c.topic == "/hht_monitor/hhs":
                n_img += 1
                assert m.encoding == "rgb8" and m.data.size == m.step * m.height
    assert topics["/diagnostics"] == "diagnostic_msgs/msg/DiagnosticArray"
    assert topics["/hht_monitor/fault"] == "std_msgs/msg/String" and topics["/hht_monitor/hhs"] == "sensor_msgs/msg/Image"
    assert topics["/rotor/ground_truth"] == "std_msgs/msg/Float64MultiArray"
    assert len(faults) == n_img == _samples(20.0) // 1440                 # every window, with its image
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
