"""The reference recordings in bags/: the expected decision per paper case, readable with rosbags,
the live node's topics / types / QoS, small, and reproduced by scripts/make_bags.py."""
from __future__ import annotations

import hashlib
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from hht_monitor_node.analyze_mcap import analyze_mcap
from msgs_util.bag_info import bag_info
from msgs_util.cdr import chunk_from_cdr
from msgs_util.mcap_read import read_raw
from msgs_util.mcap_write import qos_profile_yaml
from msgs_util.topics import (
    GROUND_TRUTH_TOPIC,
    MSG_TYPE,
    VIBRATION_TOPIC,
    resolve,  # noqa: E402
)

# the names the bags (recorded in the root namespace) hold
VIBRATION_TOPIC, GROUND_TRUTH_TOPIC = resolve(VIBRATION_TOPIC), resolve(GROUND_TRUTH_TOPIC)

ROOT = Path(__file__).resolve().parent.parent
BAGS = ROOT / "bags"
CASES = ("healthy", "crack", "rub", "crack_rub")
MANIFEST = json.loads((BAGS / "manifest.json").read_text())


def _make_bags():
    spec = importlib.util.spec_from_file_location("make_bags", ROOT / "scripts" / "make_bags.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _bag(case: str) -> Path:
    return BAGS / f"paper_{case}.mcap"


def test_the_four_bags_are_there_and_small():
    assert sorted(b["case"] for b in MANIFEST["bags"]) == sorted(CASES)
    total = 0
    for b in MANIFEST["bags"]:
        p = BAGS / b["file"]
        data = p.read_bytes()
        total += len(data)
        assert len(data) == b["bytes"] and hashlib.sha256(data).hexdigest() == b["sha256"], p
        assert b["duration_s"] >= 3.0 and b["windows"] >= 10
    assert total == MANIFEST["total_bytes"] <= 5 * 1024 * 1024


def test_readme_sizes_are_the_files():
    """bags/README.md's size column and total are the committed files' sizes (KiB, MiB rounded)."""
    import re
    text = (BAGS / "README.md").read_text()
    for case in CASES:
        m = re.search(rf"^\| `paper_{case}.mcap` \|.*\| (\d+) KiB \| {case} x \d+[^|]* \|$", text, re.M)
        assert m and int(m.group(1)) == round(_bag(case).stat().st_size / 1024), case
    total = sum(_bag(c).stat().st_size for c in CASES)
    assert f"{total / 2**20:.1f} MiB in total" in text


@pytest.mark.parametrize("case", CASES)
def test_bag_info_complete_and_gap_free(case):
    info = bag_info(_bag(case))
    assert info["complete"] and info["has_summary"] and not info["truncated"] and info["profile"] == "ros2"
    assert {t: v["type"] for t, v in info["topics"].items()} == \
        {VIBRATION_TOPIC: MSG_TYPE, GROUND_TRUTH_TOPIC: MSG_TYPE}
    for topic in (VIBRATION_TOPIC, GROUND_TRUTH_TOPIC):
        s = info["streams"][topic]
        assert s["ok"] and s["samples"] == 17280 and s["first_index"] == 0 and s["fs"] == pytest.approx(5270.4)
    assert info["streams"][VIBRATION_TOPIC]["channels"] == ["shaft_angle[deg]", "lateral_y[m]", "lateral_z[m]",
                                                            "torsional[rad]"]
    assert info["ros_distro"] == "jazzy"


@pytest.fixture(scope="module")
def analyses():
    return {case: analyze_mcap(_bag(case), None, figures=False, summary=False) for case in CASES}


@pytest.mark.parametrize("case", CASES)
def test_offline_analysis_gives_the_case_in_every_window(case, analyses):
    """Every paper case is periodic at the preset (the manifest's period > 0), so every window reads it on
    any machine: the held decision and the window's own."""
    rep = analyses[case]
    decisions = [w["decision"] for w in rep["windows"]]
    own = [w["window_decision"] for w in rep["windows"]]
    print(f"{case}: per-window decisions {decisions}; window alone {own}")
    assert rep["n_windows"] == 12 and rep["n_discarded"] == 0 and rep["events"] == {}
    assert _entry(case)["across_machines"]["period"] > 0
    assert decisions == own == [case] * 12, f"{case}: expected {case} in all 12 windows (bags/README.md)"


def test_bags_readable_with_rosbags():
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    for case in CASES:
        p = _bag(case)
        ours = {(m.topic, m.log_time_ns): chunk_from_cdr(m.data) for m in read_raw(p)}
        with AnyReader([p], default_typestore=ts) as r:
            assert {c.topic: (c.msgtype, c.msgcount) for c in r.connections} == \
                {VIBRATION_TOPIC: (MSG_TYPE, 192), GROUND_TRUTH_TOPIC: (MSG_TYPE, 192)}
            for c in r.connections:
                (q,) = c.ext.offered_qos_profiles
                assert (q.reliability.name, q.durability.name, q.history.name, q.depth) == \
                    ("RELIABLE", "VOLATILE", "KEEP_LAST", 1000)
            n = 0
            for con, t, raw in r.messages():
                msg = r.deserialize(raw, con.msgtype)
                mine = ours[(con.topic, t)]
                assert msg.layout.dim[0].label.startswith("sample;v=1;fs=")
                wire = np.asarray(msg.data).reshape(mine.n, -1)
                assert np.array_equal(wire, mine.wire_array())
                n += 1
            assert n == 384
        with Reader(p) as r:                       # the rosbag2 reader on the bare file
            assert r.message_count == 384 and r.duration > 0


def test_topics_and_qos_are_the_live_nodes():
    """The bags' offered QoS is the chunk topics' profile, msgs_util.topics.CHUNK_QOS (the one the
    simulator node offers: it builds its QoSProfile from that spec)."""
    from msgs_util.topics import CHUNK_QOS
    node_src = (ROOT / "rotor_sim_node" / "node.py").read_text()
    assert "topics.CHUNK_QOS.to_rclpy(" in node_src
    want = qos_profile_yaml(CHUNK_QOS.reliability, CHUNK_QOS.durability, "keep_last", CHUNK_QOS.depth)
    from msgs_util.mcap_read import ScanInfo
    for case in CASES:
        info = ScanInfo(str(_bag(case)))
        for _ in read_raw(_bag(case), info=info):
            pass
        assert set(info.channels) == {VIBRATION_TOPIC, GROUND_TRUTH_TOPIC}
        for ch in info.channels.values():
            assert ch["metadata"]["offered_qos_profiles"] == want
            assert ch["encoding"] == "cdr"


def test_ground_truth_matches_the_case():
    for case in CASES:
        truth = [chunk_from_cdr(m.data) for m in read_raw(_bag(case), GROUND_TRUTH_TOPIC)]
        contact = np.concatenate([c.column("contact") for c in truth])
        crack = np.concatenate([c.column("crack_open_fraction") for c in truth])
        assert (contact.any()) == (case in ("rub", "crack_rub")), case
        assert (np.ptp(crack) > 0.1) == (case in ("crack", "crack_rub")), case
        # penetration e_r - clearance (negative while clear) and the normal force travel with the samples
        pen = np.concatenate([c.column("penetration") for c in truth])
        fn = np.concatenate([c.column("normal_force") for c in truth])
        rub = case in ("rub", "crack_rub")
        assert (np.max(fn) > 1.0) == rub and np.all(fn >= 0), case
        assert (np.min(pen) < -1e-7) == rub and np.all(pen < 1e-5), case


def _entry(case: str) -> dict:
    return next(b for b in MANIFEST["bags"] if b["case"] == case)


def test_the_manifest_says_what_holds_where():
    """Periodic at the preset: healthy and crack (period 1), rub (period 2) and crack_rub (period 1), as in
    the paper; each carries the tolerance relative to the peak-to-peak, and the machine that made it."""
    periods = {c: _entry(c)["across_machines"]["period"] for c in CASES}
    assert periods == {"healthy": 1, "crack": 1, "rub": 2, "crack_rub": 1}
    for c in CASES:
        assert _entry(c)["across_machines"]["tolerance_relative_to_peak_to_peak"] == _make_bags().PERIODIC_TOL
    assert {"arch", "blas"} <= set(MANIFEST["machine"]) and MANIFEST["machine"]["blas"]


@pytest.mark.parametrize("case", CASES)
def test_regenerating_reproduces_the_bag(tmp_path, case):
    """On any machine: what bags/manifest.json says holds across machines (scripts/make_bags.py: exact
    headers, indices and angles; a periodic case within 1e-6 of each channel's peak-to-peak and the same
    period; crack_rub's statistics within the ensemble's bounds). On the machine and libraries that made
    the bags: the same bytes."""
    mb = _make_bags()
    new = tmp_path / f"paper_{case}.mcap"
    summary = mb.make_bag(case, new)
    old = _bag(case)
    assert mb.compare(_entry(case), old, new) == []
    if mb.same_machine(MANIFEST):
        assert new.read_bytes() == old.read_bytes()
        assert summary["sha256"] == _entry(case)["sha256"]


def test_the_checks_catch_a_changed_model(tmp_path):
    """The cross-machine checks are not vacuous: an unbalance 1e-4 larger moves the periodic rub case by far
    more than 1e-6 of its peak-to-peak; so does a shallower crack (a/D 0.25) the periodic crack_rub."""
    mb = _make_bags()
    for case, changes in (("rub", {"unbalance.eccentricity_m": 1.0597e-05 * (1 + 1e-4)}),
                          ("crack_rub", {"crack.depth_ratio": 0.25})):
        p = tmp_path / f"{case}.mcap"
        mb.make_bag(case, p, changes=changes)
        bad = mb.compare(_entry(case), _bag(case), p)
        assert bad and all("peak-to-peak" in b or "contact" in b or "period" in b for b in bad), bad


#: the lightly damped preset's fields (rotor_sim_node.model.config): crack_rub is not periodic there
LIGHT = {"damping.ratio": 0.0035, "rub.offset_y_m": 6.1e-7}


def test_a_case_that_is_not_periodic_is_compared_by_the_statistics_of_an_ensemble(tmp_path):
    """crack_rub of the lightly damped preset is not periodic: its bag gets period 0 and statistics bounds
    from an ensemble (stator offset changed in the 9th digit); another trajectory of the same motion
    (k = 1001) passes the comparison though its samples differ completely, a shallower crack (a/D 0.25)
    does not, and decisions of a healthy rotor fail the decisions' share."""
    from rotor_sim_node.model.config import preset
    light = preset("paper_light_damping", "crack_rub")
    assert (light.damping.ratio, light.rub.offset_y_m) == (LIGHT["damping.ratio"], LIGHT["rub.offset_y_m"])
    mb = _make_bags()
    windows = 6
    bag = tmp_path / "light.mcap"
    entry = mb.make_bag("crack_rub", bag, windows=windows, changes=LIGHT)
    entry["across_machines"] = mb.across_machines("crack_rub", bag, members=8, windows=windows, changes=LIGHT,
                                                  log=None)
    across = entry["across_machines"]
    assert across["period"] == 0 and set(across["statistics"]) == set(mb.STATISTICS)
    other = tmp_path / "other.mcap"
    mb.make_bag("crack_rub", other, windows=windows,
                changes={**LIGHT, "rub.offset_y_m": LIGHT["rub.offset_y_m"] * (1 + 1001 * mb.PERTURBATION)})
    a, b = mb.read_bag(bag), mb.read_bag(other)
    assert np.max(np.abs(a["lateral_y"] - b["lateral_y"])) > 0.1 * np.ptp(a["lateral_y"])   # another trajectory
    assert mb.compare(entry, bag, other) == []
    shallow = tmp_path / "shallow.mcap"
    mb.make_bag("crack_rub", shallow, windows=windows, changes={**LIGHT, "crack.depth_ratio": 0.25})
    assert any("outside the ensemble" in x for x in mb.compare(entry, bag, shallow))
    assert mb.compare_decisions(entry, [["healthy"] * windows] * 8)
