"""Decisions identical live / replay / offline: a reference bag replayed with ``rotor-hht play``
into the live ``hht_monitor_node`` (inside a private network namespace, tests/ros_harness.py)
gives, window for window, the decisions of the offline analysis of the same bag."""
from __future__ import annotations

import json

import pytest
from ros_harness import ROOT, run_scenario

from hht_monitor_node.messages import STATUS_NAME, fault_fields
from hht_monitor_node.offline import run_mcap
from msgs_util.mcap_read import read_messages, read_raw
from msgs_util.topics import DIAGNOSTICS_TOPIC, FAULT_TOPIC, HHS_TOPIC, VIBRATION_TOPIC

pytestmark = pytest.mark.ros

BAG = ROOT / "bags" / "paper_crack_rub.mcap"


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    rec = tmp_path_factory.mktemp("replay") / "live_results.mcap"
    out = run_scenario("replay_identity", BAG, "--record", rec, "--rate", "2.0", "--windows", "12", timeout=240)
    assert out["up"] and out["rc_play"] == 0 and out["rc_monitor"] == 0, out["_stderr"][-4000:]
    return out, rec


def _window_key(f: dict):
    return (f["window"], f["fault"], f["window_decision"], f["scores"], f["first_index"], f["last_index"])


def _live_windows(rec) -> list[dict]:
    """The live recording's window decisions. A stale notice (``fault`` ``stale``: no input for longer than
    ``stale_after_s``, which a loaded machine can cause between the player's last chunk and the monitor's
    shutdown) is a statement about wall-clock time, not a window; it must say so and is set aside."""
    faults = [json.loads(m.msg.data) for m in read_messages(rec, FAULT_TOPIC)]
    others = [f for f in faults if "window_decision" not in f]
    assert all(f["fault"] == "stale" and f["stale"] is True and f["confidence"] == 0.0 for f in others), others
    return [f for f in faults if "window_decision" in f]


def test_the_monitor_received_the_bag_unchanged(replay):
    _, rec = replay
    sent = [m.data for m in read_raw(BAG, VIBRATION_TOPIC)]
    got = [m.data for m in read_raw(rec, VIBRATION_TOPIC)]
    assert got == sent


def test_live_decisions_equal_offline_per_window(replay):
    out, rec = replay
    offline = run_mcap(BAG)                                   # the node's defaults
    off = [json.loads(fault_fields(r)["data"]) for r in offline.results]
    live = _live_windows(rec)
    print("live:   ", [f["fault"] for f in live])
    print("offline:", [f["fault"] for f in off])
    assert len(off) == 12
    assert [_window_key(f) for f in live] == [_window_key(f) for f in off]
    for a, b in zip(live, off):
        assert a["features"] == b["features"] and a["evidence"] == b["evidence"]
    # what the scenario heard on the topic is the same
    heard = [f for f in out["faults"] if f["window_decision"] is not None]
    assert [(f["window"], f["fault"]) for f in heard] == [(f["window"], f["fault"]) for f in off]


def test_live_diagnostics_and_images_equal_offline(replay):
    _, rec = replay
    from hht_monitor_node import hhs_image as H
    from hht_monitor_node import messages as M
    offline = run_mcap(BAG)
    by_window = {}
    for m in read_messages(rec, DIAGNOSTICS_TOPIC):
        for st in m.msg.status:
            if st.name == STATUS_NAME:
                v = {kv.key: kv.value for kv in st.values}
                if v.get("window", "none") != "none":
                    by_window.setdefault(int(v["window"]), (int(st.level), v["decision"]))
    assert by_window == {r.index: (M.LEVEL_BYTES[r.level], r.decision) for r in offline.results}
    images = [bytes(m.msg.data) for m in read_messages(rec, HHS_TOPIC)]
    assert images == [H.hhs_rgb(r.hhs).tobytes() for r in offline.results]


def test_offline_analysis_of_the_live_recording_is_the_same(replay):
    """The node's own recording of its input (record_input) analysed offline: the live decisions again."""
    _, rec = replay
    live = _live_windows(rec)
    again = run_mcap(rec)
    assert [(r.index, r.decision, {k: round(v, 4) for k, v in r.scores.items()}) for r in again.results] == \
        [(f["window"], f["fault"], f["scores"]) for f in live]


def test_a_recording_cut_by_kill_9_is_analysed_up_to_the_crash(tmp_path):
    """The monitor killed (SIGKILL) while recording at real time: the file has no summary; the offline
    analysis reads it up to its last complete MCAP chunk, says it is truncated, and its decisions are
    those of the offline analysis of the bag, window for window, as far as they go."""
    from hht_monitor_node.analyze_mcap import analyze_mcap
    rec = tmp_path / "killed.mcap"
    out = run_scenario("replay_identity", BAG, "--record", rec, "--rate", "1.0", "--kill-after", "4", timeout=240)
    assert out["rc_monitor"] == -9 and len(out["faults"]) >= 4, out["_stderr"][-4000:]
    rep = analyze_mcap(rec, tmp_path / "out", figures=False, summary=False)
    assert rep["truncated"] and not rep["complete"] and "recording cut" in rep["note"]
    full = run_mcap(BAG)
    n = rep["n_windows"]
    print(f"killed after {len(out['faults'])} decisions; the cut file holds {rep['stream']['samples']} samples, "
          f"{n} windows: {rep['stop_reason']}")
    assert n >= 1
    assert [(w["index"], w["decision"], w["scores"]) for w in rep["windows"]] == \
        [(r.index, r.decision, {k: round(v, 4) for k, v in r.scores.items()}) for r in full.results[:n]]
    # and the monitor's own results in the cut file agree too
    live = [json.loads(m.msg.data) for m in read_messages(rec, FAULT_TOPIC)]
    assert live
    assert [(f["window"], f["fault"]) for f in live] == [(r.index, r.decision) for r in full.results[:len(live)]]
