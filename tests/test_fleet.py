"""Three rotors' monitors in one process (``hht_monitor_node --namespaces``), fed live by one player
process: each rotor decides as the offline analysis of its bag, window for window, and keeps the
topics, parameters, ``/diagnostics`` names and hardware_id a node of its own would have; SIGTERM
ends the process cleanly. No timing is asserted (the speed is ``rotor-hht bench-fleet``'s)."""
from __future__ import annotations

import json

import pytest
from ros_harness import ROOT, run_scenario

from hht_monitor_node.messages import fault_fields
from hht_monitor_node.offline import run_mcap
from msgs_util.mcap_read import read_messages, read_raw
from msgs_util.topics import status_name

pytestmark = pytest.mark.ros

ROTORS = {"r1": "crack", "r2": "rub", "r3": "crack_rub"}
HW = {"r1": "r1", "r2": "rotor_two", "r3": "r3"}


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    r = run_scenario("fleet", "--out", out, timeout=400)
    assert r["up"] and r["player_rc"] == 0, r["_stderr"][-4000:]
    return r


def _window_key(f: dict):
    return (f["window"], f["fault"], f["window_decision"], f["scores"], f["first_index"], f["last_index"])


@pytest.mark.parametrize("ns", list(ROTORS))
def test_each_rotor_decides_as_the_offline_analysis_of_its_bag(fleet, ns):
    off = [json.loads(fault_fields(r)["data"]) for r in run_mcap(ROOT / "bags" / f"paper_{ROTORS[ns]}.mcap").results]
    live = fleet["faults"][ns]
    assert len(off) == 12
    assert [f["fault"] for f in live] == [ROTORS[ns]] * 12
    assert [_window_key(f) for f in live] == [_window_key(f) for f in off]
    for a, b in zip(live, off):
        assert a["features"] == b["features"] and a["evidence"] == b["evidence"]
    assert {f["hardware_id"] for f in live} == {HW[ns]}


def test_diagnostics_names_and_hardware_id_per_namespace(fleet):
    names = {tuple(x) for x in fleet["status_names"]}
    for ns, hw in HW.items():
        for task in ("fault", "input stream"):
            assert (status_name("hht_monitor_node", task, hw), hw) in names, (ns, task, sorted(names))
    assert {hw for _, hw in names} == set(HW.values())
    assert fleet["stale"] == {ns: True for ns in ROTORS}
    for ns in ROTORS:                                  # the stale decision on each rotor's own fault topic
        assert [f["last_window"] for f in fleet["stale_faults"][ns]] == [11], fleet["stale_faults"]
        assert fleet["stale_faults"][ns][0]["hardware_id"] == HW[ns]


def test_parameters_per_rotor(fleet):
    before, after = fleet["params_before"], fleet["params_after"]
    assert {ns: p["stale_timeout_s"] for ns, p in before.items()} == {ns: 1.0 for ns in ROTORS}   # /** applies to all
    assert {ns: p["rotor_id"] for ns, p in before.items()} == {"r1": "", "r2": "rotor_two", "r3": ""}
    assert {ns: p["publish_image"] for ns, p in before.items()} == {"r1": True, "r2": True, "r3": False}
    assert before["r1"]["record"] == fleet["record"] and before["r2"]["record"] == before["r3"]["record"] == ""
    assert fleet["set_r1"] == [True, ""]
    assert {ns: p["event_hold_s"] for ns, p in after.items()} == {"r1": 3.0, "r2": 5.0, "r3": 5.0}
    assert fleet["images"] == {"r1": 12, "r2": 12, "r3": 0}


def test_recording_per_rotor(fleet):
    topics = {m.topic for m in read_raw(fleet["record"])}
    assert topics and all(t.startswith("/r1/") or t == "/diagnostics" for t in topics), topics
    rec = [json.loads(m.msg.data) for m in read_messages(fleet["record"], "/r1/hht_monitor/fault")]
    assert [_window_key(f) for f in rec if f["fault"] != "stale"] == [_window_key(f) for f in fleet["faults"]["r1"]]


def test_sigterm_is_a_clean_exit(fleet):
    assert fleet["fleet_rc"] == 0 and not fleet["traceback"], fleet["_stderr"][-4000:]
